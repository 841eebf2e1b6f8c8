#!/usr/bin/python3
"""Linear growth of a dark-matter-only box: P(k) of the lowest k bins grows as D(a)^2.

    pk_growth.py STRATA PROBLEM.toml WORKDIR [RANKS [--paired] [strata --set options...]]

Runs the problem from its initial redshift to z = 0 with snapshots at both ends, measures the
dark-matter P(k) with tools/cosmology.py (CIC, window divided out) and compares the growth of the
three lowest bins with D(a=1)^2 / D(a_i)^2 from the growth integral (Heath 1977). Exits 1 when a
bin is off by more than 3%.

--paired runs the fixed-amplitude pair of Angulo & Pontzen (2016): two runs whose initial modes
all have |delta_k|^2 = P(k)/V, the second with every phase flipped (delta -> -delta), and
compares the mean of their z = 0 spectra. In one random realisation the lowest bins hold a few
modes, and the second-order term of each (pairs of other modes, mostly large-scale ones,
coupled into it) enters |delta_k|^2 through its cross term with the linear mode, whose sign is
random: at z = 0 in the 100 Mpc/h box of dm_only64 it moves the lowest bin by ±15%. That term is odd in
delta and cancels in the pair; the growth of the mean is the linear growth the code must give.
"""
import os
import subprocess
import sys

import h5py
import numpy as np
from scipy.integrate import quad

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools"))
import cosmology  # noqa: E402


def growth(a, om, ol):
    """Linear growth factor (unnormalised) of matter + Lambda + curvature."""
    ok = 1.0 - om - ol
    e = lambda x: np.sqrt(om / x**3 + ok / x**2 + ol)
    integral, _ = quad(lambda x: 1.0 / (x * e(x)) ** 3, 0.0, a, epsabs=0, epsrel=1e-12, limit=200)
    return 2.5 * om * e(a) * integral


def run(strata, problem, out, ranks, z_init, extra, env):
    """One run to z = 0; returns (P(k) at start, P(k) at the end, a_start, a_end, omegas)."""
    cmd = ["mpirun", "--oversubscribe", "-n", ranks, strata, "run", problem, "--quiet", "--output", out,
           "--set", f"output.redshifts=[{z_init}, 0.0]"] + extra
    subprocess.run(cmd, check=True, env=env)
    first_file, last_file = os.path.join(out, "snapshot_0000.h5"), cosmology.latest_snapshot(out)
    n = 64
    p0 = cosmology.power_spectra(cosmology.load(first_file), n)
    p1 = cosmology.power_spectra(cosmology.load(last_file), n)
    with h5py.File(first_file, "r") as f:
        om, ol, a0 = f.attrs["omega_matter"], f.attrs["omega_lambda"], f.attrs["scale_factor"]
    with h5py.File(last_file, "r") as f:
        a1 = f.attrs["scale_factor"]
    return p0, p1, a0, a1, om, ol


def main():
    strata, problem, work = sys.argv[1:4]
    ranks = sys.argv[4] if len(sys.argv) > 4 else "2"
    extra = sys.argv[5:]
    paired = "--paired" in extra
    extra = [e for e in extra if e != "--paired"]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    z_init = None
    for line in open(problem):
        if line.strip().startswith("initial_redshift"):
            z_init = float(line.split("=")[1].split("#")[0])
    fixed = ["--set", "problem.cosmological_box.fixed_amplitude=true"]
    if paired:
        members = [("run_a", extra + fixed + ["--set", "problem.cosmological_box.inverted_phases=false"]),
                   ("run_b", extra + fixed + ["--set", "problem.cosmological_box.inverted_phases=true"])]
    else:
        members = [("run", extra)]
    results = [run(strata, problem, os.path.join(work, name), ranks, z_init, opts, env) for name, opts in members]
    _, _, a0, a1, om, ol = results[0]
    expected = (growth(a1, om, ol) / growth(a0, om, ol)) ** 2
    p0 = np.mean([r[0]["P_dm"] for r in results], axis=0)
    p1 = np.mean([r[1]["P_dm"] for r in results], axis=0)
    k = results[0][0]["k_centre"]
    worst = 0.0
    for b in range(3):
        ratio = p1[b] / p0[b] / expected
        worst = max(worst, abs(ratio - 1.0))
        each = ", ".join(f"{r[1]['P_dm'][b] / r[0]['P_dm'][b] / expected - 1.0:+.4f}" for r in results)
        print(f"k = {k[b]:.4f} h/Mpc: P(z=0)/P(z={1 / a0 - 1:.0f}) = {p1[b] / p0[b]:.2f}, "
              f"D^2 ratio {expected:.2f}, relative error {ratio - 1.0:+.4f}" + (f" (members {each})" if paired else ""))
    print(f"worst relative error of the growth in the lowest three bins: {worst:.4f} (limit 0.03)")
    return 0 if worst <= 0.03 else 1


if __name__ == "__main__":
    sys.exit(main())
