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
#   FUZZ_JOBS      fuzz targets run at the same time, one core each (default JOBS)
#   RUN_TESTS      0 skips the ctest step (default 1)
#   CTEST_ARGS     extra ctest arguments of the first ctest pass (e.g. "-R Fuzz")
#   TIMING_EXCLUDE ctest regex of the tests left out under the sanitizers because they depend on
#                  wall-clock time (default: ompl_sst's determinism and closed-loop conformance
#                  tests and others, see below; '' runs all)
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
FUZZ_JOBS="${FUZZ_JOBS:-$JOBS}"
RUN_TESTS="${RUN_TESTS:-1}"
FUZZ_TARGETS="${FUZZ_TARGETS:-}"  # default: every <target>_fuzzer built in $BUILD_DIR/tests/fuzz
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

# IsolationTest crashes child processes on purpose (raise(SIGSEGV)) and checks that the parent
# sees signal 11. ASan's SEGV handler would turn that signal into a report and exit status 1, so
# these tests run in a second pass with handle_segv=0, every other sanitizer check still on, one
# at a time (their isolated runs have wall-clock limits).
SIGNAL_TESTS='^IsolationTest\.'
# Excluded from the sanitizer run, named in the summary (they run in every Release build), as
# their outcome depends on wall-clock time, which ASan stretches 3-10x:
#  - two determinism tests of ompl_sst: SST stops at 10000 iterations or at half the 1 s planning
#    budget, whichever comes first; under ASan 10000 iterations take about 0.5 s, so the clock
#    decides and two searches with the same seed grow different trees; for the same reason its
#    two closed-loop conformance cases (tests/planners/planner_closed_loop_test.cc): with the
#    clock deciding its searches, whether it stands still behind a jammed lane at the end of the
#    30 s depends on the machine's load (0.63 m/s in one sanitizer run);
#  - IsolationTest.CrashesAndHangsAreRecordedAndTheExperimentGoesOn: it gives each isolated run
#    2 s before recording a hang, and an idm_mobil run of scenario 1 takes 1.7-2.0 s under ASan.
#  - SuiteSanityTest replays the human in all of the suite's scenarios (a gigabyte of generated
#    recordings read and located); under the sanitizers that alone would take several minutes. The
#    code it exercises (generator, miner, loader, simulator) is covered there by the suite's and
#    the paper's own tests.
# Override with TIMING_EXCLUDE='' (or another ctest regex).
TIMING_EXCLUDE="${TIMING_EXCLUDE-PlannerConformanceTest\.(ResetWithTheSameSeedRepeatsTheControls|TwoInstancesWithTheSameSeedGiveTheSameControls)/ompl_sst|PlannerClosedLoopTest\..*/ompl_sst|IsolationTest\.CrashesAndHangsAreRecordedAndTheExperimentGoesOn|SuiteSanityTest\.}"
EXCLUDE="$SIGNAL_TESTS${TIMING_EXCLUDE:+|$TIMING_EXCLUDE}"

failed=0  # set by any failing step; the fuzz targets run even after a test failure
test_seconds=0
test_result="skipped (RUN_TESTS=0)"
if [ "$RUN_TESTS" != 0 ]; then
  section "ctest under ASan+UBSan"
  test_start=$(now)
  test_log="$BUILD_DIR/hardening-ctest.log"
  signal_log="$BUILD_DIR/hardening-ctest-signals.log"
  # shellcheck disable=SC2086  # CTEST_ARGS is a list of arguments
  if ! ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" -E "$EXCLUDE" \
      ${CTEST_ARGS:-} 2>&1 | tee "$test_log"; then
    echo "run_hardening: ctest failed (log: $test_log)" >&2
    failed=1
  fi
  # shellcheck disable=SC2086
  if ! ASAN_OPTIONS="$ASAN_OPTIONS:handle_segv=0" ctest --test-dir "$BUILD_DIR" \
      --output-on-failure -j 1 -R "$SIGNAL_TESTS" ${TIMING_EXCLUDE:+-E "$TIMING_EXCLUDE"} \
      ${CTEST_ARGS:-} 2>&1 | tee "$signal_log"; then
    echo "run_hardening: ctest (IsolationTest, handle_segv=0) failed (log: $signal_log)" >&2
    failed=1
  fi
  test_seconds=$(($(now) - test_start))
  test_result="$(grep -E 'tests passed' "$test_log" | tail -n 1); IsolationTest (handle_segv=0): $(grep -E 'tests passed' "$signal_log" | tail -n 1)"
  if [ "$failed" != 0 ]; then
    test_result="FAILED: $test_result; failed: $(grep -hE '^[[:space:]]+[0-9]+ - ' "$test_log" "$signal_log" | sed -E 's/^[[:space:]]+[0-9]+ - //; s/ +#.*//; s/ \(.*//' | tr '\n' ' ')"
  fi
