#!/usr/bin/env python3
"""Run every problem file for a few cycles with `strata run --profile` and print a markdown table:
per problem, the share of the evolution time of each operator it runs, the bytes per cell it
allocated, and what its pipeline skips (from `strata check`). Used for docs/performance.md
("What each problem runs").

usage: /usr/bin/python3 tools/profile_table.py [--cycles N] [--ranks R] [--bench] [--strata build/bin/strata]
                                               [PROBLEM.toml ...]

--cycles 0 runs each problem to its end; --ranks R runs it under mpirun; --bench adds the wall time
and the whole-run cell updates per second (profile.json's cell_updates over wall_seconds) as the
first columns, and after the shares the counts that do not depend on the machine's load: the
refined-level multigrid solves and their mean iterations (the run's "multigrid:" summary line),
the hypre set-ups (calls of gravity_setup) and the level rebuilds (calls of regrid_rebuild)
(tools/bench_cosmology.sh).

Shares are of the evolution: the sum of the timed operators less set-up (`initialise`) and
snapshots (`output`), each operator counted once (hydro_sweep_x/y/z are parts of hydro_sweeps
and not added again). With AMR and gravity, a regrid's multigrid set-up and first solves of new
levels are counted under both "AMR" and "gravity", so such a row may add up to more than 100%.
Operator groups: "sweeps x/y/z" are the per-direction parts of hydro_sweeps (the
rest of it is the dual-energy passes); "gravity" is deposit + Poisson + accelerations + gas
sources (+ the multigrid set-up); "particles" is kick + drift + migration + interpolation;
"expansion" is the gas expansion sources + the background a, H of each step. "bytes/cell" is the
ledger's peak of all allocated kinds together (profile.json "memory": the busiest rank's peak
times the rank count), per cell of the final hierarchy.
"""
import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile

GROUPS = [
    ("hydro_sweeps", ["hydro_sweeps"]),
    ("sweeps x/y/z", None),  # special: three shares
    ("ghost_fill", ["ghost_fill"]),
    ("timestep", ["timestep"]),
    ("AMR (regrid, restriction, reflux)", ["regrid", "restriction", "reflux"]),
    ("gravity", ["gravity_deposit", "gravity_poisson", "gravity_accel", "gravity_source", "gravity_setup"]),
    ("particles", ["particle_kick", "particle_drift", "particle_migrate", "particle_accel"]),
    ("expansion", ["expansion", "expansion_background"]),
]


def check_of(strata, path):
    text = subprocess.run([strata, "check", path], check=True, capture_output=True, text=True).stdout
    skips, never, on = [], "", False
    for line in text.splitlines():
        if line.startswith("# skips:"):
            on = True
        elif line.startswith("# never allocated:"):
            on = False
            never = line.split(":", 1)[1].strip()
        elif line.startswith("# resolved"):
            break
        elif on and line.startswith("#   "):
            skips.append(line[4:].split(":")[0].split(" —")[0])
    return skips, never


def share(ops, names, evolve):
    calls = sum(ops[n]["calls"] for n in names)
    if calls == 0:
        return "—"
    return "%.0f%%" % (100.0 * sum(ops[n]["max_seconds"] for n in names) / max(evolve, 1e-30))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problems", nargs="*")
    ap.add_argument("--cycles", type=int, default=10)
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--bench", action="store_true", help="add wall time and whole-run cell updates/s")
    ap.add_argument("--keep", help="copy each profile.json here (as <group>_<problem>.json)")
    ap.add_argument("--strata", default=os.path.join(os.path.dirname(__file__), "..", "build", "bin", "strata"))
    a = ap.parse_args(argv)
    problems = a.problems or sorted(glob.glob(os.path.join(os.path.dirname(__file__), "..", "problems", "*", "*.toml")))
    header = (["wall s", "cell updates/s"] if a.bench else []) + [g for g, _ in GROUPS] + ["bytes/cell"]
    if a.bench:
        header += ["MG solves", "MG its/solve", "hypre set-ups", "rebuilds"]
    print("| problem | cycles | " + " | ".join(header) + " | skips |")
    print("|" + " --- |" * (len(header) + 3))
    for path in problems:
        with tempfile.TemporaryDirectory() as out:
            # --bench reads the run's summary (the multigrid line), so it is not quiet.
            cmd = [a.strata, "run", path] + ([] if a.bench else ["--quiet"]) + ["--profile", "--output", out]
            if a.cycles > 0:
                cmd += ["--set", "time.max_cycles=%d" % a.cycles]
            if a.ranks > 1:
                cmd = ["mpirun", "-n", str(a.ranks)] + (["--oversubscribe"] if a.ranks > (os.cpu_count() or 1) else []) + cmd
            run = subprocess.run(cmd, capture_output=True, text=True)
            if run.returncode != 0:
                print("| %s | failed: %s |" % (path, (run.stderr.strip().splitlines() or ["?"])[-1]), flush=True)
                continue
            with open(os.path.join(out, "profile.json")) as f:
                prof = json.load(f)
            if a.keep:
                os.makedirs(a.keep, exist_ok=True)
                tag = os.path.relpath(path, os.path.join(os.path.dirname(__file__), "..", "problems"))
                with open(os.path.join(a.keep, tag.replace("/", "_").replace(".toml", ".json")), "w") as f:
                    json.dump(prof, f)
        ops = prof["operators"]
        nested = ("initialise", "output", "hydro_sweep_x", "hydro_sweep_y", "hydro_sweep_z", "regrid_flag", "regrid_cluster",
                  "regrid_reuse", "regrid_rebuild", "dual_energy", "gravity_poisson_fft", "gravity_poisson_mg")
        evolve = sum(v["max_seconds"] for k, v in ops.items() if k not in nested)
        cells = []
        if a.bench:
            cells += ["%.1f" % prof["wall_seconds"], "%.3g" % (prof["cell_updates"] / max(prof["wall_seconds"], 1e-30))]
        for group, names in GROUPS:
            if names is None:
                cells.append("/".join(share(ops, ["hydro_sweep_" + d], evolve) for d in "xyz"))
            else:
                cells.append(share(ops, names, evolve))
        mem = prof["memory"]
        # (the busiest rank's peak times the ranks: exact on 1 rank, an upper bound on more)
        cells.append("%.0f" % (mem["peak_bytes"] * prof["ranks"] / max(prof["cells"], 1)))
        if a.bench:
            solves, its = "0", "—"
            for line in run.stdout.splitlines():
                if line.startswith("multigrid:"):  # "multigrid: N level solves, X iterations on average, ..."
                    words = line.split()
                    solves, its = words[1], words[4]
            calls = lambda n: str(ops[n]["calls"]) if n in ops else "0"
            cells += [solves, its, calls("gravity_setup"), calls("regrid_rebuild")]
        skips, _ = check_of(a.strata, path)
        name = os.path.relpath(path, os.path.join(os.path.dirname(__file__), "..", "problems"))
        print("| %s | %d | %s | %s |" % (name, prof["cycles"], " | ".join(cells), ", ".join(skips)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
