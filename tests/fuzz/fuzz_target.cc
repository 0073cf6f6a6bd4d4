// libFuzzer entry point shared by every fuzz target: the executable <name>_fuzzer is this file
// compiled with MERGE_FUZZ_TARGET="<name>", running the parse function of that entry of
// merge::fuzz::FuzzTargets() (tests/fuzz/fuzz_inputs.h) on each input. An exception that leaves
// the parse function (anything but the reader's documented error) is printed and aborts, which
// libFuzzer reports as a crash and saves the input. With MERGE_FUZZ_VERBOSE=1 in the environment
// each input's outcome is printed (e.g. `MERGE_FUZZ_VERBOSE=1 lanelet2_map_fuzzer FILE...`).

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string_view>
#include <typeinfo>

#include "tests/fuzz/fuzz_inputs.h"

#ifndef MERGE_FUZZ_TARGET
#error "MERGE_FUZZ_TARGET (the target's name in FuzzTargets()) must be defined"
#endif

namespace {

const merge::fuzz::FuzzTarget& Target() {
  static const merge::fuzz::FuzzTarget* const target = [] {
    for (const merge::fuzz::FuzzTarget& t : merge::fuzz::FuzzTargets()) {
      if (t.name == MERGE_FUZZ_TARGET) return &t;
    }
    std::fprintf(stderr, "fuzz target '%s' is not in merge::fuzz::FuzzTargets()\n",
                 MERGE_FUZZ_TARGET);
    std::abort();
  }();
  return *target;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const merge::fuzz::FuzzTarget& target = Target();
  try {
    const merge::fuzz::Outcome outcome =
        target.parse(std::string_view(reinterpret_cast<const char*>(data), size));
    static const bool verbose = std::getenv("MERGE_FUZZ_VERBOSE") != nullptr;
    if (verbose) {
      std::fprintf(stderr, "==merge-fuzz== %s: %s%s\n", MERGE_FUZZ_TARGET,
                   outcome.accepted ? "accepted" : "rejected: ", outcome.error.c_str());
    }
  } catch (const merge::fuzz::FuzzInvariantError& e) {
    std::fprintf(stderr, "==merge-fuzz== %s: broken invariant: %s\n", MERGE_FUZZ_TARGET,
                 e.what());
    std::abort();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "==merge-fuzz== %s: unexpected exception %s: %s\n", MERGE_FUZZ_TARGET,
                 typeid(e).name(), e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "==merge-fuzz== %s: unexpected exception of a non-std type\n",
                 MERGE_FUZZ_TARGET);
    std::abort();
  }
  return 0;
}
