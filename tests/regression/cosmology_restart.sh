#!/usr/bin/env bash
# Cosmology (gas + dark matter + AMR: box32 shortened): a run stopped midway and restarted from its
# checkpoint ends with every snapshot bit-identical to the uninterrupted run's (the scale factor
# through the time, the particle overdensity criterion's mean, particles, level step counts, the
# output-redshift schedule); on 2 ranks a SIGTERM'd run restarts to the same bits as the
# uninterrupted 2-rank run; a 1-rank checkpoint continued on 2 ranks is bit-identical to the 1-rank
# run (the refined-level multigrid is rank-independent, as mpi.box32_ranks); a checkpoint restarted with
# incompatible physics gets a one-line error.
#   cosmology_restart.sh STRATA BOX32.toml WORK
set -euo pipefail
strata="$1"; problem="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
# CI-sized: a 16^3 root (and 16^3 particles) from 2LPT initial conditions at z = 10 to z = 8,
# 21 root steps, an output at z = 9 (cycle 10); refinement thresholds low enough that level 1
# exists from the start and level 2 from between cycles 4 and 8, both regridded every 4th step.
# (Level 1's threshold was 0.4, with level 2 from cycle 12, before the regrid's keep rule of issue
# 18 let level 2 reach level 1's edge; with 0.4 level 2 now exists by cycle 4.) About 2.5 s on one rank.
common=(--quiet --set "domain.root_dims=[16,16,16]" --set mesh.max_patch_size=8 --set cosmology.initial_redshift=10.0
        --set "amr.criteria.overdensity.gas=[2.0,0.8]" --set "amr.criteria.overdensity.particles=[2.0,0.8]"
        --set time.stop_redshift=8.0 --set "output.redshifts=[9.0]")
part=(--set time.max_cycles=14 --set output.checkpoint_interval=4 --set output.keep_checkpoints=3)
checkpoint() { echo "$1/checkpoint_$(printf %04d "$2").h5"; }
levels_of() { "$strata" info "$1" | grep -c "^  level " || true; }
cycle_of() { "$strata" info "$1" | sed -n 's/.*, cycle \([0-9]*\),.*/\1/p'; }
# Every snapshot the restarted run in folder $2 wrote (all of them: $4 = all) against the one of the
# same name in $1, to tolerance $3 (0: bit for bit, every dataset and every particle).
same_outputs() {
  local a="$1" b="$2" tol="$3" n=0
  for f in "$b"/snapshot_[0-9][0-9][0-9][0-9].h5; do
    test -e "$a/$(basename "$f")" || { echo "$a lacks $(basename "$f")"; exit 1; }
    "$strata" compare --tolerance "$tol" "$a/$(basename "$f")" "$f"
    n=$((n + 1))
  done
  test "$n" -eq "$(ls "$a"/snapshot_[0-9][0-9][0-9][0-9].h5 | wc -l)" || { echo "$b lacks snapshots of $a"; exit 1; }
}
# A restart from checkpoint $1 in a folder of its own ($2) holding only that checkpoint.
restart_in() {
  local cp="$1" dir="$2"; shift 2
  rm -rf "$dir"; mkdir -p "$dir"; cp "$cp" "$dir/"
  "$@" run "$problem" "${common[@]}" --output "$dir" --restart "$dir/$(basename "$cp")"
}

echo "== 1 rank: checkpoints at cycles 4, 8, 12; restarts from 4 (2 levels, before the z = 9 output)"
echo "   and from 12 (3 levels, after it): every snapshot bit for bit"
"$strata" run "$problem" "${common[@]}" --output "$work/full"
"$strata" run "$problem" "${common[@]}" "${part[@]}" --output "$work/part"
early="$(checkpoint "$work/part" 0)"; late="$(checkpoint "$work/part" 2)"
test "$(cycle_of "$early")" = 4 && test "$(cycle_of "$late")" = 12 || { echo "checkpoints not at cycles 4 and 12"; exit 1; }
test "$(levels_of "$early")" -eq 2 && test "$(levels_of "$late")" -eq 3 ||
  { echo "expected 2 levels at cycle 4 and 3 at cycle 12"; "$strata" info "$early"; "$strata" info "$late"; exit 1; }
