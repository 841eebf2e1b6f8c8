#!/usr/bin/env bash
# The default suite's sanitizer subset (ctest unit.sanitized): the unit tests of the hostile-input
# paths (test_params, test_snapshot, test_bad_input) built with clang against all of Strata
# instrumented with AddressSanitizer + UndefinedBehaviorSanitizer (the tests/fuzz project), run in
# a few seconds: run_sanitized_subset.sh BUILD_DIR. Fails on a failing test and on any sanitizer
# report. The whole unit, regression and MPI suites under the sanitizers are slow.sanitizers.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${1:?usage: run_sanitized_subset.sh BUILD_DIR}"

source "$ROOT/tests/fuzz/clang_project.sh"
configure_clang_project "$ROOT" "$BUILD"
tests=(params snapshot bad_input)
start=$SECONDS
cmake --build "$BUILD" -j"$(nproc)" --target sanitized_canary "${tests[@]/#/sanitized_}" > "$BUILD/build.log" 2>&1 ||
  { tail -n 60 "$BUILD/build.log" >&2; exit 1; }
echo "sanitized subset: built in $((SECONDS - start)) s"

export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
# Leaks are not checked at exit (Open MPI's start-up allocations live until then); any other report
# aborts the process and is printed to its output, which is searched as well.
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
pattern='runtime error:|ERROR: AddressSanitizer|SUMMARY: (Address|UndefinedBehavior)Sanitizer'

# The canary first: each deliberate defect must be reported, or a clean run below proves nothing.
for defect in heap int; do
  log="$BUILD/canary_$defect.log"
  ran=0
  # (the shell's own "Aborted" notice of the canary goes to the log too)
  { "$BUILD/sanitized_canary" "$defect" > "$log" 2>&1 && ran=1; } 2>> "$log" || true
  if [ "$ran" = 1 ]; then
    echo "error: sanitized_canary $defect: the deliberate defect ran to the end unreported" >&2
    exit 1
  fi
  grep -qE "$pattern" "$log" || { echo "error: sanitized_canary $defect: no sanitizer report in $log" >&2; exit 1; }
done

status=0
for t in "${tests[@]}"; do
  log="$BUILD/sanitized_$t.log"
  if ! "$BUILD/sanitized_$t" > "$log" 2>&1; then
    echo "error: sanitized_$t failed (log $log):" >&2
    tail -n 40 "$log" >&2
    status=1
  elif grep -qE "$pattern" "$log"; then
    echo "error: sanitized_$t: a sanitizer report in $log:" >&2
    grep -E -A8 "$pattern" "$log" | head -n 40 >&2
    status=1
  else
    echo "sanitized subset: $t: $(grep -E '^\[  PASSED  \]' "$log" | sed 's/\[  PASSED  \] //; s/\.$//') passed, no report"
  fi
done
exit $status
