#!/usr/bin/env bash
# The unit, regression and MPI suites under AddressSanitizer + UndefinedBehaviorSanitizer:
#   run_sanitizers.sh [BUILD_DIR [ctest options...]]
# Configures BUILD_DIR (default build-asan) with -DSTRATA_SANITIZE=ON if it has no CMake cache yet,
# builds it, and runs every ctest of it that is not labelled slow, except those listed below.
# Fails on a failing test and on any sanitizer report, also one from a process whose failure a
# test expects (the hostile-input tests): see below for where reports are looked for.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${1:-${STRATA_SANITIZE_BUILD_DIR:-$ROOT/build-asan}}"
shift || true
JOBS="$(nproc)"

# Not run here, each for its reason:
#  unit.python_tools   runs only Python (numpy, h5py) on files it writes itself: no Strata code,
#                      nothing instrumented; the default suite runs it.
EXCLUDE='^unit\.python_tools$'

mkdir -p "$BUILD"
if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  echo "sanitizers: configuring $BUILD"
  cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTRATA_SANITIZE=ON > "$BUILD/configure.log" 2>&1 ||
    { cat "$BUILD/configure.log" >&2; exit 1; }
fi
if ! grep -q "^STRATA_SANITIZE:BOOL=ON$" "$BUILD/CMakeCache.txt"; then
  echo "error: $BUILD/CMakeCache.txt: STRATA_SANITIZE is not ON (not a sanitizer build)" >&2
  exit 1
fi
echo "sanitizers: building in $BUILD (log $BUILD/build.log)"
start=$SECONDS
cmake --build "$BUILD" -j"$JOBS" > "$BUILD/build.log" 2>&1 || { tail -n 60 "$BUILD/build.log" >&2; exit 1; }
echo "sanitizers: built in $((SECONDS - start)) s"

reports="$BUILD/sanitizer-reports"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
# Leaks are not checked at exit: Open MPI's start-up allocations live until then (the fuzzers check
# leaks per input instead). Everything else aborts the process. AddressSanitizer writes its reports
# to files of $reports; UndefinedBehaviorSanitizer, as GCC links it beside AddressSanitizer, ignores
# log_path and always writes to stderr, so its reports are looked for in what the tests printed
# (ctest's log) and in every text file the tests wrote into the build tree.
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1:log_path=$reports/asan"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
pattern='runtime error:|ERROR: AddressSanitizer|ERROR: LeakSanitizer|SUMMARY: (Address|UndefinedBehavior)Sanitizer'

# First the canary: one known defect per sanitizer must be reported where this script looks, or a
# clean run below would prove nothing.
canary="$BUILD/tests/sanitizer_canary"
canary_log="$BUILD/sanitizer-canary.log"
for defect in heap int; do
  rm -rf "$reports"; mkdir -p "$reports"
  if "$canary" "$defect" > "$canary_log" 2>&1; then
    echo "error: $canary $defect: the deliberate defect ran to the end unreported" >&2
    exit 1
  fi
done
grep -q "signed integer overflow" "$canary_log" ||
  { echo "error: $canary int: no 'signed integer overflow' report in its output ($canary_log)" >&2; exit 1; }
rm -rf "$reports"; mkdir -p "$reports"
"$canary" heap > /dev/null 2>&1 || true
cat "$reports"/* 2> /dev/null | grep -q "heap-buffer-overflow" ||
  { echo "error: $canary heap: no 'heap-buffer-overflow' report in $reports" >&2; exit 1; }
echo "sanitizers: the canary's heap overflow and integer overflow were both reported"

rm -rf "$reports"; mkdir -p "$reports"
stamp="$BUILD/sanitizer-run.stamp"
touch "$stamp"
start=$SECONDS
status=0
# Tests without a time limit of their own get 5 times ctest's default of 1500 s (the explicit
# limits are scaled in the build: STRATA_TIMEOUT_SCALE, tests/CMakeLists.txt).
ctest --test-dir "$BUILD" --output-on-failure -j"$JOBS" --timeout 7500 -LE slow -E "$EXCLUDE" "$@" || status=1
echo "sanitizers: tests ran in $((SECONDS - start)) s"

# AddressSanitizer's report files, then every text file written since the tests began (ctest's
# log of their output, the logs of the scripted runs) that holds a report.
found="$( (find "$reports" -type f; find "$BUILD/Testing" "$BUILD/tests" -type f -newer "$stamp" -size -64M \
  -exec grep -IlE "$pattern" {} +) 2> /dev/null | sort -u || true)"
if [ -n "$found" ]; then
  echo "sanitizers: reports in $(echo "$found" | wc -l) file(s):" >&2
  for f in $found; do
    echo "--- $f" >&2
    grep -E -A12 "$pattern" "$f" | grep -E "$pattern|^    #[0-9]+ " | head -n 25 >&2
  done
  status=1
else
  echo "sanitizers: no AddressSanitizer or UndefinedBehaviorSanitizer report"
fi
exit $status
