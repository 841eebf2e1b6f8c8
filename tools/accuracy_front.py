#!/usr/bin/python3
# Strata's error-against-CPU-time front beside Athena++'s (../shared/reference/athena/): Sod and the
# 1D sound wave, PPM and PLM with HLLC, N = 32 ... 2048, set up as the reference was, CPU time of
# the whole process (user + system, minimum of 3 runs); CSV, plot and the ratios at equal L1.
"""Run Strata on the Athena++ reference set-ups; write a CSV, the front plot and the CPU-time ratios.

Sod: (1, 0, 1) | (0.125, 0, 0.1), gamma 1.4, x0 = 0.5 on [0, 1], outflow, t = 0.2, CFL 0.8;
L1(density) = mean over cells of |rho - rho_exact| with the exact Riemann solution at cell centres.
Sound wave: problems/hydro/linear_wave1d.toml (amplitude 1e-6, gamma 5/3, periodic [0, 1], t = 1,
CFL 0.8); L1(density) = mean |rho(t = 1) - rho(t = 0)| (the exact solution after one period).
CPU time: getrusage of the child (os.wait4), user + system, minimum over --repeats runs. Each run
writes its final snapshot only (Athena++'s runs included their output); the t = 0 state of the wave
comes from the same run stopped at t = 0 (time.stop_time = 0), whose CPU time (start-up, set-up and
one snapshot) subtracted from the full run's gives the loop's CPU time.
"""
import argparse
import math
import os
import re
import subprocess
import sys
import tempfile
import ctypes

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from shock_tube_error import l1_error  # noqa: E402
from strata_snapshot import Snapshot  # noqa: E402

ROOT = os.path.dirname(HERE)
ATHENA = os.path.join(os.path.dirname(ROOT), "shared", "reference", "athena")
PROBLEMS = {"sod": "problems/hydro/sod.toml", "sound": "problems/hydro/linear_wave1d.toml"}
# The L1 levels at which issue 20 asks for the CPU-time ratio.
LEVELS = {"sod": (1e-3, 4e-4), "sound": (1e-10, 5e-11)}


def timed_run(cmd, env):
    """Run cmd; return (stdout, user + system CPU seconds of the process with the children it reaped,
    the same of the whole process tree). This process is
    a child subreaper, so the helper Open MPI's singleton start forks (orted) is reaped here even
    when it outlives strata, and its CPU time is counted too."""
    with tempfile.TemporaryFile() as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env)
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
        seconds = own = usage.ru_utime + usage.ru_stime
        while True:  # orphans of the run, reparented to us
            try:
                _, _, orphan = os.wait4(-1, 0)
            except ChildProcessError:
                break
            seconds += orphan.ru_utime + orphan.ru_stime
        out.seek(0)
        text = out.read().decode(errors="replace")
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{text[-2000:]}")
    return text, own, seconds


def in_process_seconds(text, n):
    """Seconds of the evolution loop from the run's own summary line (N x cycles / its evolution rate of
    cell updates per second; a wall-clock figure: Strata does not print a CPU time of the loop)."""
    lines = [l for l in text.splitlines() if l.startswith("total wall time")]
    if not lines:
        return math.nan
    cycles = re.search(r"([0-9]+) cycles", lines[-1])
    rate = re.search(r"evolution ([0-9.e+-]+) cell updates/s", lines[-1])
    return n * float(cycles.group(1)) / float(rate.group(1)) if cycles and rate else math.nan


def measure(args, case, recon, n, work, env):
    problem = os.path.join(ROOT, PROBLEMS[case])
    out = os.path.join(work, f"{case}_{recon}_{n}")
    sets = [f"domain.root_dims=[{n},1,1]", f'hydro.reconstruction="{recon}"', 'hydro.riemann="hllc"',
            "time.cfl=0.8", "output.progress_interval=0"] + args.set
    cmd = [args.strata, "run", problem, "--output", out]
    for s in sets:
        cmd += ["--set", s]
    own, cpu, loop, iso = [], [], [], []
    quiet = dict(env, OMPI_MCA_ess_singleton_isolated="1")  # Open MPI 4.1: no orted for a singleton
    for _ in range(args.repeats):
        text, alone, seconds = timed_run(cmd, env)
        own.append(alone)
        cpu.append(seconds)
        loop.append(in_process_seconds(text, n))
        iso.append(timed_run(cmd, quiet)[2])
    # The same run stopped at t = 0 (start-up, set-up and the one snapshot, no step): its CPU time,
    # subtracted, gives the loop's CPU time; for the wave its snapshot is also the exact solution.
    start_dir = out + "_t0"
    cmd0 = cmd[:3] + ["--output", start_dir] + cmd[5:] + ["--set", "time.stop_time=0.0"]
    setup = min(timed_run(cmd0, env)[2] for _ in range(args.repeats))
    snaps = sorted(f for f in os.listdir(out) if f.startswith("snapshot_") and f.endswith(".h5"))
    final = os.path.join(out, snaps[-1])
    if case == "sod":
        l1 = l1_error(final)
    else:
        first = sorted(f for f in os.listdir(start_dir) if f.startswith("snapshot_"))[0]
        start = Snapshot(os.path.join(start_dir, first)).uniform("density")
        end = Snapshot(final).uniform("density")
        l1 = float(np.mean(np.abs(end - start)))
    return l1, min(cpu), min(own), min(iso), min(loop), max(min(cpu) - setup, 0.0)


