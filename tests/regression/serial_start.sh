#!/usr/bin/env bash
# A serial run (no mpirun) starts MPI only when something needs it: a hydro run never does, a
# gravity run does (FFTW and hypre run on MPI), and both give the bits of `mpirun -n 1`.
# profile.json says which ("mpi_started").
#   serial_start.sh STRATA PROBLEMS_DIR WORK
set -euo pipefail
strata="$1"; problems="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
status=0
check() { # name problem expected-mpi_started extra-args...
  local name="$1" file="$2" expected="$3"; shift 3
  env -u OMPI_COMM_WORLD_SIZE -u PMIX_RANK -u PMI_RANK -u PMI_SIZE "$strata" run "$file" --quiet --profile \
    --output "$work/$name/serial" "$@" > "$work/$name.serial.log" 2>&1 || { echo "$name: the serial run failed"; cat "$work/$name.serial.log"; exit 1; }
  mpirun -n 1 "$strata" run "$file" --quiet --output "$work/$name/mpirun" "$@" > "$work/$name.mpirun.log" 2>&1 ||
    { echo "$name: the mpirun -n 1 run failed"; cat "$work/$name.mpirun.log"; exit 1; }
  local started
  started="$(sed -n 's/^ *"mpi_started": \([a-z]*\),$/\1/p' "$work/$name/serial/profile.json")"
  if [[ "$started" != "$expected" ]]; then
    echo "$name: mpi_started is '$started' in the serial run, expected $expected"; status=1
  else
    echo "$name: serial run, mpi_started $started"
  fi
  local last
  last="$(cd "$work/$name/mpirun" && ls snapshot_[0-9][0-9][0-9][0-9].h5 | tail -n 1)"
  "$strata" compare "$work/$name/mpirun/$last" "$work/$name/serial/$last" || { echo "$name: serial differs from mpirun -n 1"; status=1; }
}
check sod "$problems/hydro/sod.toml" false
check sedov2d "$problems/hydro/sedov2d.toml" false --set time.max_cycles=5
check jeans "$problems/gravity/jeans.toml" true --set time.max_cycles=5
exit $status
