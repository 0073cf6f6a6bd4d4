cmake_minimum_required(VERSION 3.22)
project(merge_bench VERSION 0.1.0 LANGUAGES CXX)

# Release by default: planning times are only meaningful in optimised builds.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MERGE_BUILD_TESTS "Build the unit tests" ON)
option(MERGE_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ON)
# The Python module merge_bench and the "python" planner type (issue 21): pybind11, python3-dev.
option(MERGE_BUILD_PYTHON "Build the merge_bench Python module and the python planner" ON)

# Debian's GeographicLib ships only a Find module.
list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fcl REQUIRED)
find_package(pugixml REQUIRED)
find_package(GeographicLib REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(TBB REQUIRED)  # experiments: parallel runs (run_experiment --jobs)

if(MERGE_BUILD_PYTHON)
  # Debian's python3 (its numpy, matplotlib and pytest are the python3-* packages), not one
  # earlier on PATH (pyenv, a venv), unless Python3_EXECUTABLE is given.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development)
  find_package(pybind11 2.6 CONFIG REQUIRED)
  # Every library goes into the merge_bench extension module: position-independent code.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  # With -fPIC, GCC treats every exported function as interposable and inlines none of them
  # into its callers in the same file (Lane::TableIndex into PositionFast, HeadingFast): the
  # pomdp_abt model step was 13-15 % slower (pomdp_abt_benchmark). Nothing here is meant to be
  # interposed.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-fno-semantic-interposition)
  endif()
  # Where the merge_bench package is assembled in the build tree (PYTHONPATH=build/python).
  set(MERGE_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python)
endif()

add_compile_options(-Wall -Wextra -Wpedantic)

# Sanitizer and libFuzzer builds (MERGE_SANITIZE, MERGE_BUILD_FUZZERS).
include(cmake/MergeHardening.cmake)

# Every target includes from the repository root: #include "models/lane.h".
set(MERGE_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(utilities)
add_subdirectory(models)
add_subdirectory(recordings)
add_subdirectory(scenarios)
add_subdirectory(simulation)
add_subdirectory(planners)
add_subdirectory(metrics)
add_subdirectory(experiments)
if(MERGE_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(MERGE_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(MERGE_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()
