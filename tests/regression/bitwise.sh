#!/usr/bin/env bash
# Runs a problem on 1, 2 and 4 ranks and with several patch sizes; every snapshot must be
# bit-identical to the 1-rank run (the solver's results do not depend on the decomposition).
# Extra arguments go to every run. STRATA_BITWISE_RANKS_ONLY=1 varies only the rank count (with
# AMR the patch size shapes the hierarchy, so only the decomposition is varied).
# STRATA_BITWISE_TOLERANCE=X accepts differences up to X (no test sets it: every problem is
# bit-identical across rank counts, the refined-level multigrid included).
set -euo pipefail
strata="$1"; problem="$2"; work="$3"; shift 3
cycles="${STRATA_BITWISE_CYCLES:-20}"
rm -rf "$work"; mkdir -p "$work"
extra=("$@")
run() { # name ranks extra-args...
  local name="$1" ranks="$2"; shift 2
  mpirun --oversubscribe -n "$ranks" "$strata" run "$problem" --quiet --output "$work/$name" \
    --set time.max_cycles="$cycles" "${extra[@]}" "$@"
}
if [[ "${STRATA_BITWISE_RANKS_ONLY:-0}" == 1 ]]; then
  run r1 1
  run r2 2
  run r4 4
  others=(r2 r4)
else
  run r1 1 --set mesh.max_patch_size=32
  run r2 2 --set mesh.max_patch_size=32
  run r4 4 --set mesh.max_patch_size=32
  run p8 2 --set mesh.max_patch_size=8
  run p16 2 --set mesh.max_patch_size=16
  run p64 1 --set mesh.max_patch_size=64
  others=(r2 r4 p8 p16 p64)
fi
status=0
for other in "${others[@]}"; do
  echo -n "$other against r1: "
  tolerance=()
  [[ -n "${STRATA_BITWISE_TOLERANCE:-}" ]] && tolerance=(--tolerance "$STRATA_BITWISE_TOLERANCE")
  "$strata" compare "$work/r1/snapshot_0000.h5" "$work/$other/snapshot_0000.h5" "${tolerance[@]}" || status=1
done
exit $status
