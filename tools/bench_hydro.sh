#!/usr/bin/env bash
# Whole-run hydro benchmark: the 3D blast at 128³, PPM + HLLC, 20 cycles, on 1 and 2 ranks;
# reports the medians over repeats of cell updates per second per core, from the wall clock and
# from CPU time, and the peak memory per cell.
#   tools/bench_hydro.sh [repeats=3] [extra strata options...]
# The wall rate is the run's own evolution rate (set-up and output left out). The CPU rate is
# cells × cycles / ranks over the CPU seconds (user + system, the largest rank) of the 20-cycle
# run less those of the same run with 0 cycles (set-up and output alone), measured back to back:
# on a shared machine the wall rate is the share of the cores this run got, the CPU rate is not
# (MPI waits spin, so a rank's waiting for the other counts as CPU time).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${STRATA_BUILD_DIR:-$ROOT/build}"
BIN="${STRATA_BENCH_BIN:-$BUILD/bin/strata}"
source "$ROOT/tools/env.sh"
REPEATS="${1:-3}"; shift || true
N="${STRATA_BENCH_N:-128}"
CYCLES=20
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
cells=$((N * N * N))
run() {  # ranks cycles tag [options]
  local ranks=$1 cycles=$2 tag=$3; shift 3
  /usr/bin/time -f "rss_kb %M" -o "$WORK/time_$tag" mpirun -n "$ranks" \
    /usr/bin/time -f "rank_rss_kb %M cpu %U %S" -a -o "$WORK/ranks_$tag" \
    "$BIN" run "$ROOT/problems/hydro/blast3d.toml" --output "$WORK/out" \
    --set "domain.root_dims=[$N,$N,$N]" --set hydro.reconstruction=\"ppm\" --set hydro.riemann=\"hllc\" \
    --set time.max_cycles="$cycles" --set time.stop_time=10.0 --set output.progress_interval=0 "$@" > "$WORK/run_$tag.log"
}
cpu_of() { awk '/rank_rss_kb/ {s = $4 + $5; if (s > m) m = s} END {print m}' "$WORK/ranks_$1"; }
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
echo "| ranks | evolution cell updates/s per rank, wall (median of $REPEATS) | per CPU second (median of $REPEATS) | peak RSS per cell (bytes, max over ranks) |"
echo "| --- | --- | --- | --- |"
for ranks in 1 2; do
  rates=(); cpu_rates=(); mems=()
  for r in $(seq "$REPEATS"); do
    run "$ranks" "$CYCLES" "${ranks}_$r" "$@"
    run "$ranks" 0 "${ranks}_${r}_setup" "$@"
    rates+=("$(grep -o '[0-9.e+]* per rank' "$WORK/run_${ranks}_$r.log" | awk '{print $1}')")
    cpu_rates+=("$(awk -v c="$cells" -v n="$ranks" -v k="$CYCLES" -v a="$(cpu_of "${ranks}_$r")" -v b="$(cpu_of "${ranks}_${r}_setup")" \
      'BEGIN {printf "%.4g", c * k / n / (a - b)}')")
    # Peak resident memory of the largest rank, per cell it owns.
    mems+=("$(awk -v c="$cells" -v n="$ranks" '/rank_rss_kb/ {if ($2 > m) m = $2} END {printf "%.0f", m * 1024 / (c / n)}' "$WORK/ranks_${ranks}_$r")")
  done
  echo "| $ranks | $(median "${rates[@]}") | $(median "${cpu_rates[@]}") | $(median "${mems[@]}") |"
done
