# merge_bench — the Python module (issue 21): merge_bench.Env (the closed-loop simulation as a
# Gymnasium-shaped environment) and merge_bench.Planner (planners written in Python, run by
# run_experiment as the planner type "python", planners/python/). The package is assembled in
# ${MERGE_PYTHON_PACKAGE_DIR} (build/python): export PYTHONPATH=$PWD/build/python to import it
# from the build tree; `cmake --install build` installs it into MERGE_PYTHON_INSTALL_DIR.
pybind11_add_module(merge_bench_core MODULE NO_EXTRAS module.cc env_core.cc)
target_link_libraries(merge_bench_core PRIVATE merge::experiments)
target_include_directories(merge_bench_core PRIVATE ${MERGE_SOURCE_ROOT})
# No libpython in the module (planners/python/CMakeLists.txt explains the property).
set_target_properties(merge_bench_core PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${MERGE_PYTHON_PACKAGE_DIR}/merge_bench
  MERGE_PYTHON_EXTENSION ON)

set(MERGE_PYTHON_FILES __init__.py env.py planner.py spaces.py)
foreach(file IN LISTS MERGE_PYTHON_FILES)
  configure_file(merge_bench/${file} ${MERGE_PYTHON_PACKAGE_DIR}/merge_bench/${file} COPYONLY)
endforeach()

set(MERGE_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages/merge_bench"
    CACHE STRING "Where cmake --install puts the merge_bench package (relative to the prefix)")
install(TARGETS merge_bench_core LIBRARY DESTINATION ${MERGE_PYTHON_INSTALL_DIR})
list(TRANSFORM MERGE_PYTHON_FILES PREPEND merge_bench/)
install(FILES ${MERGE_PYTHON_FILES} DESTINATION ${MERGE_PYTHON_INSTALL_DIR})
