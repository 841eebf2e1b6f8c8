#!/usr/bin/python3
# The Evrard (1988) collapse against GADGET-4 SPH and the 1D PPM solution (Steinmetz & Mueller 1993):
# radial profiles, shock radius, peak density, central entropy, and the energy history. Reads snapshots through
# tools/strata_snapshot.py (format v1, DESIGN.md §4) and the reference files of reference/sph/evrard (its README).
"""Compare a Strata Evrard run with the SPH and 1D PPM references.

Examples (Debian's /usr/bin/python3):

    tools/evrard.py profiles output/evrard/snapshot_0000.h5 --reference ../shared/reference/sph/evrard -o evrard.png
    tools/evrard.py energies output/evrard/snapshot_*.h5 --reference ../shared/reference/sph/evrard -o energies.png

`profiles` prints a table (Markdown) of shock radius, peak density and central entropy for Strata, SPH and PPM,
and plots density, radial velocity and entropy A = P / rho^gamma against radius. `energies` computes K, U and
W = 1/2 sum (rho - rho_ambient) phi dV over the leaf cells of each snapshot (plus what left through the outflow
faces, /outflow), prints them and plots them with GADGET-4's energies.csv.
"""

import argparse
import os
import sys
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from strata_snapshot import Snapshot, SnapshotError  # noqa: E402

# Where the references put the shock: the radius of the steepest rise of v_r towards the centre.
CENTRAL_RADIUS = 0.02   # "central entropy": A at this radius (the innermost radius the SPH run resolves)


class EvrardError(Exception):
    pass


# --- Strata ---------------------------------------------------------------------------------------------
def strata_cells(path):
    """Leaf cells of a snapshot as arrays: r, volume, rho, v_r, P, phi (if present), plus the run's settings."""
    with Snapshot(path) as snap:
        params = tomllib.loads(snap.parameters)
        if snap.problem != "evrard":
            raise EvrardError(f"{path}: problem is {snap.problem!r}, not 'evrard'")
        names = ["density", "velocity_x", "velocity_y", "velocity_z", "pressure"]
        if "potential" in snap.levels[0].field_names:
            names.append("potential")
        leaves = snap.leaf_cells(names)
        outflow = dict(snap._file["outflow"].attrs) if "outflow" in snap._file else {}
        cells = {"time": snap.time, "gamma": snap.gamma, "levels": len(snap.levels),
                 "finest_dx": float(snap.levels[-1].dx[0]), "outflow": {k: float(v) for k, v in outflow.items()}}
    ev = params["problem"]["evrard"]
    centre = np.asarray(ev["centre"], float)
    x = leaves["centre"] - centre
    r = np.sqrt((x**2).sum(axis=1))
    v = np.stack([leaves["velocity_x"], leaves["velocity_y"], leaves["velocity_z"]], axis=1)
    cells.update(r=r, volume=leaves["volume"], rho=leaves["density"], P=leaves["pressure"],
                 v_r=(v * x).sum(axis=1) / np.maximum(r, 1e-300), v2=(v**2).sum(axis=1),
                 phi=leaves.get("potential"), ambient=float(ev["ambient_density"]))
    return cells


def strata_profile(cells, edges):
    """Shell averages: rho = shell mass / shell volume (cells binned by centre), mass-weighted v_r and A."""
    mass = cells["rho"] * cells["volume"]
    A = cells["P"] / cells["rho"] ** cells["gamma"]
    which = np.digitize(cells["r"], edges) - 1
    keep = (which >= 0) & (which < edges.size - 1)
    n = edges.size - 1
    m = np.bincount(which[keep], mass[keep], n)
    vol = np.bincount(which[keep], cells["volume"][keep], n)
    with np.errstate(invalid="ignore", divide="ignore"):
        return {"r": np.sqrt(edges[:-1] * edges[1:]),
                "rho": np.where(vol > 0, m / vol, np.nan),
                "v_r": np.bincount(which[keep], (mass * cells["v_r"])[keep], n) / m,
                "A": np.bincount(which[keep], (mass * A)[keep], n) / m}


