#!/usr/bin/python3
"""Linear growth of a dark-matter-only box: P(k) of the lowest k bins grows as D(a)^2.

    pk_growth.py STRATA PROBLEM.toml WORKDIR [RANKS [strata --set options...]]

Runs the problem from its initial redshift to z = 0 with snapshots at both ends, measures the
dark-matter P(k) with tools/cosmology.py (CIC, window divided out) and compares the growth of the
three lowest bins with D(a=1)^2 / D(a_i)^2 from the growth integral (Heath 1977). Exits 1 when a
bin is off by more than 3%.
"""
import os
import subprocess
import sys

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


def main():
    strata, problem, work = sys.argv[1:4]
    ranks = sys.argv[4] if len(sys.argv) > 4 else "2"
    extra = sys.argv[5:]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    out = os.path.join(work, "run")
    z_init = None
    for line in open(problem):
        if line.strip().startswith("initial_redshift"):
            z_init = float(line.split("=")[1].split("#")[0])
    cmd = ["mpirun", "--oversubscribe", "-n", ranks, strata, "run", problem, "--quiet", "--output", out,
           "--set", f"output.redshifts=[{z_init}, 0.0]"] + extra
    subprocess.run(cmd, check=True, env=env)
    first = cosmology.load(os.path.join(out, "snapshot_0000.h5"))
    last = cosmology.load(cosmology.latest_snapshot(out))
    n = 64
    p0, p1 = cosmology.power_spectra(first, n), cosmology.power_spectra(last, n)
    with __import__("h5py").File(os.path.join(out, "snapshot_0000.h5"), "r") as f:
        om, ol, a0 = f.attrs["omega_matter"], f.attrs["omega_lambda"], f.attrs["scale_factor"]
    with __import__("h5py").File(cosmology.latest_snapshot(out), "r") as f:
        a1 = f.attrs["scale_factor"]
    expected = (growth(a1, om, ol) / growth(a0, om, ol)) ** 2
    worst = 0.0
    for b in range(3):
        ratio = p1["P_dm"][b] / p0["P_dm"][b] / expected
        worst = max(worst, abs(ratio - 1.0))
        print(f"k = {p0['k_centre'][b]:.4f} h/Mpc: P(z=0)/P(z={1 / a0 - 1:.0f}) = {p1['P_dm'][b] / p0['P_dm'][b]:.2f}, "
              f"D^2 ratio {expected:.2f}, relative error {ratio - 1.0:+.4f}")
    print(f"worst relative error of the growth in the lowest three bins: {worst:.4f} (limit 0.03)")
    return 0 if worst <= 0.03 else 1


if __name__ == "__main__":
    sys.exit(main())
