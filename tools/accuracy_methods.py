#!/usr/bin/python3
# Error against CPU time for every reconstruction x Riemann solver: runs Strata on Sod (exact
# Riemann solution) and the 1D sound wave (exact after one period) at N = 64 ... 2048; CSV + PNG.
"""Measure L1(density) against CPU seconds per method and resolution; write a CSV table and a plot."""
import argparse
import os
import re
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from shock_tube_error import l1_error  # noqa: E402
from strata_snapshot import Snapshot  # noqa: E402

ROOT = os.path.dirname(HERE)
METHODS = [(r, s) for r in ("pcm", "plm", "ppm") for s in ("hll", "hllc", "two_shock", "exact")]


def run(strata, problem, out, sets):
    """Run one serial job; return the seconds of its evolution (set-up and output left out), from
    the cycle count and evolution rate of the run's own timing table."""
    cmd = [strata, "run", problem, "--output", out, "--set", "output.progress_interval=0"]
    for s in sets:
        cmd += ["--set", s]
    text = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    line = [l for l in text.splitlines() if l.startswith("total wall time")][-1]
    cycles = float(re.search(r"([0-9]+) cycles", line).group(1))
    rate = float(re.search(r"evolution ([0-9.e+-]+) cell updates/s", line).group(1))
    cells = float(re.search(r"root_dims=\[([0-9]+)", " ".join(sets)).group(1))
    return cells * cycles / rate


def measure(strata, case, recon, solver, n, work):
    out = os.path.join(work, f"{case}_{recon}_{solver}_{n}")
    sets = [f"domain.root_dims=[{n},1,1]", f'hydro.reconstruction="{recon}"', f'hydro.riemann="{solver}"']
    if case == "sod":
        cpu = run(strata, os.path.join(ROOT, "problems/hydro/sod.toml"), out, sets)
        return l1_error(os.path.join(out, "snapshot_0000.h5")), cpu
    # Sound wave: the exact solution after one period is the initial state (snapshot 0 at t = 0).
    cpu = run(strata, os.path.join(ROOT, "problems/hydro/linear_wave1d.toml"), out, sets + ["output.times=[0.0]"])
    start = Snapshot(os.path.join(out, "snapshot_0000.h5")).uniform("density")
    end = Snapshot(os.path.join(out, "snapshot_0001.h5")).uniform("density")
    return float(np.mean(np.abs(end - start))), cpu


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--strata", default=os.path.join(ROOT, "build/bin/strata"))
    parser.add_argument("--sizes", default="64,128,256,512,1024,2048")
    parser.add_argument("--cases", default="sod,sound")
    parser.add_argument("--csv", default=os.path.join(ROOT, "docs/figures/accuracy_methods.csv"))
    parser.add_argument("--png", default=os.path.join(ROOT, "docs/figures/accuracy_methods.png"))
    parser.add_argument("--sedov-csv", help="CSV printed by build/tests/perf/perf_sedov_front (2D Sedov panel)")
    parser.add_argument("--replot", action="store_true", help="plot the rows already in --csv instead of running")
    args = parser.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",")]
    cases = args.cases.split(",")
    rows = []
    if args.replot:
        with open(args.csv) as f:
            for line in f.read().splitlines()[1:]:
                c, r, s_, n, l1, cpu = line.split(",")
                if c in cases:
                    rows.append((c, r, s_, int(n), float(l1), float(cpu)))
        sizes = []
    with tempfile.TemporaryDirectory() as work:
        for case in cases:
            for recon, solver in METHODS:
                for n in sizes if not args.replot else []:
                    l1, cpu = measure(args.strata, case, recon, solver, n, work)
                    rows.append((case, recon, solver, n, l1, cpu))
                    print(f"{case:6s} {recon}+{solver:9s} N={n:5d}  L1 {l1:.4e}  CPU {cpu:.4f} s", flush=True)
    if args.sedov_csv:
        with open(args.sedov_csv) as f:
            for line in f.read().splitlines()[1:]:
                c, r, s_, n, l1, cpu = line.split(",")
                rows.append((c, r, s_, int(n), float(l1), float(cpu)))
        cases.append("sedov2d")
    os.makedirs(os.path.dirname(args.csv), exist_ok=True)
    with open(args.csv, "w") as f:
        f.write("case,reconstruction,riemann,N,l1_density,cpu_seconds\n")
        for r in rows:
            f.write(f"{r[0]},{r[1]},{r[2]},{r[3]},{r[4]:.6e},{r[5]:.4f}\n")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(cases), figsize=(6.5 * len(cases), 5))
    axes = np.atleast_1d(axes)
    colours = {"pcm": "tab:gray", "plm": "tab:blue", "ppm": "tab:red"}
    markers = {"hll": "o", "hllc": "s", "two_shock": "^", "exact": "D"}
    for ax, case in zip(axes, cases):
        for recon, solver in METHODS:
            sel = [r for r in rows if r[0] == case and r[1] == recon and r[2] == solver]
            ax.loglog([r[5] for r in sel], [r[4] for r in sel], marker=markers[solver], color=colours[recon],
                      label=f"{recon}+{solver}", lw=1, ms=4)
        ax.set_xlabel("CPU seconds (1 core)")
        ax.set_ylabel("L1(density)")
        ax.set_title({"sod": "Sod, t = 0.2", "sound": "1D sound wave, amplitude 1e-6, one period",
                      "sedov2d": "2D Sedov blast, t = 0.12"}[case])
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)
    print(f"wrote {args.csv} and {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
