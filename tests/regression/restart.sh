#!/usr/bin/env bash
# Checkpoint and restart: a run stopped midway and restarted (also on another rank count, after
# SIGTERM, and after a SIGKILL verified to land inside a checkpoint write) ends bit-identical to the
# uninterrupted run.
set -euo pipefail
strata="$1"; problem="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
common=(--quiet --set "domain.root_dims=[128,128,1]")
newest() { ls "$1"/checkpoint_[0-9][0-9][0-9][0-9].h5 | sort | tail -n 1; }
same() { "$strata" compare "$1" "$2"; }

echo "== restart midway, on another rank count"
"$strata" run "$problem" "${common[@]}" --output "$work/full" --set time.max_cycles=120
"$strata" run "$problem" "${common[@]}" --output "$work/part" --set time.max_cycles=50 --set output.checkpoint_interval=20
mpirun --oversubscribe -n 2 "$strata" run "$problem" "${common[@]}" --output "$work/part" --set time.max_cycles=120 \
  --restart "$(newest "$work/part")"
same "$work/full/snapshot_0000.h5" "$work/part/snapshot_0000.h5"

# The signalled runs are held to 400 cycles (time.stop_time = 1.0; at its own 0.2 the problem ends
# after 233 cycles, about 1 s on an idle machine, which a signal sent after the first cycle could miss).
echo "== SIGTERM writes a checkpoint and stops; the restart finishes identically"
"$strata" run "$problem" --quiet --output "$work/fullT" --set time.max_cycles=400 --set time.stop_time=1.0 &
mpirun -n 2 "$strata" run "$problem" --output "$work/term" --set time.max_cycles=400 --set time.stop_time=1.0 > "$work/term.log" 2>&1 &
pid=$!
# Signal once the run is cycling (on a loaded machine start-up can take seconds). The signal goes
# to the ranks themselves, as a batch system's does at the end of a job's time: signalled, mpirun
# forwards it but may kill ranks still writing their checkpoint (a log cut mid-run, no checkpoint,
# seen once on a quiet machine).
for _ in $(seq 300); do grep -q "^cycle " "$work/term.log" 2>/dev/null && break; sleep 0.1; done
pkill -TERM -P "$pid"
wait "$pid" || true
wait
grep -q "stopped at cycle" "$work/term.log" || { echo "no clean stop after SIGTERM"; cat "$work/term.log"; exit 1; }
test ! -e "$work/term/snapshot_0000.h5" || { echo "a stopped run wrote a final snapshot"; exit 1; }
mpirun --oversubscribe -n 4 "$strata" run "$problem" --quiet --output "$work/term" --set time.max_cycles=400 --set time.stop_time=1.0 \
  --restart "$(newest "$work/term")"
same "$work/fullT/snapshot_0000.h5" "$work/term/snapshot_0000.h5"

echo "== SIGKILL inside a checkpoint write leaves the previous ones intact"
# A checkpoint is written as checkpoint_NNNN.h5.tmp and renamed when complete: once a few exist,
# the run is killed as soon as the next one's temporary file appears. The kill landed inside the
# write if that file is still there afterwards (else the attempt is repeated, at most 5 times).
landed=""
for attempt in 1 2 3 4 5; do
  rm -rf "$work/kill"
  "$strata" run "$problem" --quiet --output "$work/kill" --set time.max_cycles=400 --set time.stop_time=1.0 --set output.checkpoint_interval=1 \
    --set output.keep_checkpoints=3 &
  pid=$!
  for _ in $(seq 3000); do [ "$(ls "$work/kill"/checkpoint_[0-9][0-9][0-9][0-9].h5 2>/dev/null | wc -l)" -ge 3 ] && break; sleep 0.01; done
  while kill -0 "$pid" 2> /dev/null && ! compgen -G "$work/kill/checkpoint_*.h5.tmp" > /dev/null; do :; done
  kill -KILL "$pid" 2> /dev/null || true
  wait "$pid" || true
  if compgen -G "$work/kill/checkpoint_*.h5.tmp" > /dev/null; then landed="$attempt"; break; fi
done
test -n "$landed" || { echo "no SIGKILL landed inside a checkpoint write in 5 attempts"; exit 1; }
partial="$(compgen -G "$work/kill/checkpoint_*.h5.tmp" | head -n 1)"
last="$(newest "$work/kill")"
echo "(attempt $landed: killed inside the write of $(basename "$partial"), $(stat -c %s "$partial") of $(stat -c %s "$last") bytes; restarting from $(basename "$last"))"
# The temporary file is incomplete (its Strata header is written last): refused in one line.
if "$strata" info "$partial" > /dev/null 2> "$work/err"; then echo "the interrupted $partial reads as complete"; exit 1; fi
grep -q "no Strata header" "$work/err" || { cat "$work/err"; exit 1; }
"$strata" info "$last" > /dev/null
"$strata" run "$problem" --quiet --output "$work/kill" --set time.max_cycles=400 --set time.stop_time=1.0 --restart "$last"
same "$work/fullT/snapshot_0000.h5" "$work/kill/snapshot_0000.h5"

