#!/usr/bin/env bash
# Every problem file in problems/, a few cycles on 1, 2 and 4 ranks: every snapshot bit-identical to
# the 1-rank run (fields, levels, particles; tolerance 0). Gravity on refined levels, particles,
# cosmology and AMR included: nothing in Strata depends on the rank count. Each is also run serially
# (no mpirun: MPI starts only if the problem needs it, as a singleton) and must match the 1-rank run.
# The 64^3 boxes (a minute or more per run even for a few cycles, 3.5 GB for lcdm_gas64) are the
# slow label's: MODE = light (the default: every other file) or heavy (only those).
#   all_problems_ranks.sh STRATA PROBLEMS_DIR WORK [CYCLES] [light|heavy]
set -euo pipefail
strata="$1"; problems="$2"; work="$3"; cycles="${4:-3}"; mode="${5:-light}"
heavy=" cosmology_box64 cosmology_dm_only64 cosmology_lcdm_gas64 "
rm -rf "$work"; mkdir -p "$work"
status=0; count=0
for file in "$problems"/*/*.toml; do
  name="$(basename "$(dirname "$file")")_$(basename "$file" .toml)"
  is_heavy=0; [[ "$heavy" == *" $name "* ]] && is_heavy=1
  if [[ "$mode" == heavy ]]; then ((is_heavy)) || continue; else ((is_heavy)) && continue; fi
  mkdir -p "$work/$name"
  for ranks in 1 2 4; do
    mpirun --oversubscribe -n "$ranks" "$strata" run "$file" --quiet --output "$work/$name/r$ranks" \
      --set time.max_cycles="$cycles" > "$work/$name/r$ranks.log" 2>&1 ||
      { echo "$name: the run on $ranks ranks failed"; tail -n 5 "$work/$name/r$ranks.log"; status=1; continue 2; }
  done
  env -u OMPI_COMM_WORLD_SIZE -u PMIX_RANK -u PMI_RANK -u PMI_SIZE "$strata" run "$file" --quiet --output "$work/$name/rserial" \
    --set time.max_cycles="$cycles" > "$work/$name/rserial.log" 2>&1 ||
    { echo "$name: the serial run failed"; tail -n 5 "$work/$name/rserial.log"; status=1; continue; }
  last="$(ls "$work/$name/r1"/snapshot_[0-9][0-9][0-9][0-9].h5 | tail -n 1)"
  for ranks in 2 4 serial; do
    if ! out="$("$strata" compare "$last" "$work/$name/r$ranks/$(basename "$last")" 2>&1)"; then
      echo "$name: $ranks (ranks) differs from 1 rank: $out"; status=1
    fi
  done
  echo "$name: 1, 2 and 4 ranks and the serial run identical ($(basename "$last"))"
  count=$((count + 1))
done
expected=$(($(ls "$problems"/*/*.toml | wc -l) - 3)); [[ "$mode" == heavy ]] && expected=3
test "$count" -eq "$expected" || { echo "$count problem files checked, expected $expected"; exit 1; }
exit $status
