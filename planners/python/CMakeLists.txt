# The Python planner ("python", issue 21): a planner written in Python (a subclass of
# merge_bench.Planner) run by run_experiment like any other. Built with MERGE_BUILD_PYTHON.
#
# Linking: the executables (run_experiment, tests, tools) embed the interpreter and link
# libpython; the merge_bench extension module, loaded into a python3 process, must not (Debian's
# python3 has the interpreter linked in statically: a second libpython in the process breaks
# it). merge_planners therefore links libpython only into consumers that do not set the target
# property MERGE_PYTHON_EXTENSION (python/CMakeLists.txt sets it on the module).
if(MERGE_BUILD_PYTHON)
  target_sources(merge_planners PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/python_planner.cc
                                        ${CMAKE_CURRENT_SOURCE_DIR}/python_runtime.cc
                                        ${CMAKE_CURRENT_SOURCE_DIR}/python_convert.cc)
  target_compile_definitions(merge_planners PUBLIC MERGE_WITH_PYTHON=1
                             PRIVATE MERGE_PYTHON_PACKAGE_DIR="${MERGE_PYTHON_PACKAGE_DIR}")
  target_link_libraries(merge_planners PUBLIC pybind11::headers Python3::Module
    "$<$<NOT:$<BOOL:$<TARGET_PROPERTY:MERGE_PYTHON_EXTENSION>>>:Python3::Python>")
endif()
