#!/usr/bin/python3
# Galilean invariance, measured: Sod and the Kelvin-Helmholtz problem of kh2d.toml run with a uniform
# boost of 0, 1, 5 and 20 sound speeds along x, compared with the unboosted run in the moving frame.
"""Boosted Sod and Kelvin-Helmholtz runs against the unboosted ones; CSV, table and plot.

Sod (problems/hydro/sod.toml, PPM+HLLC, CFL 0.8, t = 0.2): both states get velocity U = M c_L
(c_L = sqrt(1.4), the left state's sound speed), rounded so that U t is a whole number of cells;
the tube is lengthened to [0, 1 + U t] (outflow at both ends, the interface at 0.5) so the pattern
never reaches a boundary. L1(density) is the mean over the unboosted run's N cells of
|rho_boosted(x + U t) - rho_unboosted(x)|, and also against the exact solution.

Kelvin-Helmholtz (problems/hydro/kh2d.toml, periodic unit box, t = 1.5): both streams get U = M c
(c = sqrt(gamma p / rho_outer) = 2.041, the larger sound speed), rounded so that U * 0.25 is a whole
number of cells. The mode amplitude of McNally, Lyra & Passy (2012, eq. 10-13) is measured every
0.25; it does not depend on the mode's phase, so the moving frame needs no shift. L1(density) at
t = 1.5 is against the unboosted run shifted by U t.
"""
import argparse
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from exact_riemann import RiemannProblem  # noqa: E402
from strata_snapshot import Snapshot  # noqa: E402

ROOT = os.path.dirname(HERE)
SOD_T = 0.2
C_SOD = math.sqrt(1.4)
C_KH = math.sqrt(5.0 / 3.0 * 2.5 / 1.0)
KH_TIMES = [0.25 * k for k in range(7)]


def sod_shift(mach, n):
    """Cells the boosted pattern moves by t = 0.2, and the boost speed that makes it exact."""
    s = int(round(mach * C_SOD * SOD_T * n))
    return s, s / (SOD_T * n)


def kh_boost(mach, n):
    """Boost speed with U * 0.25 a whole number of cells (even, for n and n / 2)."""
    q = int(round(mach * C_KH * 0.25 * n / 2.0)) * 2
    return q / (0.25 * n)


def strata(args, problem, out, sets, env):
    cmd = [args.strata, "run", os.path.join(ROOT, problem), "--output", out, "--set", "output.progress_interval=0"]
    for s in sets:
        cmd += ["--set", s]
    text = subprocess.run(cmd, check=True, capture_output=True, text=True, env=env).stdout
    cycles = [l for l in text.splitlines() if l.startswith("total wall time")][-1].split(",")[1].split()[0]
    return int(cycles)


def snaps(out):
    return [os.path.join(out, f) for f in sorted(os.listdir(out)) if f.startswith("snapshot_") and f.endswith(".h5")]


