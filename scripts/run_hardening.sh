#!/usr/bin/env bash
# Hardening run (issue 10): one clang build of the whole project with AddressSanitizer +
# UndefinedBehaviorSanitizer and the libFuzzer targets (the `asan` preset of CMakePresets.json),
# the whole ctest suite under the sanitizers, then every fuzz target for a bounded time.
# Fails (non-zero exit) on a build error, a failing test, any sanitizer report (leaks included),
# and any fuzzer crash, leak, timeout or out-of-memory.
#
#   scripts/run_hardening.sh                     # build-asan/, 60 s per fuzz target
#   FUZZ_SECONDS=300 scripts/run_hardening.sh    # longer fuzzing
#
# Environment:
#   BUILD_DIR      build directory (default build-asan; the preset's binaryDir is overridden)
#   JOBS           parallel build and test jobs (default 2)
#   FUZZ_SECONDS   -max_total_time of each fuzz target (default 60; 0 skips fuzzing)
#   FUZZ_TARGETS   space-separated subset of the targets (default: all of tests/fuzz)
#   RUN_TESTS      0 skips the ctest step (default 1)
#   CTEST_ARGS     extra ctest arguments (e.g. "-R Fuzz"); nothing is excluded by default
#
# The committed seed corpora (tests/fuzz/corpus/<target>/) are copied to a temporary working
# corpus, so they are never modified. A crashing input is kept in $BUILD_DIR/fuzz/<target>/
# (crash-*, leak-*, timeout-*, oom-*) with the fuzzer's log; once the bug is fixed, add the input
# to tests/fuzz/regressions/<target>/ (see tests/fuzz/regressions/README.md).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
BUILD_DIR="${BUILD_DIR:-build-asan}"
case "$BUILD_DIR" in /*) ;; *) BUILD_DIR="$ROOT/$BUILD_DIR" ;; esac
JOBS="${JOBS:-2}"
FUZZ_SECONDS="${FUZZ_SECONDS:-60}"
RUN_TESTS="${RUN_TESTS:-1}"
ALL_TARGETS="lanelet2_map exid_recording_meta exid_tracks_meta exid_tracks scenario_yaml experiment_config"
FUZZ_TARGETS="${FUZZ_TARGETS:-$ALL_TARGETS}"
SUPP="$ROOT/scripts/sanitizer_suppressions"

# Any sanitizer report is fatal; the same options as the preset's test environment.
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:print_stacktrace=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1:suppressions=$SUPP/asan.supp"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$SUPP/ubsan.supp"
export LSAN_OPTIONS="suppressions=$SUPP/lsan.supp:print_suppressions=0"

now() { date +%s; }
section() { printf '\n==== %s ====\n' "$*"; }

start=$(now)
section "configure ($BUILD_DIR, preset asan)"
mkdir -p "$BUILD_DIR"
cmake --preset asan -B "$BUILD_DIR" >"$BUILD_DIR/hardening-configure.log" 2>&1 || {
  cat "$BUILD_DIR/hardening-configure.log"
  exit 1
}
tail -n 1 "$BUILD_DIR/hardening-configure.log"

section "build (-j$JOBS)"
build_start=$(now)
cmake --build "$BUILD_DIR" -j "$JOBS"
build_seconds=$(($(now) - build_start))

test_seconds=0
test_result="skipped (RUN_TESTS=0)"
if [ "$RUN_TESTS" != 0 ]; then
  section "ctest under ASan+UBSan"
  test_start=$(now)
  test_log="$BUILD_DIR/hardening-ctest.log"
  # shellcheck disable=SC2086  # CTEST_ARGS is a list of arguments
  if ! ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" ${CTEST_ARGS:-} 2>&1 |
      tee "$test_log"; then
    echo "run_hardening: ctest failed (log: $test_log)" >&2
    exit 1
  fi
  test_seconds=$(($(now) - test_start))
  test_result="$(grep -E 'tests passed' "$test_log" | tail -n 1)"
fi

dictionary_of() {
  case "$1" in
    lanelet2_map) echo "$ROOT/tests/fuzz/dictionaries/lanelet2_map.dict" ;;
    exid_*) echo "$ROOT/tests/fuzz/dictionaries/exid_csv.dict" ;;
    *) echo "$ROOT/tests/fuzz/dictionaries/yaml_config.dict" ;;
  esac
}

declare -a summary=()
failed=0
if [ "$FUZZ_SECONDS" != 0 ]; then
  work="$(mktemp -d "${TMPDIR:-/tmp}/merge-fuzz.XXXXXX")"
  trap 'rm -rf "$work"' EXIT
  for target in $FUZZ_TARGETS; do
    section "fuzz $target (${FUZZ_SECONDS} s)"
    fuzzer="$BUILD_DIR/tests/fuzz/${target}_fuzzer"
    [ -x "$fuzzer" ] || { echo "run_hardening: $fuzzer was not built" >&2; exit 1; }
    artifacts="$BUILD_DIR/fuzz/$target"
    rm -rf "$artifacts"
    mkdir -p "$artifacts" "$work/$target"
    cp "$ROOT/tests/fuzz/corpus/$target/"* "$work/$target/"
    log="$artifacts/fuzz.log"
    rc=0
    "$fuzzer" -max_total_time="$FUZZ_SECONDS" -timeout=10 -rss_limit_mb=2048 \
      -print_final_stats=1 -use_value_profile=1 -dict="$(dictionary_of "$target")" \
      -artifact_prefix="$artifacts/" "$work/$target" >"$log" 2>&1 || rc=$?
    runs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)"
    rate="$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n 1)"
    done_line="$(grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -n 1 || true)"
    cov="$(sed -n 's/.* cov: \([0-9]*\) ft: \([0-9]*\) corp: \([^ ]*\).*/cov \1, ft \2, corpus \3/p' \
      <<<"$done_line")"
    found="$(find "$artifacts" -maxdepth 1 -type f ! -name fuzz.log -printf '%f ' || true)"
    if [ "$rc" -ne 0 ] || [ -n "$found" ]; then
      failed=1
      verdict="FAILED (exit $rc) ${found:+inputs: $found}"
      grep -E '==ERROR|==merge-fuzz==|runtime error|SUMMARY|Test unit written' "$log" | head -n 20 >&2 || true
      echo "run_hardening: $target failed; log $log" >&2
    else
      verdict="ok"
    fi
    summary+=("$(printf '%-20s %10s runs  %6s exec/s  %-34s %s' "$target" "${runs:-?}" \
      "${rate:-?}" "${cov:-}" "$verdict")")
  done
fi

section "summary"
echo "build:  ${build_seconds} s ($BUILD_DIR)"
echo "ctest:  ${test_result} (${test_seconds} s)"
if [ "$FUZZ_SECONDS" != 0 ]; then
  echo "fuzz:   ${FUZZ_SECONDS} s per target"
  for line in "${summary[@]}"; do echo "  $line"; done
fi
echo "total:  $(($(now) - start)) s"
exit "$failed"