def read_athena(case):
    path = os.path.join(ATHENA, {"sod": "sod_front.csv", "sound": "wave_front.csv"}[case])
    rows = []
    with open(path) as f:
        for line in f.read().splitlines()[1:]:
            method, n, l1, cpu, loop = line.split(",")
            rows.append((method.split("_")[0], int(n), float(l1), float(cpu), float(loop)))
    return rows


def cpu_at(points, level, extrapolate=False):
    """CPU seconds at L1 = level, interpolated linearly in log-log between the bracketing points of a
    curve given as [(l1, cpu)] (nan when the level is outside the curve's range, unless extrapolate:
    then the line through the curve's last two points, the most accurate ones)."""
    pts = sorted((p for p in points if p[1] > 0), key=lambda p: -p[0])
    pairs = list(zip(pts, pts[1:]))
    for (e0, c0), (e1, c1) in pairs:
        if e1 <= level <= e0 and e0 > e1:
            break
    else:
        if not (extrapolate and pairs and level < pts[-1][0]):
            return math.nan
        (e0, c0), (e1, c1) = pairs[-1]
    w = math.log(level / e0) / math.log(e1 / e0)
    return math.exp(math.log(c0) + w * (math.log(c1) - math.log(c0)))


def ratios(rows, case, athena, column):
    """For each method, the Strata / Athena++ CPU ratio at the issue's levels and its extremes over the
    common L1 range (sampled at 50 log-spaced levels)."""
    result = {}
    for recon in ("ppm", "plm"):
        mine = [(r[3], r[column]) for r in rows if r[0] == case and r[1] == recon and r[column] > 0]
        theirs = [(a[2], a[3] if column in (4, 5, 6) else a[4]) for a in athena if a[0] == recon]
        lo = max(min(p[0] for p in mine), min(p[0] for p in theirs))
        hi = min(max(p[0] for p in mine), max(p[0] for p in theirs))
        at = {lev: cpu_at(mine, lev) / cpu_at(theirs, lev) for lev in LEVELS[case]}
        for lev in LEVELS[case]:
            if math.isnan(at[lev]) and not math.isnan(cpu_at(mine, lev)):
                at[f"{lev:g} (Athena++ extrapolated)"] = cpu_at(mine, lev) / cpu_at(theirs, lev, True)
        sweep = [cpu_at(mine, l) / cpu_at(theirs, l) for l in np.geomspace(lo, hi, 50)] if lo < hi else []
        sweep = [s for s in sweep if not math.isnan(s)]
        result[recon] = (at, (lo, hi), (min(sweep), max(sweep)) if sweep else (math.nan, math.nan))
    return result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--strata", default=os.path.join(ROOT, "build/bin/strata"))
    parser.add_argument("--sizes", default="32,64,128,256,512,1024,2048")
    parser.add_argument("--cases", default="sod,sound")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--set", action="append", default=[], help="extra --set for every Strata run")
    parser.add_argument("--csv", default=os.path.join(ROOT, "docs/figures/accuracy_front.csv"))
    parser.add_argument("--png", default=os.path.join(ROOT, "docs/figures/accuracy_front.png"))
    parser.add_argument("--replot", action="store_true", help="plot the rows already in --csv instead of running")
    args = parser.parse_args(argv)
    cases = args.cases.split(",")
    ctypes.CDLL(None, use_errno=True).prctl(36, 1, 0, 0, 0)  # PR_SET_CHILD_SUBREAPER
    env = dict(os.environ)
    if os.getuid() == 0:
        env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    rows = []
    if args.replot:
        with open(args.csv) as f:
            for line in f.read().splitlines()[1:]:
                c, r, n, l1, cpu, own, iso, loop, loop_cpu = line.split(",")
                if c in cases:
                    rows.append((c, r, int(n), float(l1), float(cpu), float(own), float(iso), float(loop),
                                 float(loop_cpu)))
    else:
        with tempfile.TemporaryDirectory() as work:
            for case in cases:
                for recon in ("ppm", "plm"):
                    for n in (int(s) for s in args.sizes.split(",")):
                        l1, cpu, own, iso, loop, loop_cpu = measure(args, case, recon, n, work, env)
                        rows.append((case, recon, n, l1, cpu, own, iso, loop, loop_cpu))
                        print(f"{case:5s} {recon}+hllc N={n:5d}  L1 {l1:.4e}  CPU {cpu:.4f} s (process, min of "
                              f"{args.repeats}; strata alone {own:.4f} s; isolated singleton {iso:.4f} s)  loop {loop:.4f} s (wall, in process), "
                              f"{loop_cpu:.4f} s (CPU, run minus t = 0 run)", flush=True)
        os.makedirs(os.path.dirname(args.csv), exist_ok=True)
        with open(args.csv, "w") as f:
            f.write("case,reconstruction,N,l1_density,cpu_seconds_process_tree,cpu_seconds_strata_alone,cpu_seconds_isolated_singleton,wall_seconds_loop,cpu_seconds_loop\n")
            for r in rows:
                f.write(f"{r[0]},{r[1]},{r[2]},{r[3]:.6e},{r[4]:.6f},{r[5]:.6f},{r[6]:.6f},{r[7]:.6f},{r[8]:.6f}\n")

    for case in cases:
        athena = read_athena(case)
        for label, column in (("whole process tree (strata + the orted it forks), user+sys", 4),
                              ("strata's process alone (wait4 of the child), user+sys", 5),
                              ("whole process with OMPI_MCA_ess_singleton_isolated=1 (no orted), user+sys", 6),
                              ("loop only (Strata: wall seconds of the loop, as printed; Athena++: its cpu time)", 7),
                              ("loop only (Strata: CPU of the run minus CPU of the t = 0 run; Athena++: its cpu time)", 8)):
            print(f"\n{case}: Strata / Athena++ CPU seconds at equal L1(density), {label}")
            for recon, (at, (lo, hi), (rmin, rmax)) in ratios(rows, case, athena, column).items():
                levels = ", ".join(f"L1={lev if isinstance(lev, str) else format(lev, 'g')}: {v:.3f}" for lev, v in at.items())
                print(f"  {recon}+hllc  {levels};  over L1 {hi:.3g} ... {lo:.3g}: {rmin:.3f} ... {rmax:.3f}")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(cases), figsize=(6.5 * len(cases), 5))
    axes = np.atleast_1d(axes)
    colours = {"ppm": "tab:red", "plm": "tab:blue"}
    for ax, case in zip(axes, cases):
        athena = read_athena(case)
        for recon in ("ppm", "plm"):
            sel = [r for r in rows if r[0] == case and r[1] == recon]
            name = recon.upper() + "+HLLC"
            ax.loglog([r[4] for r in sel], [r[3] for r in sel], "-o", color=colours[recon], ms=4,
                      label=f"Strata {name}, whole process")
            ax.loglog([r[6] for r in sel], [r[3] for r in sel], "-.", color=colours[recon], lw=1,
                      label=f"Strata {name}, whole process, isolated singleton")
            ax.loglog([r[7] for r in sel], [r[3] for r in sel], ":", color=colours[recon], lw=1,
                      label=f"Strata {name}, loop only (wall s, >= its CPU)")
            ath = [a for a in athena if a[0] == recon]
            ax.loglog([a[3] for a in ath], [a[2] for a in ath], "--s", color=colours[recon], mfc="none", ms=5,
                      label=f"Athena++ {name}, whole process")
            ax.loglog([a[4] for a in ath], [a[2] for a in ath], ":x", color=colours[recon], ms=4, lw=0.6,
                      label=f"Athena++ {name}, loop only (cpu)")
        for lev in LEVELS[case]:
            ax.axhline(lev, color="0.6", lw=0.6, ls=":")
        ax.set_xlabel(f"CPU seconds, user + system, min of {args.repeats} runs (Strata's loop: wall seconds)")
        ax.set_ylabel("L1(density)")
        ax.set_title({"sod": "Sod, t = 0.2, N = 32 ... 2048", "sound": "1D sound wave, amplitude 1e-6, one period"}[case])
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)
    print(f"wrote {args.png}" + ("" if args.replot else f" and {args.csv}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
