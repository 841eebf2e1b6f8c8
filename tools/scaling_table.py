#!/usr/bin/python3
"""Per-rank traffic, metadata, imbalance and memory of one problem on several rank counts (issue 16).

Runs PROBLEM.toml with --profile on each rank count (oversubscribed beyond the cores), for a fixed
number of root cycles, and prints per rank and root step: the messages and bytes this rank handed
to MPI for other ranks (largest rank and mean; FFTW's and hypre's own messages not included), the
collectives called, the replicated hierarchy's metadata bytes per rank, the load imbalance (the
largest rank's time in an operator over the ranks' mean), and the peak memory per rank (the array
ledger and the resident set).

  tools/scaling_table.py [--ranks 1,2,4,8,16] [--cycles 20] [--set key=value ...] PROBLEM.toml
  tools/scaling_table.py --read DIR ...       (the table from earlier runs' profile.json files)
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(strata, problem, ranks, cycles, sets, out):
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    cmd = ["mpirun", "--oversubscribe", "-n", str(ranks), strata, "run", problem, "--quiet", "--profile",
           "--output", out, "--set", f"time.max_cycles={cycles}", "--set", "output.redshifts=[]"]
    for s in sets:
        cmd += ["--set", s]
    done = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if done.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stdout[-2000:]}")
    return os.path.join(out, "profile.json")


def imbalance(prof, names):
    worst = sum(prof["operators"][n]["max_seconds"] for n in names)
    mean = sum(prof["operators"][n]["mean_seconds"] for n in names)
    return worst / mean if mean > 0 else float("nan")


def row(prof):
    steps = max(prof["cycles"], 1)
    t = prof["traffic"]
    cells_per_rank = prof["cells"] / prof["ranks"]
    return [
        str(prof["ranks"]), str(prof["cycles"]), str(prof["patches"]),
        f"{t['messages_max'] / steps:.1f}", f"{t['messages_mean'] / steps:.1f}",
        f"{t['bytes_max'] / steps / 1e6:.3f}", f"{t['bytes_mean'] / steps / 1e6:.3f}",
        f"{t['collectives'] / steps:.1f}",
        f"{prof['metadata_bytes_per_rank'] / 1e3:.1f}",
        f"{imbalance(prof, ['hydro_sweeps']):.3f}",
        f"{imbalance(prof, ['gravity_poisson_mg']) if prof['operators']['gravity_poisson_mg']['mean_seconds'] > 0 else float('nan'):.3f}",
        f"{prof['memory']['peak_bytes'] / 1e6:.1f}", f"{prof['resident_peak_bytes_max'] / 1e6:.1f}",
        f"{prof['memory']['peak_bytes'] / max(cells_per_rank, 1):.0f}",
    ]


HEADER = ["ranks", "root steps", "patches", "messages/rank/step (max)", "(mean)", "MB/rank/step (max)", "(mean)",
          "collectives/step", "metadata kB/rank", "sweep imbalance", "multigrid imbalance", "ledger peak MB/rank",
          "resident peak MB/rank", "ledger bytes/cell (busiest rank, cells/rank)"]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("problem", nargs="?")
    parser.add_argument("--ranks", default="1,2,4,8,16")
    parser.add_argument("--cycles", type=int, default=20)
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--strata", default=os.path.join(ROOT, "build/bin/strata"))
    parser.add_argument("--keep", help="a directory to keep the runs in (default: a temporary one)")
    parser.add_argument("--read", nargs="+", help="directories holding profile.json from earlier runs")
    args = parser.parse_args(argv)
    if args.read:
        profiles = [os.path.join(d, "profile.json") for d in args.read]
    else:
        if not args.problem:
            parser.error("give PROBLEM.toml or --read DIR ...")
        work = args.keep or tempfile.mkdtemp(prefix="strata_scaling_")
        profiles = []
        for n in (int(r) for r in args.ranks.split(",")):
            out = os.path.join(work, f"r{n}")
            profiles.append(run(args.strata, args.problem, n, args.cycles, args.set, out))
            print(f"ran {n} ranks -> {out}", file=sys.stderr, flush=True)
    rows = []
    for path in profiles:
        with open(path) as f:
            rows.append(row(json.load(f)))
    print("| " + " | ".join(HEADER) + " |")
    print("|" + " --- |" * len(HEADER))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