def run_sod(args, n, work, env):
    rows = []
    ref = None
    for mach in args.machs:
        s, u = sod_shift(mach, n)
        total = -(-(n + s) // 4) * 4
        out = os.path.join(work, f"sod_{mach}")
        cycles = strata(args, "problems/hydro/sod.toml", out,
                        [f"domain.root_dims=[{total},1,1]", f"domain.hi=[{total / n!r},1.0,1.0]",
                         f"problem.shock_tube.left=[1.0,{u!r},1.0]", f"problem.shock_tube.right=[0.125,{u!r},0.1]"], env)
        rho = Snapshot(snaps(out)[-1]).uniform("density").reshape(-1)
        window = rho[s:s + n]
        if ref is None:
            ref = window.copy()
        x = (np.arange(n) + 0.5) / n
        exact = RiemannProblem((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4).fields(x, SOD_T, 0.5)["density"]
        rows.append(dict(mach=mach, u=u, cycles=cycles, l1_unboosted=float(np.mean(np.abs(window - ref))),
                         l1_exact=float(np.mean(np.abs(window - exact))), profile=window))
        print(f"sod  N={n} M={mach:4g} U={u:.5f} ({u / C_SOD:.4f} c) cycles {cycles:5d}  "
              f"L1 vs unboosted {rows[-1]['l1_unboosted']:.4e}  L1 vs exact {rows[-1]['l1_exact']:.4e}", flush=True)
    return rows


def kh_mode(vy, n):
    """McNally et al. (2012) eq. 10-13: the amplitude of the seeded k = 2 mode of v_y."""
    x = (np.arange(n) + 0.5) / n
    y = (np.arange(n) + 0.5) / n
    X, Y = np.meshgrid(x, y)  # [y, x] as the snapshot stores it
    w = np.where(Y < 0.5, np.exp(-4 * np.pi * np.abs(Y - 0.25)), np.exp(-4 * np.pi * np.abs((1 - Y) - 0.25)))
    s = np.sum(vy * np.sin(4 * np.pi * X) * w)
    c = np.sum(vy * np.cos(4 * np.pi * X) * w)
    d = np.sum(w)
    return 2.0 * math.hypot(s / d, c / d)


def run_kh(args, n, work, env):
    rows = []
    ref = None
    times = ",".join(repr(t) for t in KH_TIMES)
    for mach in args.machs:
        u = kh_boost(mach, n)
        out = os.path.join(work, f"kh_{n}_{mach}")
        cycles = strata(args, "problems/hydro/kh2d.toml", out,
                        [f"domain.root_dims=[{n},{n},1]", f"problem.kelvin_helmholtz.velocity=[{0.5 + u!r},{-0.5 + u!r}]",
                         f"output.times=[{times}]"], env)
        files = snaps(out)
        modes = [kh_mode(Snapshot(f).uniform("velocity_y")[0], n) for f in files[:len(KH_TIMES)]]
        rho = Snapshot(files[len(KH_TIMES) - 1]).uniform("density")[0]
        shift = int(round(u * KH_TIMES[-1] * n))
        back = np.roll(rho, -shift, axis=1)  # the boosted pattern moved +shift cells along x
        if ref is None:
            ref = back.copy()
        rows.append(dict(mach=mach, u=u, cycles=cycles, modes=modes, l1_unboosted=float(np.mean(np.abs(back - ref)))))
        print(f"kh   N={n} M={mach:4g} U={u:.5f} ({u / C_KH:.4f} c) cycles {cycles:5d}  mode "
              + " ".join(f"{m:.4e}" for m in modes) + f"  L1(t=1.5) vs unboosted {rows[-1]['l1_unboosted']:.4e}",
              flush=True)
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--strata", default=os.path.join(ROOT, "build/bin/strata"))
    parser.add_argument("--machs", default="0,1,5,20", type=lambda s: [float(v) for v in s.split(",")])
    parser.add_argument("--sod-n", default=256, type=int)
    parser.add_argument("--kh-n", default="64,128", type=lambda s: [int(v) for v in s.split(",") if v],
                        help="KH grids (empty: Sod only)")
    parser.add_argument("--csv", default=os.path.join(ROOT, "docs/figures/galilean.csv"))
    parser.add_argument("--png", default=os.path.join(ROOT, "docs/figures/galilean.png"))
    args = parser.parse_args(argv)
    env = dict(os.environ)
    if os.getuid() == 0:
        env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    with tempfile.TemporaryDirectory() as work:
        sod = run_sod(args, args.sod_n, work, env)
        kh = {n: run_kh(args, n, work, env) for n in args.kh_n}
    with open(args.csv, "w") as f:
        f.write("problem,N,mach,boost,cycles,l1_vs_unboosted,l1_vs_exact," + ",".join(f"mode_t{t:g}" for t in KH_TIMES) + "\n")
        for r in sod:
            f.write(f"sod,{args.sod_n},{r['mach']:g},{r['u']:.6f},{r['cycles']},{r['l1_unboosted']:.6e},{r['l1_exact']:.6e}"
                    + "," * len(KH_TIMES) + "\n")
        for n, rows in kh.items():
            for r in rows:
                f.write(f"kh,{n},{r['mach']:g},{r['u']:.6f},{r['cycles']},{r['l1_unboosted']:.6e},,"
                        + ",".join(f"{m:.6e}" for m in r["modes"]) + "\n")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(18, 5))
    x = (np.arange(args.sod_n) + 0.5) / args.sod_n
    exact = RiemannProblem((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4).fields(x, SOD_T, 0.5)["density"]
    axes[0].plot(x, exact, "k-", lw=0.8, label="exact")
    for r in sod:
        axes[0].plot(x, r["profile"], "-", lw=1, label=f"boost {r['mach']:g} c: L1 vs exact {r['l1_exact']:.2e}")
    axes[0].set_xlim(0.45, 0.9)
    axes[0].set_ylim(0.1, 0.45)
    axes[0].set_xlabel("x − U t")
    axes[0].set_ylabel("density")
    axes[0].set_title(f"Sod, PPM+HLLC, N = {args.sod_n}, t = 0.2, moving frame (contact and shock)")
    axes[0].legend(fontsize=8)
    machs = [r["mach"] for r in sod][1:]
    axes[1].loglog(machs, [r["l1_unboosted"] for r in sod][1:], "-o", color="k", label=f"Sod {args.sod_n}: L1 vs unboosted")
    axes[1].loglog(machs, [r["l1_exact"] for r in sod][1:], "--o", color="0.5",
                   label=f"Sod {args.sod_n}: L1 vs exact (unboosted {sod[0]['l1_exact']:.2e})")
    for n, rows in kh.items():
        axes[1].loglog(machs, [r["l1_unboosted"] for r in rows][1:], "-s", label=f"KH {n}²: L1(density, t = 1.5) vs unboosted")
        axes[1].loglog(machs, [abs(r["modes"][-1] / rows[0]["modes"][-1] - 1) for r in rows][1:], ":^",
                       label=f"KH {n}²: |mode(1.5) / unboosted − 1|")
    axes[1].set_xlabel("boost (sound speeds)")
    axes[1].set_title("Change against the unboosted answer")
    axes[1].legend(fontsize=7)
    styles = {n: ls for n, ls in zip(args.kh_n, ["--", "-", ":"])}
    for n, rows in kh.items():
        for i, r in enumerate(rows[1:], start=1):
            axes[2].plot(KH_TIMES[1:], [m / m0 - 1 for m, m0 in zip(r["modes"][1:], rows[0]["modes"][1:])], styles[n],
                         marker="o", ms=3, color=f"C{i}", label=f"{n}², boost {r['mach']:g} c")
    axes[2].set_xlabel("t")
    axes[2].set_ylabel("mode amplitude / unboosted − 1")
    axes[2].set_title("Kelvin–Helmholtz (kh2d.toml) mode growth, boosted along x")
    axes[2].legend(fontsize=7, ncol=2)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)
    print(f"wrote {args.csv} and {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