fi

dictionary_of() {
  case "$1" in
    lanelet2_map) echo "$ROOT/tests/fuzz/dictionaries/lanelet2_map.dict" ;;
    exid_*) echo "$ROOT/tests/fuzz/dictionaries/exid_csv.dict" ;;
    *) echo "$ROOT/tests/fuzz/dictionaries/yaml_config.dict" ;;
  esac
}

# One fuzz target for FUZZ_SECONDS; its verdict line goes to $work/<target>.result, and the
# function returns non-zero on any finding.
fuzz_target() {
  local target="$1"
  local fuzzer="$BUILD_DIR/tests/fuzz/${target}_fuzzer"
  local artifacts="$BUILD_DIR/fuzz/$target"
  local log="$artifacts/fuzz.log"
  rm -rf "$artifacts"
  mkdir -p "$artifacts" "$work/$target"
  cp "$ROOT/tests/fuzz/corpus/$target/"* "$work/$target/"
  local rc=0
  "$fuzzer" -max_total_time="$FUZZ_SECONDS" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -use_value_profile=1 -dict="$(dictionary_of "$target")" \
    -artifact_prefix="$artifacts/" "$work/$target" >"$log" 2>&1 || rc=$?
  local runs rate done_line cov found verdict
  runs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)"
  rate="$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n 1)"
  done_line="$(grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -n 1 || true)"
  cov="$(sed -n 's/.* cov: \([0-9]*\) ft: \([0-9]*\) corp: \([^ ]*\).*/cov \1, ft \2, corpus \3/p' \
    <<<"$done_line")"
  found="$(find "$artifacts" -maxdepth 1 -type f ! -name fuzz.log -printf '%f ' || true)"
  if [ "$rc" -ne 0 ] || [ -n "$found" ]; then
    verdict="FAILED (exit $rc) ${found:+inputs: $found}; log $log"
    {
      echo "run_hardening: fuzz target $target failed; log $log"
      grep -E '==ERROR|==merge-fuzz==|runtime error|SUMMARY|Test unit written' "$log" | head -n 20
    } >&2
  else
    verdict="ok"
  fi
  printf '%-20s %10s runs %6s exec/s  %-36s %s\n' "$target" "${runs:-?}" "${rate:-?}" \
    "${cov:-}" "$verdict" >"$work/$target.result"
  [ "$verdict" = ok ]
}

if [ "$FUZZ_SECONDS" != 0 ] && [ -z "$FUZZ_TARGETS" ]; then
  for fuzzer in "$BUILD_DIR"/tests/fuzz/*_fuzzer; do
    [ -x "$fuzzer" ] && FUZZ_TARGETS="$FUZZ_TARGETS $(basename "$fuzzer" _fuzzer)"
  done
  FUZZ_TARGETS="${FUZZ_TARGETS# }"
  [ -n "$FUZZ_TARGETS" ] || { echo "run_hardening: no fuzz targets in $BUILD_DIR/tests/fuzz" >&2; exit 1; }
fi
if [ "$FUZZ_SECONDS" != 0 ]; then
  section "fuzz: $FUZZ_TARGETS (${FUZZ_SECONDS} s each, $FUZZ_JOBS at a time)"
  for target in $FUZZ_TARGETS; do
    [ -x "$BUILD_DIR/tests/fuzz/${target}_fuzzer" ] || {
      echo "run_hardening: $BUILD_DIR/tests/fuzz/${target}_fuzzer was not built" >&2
      exit 1
    }
  done
  work="$(mktemp -d "${TMPDIR:-/tmp}/merge-fuzz.XXXXXX")"
  trap 'rm -rf "$work"' EXIT
  running=0
  for target in $FUZZ_TARGETS; do
    if [ "$running" -ge "$FUZZ_JOBS" ]; then
      wait -n || failed=1
      running=$((running - 1))
    fi
    echo "fuzzing $target"
    fuzz_target "$target" &
    running=$((running + 1))
  done
  while [ "$running" -gt 0 ]; do
    wait -n || failed=1
    running=$((running - 1))
  done
fi

section "summary"
echo "build:  ${build_seconds} s ($BUILD_DIR)"
echo "ctest:  ${test_result} (${test_seconds} s)"
[ -z "$TIMING_EXCLUDE" ] || echo "        not run under the sanitizers (timing, see above): $TIMING_EXCLUDE"
if [ "$FUZZ_SECONDS" != 0 ]; then
  echo "fuzz:   ${FUZZ_SECONDS} s per target, $FUZZ_JOBS at a time"
  for target in $FUZZ_TARGETS; do
    if [ -f "$work/$target.result" ]; then
      echo "  $(cat "$work/$target.result")"
    else
      echo "  $target: no result"
      failed=1
    fi
  done
fi
echo "total:  $(($(now) - start)) s"
exit "$failed"
