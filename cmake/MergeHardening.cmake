# Hardening builds (issue 10): sanitizers for the whole project and libFuzzer targets.
#
#   MERGE_SANITIZE=ON       compiles and links every target (libraries, tools, tests, benchmarks)
#                           with AddressSanitizer + UndefinedBehaviorSanitizer, every UBSan check
#                           fatal (-fno-sanitize-recover=all). clang or gcc.
#   MERGE_BUILD_FUZZERS=ON  builds the libFuzzer targets of tests/fuzz (clang only). All code is
#                           then compiled with -fsanitize=fuzzer-no-link (coverage feedback for the
#                           fuzzer; harmless in the other executables) and the fuzz targets are
#                           linked with -fsanitize=fuzzer. Use it together with MERGE_SANITIZE.
#
# The `asan` preset of CMakePresets.json and scripts/run_hardening.sh turn both on in a clang
# RelWithDebInfo build (-O1 -g, assertions kept).
option(MERGE_SANITIZE "Build everything with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(MERGE_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)

if(MERGE_SANITIZE)
  set(MERGE_SANITIZER_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all
                            -fno-omit-frame-pointer)
  add_compile_options(${MERGE_SANITIZER_FLAGS})
  add_link_options(${MERGE_SANITIZER_FLAGS})
endif()

if(MERGE_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MERGE_BUILD_FUZZERS=ON needs clang (libFuzzer), not "
                        "${CMAKE_CXX_COMPILER_ID}: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  if(NOT MERGE_BUILD_TESTS)
    message(FATAL_ERROR "MERGE_BUILD_FUZZERS=ON needs MERGE_BUILD_TESTS=ON (tests/fuzz)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
