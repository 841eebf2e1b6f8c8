#!/usr/bin/env bash
# Whole-run cosmology benchmark (issue 16): box32 and amr_cosmology (and box64 with --box64), z = 50
# -> 0 with --profile on 2 ranks (STRATA_BENCH_RANKS); prints per run the wall time, the whole-run
# cell updates per second, each operator's share of the evolution and the ledger's peak bytes per
# cell (tools/profile_table.py --cycles 0 --bench). One run each: quote it with the machine's load.
#   tools/bench_cosmology.sh [--box64] [extra profile_table.py options...]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${STRATA_BUILD_DIR:-$ROOT/build}"
source "$ROOT/tools/env.sh"
FILES=("$ROOT/problems/cosmology/box32.toml" "$ROOT/problems/cosmology/amr_cosmology.toml")
if [ "${1:-}" = "--box64" ]; then FILES+=("$ROOT/problems/cosmology/box64.toml"); shift; fi
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
/usr/bin/python3 "$ROOT/tools/profile_table.py" --cycles 0 --bench --ranks "${STRATA_BENCH_RANKS:-2}" \
  --strata "$BUILD/bin/strata" "$@" "${FILES[@]}"