# --- references -----------------------------------------------------------------------------------------
def read_csv(path):
    if not os.path.exists(path):
        raise EvrardError(f"{path}: no such file (is --reference the reference/sph/evrard folder?)")
    with open(path) as f:
        lines = [line for line in f if not line.startswith("#")]
    header = lines[0].strip().split(",")
    data = np.genfromtxt(lines[1:], delimiter=",")
    return {name: data[:, i] for i, name in enumerate(header)}


def sph_profile(reference, time):
    p = read_csv(os.path.join(reference, f"profiles_t{time:.1f}.csv"))
    return {"r": p["r_mid"], "rho": p["rho_sph"], "v_r": p["v_r"], "A": p["A"]}


def ppm_profile(reference):
    p = read_csv(os.path.join(reference, "ppm_1d_t0.8_steinmetz_mueller1993.csv"))
    inside = p["r"] < 1.1   # beyond, the PPM's own outer medium (its README)
    return {k: p[k][inside] for k in ("r", "rho", "v_r", "A")}


# --- figures of merit -----------------------------------------------------------------------------------
def shock_radius(prof, rmin=0.05, rmax=0.6):
    """Mid-point of the largest rise of v_r between neighbouring points going inwards (r in [rmin, rmax])."""
    r, v = prof["r"], prof["v_r"]
    ok = np.isfinite(v) & (r > rmin) & (r < rmax)
    r, v = r[ok], v[ok]
    jump = v[:-1] - v[1:]        # inner minus outer
    i = int(np.argmax(jump))
    return 0.5 * (r[i] + r[i + 1]), v[i], v[i + 1]


def at_radius(prof, key, radius):
    ok = np.isfinite(prof[key])
    return float(np.exp(np.interp(np.log(radius), np.log(prof["r"][ok]), np.log(np.abs(prof[key][ok])))))


def summary(name, prof, peak):
    rs, v_in, v_out = shock_radius(prof)
    return {"name": name, "r_s": rs, "v_in": v_in, "v_out": v_out, "peak": peak,
            "A_c": at_radius(prof, "A", CENTRAL_RADIUS), "rho_02": at_radius(prof, "rho", 0.2),
            "A_post": float(np.nanmax(prof["A"][(prof["r"] > 0.5 * rs) & (prof["r"] < rs)]))}


