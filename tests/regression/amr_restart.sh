#!/usr/bin/env bash
# Checkpoint and restart with AMR: a run stopped midway (all levels and their step counts in the
# checkpoint) and restarted on another rank count ends bit-identical to the uninterrupted run.
set -euo pipefail
strata="$1"; problem="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
newest() { ls "$1"/checkpoint_[0-9][0-9][0-9][0-9].h5 | sort | tail -n 1; }
"$strata" run "$problem" --quiet --output "$work/full" --set time.max_cycles=60
"$strata" run "$problem" --quiet --output "$work/part" --set time.max_cycles=25 --set output.checkpoint_interval=10
mpirun --oversubscribe -n 2 "$strata" run "$problem" --quiet --output "$work/part" --set time.max_cycles=60 \
  --restart "$(newest "$work/part")"
"$strata" compare "$work/full/snapshot_0000.h5" "$work/part/snapshot_0000.h5"
