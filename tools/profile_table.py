#!/usr/bin/env python3
"""Run every problem file for a few cycles with `strata run --profile` and print a markdown table:
per problem, the share of the evolution time of each operator it runs, and what its pipeline skips
(from `strata check`). Used for docs/performance.md ("What each problem runs").

usage: /usr/bin/python3 tools/profile_table.py [--cycles N] [--strata build/bin/strata] [PROBLEM.toml ...]
"""
import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile

# Shares of the evolution: set-up and the final snapshot (which dominate a few cycles of a 1D run)
# are left out.
COLUMNS = ["hydro_sweeps", "ghost_fill", "timestep", "regrid", "restriction", "reflux", "gravity_poisson",
           "gravity_deposit", "particle_kick"]


def skips_of(strata, path):
    text = subprocess.run([strata, "check", path], check=True, capture_output=True, text=True).stdout
    skips, on = [], False
    for line in text.splitlines():
        if line.startswith("# skips:"):
            on = True
        elif line.startswith("# resolved"):
            break
        elif on and line.startswith("#   "):
            skips.append(line[4:].split(":")[0])
    return skips


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problems", nargs="*")
    ap.add_argument("--cycles", type=int, default=10)
    ap.add_argument("--strata", default=os.path.join(os.path.dirname(__file__), "..", "build", "bin", "strata"))
    a = ap.parse_args(argv)
    problems = a.problems or sorted(glob.glob(os.path.join(os.path.dirname(__file__), "..", "problems", "*", "*.toml")))
    print("| problem | cycles | " + " | ".join(COLUMNS) + " | skips |")
    print("|" + " --- |" * (len(COLUMNS) + 3))
    for path in problems:
        with tempfile.TemporaryDirectory() as out:
            subprocess.run([a.strata, "run", path, "--quiet", "--profile", "--output", out,
                            "--set", "time.max_cycles=%d" % a.cycles], check=True, capture_output=True)
            with open(os.path.join(out, "profile.json")) as f:
                prof = json.load(f)
        ops = prof["operators"]
        total = sum(v["max_seconds"] for k, v in ops.items() if k not in ("initialise", "output"))
        cells = []
        for c in COLUMNS:
            v = ops[c]
            cells.append("—" if v["calls"] == 0 else "%.0f%%" % (100.0 * v["max_seconds"] / max(total, 1e-30)))
        name = os.path.relpath(path, os.path.join(os.path.dirname(__file__), "..", "problems"))
        print("| %s | %d | %s | %s |" % (name, prof["cycles"], " | ".join(cells), ", ".join(skips_of(a.strata, path))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
