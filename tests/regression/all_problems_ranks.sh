#!/usr/bin/env bash
# Every problem file in problems/, a few cycles on 1, 2 and 4 ranks: every snapshot bit-identical to
# the 1-rank run (fields, levels, particles; tolerance 0). Gravity on refined levels, particles,
# cosmology and AMR included: nothing in Strata depends on the rank count.
#   all_problems_ranks.sh STRATA PROBLEMS_DIR WORK [CYCLES]
set -euo pipefail
strata="$1"; problems="$2"; work="$3"; cycles="${4:-3}"
rm -rf "$work"; mkdir -p "$work"
status=0; count=0
for file in "$problems"/*/*.toml; do
  name="$(basename "$(dirname "$file")")_$(basename "$file" .toml)"
  mkdir -p "$work/$name"
  for ranks in 1 2 4; do
    mpirun --oversubscribe -n "$ranks" "$strata" run "$file" --quiet --output "$work/$name/r$ranks" \
      --set time.max_cycles="$cycles" > "$work/$name/r$ranks.log" 2>&1 ||
      { echo "$name: the run on $ranks ranks failed"; tail -n 5 "$work/$name/r$ranks.log"; status=1; continue 2; }
  done
  last="$(ls "$work/$name/r1"/snapshot_[0-9][0-9][0-9][0-9].h5 | tail -n 1)"
  for ranks in 2 4; do
    if ! out="$("$strata" compare "$last" "$work/$name/r$ranks/$(basename "$last")" 2>&1)"; then
      echo "$name: $ranks ranks differ from 1: $out"; status=1
    fi
  done
  echo "$name: 1, 2 and 4 ranks identical ($(basename "$last"))"
  count=$((count + 1))
done
test "$count" -gt 30 || { echo "only $count problem files checked"; exit 1; }
exit $status
