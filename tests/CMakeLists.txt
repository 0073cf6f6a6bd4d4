# One executable per *_test.cc file, so a test file only needs the libraries it links.
# merge_add_test_dir(DIR LIBS...) adds every DIR/*_test.cc with the given libraries.
function(merge_add_test_dir dir)
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cc)
  foreach(test_source IN LISTS test_sources)
    get_filename_component(test_name ${test_source} NAME_WE)
    add_executable(${test_name} ${test_source})
    target_link_libraries(${test_name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main GTest::gmock)
    target_compile_definitions(${test_name} PRIVATE MERGE_SOURCE_DIR="${MERGE_SOURCE_ROOT}")
    gtest_discover_tests(${test_name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endforeach()
endfunction()

merge_add_test_dir(utilities merge::utilities)
merge_add_test_dir(models merge::models fcl)
merge_add_test_dir(recordings merge::recordings)
merge_add_test_dir(scenarios merge::simulation)
merge_add_test_dir(simulation merge::simulation)
merge_add_test_dir(scenarios/mining merge::scenarios)
merge_add_test_dir(scenarios/suite merge::scenarios)
merge_add_test_dir(metrics merge::metrics)
merge_add_test_dir(planners merge::planners merge::simulation)
merge_add_test_dir(experiments merge::experiments)
merge_add_test_dir(planners/pomdp_abt/solver merge::abt_solver merge::abt_examples)

# Fuzz inputs: the regression test in every build; the libFuzzer targets with MERGE_BUILD_FUZZERS.
merge_add_test_dir(fuzz merge::experiments fmt::fmt)
if(MERGE_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# The merge_bench Python module and the python planner type (issue 21): pytest, one ctest entry
# per test file, against this build's package and run_experiment.
if(MERGE_BUILD_PYTHON)
  file(GLOB python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(test_file IN LISTS python_tests)
    get_filename_component(test_name ${test_file} NAME_WE)
    add_test(NAME python.${test_name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file})
    set_tests_properties(python.${test_name} PROPERTIES TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${MERGE_PYTHON_PACKAGE_DIR};MERGE_BUILD_DIR=${CMAKE_BINARY_DIR}")
  endforeach()
endif()

# The house's include rules (ARCHITECTURE.md): no room includes from a room above it, planners
# see the simulation through merge::observation only; and the checker's own self-test.
if(NOT TARGET Python3::Interpreter)
  find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter)
endif()
add_test(NAME layout.include_rules
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layout/check_include_rules.py
                 ${MERGE_SOURCE_ROOT})
add_test(NAME layout.include_rules_self_test
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layout/check_include_rules.py
                 --self-test)
