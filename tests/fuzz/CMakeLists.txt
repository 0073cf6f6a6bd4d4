# libFuzzer targets (MERGE_BUILD_FUZZERS=ON, clang; see cmake/MergeHardening.cmake): one
# executable <name>_fuzzer per entry of merge::fuzz::FuzzTargets() (fuzz_inputs.h), all built from
# fuzz_target.cc. Seeds: corpus/<name>/ (scripts/make_fuzz_corpus.py); dictionaries:
# dictionaries/{exid_csv,lanelet2_map,yaml_config}.dict; crashing inputs found so far:
# regressions/<name>/ (replayed in every build by fuzz_regression_test).
# scripts/run_hardening.sh runs each for FUZZ_SECONDS.
set(MERGE_FUZZ_TARGETS
    lanelet2_map exid_recording_meta exid_tracks_meta exid_tracks scenario_yaml experiment_config)
foreach(name IN LISTS MERGE_FUZZ_TARGETS)
  add_executable(${name}_fuzzer fuzz_target.cc)
  target_link_libraries(${name}_fuzzer PRIVATE merge::experiments fmt::fmt)
  target_compile_definitions(${name}_fuzzer PRIVATE MERGE_FUZZ_TARGET="${name}"
                             MERGE_SOURCE_DIR="${MERGE_SOURCE_ROOT}")
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
endforeach()
add_custom_target(merge_fuzzers)
list(TRANSFORM MERGE_FUZZ_TARGETS APPEND _fuzzer OUTPUT_VARIABLE MERGE_FUZZ_EXECUTABLES)
add_dependencies(merge_fuzzers ${MERGE_FUZZ_EXECUTABLES})
