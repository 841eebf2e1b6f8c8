#!/usr/bin/env bash
# Builds the libFuzzer harnesses of tests/fuzz with clang (sanitizers on) and runs each for a
# bounded time: run_fuzz.sh SECONDS [BUILD_DIR]. Fails on any crash, leak or sanitizer report.
set -euo pipefail

SECONDS_EACH="${1:-60}"
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${2:-${STRATA_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}}"

source "$ROOT/tests/fuzz/clang_project.sh"
configure_clang_project "$ROOT" "$BUILD"
cmake --build "$BUILD" -j"$(nproc)" --target fuzz_params fuzz_snapshot fuzz_checkpoint fuzz_gadget fuzz_enzo_ic > "$BUILD/build.log" 2>&1 ||
  { tail -n 60 "$BUILD/build.log" >&2; exit 1; }

export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:leak_check_at_exit=0:abort_on_error=1:allocator_may_return_null=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$ROOT/tests/fuzz/lsan.supp:print_suppressions=0}"

status=0
for harness in params snapshot checkpoint gadget enzo_ic; do
  corpus="$BUILD/corpus/$harness"
  artifacts="$BUILD/artifacts/$harness"
  mkdir -p "$corpus" "$artifacts"
  seeds=()
  # The parameter files of problems/ seed the parameter harness; the snapshot and GADGET
  # harnesses write their own valid seeds into the corpus at start-up, and the checkpoint
  # harness's inputs are edits of the checkpoints it writes at start-up.
  [ "$harness" = params ] && seeds=("$ROOT/problems")
  log="$BUILD/fuzz_$harness.log"
  echo "fuzz: $harness for ${SECONDS_EACH} s (log $log)"
  # HDF5 (uninstrumented) asks for whatever size a hostile file claims (4 GiB for a string, 1 TiB
  # for a metadata entry) and fails cleanly when malloc says no, as glibc does: so huge mallocs
  # return null here too; -rss_limit_mb still catches memory really used.
  if ! "$BUILD/fuzz_$harness" -max_total_time="$SECONDS_EACH" -timeout=25 -rss_limit_mb=2048 -malloc_limit_mb=1048576 \
      -artifact_prefix="$artifacts/" -print_final_stats=1 "$corpus" "${seeds[@]}" > "$log" 2>&1; then
    echo "fuzz: $harness FAILED; the input is in $artifacts:" >&2
    grep -E "ERROR:|runtime error:|SUMMARY:|Test unit written|deadly signal|terminate called" "$log" | head -n 20 >&2
    status=1
    continue
  fi
  if grep -qE "ERROR: (Address|Leak|UndefinedBehavior)Sanitizer|runtime error:" "$log"; then
    echo "fuzz: $harness reported a sanitizer error:" >&2
    grep -E "ERROR:|runtime error:|SUMMARY:" "$log" | head -n 20 >&2
    status=1
    continue
  fi
  grep -E "^stat::number_of_executed_units|^stat::new_units_added" "$log" | sed "s/^/fuzz: $harness /"
done
exit $status
