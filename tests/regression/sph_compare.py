#!/usr/bin/python3
# lcdm_gas (problems/cosmology/lcdm_gas.toml) on its uniform 32^3 root grid, measured by
# tools/cosmology.py compare-sph against the GADGET-4 SPH reference (docs/comparison-sph.md): every
# Strata figure of the comparison table at its measured value within the stated margin.
"""Usage: sph_compare.py STRATA PROBLEM WORK RANKS {full,short} [REFERENCE]

full: z = 10 -> 0, the table of docs/comparison-sph.md ("32^3 root grid"); label slow.
short: z = 10 -> 2, the same figures of the z = 2 snapshot (the GADGET column is still its z = 0);
the default suite.

The reference is an input from outside the checkout: absent, the test fails, unless
STRATA_ALLOW_MISSING_INPUTS=1, when it exits with 77 (ctest: "not run").
"""

import os
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
TOOLS = os.path.join(HERE, "..", "..", "tools")
NOT_RUN = 77

# Margins: the power spectra, temperatures, mass fractions and the halo masses are deterministic
# (a uniform grid with FFT gravity gives the same bits on any rank count): 3% absorbs changes of
# compiler or platform. Halo counts and abundances move in whole halos: 2 halos of the 45, and
# 1 halo in n(> M) (1 / (50 Mpc/h)^3 = 8e-6).
MARGIN = 0.03
COUNT_MARGIN = 2
ABUNDANCE_MARGIN = 8.0e-6

# Strata's column, measured (docs/comparison-sph.md): quantity -> value. Temperatures with GADGET's
# mu = 0.58824 for both codes (the comparison's one mu; with lcdm_gas.toml's 1.2195 they were 2.0746x
# higher: 1.418e6 and 2.012e4 K for the full run, 5.388e4 and 90.41 K for the short one).
MEASURED = {
    "full": {
        "P_dm(k = 0.126 h/Mpc) [(Mpc/h)^3]": 2436,
        "P_gas(k = 0.126 h/Mpc) [(Mpc/h)^3]": 2343,
        "P_dm(k = 0.503 h/Mpc) [(Mpc/h)^3]": 464.9,
        "P_gas(k = 0.503 h/Mpc) [(Mpc/h)^3]": 446.1,
        "P_dm(k = 1.005 h/Mpc) [(Mpc/h)^3]": 177.6,
        "P_gas(k = 1.005 h/Mpc) [(Mpc/h)^3]": 177.5,
        "P_dm(k = 2.011 h/Mpc) [(Mpc/h)^3]": 60.61,
        "P_gas(k = 2.011 h/Mpc) [(Mpc/h)^3]": 81.83,
        "gas mass-weighted mean T [K] (mu = 0.58824)": 6.834e5,
        "gas median T [K]": 9698,
        "gas mass-weighted mean specific internal energy [cm^2/s^2]": 1.439e14,
        "gas mass fraction with delta > 100": 0.03142,
        "maximum gas delta": 237.7,
        "FOF halos with >= 20 particles": 45,
        "most massive FOF halo [Msun/h]": 1.164e14,
        "n(> 1e+13 Msun/h) [(Mpc/h)^-3]": 2.560e-4,
        "n(> 1e+14 Msun/h) [(Mpc/h)^-3]": 1.600e-5,
    },
    "short": {
        "P_dm(k = 0.126 h/Mpc) [(Mpc/h)^3]": 480.2,
        "P_gas(k = 0.126 h/Mpc) [(Mpc/h)^3]": 476.7,
        "P_dm(k = 0.503 h/Mpc) [(Mpc/h)^3]": 58.49,
        "P_gas(k = 0.503 h/Mpc) [(Mpc/h)^3]": 58.22,
        "P_dm(k = 1.005 h/Mpc) [(Mpc/h)^3]": 17.17,
        "P_gas(k = 1.005 h/Mpc) [(Mpc/h)^3]": 16.24,
        "P_dm(k = 2.011 h/Mpc) [(Mpc/h)^3]": 3.597,
        "P_gas(k = 2.011 h/Mpc) [(Mpc/h)^3]": 3.29,
        "gas mass-weighted mean T [K] (mu = 0.58824)": 2.597e4,
        "gas median T [K]": 43.59,
        "gas mass-weighted mean specific internal energy [cm^2/s^2]": 5.467e12,
        "gas mass fraction with delta > 100": 0.0,
        "maximum gas delta": 34.7,
        "FOF halos with >= 20 particles": 1,
        "most massive FOF halo [Msun/h]": 7.708e12,
        "n(> 1e+13 Msun/h) [(Mpc/h)^-3]": 0.0,
        "n(> 1e+14 Msun/h) [(Mpc/h)^-3]": 0.0,
    },
}
STOP = {"full": 0.0, "short": 2.0}