restart_in "$early" "$work/early" "$strata"
same_outputs "$work/full" "$work/early" 0
restart_in "$late" "$work/late" "$strata"
test ! -e "$work/late/snapshot_0000.h5" || { echo "the z = 9 output was written again after the restart"; exit 1; }
"$strata" compare "$work/full/snapshot_0001.h5" "$work/late/snapshot_0001.h5"

echo "== the 1-rank checkpoints continued on 2 ranks: every snapshot bit for bit"
restart_in "$early" "$work/cross_early" mpirun --oversubscribe -n 2 "$strata"
same_outputs "$work/full" "$work/cross_early" 0
restart_in "$late" "$work/cross_late" mpirun --oversubscribe -n 2 "$strata"
"$strata" compare "$work/full/snapshot_0001.h5" "$work/cross_late/snapshot_0001.h5"

echo "== 2 ranks: a 2-rank checkpoint (cycle 12, 3 levels) restarted on 2 ranks, bit for bit"
mpirun --oversubscribe -n 2 "$strata" run "$problem" "${common[@]}" --output "$work/full2"
mpirun --oversubscribe -n 2 "$strata" run "$problem" "${common[@]}" "${part[@]}" --output "$work/part2"
restart_in "$(checkpoint "$work/part2" 2)" "$work/late2" mpirun --oversubscribe -n 2 "$strata"
"$strata" compare "$work/full2/snapshot_0001.h5" "$work/late2/snapshot_0001.h5"

echo "== 2 ranks: SIGTERM writes a checkpoint and stops; the restart on 2 ranks finishes bit for bit"
# Steps twenty times shorter (about 400 cycles, 3.4 s on 2 ranks), so that the signal, which mpirun
# forwards with some delay, reliably arrives mid-run; the uninterrupted reference runs the same.
# (With level 1's threshold at 0.8 the run at five times shorter steps, 101 cycles, ends within
# 0.9 s and the signal, handled about 1 s after the first cycle line, sometimes came too late.)
slow=(--set cosmology.max_expansion=0.0005)
mpirun --oversubscribe -n 2 "$strata" run "$problem" "${common[@]}" "${slow[@]}" --output "$work/fullT"
quiet_off=("${common[@]:1}")
mpirun --oversubscribe -n 2 "$strata" run "$problem" "${quiet_off[@]}" "${slow[@]}" --output "$work/term" > "$work/term.log" 2>&1 &
pid=$!
for _ in $(seq 1200); do grep -q "^cycle " "$work/term.log" 2>/dev/null && break; sleep 0.05; done
pkill -TERM -P "$pid"  # to the ranks themselves (see restart.sh)
wait "$pid" || true
grep -q "stopped at cycle" "$work/term.log" || { echo "no clean stop after SIGTERM"; cat "$work/term.log"; exit 1; }
test ! -e "$work/term/snapshot_0001.h5" || { echo "a stopped run wrote its final snapshot"; exit 1; }
grep "stopped at cycle" "$work/term.log"
mpirun --oversubscribe -n 2 "$strata" run "$problem" "${common[@]}" "${slow[@]}" --output "$work/term" \
  --restart "$(ls "$work"/term/checkpoint_[0-9][0-9][0-9][0-9].h5 | sort | tail -n 1)"
same_outputs "$work/fullT" "$work/term" 0

echo "== a cosmology checkpoint with other physics in the parameter file: one-line errors"
bad() {
  local expect="$1"; shift
  if "$strata" run "$problem" "${common[@]}" --output "$work/bad" --restart "$late" "$@" 2> "$work/err"; then
    echo "restart with $* did not fail"; exit 1
  fi
  test "$(wc -l < "$work/err")" -eq 1 && grep -q "^error: $late: .*$expect" "$work/err" || { echo "for $*:"; cat "$work/err"; exit 1; }
  cat "$work/err"
}
bad "cosmology.omega_matter" --set cosmology.omega_matter=0.31 --set cosmology.omega_lambda=0.69
bad "cosmology.box_size" --set cosmology.box_size=40.0
bad "hydro.gamma" --set hydro.gamma=1.4
bad "particles.enabled = false" --set particles.enabled=false --set "amr.criteria.overdensity.particles=[]"
echo "all cosmology restart checks passed"