echo "== SIGUSR1 (through mpirun) and --walltime stop the same way; the restarts finish identically"
mpirun -n 2 "$strata" run "$problem" --output "$work/usr1" --set time.max_cycles=400 --set time.stop_time=1.0 > "$work/usr1.log" 2>&1 &
pid=$!
for _ in $(seq 300); do grep -q "^cycle " "$work/usr1.log" 2>/dev/null && break; sleep 0.1; done
kill -USR1 "$pid"
wait "$pid" || { echo "mpirun exited with an error after SIGUSR1"; cat "$work/usr1.log"; exit 1; }
grep -q "stopped at cycle .* (signal)" "$work/usr1.log" || { echo "no clean stop after SIGUSR1"; cat "$work/usr1.log"; exit 1; }
"$strata" run "$problem" --quiet --output "$work/usr1" --set time.max_cycles=400 --set time.stop_time=1.0 --restart "$(newest "$work/usr1")"
same "$work/fullT/snapshot_0000.h5" "$work/usr1/snapshot_0000.h5"
# 6 s of wall time: the run keeps 5 s and three of its slowest cycles for the checkpoint, so it
# stops after less than 1 s, well before its 400 cycles (3.5 s on an idle core, more when loaded).
# Checkpoints every 0.3 s of wall time on the way (output.checkpoint_minutes), of which the newest
# output.keep_checkpoints = 2 are kept.
"$strata" run "$problem" --walltime 00:00:06 --output "$work/wall" --set time.max_cycles=400 --set time.stop_time=1.0 \
  --set output.checkpoint_minutes=0.005 > "$work/wall.log" 2>&1
grep -q "stopped at cycle .* (wall-time limit)" "$work/wall.log" || { echo "no stop at the wall-time limit"; cat "$work/wall.log"; exit 1; }
last_wall="$(basename "$(newest "$work/wall")" .h5)"
test "$((10#${last_wall#checkpoint_}))" -ge 1 || { echo "no timed checkpoint before the wall-time one"; ls "$work/wall"; exit 1; }
test "$(ls "$work"/wall/checkpoint_*.h5 | wc -l)" -eq 2 || { echo "not the newest 2 checkpoints kept"; ls "$work/wall"; exit 1; }
"$strata" run "$problem" --quiet --output "$work/wall" --set time.max_cycles=400 --set time.stop_time=1.0 --restart "$(newest "$work/wall")"
same "$work/fullT/snapshot_0000.h5" "$work/wall/snapshot_0000.h5"

echo "== output that cannot be written: one line naming the file; the earlier outputs intact"
mkdir -p "$work/unwritable/snapshot_0002.h5.tmp"  # a directory where the third snapshot's file goes
if "$strata" run "$problem" "${common[@]}" --output "$work/unwritable" --set output.interval=10 --set time.max_cycles=40 \
    2> "$work/err"; then
  echo "a run whose snapshot could not be written succeeded"; exit 1
fi
grep -q "^error: $work/unwritable/snapshot_0002.h5.tmp: cannot create snapshot file" "$work/err" || { cat "$work/err"; exit 1; }
for n in 0 1; do "$strata" info "$work/unwritable/snapshot_000$n.h5" > /dev/null; done
# A full disk: a 2 MiB tmpfs, or where this process may not mount one, a 2 MiB ext2 image mounted
# through a loop device; where neither can be mounted the check is not run, and the script says so
# and exits with status 77 after the other checks (ctest: "not run", never passed).
# STRATA_FULL_DISK=tmpfs|loop|none forces one way (to test the fallbacks).
full="$work/full_disk"
mkdir -p "$full"
full_disk_not_run=""
mount_full_disk() {
  local how="${STRATA_FULL_DISK:-any}"
  if [ "$how" = any ] || [ "$how" = tmpfs ]; then
    mount -t tmpfs -o size=2m tmpfs "$full" 2> /dev/null && { echo "(full disk: a 2 MiB tmpfs)"; return 0; }
  fi
  if [ "$how" = any ] || [ "$how" = loop ]; then
    rm -f "$work/full_disk.img"
    if truncate -s 2M "$work/full_disk.img" && mkfs.ext2 -q -F -m 0 "$work/full_disk.img" > /dev/null 2>&1 &&
        mount -o loop "$work/full_disk.img" "$full" 2> /dev/null; then
      echo "(full disk: a 2 MiB ext2 image on a loop device)"; return 0
    fi
  fi
  return 1
}
if mount_full_disk; then
  trap 'umount "$full" 2> /dev/null || true' EXIT
  if "$strata" run "$problem" "${common[@]}" --output "$full/out" --set output.interval=5 --set time.max_cycles=200 \
      2> "$work/err"; then
    echo "a run on a full disk succeeded"; exit 1
  fi
  test "$(wc -l < "$work/err")" -eq 1 && grep -q "^error: $full/out/snapshot_[0-9]*.h5: not enough disk space" "$work/err" ||
    { cat "$work/err"; exit 1; }
  cat "$work/err"
  written=$(ls "$full"/out/snapshot_[0-9][0-9][0-9][0-9].h5 | wc -l)
  test "$written" -ge 1 || { echo "no snapshot fitted before the disk was full"; exit 1; }
  for f in "$full"/out/snapshot_[0-9][0-9][0-9][0-9].h5; do "$strata" info "$f" > /dev/null; done
  umount "$full"
  trap - EXIT
else
  full_disk_not_run="this process may mount neither a tmpfs nor a loop device"
fi

echo "== hostile restart files get a one-line error"
for bad in "$work/full/snapshot_0000.h5" "$work/missing.h5"; do
  if "$strata" run "$problem" --quiet --output "$work/bad" --restart "$bad" 2> "$work/err"; then
    echo "restart from $bad did not fail"; exit 1
  fi
  test "$(wc -l < "$work/err")" -eq 1 && grep -q "^error: $bad: " "$work/err" || { cat "$work/err"; exit 1; }
done
head -c 5000 "$last" > "$work/truncated.h5"
if "$strata" run "$problem" --quiet --output "$work/bad" --restart "$work/truncated.h5" 2> "$work/err"; then exit 1; fi
grep -q "^error: $work/truncated.h5: " "$work/err" || { cat "$work/err"; exit 1; }
if [ -n "$full_disk_not_run" ]; then
  echo "NOT RUN: the full-disk check ($full_disk_not_run); every other restart check passed"
  exit 77
fi
echo "all restart checks passed"