def table_column(path):
    """The Strata column of comparison_table.md's first table: quantity -> value."""
    values = {}
    inside = False
    with open(path) as f:
        for line in f:
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if cells[0] == "quantity":
                inside = True
            elif inside and not line.startswith("|"):
                break
            elif inside and not cells[0].startswith("---"):
                values[cells[0]] = float(cells[2])
    return values


def allowed(quantity, measured):
    if quantity.startswith("FOF halos"):
        return COUNT_MARGIN
    if quantity.startswith("n(>"):
        return ABUNDANCE_MARGIN
    return MARGIN * abs(measured)


def main(argv):
    if len(argv) not in (6, 7) or argv[5] not in MEASURED:
        print(__doc__, file=sys.stderr)
        return 2
    strata, problem, work, ranks, mode = argv[1:6]
    reference = argv[6] if len(argv) == 7 else os.path.join(HERE, "..", "..", "..", "shared", "reference", "sph", "lcdm_gas")
    if not os.path.exists(os.path.join(reference, "snapshot_z0.hdf5")):
        if os.environ.get("STRATA_ALLOW_MISSING_INPUTS") == "1":
            print(f"NOT RUN: the GADGET-4 reference {reference} is absent (STRATA_ALLOW_MISSING_INPUTS=1)")
            return NOT_RUN
        print(f"the GADGET-4 reference {reference} is absent (STRATA_ALLOW_MISSING_INPUTS=1 reports the test not run)")
        return 1
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    out = os.path.join(work, "run")
    stop = STOP[mode]
    redshifts = "[5.0, 3.0, 2.0]" if mode == "short" else "[5.0, 3.0, 2.0, 1.0, 0.5, 0.0]"
    subprocess.run(["mpirun", "--oversubscribe", "-n", ranks, strata, "run", problem, "--quiet", "--output", out,
                    "--set", "amr.max_level=0", "--set", f"time.stop_redshift={stop}",
                    "--set", f"output.redshifts={redshifts}"], check=True)
    snapshots = sorted(f for f in os.listdir(out) if f.startswith("snapshot_") and f.endswith(".h5"))
    last = os.path.join(out, snapshots[-1])
    others = [os.path.join(out, f) for f in snapshots[:-1]]
    subprocess.run(["/usr/bin/python3", os.path.join(TOOLS, "cosmology.py"), "compare-sph", last, *others,
                    "--reference", reference, "-o", os.path.join(work, "compare")], check=True,
                   stdout=subprocess.DEVNULL)
    got = table_column(os.path.join(work, "compare", "comparison_table.md"))
    expected = MEASURED[mode]
    failures = 0
    for quantity, value in got.items():
        if quantity not in expected:
            print(f"  {quantity}: {value:.4g} (not measured)")
            failures += 1
            continue
        limit = allowed(quantity, expected[quantity])
        ok = abs(value - expected[quantity]) <= limit
        print(f"  {quantity}: {value:.4g}, measured {expected[quantity]:.4g} +- {limit:.3g}" + ("" if ok else "  FAILED"))
        failures += 0 if ok else 1
    for quantity in expected:
        if quantity not in got:
            print(f"  {quantity}: missing from the table  FAILED")
            failures += 1
    print(f"lcdm_gas 32^3 uniform to z = {stop}: {len(got)} figures, {failures} outside their margins")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
