#!/usr/bin/env bash
# Gravity and particles: a run stopped midway and restarted from its checkpoint (particles, gas
# and the counters; the potential is recomputed from them) ends bit-identical to the
# uninterrupted run; on 2 ranks (other patches, other FFT slabs, the refined levels' multigrid on
# another decomposition) too.
set -euo pipefail
strata="$1"; problem="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
# The gas gravitates too, so every coupling (gas deposit, gas kicks, particle kicks) is exercised.
common=(--quiet --set hydro.enabled=true --set gravity.gas=true --set problem.two_body.gas_density=1e-2 --set problem.two_body.gas_pressure=1e-3)
newest() { ls "$1"/checkpoint_[0-9][0-9][0-9][0-9].h5 | sort | tail -n 1; }
echo "== restart midway on the same rank count: bit for bit"
"$strata" run "$problem" "${common[@]}" --output "$work/full" --set time.max_cycles=40
"$strata" run "$problem" "${common[@]}" --output "$work/part" --set time.max_cycles=25 --set output.checkpoint_interval=10
"$strata" run "$problem" "${common[@]}" --output "$work/part" --set time.max_cycles=40 --restart "$(newest "$work/part")"
"$strata" compare "$work/full/snapshot_0000.h5" "$work/part/snapshot_0000.h5"
echo "== 2 ranks against 1: bit for bit"
mpirun --oversubscribe -n 2 "$strata" run "$problem" "${common[@]}" --output "$work/two" --set time.max_cycles=40
"$strata" compare "$work/full/snapshot_0000.h5" "$work/two/snapshot_0000.h5"
echo "== restart of a 1-rank checkpoint on 2 ranks"
mpirun --oversubscribe -n 2 "$strata" run "$problem" "${common[@]}" --output "$work/part2" --set time.max_cycles=40 \
  --restart "$(newest "$work/part")"
"$strata" compare "$work/full/snapshot_0000.h5" "$work/part2/snapshot_0000.h5"
echo "== refined levels (the Jeans wave with a static refined region): restart bit for bit"
jeans="$(dirname "$problem")/jeans.toml"
amr=(--quiet --set amr.max_level=1 --set "amr.criteria.region.boxes=[0.25,0,0,0.75,1,1]")
"$strata" run "$jeans" "${amr[@]}" --output "$work/amr_full" --set time.max_cycles=30
"$strata" run "$jeans" "${amr[@]}" --output "$work/amr_part" --set time.max_cycles=15 --set output.checkpoint_interval=10
"$strata" run "$jeans" "${amr[@]}" --output "$work/amr_part" --set time.max_cycles=30 --restart "$(newest "$work/amr_part")"
"$strata" compare "$work/amr_full/snapshot_0000.h5" "$work/amr_part/snapshot_0000.h5"
echo "== refined levels on 2 ranks: bit for bit (the multigrid is rank-independent)"
mpirun --oversubscribe -n 2 "$strata" run "$jeans" "${amr[@]}" --output "$work/amr_two" --set time.max_cycles=30
"$strata" compare "$work/amr_full/snapshot_0000.h5" "$work/amr_two/snapshot_0000.h5"
echo "== particles owned by a refined level, gas gravitating: restart bit for bit"
pamr=("${common[@]}" --set amr.max_level=1 --set "amr.criteria.region.boxes=[0.25,0.25,0.25,0.75,0.75,0.75]"
      --set mesh.max_patch_size=32 --set amr.regrid_interval=4)
"$strata" run "$problem" "${pamr[@]}" --output "$work/pamr_full" --set time.max_cycles=24
"$strata" run "$problem" "${pamr[@]}" --output "$work/pamr_part" --set time.max_cycles=15 --set output.checkpoint_interval=10
"$strata" run "$problem" "${pamr[@]}" --output "$work/pamr_part" --set time.max_cycles=24 --restart "$(newest "$work/pamr_part")"
"$strata" compare "$work/pamr_full/snapshot_0000.h5" "$work/pamr_part/snapshot_0000.h5"
echo "all gravity restart checks passed"