def profiles(args):
    cells = strata_cells(args.snapshot)
    t = cells["time"]
    if abs(t - 0.8) > 1e-6:
        raise EvrardError(f"{args.snapshot}: t = {t:g}; the PPM reference is at t = 0.8")
    fine = np.geomspace(0.005, 2.0, args.bins + 1)
    strata = strata_profile(cells, fine)
    binned = strata_profile(cells, np.geomspace(0.01, 2.0, 41))   # the SPH files' bins
    sph = sph_profile(args.reference, 0.8)
    ppm = ppm_profile(args.reference)
    rows = [summary(f"Strata ({cells['levels']} levels, finest dx {cells['finest_dx']:.4g})", strata, cells["rho"].max()),
            summary("Strata in the SPH bins", binned, np.nanmax(binned["rho"])),
            summary("GADGET-4 SPH N = 33552", sph, 208.0),          # peak particle density: the reference README
            summary("1D PPM (Steinmetz & Mueller 1993)", ppm, float(ppm["rho"].max()))]
    print("| run | shock radius | v_r inside / outside | peak density | rho(r = 0.2) | A(r = 0.02) | peak post-shock A |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for s in rows:
        print(f"| {s['name']} | {s['r_s']:.3f} | {s['v_in']:.2f} / {s['v_out']:.2f} | {s['peak']:.0f} | "
              f"{s['rho_02']:.2f} | {s['A_c']:.4f} | {s['A_post']:.3f} |")
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    for key, ax, label in (("rho", axes[0], r"$\rho$ [M/R$^3$]"), ("v_r", axes[1], r"$v_r$ [(GM/R)$^{1/2}$]"),
                           ("A", axes[2], r"$A = P/\rho^\gamma$")):
        ax.plot(ppm["r"], ppm[key], "k-", lw=1.2, label="1D PPM (Steinmetz & Müller 1993)")
        ax.plot(sph["r"], sph[key], "o", ms=3.5, mfc="none", color="tab:blue", label="GADGET-4 SPH, N = 33552")
        gas = strata["rho"] > 100.0 * cells["ambient"]   # leave out the shells of the ambient medium
        ax.plot(strata["r"][gas], strata[key][gas], "-", color="tab:red", lw=1.2, label="Strata (shell averages)")
        ax.set_xscale("log")
        if key != "v_r":
            ax.set_yscale("log")
        ax.set_xlim(0.005, 2.0)
        ax.set_xlabel("r [R]")
        ax.set_ylabel(label)
    axes[2].set_ylim(1e-3, 1.0)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Evrard collapse at t = {t:g}", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.output, dpi=110)
    print(f"wrote {args.output}")


def energies(args):
    rows = []
    for path in args.snapshots:
        c = strata_cells(path)
        if c["phi"] is None:
            raise EvrardError(f"{path}: no potential dataset (a run without gravity?)")
        K = float((0.5 * c["rho"] * c["v2"] * c["volume"]).sum())
        U = float((c["P"] / (c["gamma"] - 1.0) * c["volume"]).sum())
        W = float((0.5 * (c["rho"] - c["ambient"]) * c["phi"] * c["volume"]).sum())
        out = c["outflow"].get("energy", 0.0) + c["outflow"].get("potential", 0.0)
        rows.append((c["time"], U, W, K, out))
    rows.sort()
    e0 = rows[0][1] + rows[0][2] + rows[0][3] + rows[0][4]
    print("t,E_thermal,E_potential,E_kinetic,E_outflow,E_total,rel_err_E_tot")
    for t, U, W, K, out in rows:
        e = U + W + K + out
        print(f"{t:.4f},{U:.6f},{W:.6f},{K:.6f},{out:.3e},{e:.6f},{(e - e0) / abs(e0):.3e}")
    ref = read_csv(os.path.join(args.reference, "energies.csv")) if args.reference else None
    t = np.array([r[0] for r in rows])
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for i, (key, colour, label) in enumerate((("E_thermal", "tab:red", "thermal"), ("E_potential", "tab:blue", "potential"),
                                              ("E_kinetic", "tab:green", "kinetic"))):
        if ref is not None:
            ax.plot(ref["t"], ref[key], "-", color=colour, lw=1, alpha=0.7, label=f"{label}, GADGET-4 SPH")
        ax.plot(t, [r[1 + i] for r in rows], "o", ms=3.5, color=colour, label=f"{label}, Strata")
    if ref is not None:
        ax.plot(ref["t"], ref["E_total"], "k-", lw=1, alpha=0.7, label="total, GADGET-4 SPH")
    ax.plot(t, [r[1] + r[2] + r[3] + r[4] for r in rows], "ko", ms=3.5, label="total, Strata (with outflow)")
    ax.set_xlabel("t [(R³/GM)^½]")
    ax.set_ylabel("energy [GM²/R]")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("Evrard collapse: energies", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.output, dpi=110)
    print(f"wrote {args.output}")


def main(argv=None):
    parser = argparse.ArgumentParser(description="Compare a Strata Evrard run with GADGET-4 SPH and the 1D PPM solution.")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("profiles", help="radial profiles at t = 0.8 and the figures of merit (Markdown table)")
    p.add_argument("snapshot")
    p.add_argument("--reference", required=True, help="the reference/sph/evrard folder")
    p.add_argument("--bins", type=int, default=120, help="log radial bins of the Strata profile (0.005 to 2)")
    p.add_argument("-o", "--output", default="evrard_profiles.png")
    e = sub.add_parser("energies", help="energy history of a run's snapshots against GADGET-4's energies.csv")
    e.add_argument("snapshots", nargs="+")
    e.add_argument("--reference", help="the reference/sph/evrard folder (its energies.csv is drawn too)")
    e.add_argument("-o", "--output", default="evrard_energies.png")
    args = parser.parse_args(argv)
    try:
        profiles(args) if args.command == "profiles" else energies(args)
    except (EvrardError, SnapshotError) as err:
        print(f"evrard.py: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
