#!/usr/bin/python3
"""The shock radius of a 3D Sedov-Taylor snapshot (centre at the origin) and its spread over direction.

The composite density (the finest data wherever it exists, at the finest level's resolution) is
binned in radius with bins of half a finest cell, once over all directions and once per direction
(6 bins in cos(theta) x 12 in phi, equal solid angle); the radius of each profile's density peak,
refined by the parabola through the peak bin and its neighbours, is the shock radius. The same
estimator as regression_amr's AmrSedov tests, applied to a snapshot, so that an AMR run and a
uniform grid are measured alike.

    /usr/bin/python3 tools/sedov_radius.py output/sedov3d_amr/snapshot_0001.h5 [--exact R]
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from strata_snapshot import Snapshot, SnapshotError  # noqa: E402


def peak_radius(total, weight, width):
    mean = np.divide(total, weight, out=np.zeros_like(total), where=weight > 0)
    peak = 1 + int(np.argmax(mean[1:-1]))
    a, c, e = mean[peak - 1], mean[peak], mean[peak + 1]
    denom = a - 2 * c + e
    offset = 0.5 * (a - e) / denom if denom != 0 else 0.0
    return (peak + 0.5 + offset) * width


def measure(snapshot, nmu=6, nphi=12, reach=0.6):
    rho = snapshot.composite("density")
    top = len(snapshot.levels) - 1
    dx = float(snapshot.levels[top].dx[0])
    x, y, z = snapshot.cell_centres(top)
    zz, yy, xx = np.meshgrid(z, y, x, indexing="ij")
    r = np.sqrt(xx * xx + yy * yy + zz * zz)
    width = 0.5 * dx
    nbins = int(reach / width)
    b = (r / width).astype(np.int64)
    keep = (b < nbins) & (r > 0)
    b, rho_k = b[keep], rho[keep]
    rk, zk = r[keep], zz[keep]
    mu = np.minimum(nmu - 1, ((zk / rk + 1.0) * 0.5 * nmu).astype(np.int64))
    phi = np.minimum(nphi - 1, ((np.arctan2(yy[keep], xx[keep]) + np.pi) / (2 * np.pi) * nphi).astype(np.int64))
    all_sum = np.bincount(b, weights=rho_k, minlength=nbins)
    all_weight = np.bincount(b, minlength=nbins).astype(float)
    radius = peak_radius(all_sum, all_weight, width)
    slot = (mu * nphi + phi) * nbins + b
    dir_sum = np.bincount(slot, weights=rho_k, minlength=nmu * nphi * nbins).reshape(nmu * nphi, nbins)
    dir_weight = np.bincount(slot, minlength=nmu * nphi * nbins).reshape(nmu * nphi, nbins).astype(float)
    radii = np.array([peak_radius(dir_sum[d], dir_weight[d], width) for d in range(nmu * nphi)])
    spread = float(np.sqrt(np.mean((radii - radius) ** 2)))
    return radius, spread, dx


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("snapshot")
    ap.add_argument("--exact", type=float, help="the similarity solution's shock radius, for the relative error")
    args = ap.parse_args(argv)
    try:
        with Snapshot(args.snapshot) as snap:
            radius, spread, dx = measure(snap)
            t = snap.time
    except (SnapshotError, OSError) as e:
        sys.exit(f"sedov_radius.py: {e}")
    line = f"{args.snapshot}: t = {t:.5f}, shock radius {radius:.5f}, rms spread over 72 directions {spread / dx:.3f} finest cells"
    if args.exact:
        line += f", {100 * (radius / args.exact - 1):+.2f}% from {args.exact:.5f}"
    print(line)


if __name__ == "__main__":
    main()
