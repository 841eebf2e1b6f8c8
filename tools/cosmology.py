#!/usr/bin/python3
# Cosmology analysis of Strata snapshots (and GADGET HDF5 snapshots) to PNG/CSV: projection, P(k), rho-T phase,
# FOF halos (Davis et al. 1985), radial profiles, temperature history, the SPH comparison. Snapshot format: DESIGN.md §4.
"""Cosmology analysis tools for Strata snapshots (and GADGET-4 HDF5 snapshots for comparison).

Run with Debian's /usr/bin/python3 (numpy, scipy, h5py, matplotlib):

    tools/cosmology.py project out/snapshot_0010.h5 -o proj.png [--field density|temperature] [--axis z]
    tools/cosmology.py power   out/snapshot_0010.h5 -o pk.png [--csv pk.csv] [--grid 64] [--reference DIR]
    tools/cosmology.py phase   out/snapshot_0010.h5 -o phase.png [--csv phase.csv]
    tools/cosmology.py halos   out/snapshot_0010.h5 -o hmf.png [--csv halos.csv] [--linking 0.2]
    tools/cosmology.py profile out/snapshot_0010.h5 -o profile.png
    tools/cosmology.py history out/snapshot_*.h5 -o history.png [--csv history.csv]
    tools/cosmology.py compare-sph out/snapshot_z0.h5 [out/snapshot_*.h5 ...] --reference DIR -o OUTDIR
    tools/cosmology.py compare-enzo --strata out/snapshot_000?.h5 --enzo RD000?/RD000? -o OUTDIR
    tools/cosmology.py refinement SNAP|RD0003/RD0003 ... [--overdensity 8] [--buffer 1] [--edge 4]
    tools/cosmology.py mainjob OUTDIR          # OUTDIR/projection.png and OUTDIR/power_spectrum.png

Every SNAP argument may also be a GADGET HDF5 snapshot (Header, PartType0 gas, PartType1 dark matter).

Conventions (those of the GADGET reference in shared/reference/sph/lcdm_gas, README.md there):
- Positions are fractions of the periodic box; lengths are printed in comoving Mpc/h, masses in Msun/h.
- Overdensity delta = rho / <rho> per species. Strata's `density` is in units of the mean total matter
  density, so <rho_gas> = Omega_b/Omega_m; it is computed here as (total gas mass)/(box volume).
- T = (gamma - 1) mu m_H e / k_B. Strata: mu = the `mean_molecular_weight` attribute and m_H (as the C++
  code); GADGET: mu = 4/(3 + 5X) = 0.58824 (X = 0.76) and m_p (as the reference's README). The two masses differ by 0.05 %.
- P(k): an N^3 grid (N = 64 by default) with nodes at j L/N (the reference's choice: with nodes at
  (j + 1/2) L/N instead its P(k) near k_Ny differs by up to 9 % at z = 0 and 2x at z = 10, where the
  particles are still on a lattice); delta_k = (1/N^3) sum_x delta(x) exp(-i k.x); P = L^3 <|delta_k / W(k)|^2> in bins of width k_f = 2 pi/L centred on
  n k_f (n = 1..N/2; the bin of a mode is round(|k|/k_f)), k in h/Mpc, P in (Mpc/h)^3, no shot-noise
  subtraction. Particles (dark matter, SPH gas) are deposited with cloud-in-cell (Hockney & Eastwood
  1981), W = prod_i sinc^2(k_i L/2N) per axis.
- Gas from the grid (the documented equivalent of CIC for a finite-volume field): a cell value is the
  average of the density over the cell. Leaves no larger than an analysis cell (they nest in exactly one
  when N is a multiple of the root grid) are summed into the analysis cell that holds them: that is the exact
  analysis-cell average of the field over them, window prod_i sinc(k_i L/2N) whatever their own size. A leaf
  r > 1 analysis cells wide is spread evenly over its r^3 analysis cells, window
  prod_i sinc(k_i r L/2N) sin(k_i r L/2N) / (r sin(k_i L/2N)). The field is the sum of these parts, one per
  leaf size, and each part is divided by its own window (leaf_delta_k; until issue 18 every mode was divided
  by the root cell's window, which over-corrected the mass in refined cells: 2.4x the dark matter's power at
  the root Nyquist of box32). Mass is conserved exactly; a sinusoid stored as exact cell averages is
  recovered exactly, and an AMR snapshot gives the P(k) of the same field on a uniform grid at its finest
  resolution (tools/test_cosmology_analysis.py).
  The analysis cells are centred on (j + 1/2) L/N, so delta_k is multiplied by exp(-i k.(1,1,1) L/2N) to
  refer it to the same origin as the particle grid (this matters only for the total-matter cross term).
  When N and the root grid are not commensurate, leaf centres are deposited with CIC instead. Gas bins
  beyond the Nyquist wave number of the widest leaf (the root's, when root leaves remain and the root grid
  is coarser than N) are NaN: there that part holds only images.
  Total matter: delta_k = f_gas delta_gas,k + f_dm delta_dm,k (mass fractions), each window-corrected.
- FOF: friends-of-friends (Davis, Efstathiou, Frenk & White 1985, ApJ 292, 371) with periodic wrap,
  linking length b times the mean interparticle spacing (box / N_p^(1/3)), at least 20 particles.
"""

import argparse
import glob
import os
import re
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

try:
    import h5py
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.colors as mcolors  # noqa: E402
    import matplotlib.pyplot as plt  # noqa: E402
    from scipy.sparse import coo_matrix  # noqa: E402
    from scipy.sparse.csgraph import connected_components  # noqa: E402
    from scipy.integrate import quad  # noqa: E402
    from scipy.spatial import cKDTree  # noqa: E402
except ImportError as err:  # pragma: no cover - depends on the interpreter
    sys.exit(f"cosmology.py: {err}; run the tools with Debian's /usr/bin/python3")

from strata_snapshot import Snapshot, SnapshotError  # noqa: E402

# cgs constants (CODATA 2018; IAU 2015 nominal solar mass)
K_B = 1.380649e-16
M_H = 1.6735575e-24
M_P = 1.67262192e-24
MSUN_G = 1.98841e33
MPC_CM = 3.0856775814913673e24
GADGET_MU = 4.0 / (3.0 + 5.0 * 0.76)  # 0.58824, fully ionised primordial gas with X = 0.76 (the reference)
MIN_HALO = 20


class CosmologyError(Exception):
    """A bad input; the message is one line naming the file."""


# --- data sets --------------------------------------------------------------------------------------------
class Data:
    """What the statistics need, in box units (positions are fractions of the periodic box)."""

    source = ""
    path = ""
    redshift = 0.0
    scale_factor = 1.0
    box = 1.0                 # comoving box side in Mpc/h
    mass_msun_h = 1.0         # one mass unit of `dm_mass` / `gas_mass` in Msun/h
    dm_pos = dm_mass = None   # [n, 3], [n]
    dm_id = None              # [n] particle ids (the same particle has the same id in Strata and ENZO), if known
    gas_pos = gas_mass = gas_temperature = gas_delta = None  # [n, 3], [n], [n] in K, [n] rho / <rho_gas>

    @property
    def has_gas(self):
        return self.gas_mass is not None and self.gas_mass.size > 0 and float(self.gas_mass.sum()) > 0

    @property
    def has_dm(self):
        return self.dm_mass is not None and self.dm_mass.size > 0

    def gas_delta_k(self, n):
        """(delta_k, window): the FFT (divided by n^3) of the gas overdensity on the n^3 grid, and its window."""
        return cic_delta_k(self.gas_pos, self.gas_mass, n)


class StrataData(Data):
    source = "Strata"

    def __init__(self, path):
        self.path = path
        try:
            with Snapshot(path) as snap:
                self._read(snap)
        except SnapshotError as err:
            raise CosmologyError(str(err)) from None
        except KeyError as err:
            raise CosmologyError(f"{path}: missing {err}") from None

    def _read(self, snap):
        f = snap._file
        self.redshift, self.scale_factor, self.gamma = snap.redshift, snap.scale_factor, snap.gamma
        extent = snap.domain_hi - snap.domain_lo
        if not np.allclose(extent, extent[0]):
            raise CosmologyError(f"{self.path}: the domain is not a cube ({list(extent)})")
        self.dimensionality = snap.dimensionality
        self.root_dims = snap.root_dims.copy()
        self.hubble = float(f.attrs["hubble"]) if "hubble" in f.attrs else None
        self.cosmological = "omega_matter" in f.attrs
        for key in ("omega_matter", "omega_lambda", "omega_baryon"):
            setattr(self, key, float(f.attrs[key]) if key in f.attrs else None)
        length_box = snap.units["length_unit_cm"] * extent[0]
        if "box_size_mpc_h" in f.attrs:
            self.box = float(f.attrs["box_size_mpc_h"])
        elif self.hubble:
            self.box = length_box * self.hubble / MPC_CM
        else:
            raise CosmologyError(f"{self.path}: not a cosmological snapshot (no box_size_mpc_h or hubble attribute)")
        h = self.hubble if self.hubble else self.box * MPC_CM / length_box
        self.mass_msun_h = snap.units["mass_unit_g"] * h / MSUN_G
        self.mu = float(f.attrs["mean_molecular_weight"]) if "mean_molecular_weight" in f.attrs else 0.6
        energy_unit = snap.units["specific_energy_unit_erg_g"]
        if "density" in snap.levels[0].field_names:
            self._read_gas(snap, lo=snap.domain_lo, side=extent[0], energy_unit=energy_unit)
        # else a particles-only run (hydro.enabled = false): no gas fields; has_gas is False
        lo, side = snap.domain_lo, extent[0]
        parts = snap.particles
        if parts and "position" in parts and len(parts["position"]):
            self.dm_pos = np.mod((np.asarray(parts["position"], float).reshape(-1, 3) - lo) / side, 1.0)
            self.dm_mass = np.asarray(parts["mass"], float).reshape(-1)
            if "id" in parts:
                self.dm_id = np.asarray(parts["id"], np.int64).reshape(-1)
        self.levels = len(snap.levels)

    def _read_gas(self, snap, lo, side, energy_unit):
        names = ["density"] + (["internal_energy"] if "internal_energy" in snap.levels[0].field_names else [])
        leaves = snap.leaf_cells(names)
        self.gas_pos = np.mod((leaves["centre"] - lo) / side, 1.0)
        self.gas_volume = leaves["volume"] / side**3              # fraction of the box
        self.gas_dx = leaves["dx"] / side
        self.gas_level = leaves["level"]
        rho = leaves["density"]
        self.gas_density = rho                                     # code units: the mean matter density
        self.gas_mass = rho * leaves["volume"]                     # code mass units
        total = float(self.gas_mass.sum())
        mean = total / float(leaves["volume"].sum()) if total > 0 else 1.0
        self.gas_delta = rho / mean
        if "internal_energy" in leaves:
            self.gas_temperature = ((self.gamma - 1.0) * self.mu * M_H * leaves["internal_energy"] * energy_unit
                                    / K_B)
        else:
            self.gas_temperature = np.full(rho.shape, np.nan)

    def gas_delta_k(self, n):
        if self.dimensionality != 3:
            raise CosmologyError(f"{self.path}: a power spectrum needs a 3D snapshot (this one is "
                                 f"{self.dimensionality}D)")
        root = int(self.root_dims[0])
        if not np.all(self.root_dims == root) or (n % root and root % n):
            return cic_delta_k(self.gas_pos, self.gas_mass, n)
        corrected, raw, self.gas_valid_bins = leaf_delta_k(self.gas_pos, self.gas_dx[:, 0], self.gas_mass, n)
        # (delta_k, window) as for particles: the raw modes and the effective window, raw / corrected (with one
        # leaf size exactly that size's window; with several, the mode's mixture of theirs).
        with np.errstate(invalid="ignore", divide="ignore"):
            window = np.where(np.abs(corrected) > 0, raw / corrected, 1.0)
        return raw, window


def _spread_window(r, n):
    """Window, relative to the continuous field, of cell averages over cells r analysis cells wide spread
    evenly onto their r^3 analysis cells of an n^3 grid (r = 1: the analysis cells' own top hat)."""
    m = mode_numbers(n)
    window = np.ones((n, n, n))
    for mi in np.meshgrid(m, m, m, indexing="ij"):
        s = np.pi * mi / n                                    # k_i L / 2N
        if r == 1:
            w = np.sinc(mi / n)
        else:
            with np.errstate(invalid="ignore", divide="ignore"):
                w = np.where(mi == 0, 1.0, np.sinc(r * mi / n) * np.sin(r * s) / (r * np.sin(s)))
        window *= w
    return window


def _assign(pos, weight, r, n):
    """Sum of `weight` per analysis cell [n^3]: leaves no wider than an analysis cell (r = 1) into the cell that
    holds their centre, leaves r > 1 analysis cells wide spread evenly over their r^3 cells."""
    out = np.zeros(n**3)
    if r == 1:
        cell = np.floor(pos * n + 1e-9).astype(np.int64) % n
        out += np.bincount((cell[:, 2] * n + cell[:, 1]) * n + cell[:, 0], weights=weight, minlength=n**3)
        return out
    first = np.floor(pos * n - r / 2.0 + 0.5).astype(np.int64)
    share = weight / r**3
    for dz in range(r):
        for dy in range(r):
            for dx in range(r):
                c = (first + np.array([dx, dy, dz])) % n
                out += np.bincount((c[:, 2] * n + c[:, 1]) * n + c[:, 0], weights=share, minlength=n**3)
    return out


def leaf_delta_k(pos, dx, mass, n):
    """The gas overdensity's Fourier modes on an n^3 analysis grid from leaf cells of any size. Returns
    (delta_k window-corrected [n, n, n], FFT order, divided by n^3; the same uncorrected; the number of valid
    bins, n/2 / (the widest leaf in analysis cells)).

    Every leaf's mass goes onto the analysis grid (_assign): a leaf no wider than an analysis cell (they nest
    in one when n is a multiple of the root grid and the refinement ratio 2) into the cell that holds it, so
    that cell holds the exact analysis-cell average of the field over those leaves, whatever their size; a
    leaf r > 1 analysis cells wide spread evenly over its r^3 cells. The raw field is divided by the analysis
    cells' top hat, sinc(k_i L/2N) per axis: that is exact for the mass in leaves up to an analysis cell
    (refined cells), where the previous correction divided every mode by the root cell's window and so
    over-corrected them. Leaves wider than an analysis cell have lost their sub-cell structure: that part is
    restored with their own window W_r = sinc(k_i r L/2N) sin(r k_i L/2N) / (r sin(k_i L/2N)), applied to
    their fluctuation about a smooth field S (the raw field smoothed by a Gaussian of twice the widest leaf):
        delta_k = raw / sinc + sum_r FFT(rho_r - S vol_r) (1/W_r - 1/sinc),
    rho_r and vol_r the mass and volume of the r-wide leaves per analysis cell. Using the fluctuation about S,
    not rho_r itself, keeps the edges of the regions the r-wide leaves cover (a jump of the whole density)
    out of the deconvolution, whose images would otherwise swamp the bins near their Nyquist; S, smooth, has
    no sub-cell structure to restore. With one leaf size everywhere, delta_k = raw / W_r exactly.
    tools/test_cosmology_analysis.py checks the result against the same
    field on a uniform grid at the finest resolution."""
    m = mode_numbers(n)
    mz, my, mx = np.meshgrid(m, m, m, indexing="ij")
    phase = np.exp(-1j * np.pi * (mx + my + mz) / n)        # cell centres (j + 1/2)/n -> origin of the nodes
    width = np.rint(dx * n).astype(np.int64)                 # analysis cells per leaf side
    width[dx * n <= 1.0 + 1e-9] = 1
    mean = float(mass.sum()) / n**3
    rho = {int(r): _assign(pos[width == r], mass[width == r], int(r), n).reshape(n, n, n) for r in np.unique(width)}
    raw = np.fft.fftn(sum(rho.values()) / mean) / n**3 * phase
    top_hat = _spread_window(1, n)
    delta_k = raw / top_hat
    widest = int(width.max())
    if len(rho) == 1 and widest > 1:
        # One leaf size everywhere (a uniform grid coarser than the analysis grid): its window is exact.
        with np.errstate(invalid="ignore", divide="ignore"):
            window = _spread_window(widest, n)
            delta_k = np.where(window != 0.0, raw / window, np.nan)
    elif widest > 1:
        smooth = np.exp(-0.5 * (2.0 * np.pi * 2.0 * widest / n) ** 2 * (mx**2 + my**2 + mz**2))
        field = np.real(np.fft.ifftn(np.fft.fftn(sum(rho.values())) * smooth))    # S, mass per analysis cell
        for r in rho:
            if r == 1:
                continue
            pick = width == r
            volume = _assign(pos[pick], np.prod(dx[pick] * n, axis=1) if dx.ndim > 1 else (dx[pick] * n) ** 3,
                             r, n).reshape(n, n, n)                               # analysis cells covered
            fluct = np.fft.fftn((rho[r] - field * volume) / mean) / n**3 * phase
            window = _spread_window(r, n)
            with np.errstate(invalid="ignore", divide="ignore"):
                delta_k += np.where(window != 0.0, fluct * (1.0 / window - 1.0 / top_hat), np.nan)
    delta_k[0, 0, 0] = 0.0                                    # delta = rho/mean - 1
    raw[0, 0, 0] = 0.0
    return delta_k, raw, n // (2 * widest)


def enzo_grids(path, root):
    """The grids of an ENZO output's .hierarchy (beside its parameter file `path`), one dict per grid: its
    entries as text plus left, right (box units), dims (active cells), dx, level (from dx and the root grid's
    `root` cells per side) and file (the HDF5 file holding it)."""
    grids, current = [], None
    with open(path + ".hierarchy", errors="replace") as f:
        for line in f:
            if line.startswith("Grid = "):
                current = {"id": int(line.split("=")[1])}
                grids.append(current)
            elif current is not None and "=" in line and not line.startswith("Pointer"):
                key, value = line.split("=", 1)
                current[key.strip()] = value.strip()
    directory = os.path.dirname(os.path.abspath(path))
    for g in grids:
        g["left"] = np.array([float(v) for v in g["GridLeftEdge"].split()])
        g["right"] = np.array([float(v) for v in g["GridRightEdge"].split()])
        start = np.array([int(v) for v in g["GridStartIndex"].split()])
        end = np.array([int(v) for v in g["GridEndIndex"].split()])
        g["dims"] = end - start + 1
        g["dx"] = (g["right"] - g["left"]) / g["dims"]
        g["level"] = int(round(np.log2((1.0 / root) / g["dx"][0])))
        g["file"] = os.path.join(directory, os.path.basename(g["BaryonFileName"]))
    return grids


class EnzoData(StrataData):
    """An ENZO output (its parameter file, e.g. RD0003/RD0003, with the .hierarchy text file and the .cpuNNNN
    HDF5 grids beside it), read with h5py: the leaf cells of every level (cells not covered by a finer grid)
    and the particles. ENZO's units (CosmologyGetUnits): Density in units of the comoving mean matter density
    (Strata's code density), GasEnergy the specific internal energy in ENZO's constant velocity unit
    1.22475e7 box sqrt(Omega_m) sqrt(1 + z_i) cm/s, computed here from its definition (L sqrt(4 pi G rho_m0)
    sqrt(1 + z_i), Strata's constants), positions in box units, particle_mass the mass over the volume of a cell of the
    particle's grid (in units of the mean matter density). T = (gamma - 1) mu m_H e / k_B with ENZO's Mu (0.6), the formula the
    Strata snapshots use. Masses are converted to Strata's mass unit Omega_m rho_crit,0 L^3 (box mass 1)."""

    source = "ENZO"

    def __init__(self, path):
        self.path = path
        try:
            self._read_enzo(path)
        except OSError as err:
            raise CosmologyError(f"{path}: {str(err).splitlines()[0]}") from None
        except (KeyError, ValueError, IndexError) as err:
            raise CosmologyError(f"{path}: malformed ENZO output ({err})") from None

    @staticmethod
    def _parameters(path):
        out = {}
        with open(path, errors="replace") as f:
            for line in f:
                line = line.split("//")[0]
                if "=" in line and not line.lstrip().startswith("#"):
                    key, value = line.split("=", 1)
                    out[key.strip()] = value.strip()
        return out

    def _read_enzo(self, path):
        p = self._parameters(path)
        num = lambda key: [float(v) for v in p[key].split()]  # noqa: E731
        self.redshift = num("CosmologyCurrentRedshift")[0]
        self.scale_factor = 1.0 / (1.0 + self.redshift)
        self.gamma = num("Gamma")[0]
        self.mu = num("Mu")[0] if "Mu" in p else 0.6
        self.omega_matter, self.omega_lambda = num("CosmologyOmegaMatterNow")[0], num("CosmologyOmegaLambdaNow")[0]
        self.hubble, self.box = num("CosmologyHubbleConstantNow")[0], num("CosmologyComovingBoxSize")[0]
        zi = num("CosmologyInitialRedshift")[0]
        self.root_dims = np.array([int(v) for v in num("TopGridDimensions")], np.int64)
        self.dimensionality = int(num("TopGridRank")[0])
        self.cosmological = True
        g_cgs = 6.67430e-8
        rho_crit = 3.0 * (self.hubble * 3.2407792894443648e-18) ** 2 / (8.0 * np.pi * g_cgs)
        rho_m0 = self.omega_matter * rho_crit
        length = self.box * MPC_CM / self.hubble
        velocity_unit = length * np.sqrt(4.0 * np.pi * g_cgs * rho_m0) * np.sqrt(1.0 + zi)
        self.velocity_unit = velocity_unit
        mass_unit_g = rho_m0 * length**3
        self.mass_msun_h = mass_unit_g * self.hubble / MSUN_G
        self.omega_baryon = None
        grids = self.grids = enzo_grids(path, int(self.root_dims[0]))
        centres, dxs, levels, rho, energy, dm_pos, dm_mass, dm_id = [], [], [], [], [], [], [], []
        handles = {}
        try:
            for g in grids:
                f = handles.setdefault(g["file"], h5py.File(g["file"], "r"))
                group = f[f"Grid{g['id']:08d}"]
                nx, ny, nz = g["dims"]
                idx = np.stack(np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")[::-1], axis=-1)
                centre = g["left"] + (idx.reshape(-1, 3) + 0.5) * g["dx"]        # [z][y][x] order, x fastest
                keep = np.ones(centre.shape[0], bool)
                for child in grids:
                    if child["level"] == g["level"] + 1:
                        inside = np.all((centre >= child["left"]) & (centre < child["right"]), axis=1)
                        keep &= ~inside
                centres.append(centre[keep])
                dxs.append(np.broadcast_to(g["dx"], (int(keep.sum()), 3)))
                levels.append(np.full(int(keep.sum()), g["level"]))
                rho.append(np.asarray(group["Density"][...], float).reshape(-1)[keep])
                energy.append(np.asarray(group["GasEnergy"][...], float).reshape(-1)[keep])
                if "particle_mass" in group and int(g.get("NumberOfParticles", "0")) > 0:
                    dm_pos.append(np.stack([group[f"particle_position_{a}"][...] for a in "xyz"], axis=1))
                    # ENZO's particle_mass is a density: the mass over the volume of a cell of the grid holding it.
                    dm_mass.append(np.asarray(group["particle_mass"][...], float) * float(np.prod(g["dx"])))
                    # particle_index: the particle's place in inits' ParticlePositions, Strata's particle id
                    dm_id.append(np.asarray(group["particle_index"][...], np.int64))
        finally:
            for f in handles.values():
                f.close()
        centre = np.concatenate(centres)
        dx = np.concatenate(dxs)
        self.gas_pos = np.mod(centre, 1.0)
        self.gas_dx = dx
        self.gas_level = np.concatenate(levels)
        self.gas_volume = np.prod(dx, axis=1)
        density = np.concatenate(rho)
        self.gas_density = density
        self.gas_mass = density * self.gas_volume
        self.gas_delta = density / (self.gas_mass.sum() / self.gas_volume.sum())
        self.gas_temperature = (self.gamma - 1.0) * self.mu * M_H * np.concatenate(energy) * velocity_unit**2 / K_B
        if dm_pos:
            self.dm_pos = np.mod(np.concatenate(dm_pos), 1.0)
            self.dm_mass = np.concatenate(dm_mass)
            self.dm_id = np.concatenate(dm_id)
        self.levels = int(self.gas_level.max()) + 1
        self.cells_per_level = np.bincount(self.gas_level)            # leaf cells
        self.grid_cells_per_level = np.bincount([g["level"] for g in grids],
                                                weights=[float(np.prod(g["dims"])) for g in grids]).astype(int)


class GadgetData(Data):
    """A GADGET-2/3/4 HDF5 snapshot (SnapFormat 3): Header, PartType0 (gas), PartType1 (dark matter).
    Units as in the reference README: kpc/h, 1e10 Msun/h, km/s; `Density` is comoving SPH density."""

    source = "GADGET"

    def __init__(self, path):
        self.path = path
        try:
            with h5py.File(path, "r") as f:
                if "Header" not in f:
                    raise CosmologyError(f"{path}: not a GADGET snapshot (no Header group)")
                head = f["Header"].attrs
                box = float(head["BoxSize"])
                self.scale_factor = float(head["Time"])
                self.redshift = float(head["Redshift"])
                masstable = np.asarray(head["MassTable"], float)
                length_mpc_h = 1e-3  # kpc/h (GADGET's own kpc, 3.085678e21 cm, so the reference box is 50 Mpc/h)
                if "Parameters" in f and "UnitLength_in_cm" in f["Parameters"].attrs:
                    length_mpc_h = 1e-3 * float(f["Parameters"].attrs["UnitLength_in_cm"]) / 3.085678e21
                self.box = box * length_mpc_h
                self.mass_msun_h = 1e10
                self.gamma = 5.0 / 3.0
                self.mu = GADGET_MU
                par = f["Parameters"].attrs if "Parameters" in f else head
                self.omega_matter = float(par["Omega0"]) if "Omega0" in par else None
                self.hubble = float(par["HubbleParam"]) if "HubbleParam" in par else None

                def masses(group, ptype):
                    if "Masses" in f[group]:
                        return np.asarray(f[group]["Masses"][...], float)
                    return np.full(f[group]["Coordinates"].shape[0], masstable[ptype])

                if "PartType1" in f:
                    self.dm_pos = np.mod(np.asarray(f["PartType1/Coordinates"][...], float) / box, 1.0)
                    self.dm_mass = masses("PartType1", 1)
                if "PartType0" in f:
                    g = f["PartType0"]
                    self.gas_pos = np.mod(np.asarray(g["Coordinates"][...], float) / box, 1.0)
                    self.gas_mass = masses("PartType0", 0)
                    u = np.asarray(g["InternalEnergy"][...], float) * 1e10  # (km/s)^2 -> (cm/s)^2
                    self.gas_temperature = (self.gamma - 1.0) * self.mu * M_P * u / K_B
                    if "Density" in g:
                        mean = self.gas_mass.sum() / box**3
                        self.gas_delta = np.asarray(g["Density"][...], float) / mean
        except OSError as err:
            raise CosmologyError(f"{path}: not a readable HDF5 file ({str(err).splitlines()[0]})") from None
        except KeyError as err:
            raise CosmologyError(f"{path}: malformed GADGET snapshot (missing {err})") from None


def load(path):
    """A Strata or GADGET snapshot as a Data."""
    if not os.path.exists(path):
        raise CosmologyError(f"{path}: no such file")
    if os.path.isdir(path):
        raise CosmologyError(f"{path}: is a directory, not a snapshot file")
    if os.path.exists(path + ".hierarchy"):
        return EnzoData(path)
    try:
        with h5py.File(path, "r") as f:
            gadget = "Header" in f and "code" not in f.attrs
    except OSError as err:
        raise CosmologyError(f"{path}: not a readable HDF5 file ({str(err).splitlines()[0]})") from None
    return GadgetData(path) if gadget else StrataData(path)


# --- power spectrum ---------------------------------------------------------------------------------------
def mode_numbers(n):
    """Integer wave numbers of an n-point FFT axis, -n/2..n/2-1 in FFT order."""
    return np.rint(np.fft.fftfreq(n) * n).astype(np.int64)


def cic_weights(pos, n):
    """CIC onto nodes at j/n (as the reference): for each of the 8 corners, (flat node index [np], weight [np])."""
    u = pos * n
    base = np.floor(u).astype(np.int64)
    frac = u - base
    out = []
    for corner in range(8):
        offset = np.array([(corner >> a) & 1 for a in range(3)])
        idx = (base + offset) % n
        w = np.prod(np.where(offset == 1, frac, 1.0 - frac), axis=1)
        out.append(((idx[:, 2] * n + idx[:, 1]) * n + idx[:, 0], w))
    return out


def cic_deposit(pos, mass, n):
    """Mass per node [n, n, n] ([z][y][x]) from CIC deposit of point masses at `pos` (box units)."""
    rho = np.zeros(n**3)
    for flat, w in cic_weights(pos, n):
        rho += np.bincount(flat, weights=w * mass, minlength=n**3)
    return rho.reshape(n, n, n)


def cic_window(n):
    m = mode_numbers(n)
    wz, wy, wx = (np.sinc(a / n) ** 2 for a in np.meshgrid(m, m, m, indexing="ij"))
    return wx * wy * wz


def cic_delta_k(pos, mass, n):
    rho = cic_deposit(pos, mass, n)
    return np.fft.fftn(rho / rho.mean() - 1.0) / n**3, cic_window(n)


def bin_spectrum(power, n, box):
    """Bin a P(k) array [n, n, n] (FFT order) into bins of width k_f centred on j k_f, j = 1..n/2.
    Returns dict k_centre, k_mean, P, n_modes (each [n/2])."""
    m = mode_numbers(n)
    mz, my, mx = np.meshgrid(m, m, m, indexing="ij")
    mod = np.sqrt(mx**2 + my**2 + mz**2).ravel()
    index = np.rint(mod).astype(np.int64)
    nbins = n // 2
    keep = (index >= 1) & (index <= nbins)
    counts = np.bincount(index[keep], minlength=nbins + 1)[1:]
    psum = np.bincount(index[keep], weights=power.ravel()[keep], minlength=nbins + 1)[1:]
    ksum = np.bincount(index[keep], weights=mod[keep], minlength=nbins + 1)[1:]
    kf = 2.0 * np.pi / box
    with np.errstate(invalid="ignore", divide="ignore"):
        return {"k_centre": kf * np.arange(1, nbins + 1), "k_mean": kf * ksum / counts, "P": psum / counts,
                "n_modes": counts}


def power_spectra(data, n=64):
    """Gas, dark-matter and total-matter P(k) of a Data: dict k_centre, k_mean, n_modes, P_gas, P_dm, P_total
    (missing species give NaN), plus the shot-noise levels L^3 sum m^2 / (sum m)^2."""
    box3 = data.box**3
    out, fields, weights = {}, [], []
    for name, have, get, mass in (("gas", data.has_gas, lambda: data.gas_delta_k(n), data.gas_mass),
                                  ("dm", data.has_dm, lambda: cic_delta_k(data.dm_pos, data.dm_mass, n),
                                   data.dm_mass)):
        if not have:
            continue
        delta_k, window = get()
        corrected = delta_k / window
        spec = bin_spectrum(box3 * np.abs(corrected) ** 2, n, data.box)
        if name == "gas" and getattr(data, "gas_valid_bins", n // 2) < n // 2:
            # A root grid coarser than the FFT grid: bins beyond its Nyquist hold only the images of the
            # piecewise-constant cells, so they are not reported (NaN), for the gas and the total.
            spec["P"][data.gas_valid_bins:] = np.nan
        out.update({k: v for k, v in spec.items() if k != "P"})
        out[f"P_{name}"] = spec["P"]
        fields.append(corrected)
        weights.append(float(mass.sum()))
        if name == "dm" or isinstance(data, GadgetData):
            out[f"shot_{name}"] = box3 * float((mass**2).sum()) / float(mass.sum()) ** 2
    if not fields:
        raise CosmologyError(f"{data.path}: neither gas nor particles to measure a power spectrum from")
    total = sum(w * f for w, f in zip(weights, fields)) / sum(weights)
    out["P_total"] = bin_spectrum(box3 * np.abs(total) ** 2, n, data.box)["P"]
    out["P_total"][~np.isfinite(out.get("P_gas", out["P_total"]))] = np.nan
    for name in ("gas", "dm"):
        out.setdefault(f"P_{name}", np.full(n // 2, np.nan))
    return out


def write_power_csv(path, spec, data):
    header = (f"{data.source} {data.path}, z={data.redshift:.4f}; box {data.box:g} Mpc/h; P = L^3 <|delta_k/W|^2>, "
              "no shot-noise subtraction (tools/cosmology.py)\n"
              "k_centre_h_per_Mpc,k_mean_h_per_Mpc,P_gas_Mpc3_h3,P_dm_Mpc3_h3,P_total_Mpc3_h3,n_modes")
    table = np.column_stack([spec["k_centre"], spec["k_mean"], spec["P_gas"], spec["P_dm"], spec["P_total"],
                             spec["n_modes"]])
    np.savetxt(path, table, delimiter=",", header=header, fmt=["%.6e"] * 5 + ["%d"])


def read_reference_power(path):
    """A reference powerspec_z*.csv: dict of columns."""
    with open(path) as f:
        lines = [line for line in f if line.strip() and not line.startswith("#")]
    names = lines[0].strip().split(",")
    table = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    return {name: table[:, i] for i, name in enumerate(names)}


def reference_file(directory, pattern, redshift):
    """The file in `directory` matching pattern (with one {z} float) closest in redshift, or None if none is
    within 0.05 (1 + z)."""
    best, best_dz = None, None
    regex = re.compile(re.escape(pattern).replace(r"\{z\}", r"([0-9.]+?)") + "$")
    for path in glob.glob(os.path.join(directory, "*")):
        match = regex.match(os.path.basename(path))
        if match:
            dz = abs(float(match.group(1)) - redshift)
            if best is None or dz < best_dz:
                best, best_dz = path, dz
    if best is None or best_dz > 0.05 * (1.0 + redshift):
        return None
    return best


# --- gas statistics ---------------------------------------------------------------------------------------
def weighted_median(values, weights):
    order = np.argsort(values)
    v, w = values[order], weights[order]
    c = np.cumsum(w)
    half = 0.5 * c[-1]
    i = int(np.searchsorted(c, half))
    if i + 1 < v.size and abs(c[i] - half) <= 1e-12 * c[-1]:
        return 0.5 * (v[i] + v[i + 1])  # exactly between two samples (equal masses, even count)
    return float(v[i])


def temperature_stats(data):
    m, t = data.gas_mass, data.gas_temperature
    if not np.all(np.isfinite(t)):
        raise CosmologyError(f"{data.path}: the gas has no internal_energy (no temperatures)")
    out = {"T_mean": float((m * t).sum() / m.sum()), "T_median": weighted_median(t, m),
           "T_geo": float(np.exp((m * np.log(np.maximum(t, 1e-300))).sum() / m.sum()))}
    if data.gas_delta is not None:
        low = data.gas_delta < 10
        out["T_mean_delta_lt10"] = float((m[low] * t[low]).sum() / m[low].sum()) if low.any() else float("nan")
        out["f_delta_gt100"] = float(m[data.gas_delta > 100].sum() / m.sum())
        out["max_delta"] = float(data.gas_delta.max())
    out["max_T"] = float(t.max())
    return out


def density_pdf(data, edges=None):
    """The gas overdensity's PDF over the leaf cells (each at its own size): dict edges (log10 delta), mass
    [bins] (mass fraction per bin) and volume [bins] (volume fraction per bin; SPH particles: volume m/rho).
    Values outside the edges are left out (the fractions then sum to less than 1)."""
    if not data.has_gas or data.gas_delta is None:
        raise CosmologyError(f"{data.path}: no gas densities")
    edges = np.round(np.arange(PHASE_DELTA[0], PHASE_DELTA[1] + 0.5 * PHASE_STEP, PHASE_STEP), 10) if edges is None \
        else np.asarray(edges, float)
    volume = getattr(data, "gas_volume", None)
    if volume is None:
        volume = data.gas_mass / data.gas_delta
    with np.errstate(divide="ignore"):
        x = np.log10(data.gas_delta)
    mass = np.histogram(x, edges, weights=data.gas_mass)[0] / data.gas_mass.sum()
    vol = np.histogram(x, edges, weights=volume)[0] / volume.sum()
    return {"edges": edges, "mass": mass, "volume": vol}


PHASE_DELTA = (-2.0, 4.5)
PHASE_T = (-1.0, 8.0)
PHASE_STEP = 0.1


def phase_histogram(data):
    """Gas mass fraction per 0.1-dex cell of log10(delta) x log10(T/K) (delta 1e-2..10^4.5, T 0.1 K..1e8 K).
    Returns (hist [n_delta, n_T], delta_edges, T_edges, mass fraction outside the grid)."""
    if not data.has_gas:
        raise CosmologyError(f"{data.path}: no gas")
    temperature_stats(data)  # checks temperatures
    de = np.round(np.arange(PHASE_DELTA[0], PHASE_DELTA[1] + 0.5 * PHASE_STEP, PHASE_STEP), 10)
    te = np.round(np.arange(PHASE_T[0], PHASE_T[1] + 0.5 * PHASE_STEP, PHASE_STEP), 10)
    with np.errstate(divide="ignore"):
        x, y = np.log10(data.gas_delta), np.log10(data.gas_temperature)
    m = data.gas_mass / data.gas_mass.sum()
    hist, _, _ = np.histogram2d(x, y, bins=[de, te], weights=m)
    return hist, de, te, float(1.0 - hist.sum())


def write_phase_csv(path, hist, de, te, outside, data):
    i, j = np.nonzero(hist)
    header = (f"{data.source} {data.path}, z={data.redshift:.4f}: gas mass fraction per cell of "
              f"log10(rho/<rho_gas>) x log10(T/K); 0.1 dex cells; only non-empty cells listed; gas mass outside "
              f"the grid: {outside:.3e}\nlog10_delta_lo,log10_delta_hi,log10_T_lo,log10_T_hi,mass_fraction")
    np.savetxt(path, np.column_stack([de[i], de[i + 1], te[j], te[j + 1], hist[i, j]]), delimiter=",",
               header=header, fmt=["%.2f"] * 4 + ["%.6e"])


def read_phase_csv(path):
    """A rho_T_hist csv back onto the phase grid: hist [n_delta, n_T]."""
    de = np.round(np.arange(PHASE_DELTA[0], PHASE_DELTA[1] + 0.5 * PHASE_STEP, PHASE_STEP), 10)
    te = np.round(np.arange(PHASE_T[0], PHASE_T[1] + 0.5 * PHASE_STEP, PHASE_STEP), 10)
    hist = np.zeros((de.size - 1, te.size - 1))
    with open(path) as f:
        rows = [line.split(",") for line in f if line.strip() and not line.startswith("#")]
    for dlo, _, tlo, _, frac in ([float(v) for v in r] for r in rows if not r[0].strip()[0].isalpha()):
        i, j = int(round((dlo - de[0]) / PHASE_STEP)), int(round((tlo - te[0]) / PHASE_STEP))
        if 0 <= i < hist.shape[0] and 0 <= j < hist.shape[1]:
            hist[i, j] += frac
    return hist, de, te


# --- friends of friends -----------------------------------------------------------------------------------
def fof(pos, mass, linking=0.2, min_members=MIN_HALO):
    """Friends-of-friends groups (Davis et al. 1985) of particles at `pos` (box units, periodic), linking length
    `linking` times the mean interparticle spacing. Returns (halos sorted by mass, descending: dict mass [h],
    n [h], centre [h, 3] (periodic centre of mass, box units)) and labels [n] (halo index or -1)."""
    npart = len(pos)
    if npart == 0:
        return {"mass": np.empty(0), "n": np.empty(0, int), "centre": np.empty((0, 3))}, np.empty(0, int)
    pos = np.mod(pos, 1.0)
    pos[pos >= 1.0] = 0.0
    tree = cKDTree(pos, boxsize=1.0)
    pairs = tree.query_pairs(linking / npart ** (1.0 / 3.0), output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(npart, npart))
    _, groups = connected_components(graph, directed=False)
    sizes = np.bincount(groups)
    big = np.flatnonzero(sizes >= min_members)
    masses = np.bincount(groups, weights=mass)[big]
    order = np.argsort(-masses, kind="stable")
    big, masses = big[order], masses[order]
    relabel = np.full(sizes.size, -1)
    relabel[big] = np.arange(big.size)
    labels = relabel[groups]
    centres = np.empty((big.size, 3))
    member = labels >= 0
    idx = np.flatnonzero(member)
    lab = labels[idx]
    first = np.full(big.size, -1)
    first[lab[::-1]] = idx[::-1]                           # one member of each halo as the reference point
    d = pos[idx] - pos[first[lab]]
    d -= np.rint(d)                                        # nearest periodic image of the reference
    for a in range(3):
        centres[:, a] = pos[first, a] + np.bincount(lab, weights=mass[idx] * d[:, a], minlength=big.size) / masses
    return {"mass": masses, "n": sizes[big], "centre": np.mod(centres, 1.0)}, labels


def halos_of(data, linking=0.2):
    if not data.has_dm:
        raise CosmologyError(f"{data.path}: no dark-matter particles for the halo finder")
    halos, labels = fof(data.dm_pos, data.dm_mass, linking)
    halos["mass_msun_h"] = halos["mass"] * data.mass_msun_h
    return halos, labels


def match_halos(a, b, linking=0.2):
    """Each FOF halo (>= MIN_HALO particles) of data set `a` against the FOF groups of any size of `b`, the particles
    matched by id (both need dm_id, the same particles): per halo of a, its particle count n, the particle count
    n_match of the group of b holding most of its particles, the particles the two share, and the mass ratio
    (b's group / a's halo). None when the ids are missing or differ."""
    if a.dm_id is None or b.dm_id is None or a.dm_id.size != b.dm_id.size:
        return None
    oa, ob = np.argsort(a.dm_id, kind="stable"), np.argsort(b.dm_id, kind="stable")
    if not np.array_equal(a.dm_id[oa], b.dm_id[ob]):
        return None
    halos_a, labels_a = fof(a.dm_pos, a.dm_mass, linking)
    groups_b, labels_b = fof(b.dm_pos, b.dm_mass, linking, min_members=1)
    la, lb = labels_a[oa], labels_b[ob]                   # both in id order
    out = {"n": halos_a["n"], "mass": halos_a["mass"], "n_match": np.zeros(len(halos_a["n"]), int),
           "shared": np.zeros(len(halos_a["n"]), int), "ratio": np.zeros(len(halos_a["n"]))}
    for h in range(len(halos_a["n"])):
        hit = np.bincount(lb[la == h])
        g = int(np.argmax(hit))
        out["shared"][h], out["n_match"][h] = hit[g], groups_b["n"][g]
        out["ratio"][h] = groups_b["mass"][g] / halos_a["mass"][h]
    return out


def mass_function(masses_msun_h, box):
    """Cumulative n(>M) in (Mpc/h)^-3 at each halo mass (sorted descending)."""
    m = np.sort(np.asarray(masses_msun_h))[::-1]
    return m, np.arange(1, m.size + 1) / box**3


# --- profiles ---------------------------------------------------------------------------------------------
def radial_profiles(data, centre, bins=20, rmin=None, rmax=None):
    """Gas and DM density (in units of the mean total matter density) and mass-weighted gas temperature in
    spherical shells about `centre` (box units); radii in comoving Mpc/h."""
    total_mass = (data.gas_mass.sum() if data.has_gas else 0.0) + (data.dm_mass.sum() if data.has_dm else 0.0)
    if rmin is None:
        rmin = 0.5 / (data.dm_pos.shape[0] ** (1 / 3) if data.has_dm else 64) / 4
    rmax = 0.25 if rmax is None else rmax
    edges = np.geomspace(rmin, rmax, bins + 1)
    shell = 4.0 / 3.0 * np.pi * np.diff(edges**3)
    out = {"r_lo": edges[:-1] * data.box, "r_hi": edges[1:] * data.box,
           "r": np.sqrt(edges[:-1] * edges[1:]) * data.box}

    def distance(pos):
        d = pos - centre
        d -= np.rint(d)
        return np.sqrt((d**2).sum(axis=1))

    for name, have, pos, mass in (("gas", data.has_gas, data.gas_pos, data.gas_mass),
                                  ("dm", data.has_dm, data.dm_pos, data.dm_mass)):
        if not have:
            out[f"rho_{name}"] = np.full(bins, np.nan)
            continue
        r = distance(pos)
        count = np.histogram(r, edges)[0]
        with np.errstate(invalid="ignore", divide="ignore"):   # shells holding no cell centre / particle: NaN
            out[f"rho_{name}"] = np.where(count > 0, np.histogram(r, edges, weights=mass)[0] / shell / total_mass,
                                          np.nan)
        if name == "gas":
            m = np.histogram(r, edges, weights=mass)[0]
            mt = np.histogram(r, edges, weights=mass * data.gas_temperature)[0]
            with np.errstate(invalid="ignore", divide="ignore"):
                out["T_gas"] = np.where(m > 0, mt / m, np.nan)
    out.setdefault("T_gas", np.full(bins, np.nan))
    return out


# --- projection -------------------------------------------------------------------------------------------
def projection(path, field="density", axis="z", max_pixels=1024):
    """Projected gas along `axis` from the leaf cells: column density in units of its mean, or the mass-weighted
    temperature in K. Returns (image[row][col], extent in Mpc/h (or box units), axis labels, Data)."""
    data = load(path) if not isinstance(path, Data) else path
    a = "xyz".index(axis)
    first, second = [b for b in range(3) if b != a]
    if isinstance(data, GadgetData):
        return _particle_projection(data, field, a, first, second)
    dims = np.rint(1.0 / data.gas_dx.min(axis=0)).astype(np.int64)
    shape = (int(min(dims[second], max_pixels)), int(min(dims[first], max_pixels)))
    column = np.zeros(shape)
    weighted = np.zeros(shape)
    depth = data.gas_dx[:, a]
    sigma = data.gas_density * depth
    if field == "temperature":
        temperature_stats(data)
    for level in np.unique(data.gas_level):
        pick = data.gas_level == level
        ld = np.rint(1.0 / data.gas_dx[pick][0]).astype(np.int64)
        lshape = (int(ld[second]), int(ld[first]))
        ij = np.floor(data.gas_pos[pick][:, [second, first]] * np.array(lshape) + 1e-9).astype(np.int64)
        ij %= np.array(lshape)
        for target, values in ((column, sigma[pick]),
                               (weighted, sigma[pick] * (data.gas_temperature[pick] if field == "temperature" else 0))):
            if field != "temperature" and target is weighted:
                continue
            img = np.zeros(lshape)
            np.add.at(img, (ij[:, 0], ij[:, 1]), values)
            for dim in (0, 1):
                if lshape[dim] <= shape[dim]:
                    img = np.repeat(img, shape[dim] // lshape[dim], axis=dim)
                else:
                    r = lshape[dim] // shape[dim]
                    img = img.reshape(img.shape[:dim] + (shape[dim], r) + img.shape[dim + 1:]).mean(axis=dim + 1)
            target += img
    if field == "temperature":
        image = weighted / column
    else:
        image = column / column.mean()
    labels = ("xyz"[first], "xyz"[second])
    return image, [0, data.box, 0, data.box], labels, data


def _particle_projection(data, field, a, first, second, pixels=None):
    """SPH gas of a GADGET snapshot projected by binning particle masses into pixels (nearest grid point)."""
    if not data.has_gas:
        raise CosmologyError(f"{data.path}: no gas particles to project")
    if pixels is None:  # two pixels per mean interparticle spacing
        pixels = 2 * max(1, int(round(len(data.gas_mass) ** (1.0 / 3.0))))
    edges = np.linspace(0.0, 1.0, pixels + 1)
    xy = (data.gas_pos[:, second], data.gas_pos[:, first])
    column = np.histogram2d(*xy, bins=[edges, edges], weights=data.gas_mass)[0]
    if field == "temperature":
        with np.errstate(invalid="ignore", divide="ignore"):
            image = np.histogram2d(*xy, bins=[edges, edges], weights=data.gas_mass * data.gas_temperature)[0] / column
    else:
        image = column / column.mean()
    return image, [0, data.box, 0, data.box], ("xyz"[first], "xyz"[second]), data


# --- plots ------------------------------------------------------------------------------------------------
def _title(data, what):
    return f"{what}   {data.source}   z = {max(data.redshift, 0.0) + 0.0:.2f}"


def _save(fig, path):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_projection(path, out, field="density", axis="z"):
    image, extent, labels, data = projection(path, field, axis)
    fig, ax = plt.subplots(figsize=(6.4, 5.4))
    finite = image[np.isfinite(image) & (image > 0)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (1.0, 10.0)
    if hi <= lo * (1 + 1e-9):
        lo, hi = lo / 1.1, hi * 1.1
    im = ax.imshow(image, origin="lower", extent=extent, norm=mcolors.LogNorm(lo, hi),
                   cmap="inferno" if field == "density" else "magma", interpolation="nearest")
    fig.colorbar(im, ax=ax, label="projected gas density / mean" if field == "density"
                 else "mass-weighted temperature [K]")
    ax.set_xlabel(f"{labels[0]} [Mpc/h]")
    ax.set_ylabel(f"{labels[1]} [Mpc/h]")
    ax.set_title(_title(data, f"gas {field}, projected along {axis}"))
    fig.tight_layout()
    return _save(fig, out), image


def plot_power(spec, data, out, reference=None):
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for name, colour in (("gas", "C0"), ("dm", "C1"), ("total", "k")):
        p = spec[f"P_{name}"]
        if np.all(~np.isfinite(p)):
            continue
        ax.loglog(spec["k_mean"], p, "-o", ms=3, color=colour, label=f"{data.source} {name}")
    if reference is not None:
        ref = read_reference_power(reference)
        for name, colour in (("gas", "C0"), ("dm", "C1"), ("total", "k")):
            key = f"P_{name}_Mpc3_h3"
            if key in ref:
                ax.loglog(ref["k_mean_h_per_Mpc"], ref[key], "--", color=colour, alpha=0.7,
                          label=f"GADGET {name} ({os.path.basename(reference)})")
    if "shot_dm" in spec:
        ax.axhline(spec["shot_dm"], color="grey", lw=0.8, ls=":", label="DM shot noise")
    ax.set_xlabel("k [h/Mpc]")
    ax.set_ylabel("P(k) [(Mpc/h)$^3$]")
    ax.set_title(_title(data, "power spectrum"))
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, out)


def _phase_axes(ax, hist, de, te, title):
    masked = np.ma.masked_where(hist <= 0, hist)
    im = ax.pcolormesh(de, te, masked.T, norm=mcolors.LogNorm(1e-6, max(1e-5, float(hist.max()))), cmap="viridis")
    ax.set_xlabel(r"log$_{10}$ $\rho/\langle\rho_{gas}\rangle$")
    ax.set_ylabel(r"log$_{10}$ T [K]")
    ax.set_title(title, fontsize=9)
    return im


def plot_phase(data, out):
    hist, de, te, outside = phase_histogram(data)
    fig, ax = plt.subplots(figsize=(6.4, 5))
    im = _phase_axes(ax, hist, de, te, _title(data, "gas mass fraction per 0.1 dex$^2$"))
    fig.colorbar(im, ax=ax, label="gas mass fraction")
    fig.tight_layout()
    return _save(fig, out), (hist, de, te, outside)


def plot_halos(halos, data, out):
    m, n = mass_function(halos["mass_msun_h"], data.box)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if m.size:
        ax.step(m, n, where="post", label=f"{data.source} FOF ({m.size} halos, >= {MIN_HALO} particles)")
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.set_xlabel(r"M [M$_\odot$/h]")
    ax.set_ylabel(r"n(>M) [(Mpc/h)$^{-3}$]")
    ax.set_title(_title(data, "cumulative halo mass function"))
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, out)


def write_halo_csv(path, halos, data):
    header = (f"{data.source} {data.path}, z={data.redshift:.4f}: FOF halos (>= {MIN_HALO} particles), sorted by mass;"
              f" centre of mass in comoving Mpc/h\nmass_Msun_h,n_particles,x_Mpc_h,y_Mpc_h,z_Mpc_h")
    table = np.column_stack([halos["mass_msun_h"], halos["n"], halos["centre"] * data.box])
    np.savetxt(path, table, delimiter=",", header=header, fmt=["%.6e", "%d", "%.5f", "%.5f", "%.5f"])


def plot_profile(prof, data, halo_mass, out):
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(6.4, 7), sharex=True)
    ax.loglog(prof["r"], prof["rho_gas"], "-o", ms=3, label="gas")
    ax.loglog(prof["r"], prof["rho_dm"], "-s", ms=3, label="dark matter")
    ax.set_ylabel(r"$\rho / \langle\rho_m\rangle$")
    ax.legend()
    ax.set_title(_title(data, f"profile of the most massive halo ({halo_mass:.3g} Msun/h)"), fontsize=9)
    bx.loglog(prof["r"], prof["T_gas"], "-o", ms=3, color="C3")
    bx.set_ylabel("mass-weighted gas T [K]")
    bx.set_xlabel("comoving r [Mpc/h]")
    fig.tight_layout()
    return _save(fig, out)


def with_gadget_temperatures(data):
    """A Data with its temperatures in GADGET's convention (mu = 0.58824 with m_p, the reference's), so that a
    Strata run with another cosmology.mean_molecular_weight compares with one mu: T scales as mu m."""
    if isinstance(data, GadgetData) or data.gas_temperature is None:
        return data
    data.gas_temperature = data.gas_temperature * (GADGET_MU * M_P) / (data.mu * M_H)
    data.mu = GADGET_MU
    return data


def history_rows(paths, gadget_mu=False):
    rows = []
    for path in paths:
        data = with_gadget_temperatures(load(path)) if gadget_mu else load(path)
        if not data.has_gas:
            raise CosmologyError(f"{path}: no gas")
        stats = temperature_stats(data)
        rows.append((data.redshift, data.scale_factor, stats["T_mean"], stats["T_median"],
                     stats.get("f_delta_gt100", np.nan)))
    rows.sort(key=lambda r: -r[0])
    return np.array(rows)


def read_gadget_history(directory):
    path = os.path.join(directory, "gas_temperature_vs_z.csv")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        lines = [line for line in f if line.strip() and not line.startswith("#")]
    names = lines[0].strip().split(",")
    table = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    return {name: table[:, i] for i, name in enumerate(names)}


def plot_history(rows, out, gadget=None, label="Strata"):
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if len(rows):
        ax.semilogy(1 + rows[:, 0], rows[:, 2], "-o", color="C0", label=f"{label} mass-weighted mean")
        ax.semilogy(1 + rows[:, 0], rows[:, 3], "-s", color="C1", label=f"{label} median")
    if gadget is not None:
        ax.semilogy(1 + gadget["z"], gadget["T_mw_mean_K"], "--", color="C0", label="GADGET mean")
        ax.semilogy(1 + gadget["z"], gadget["T_median_K"], "--", color="C1", label="GADGET median")
    ax.set_xscale("log")
    ax.set_xlabel("1 + z")
    ax.set_ylabel("gas temperature [K]")
    ax.set_title("gas temperature history")
    ax.invert_xaxis()
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, out)


# --- the SPH comparison -----------------------------------------------------------------------------------
def _bin_value(spec, key, k):
    i = int(np.argmin(np.abs(spec["k_centre"] - k)))
    return float(spec[key][i]), float(spec["k_centre"][i])


def plot_mass_functions(pairs, linking, path):
    """The cumulative FOF mass functions of (data, halos, style) pairs, the reference first (drawn solid)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for (data, halos, _), line in zip(pairs, ("k-", "C0--")):
        m, n = mass_function(halos["mass_msun_h"], data.box)
        if m.size:
            ax.step(m, n, line, where="post", label=f"{data.source} ({m.size} FOF halos)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"M$_{FOF}$ [M$_\odot$/h]")
    ax.set_ylabel(r"n(>M) [(Mpc/h)$^{-3}$]")
    ax.set_title(f"cumulative FOF mass function (b = {linking}, >= {MIN_HALO} particles)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def plot_halo_profiles(pairs, rmin, title, mu_label, path):
    """Gas density, temperature and entropy profiles of each pair's most massive halo (16 bins from rmin to
    0.1 comoving Mpc/h): the file written and the profiles by their data's source."""
    profiles = {}
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 9), sharex=True)
    for data, halos, style in pairs:
        prof = radial_profiles(data, halos["centre"][0], bins=16, rmin=rmin, rmax=0.1)
        prof["K"] = entropy_profile(prof, data)
        profiles[data.source] = prof
        axes[0].loglog(prof["r"], prof["rho_gas"], style, ms=3, label=f"{data.source} ({halos['mass_msun_h'][0]:.3g} Msun/h)")
        axes[1].loglog(prof["r"], prof["T_gas"], style, ms=3)
        axes[2].loglog(prof["r"], prof["K"], style, ms=3)
    axes[0].set_ylabel(r"gas $\rho / \langle\rho_m\rangle$")
    axes[0].legend(fontsize=8)
    axes[0].set_title(title)
    axes[1].set_ylabel(f"mass-weighted T [K] (mu = {mu_label})")
    axes[2].set_ylabel(r"K = k$_B$T n$^{-2/3}$ [keV cm$^2$]")
    axes[2].set_xlabel("comoving r [Mpc/h]")
    fig.tight_layout()
    return _save(fig, path), profiles


def compare_sph(z0, others, reference, outdir, linking=0.2, grid=64):
    os.makedirs(outdir, exist_ok=True)
    gadget_path = os.path.join(reference, "snapshot_z0.hdf5")
    if not os.path.exists(gadget_path):
        raise CosmologyError(f"{gadget_path}: no such file (--reference must be the lcdm_gas reference folder)")
    strata, gadget = with_gadget_temperatures(load(z0)), GadgetData(gadget_path)
    ps, pg = power_spectra(strata, grid), power_spectra(gadget, grid)
    ref_pk = reference_file(reference, "powerspec_z{z}.csv", 0.0)
    files = {}
    # P(k)
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    for col, name in enumerate(("gas", "dm")):
        ax, rx = axes[0, col], axes[1, col]
        ax.loglog(pg["k_mean"], pg[f"P_{name}"], "k-", label="GADGET-4 SPH (this reader)")
        ax.loglog(ps["k_mean"], ps[f"P_{name}"], "C0-o", ms=3, label="Strata")
        if "shot_dm" in pg:
            ax.axhline(pg["shot_dm"], color="grey", ls=":", lw=0.8, label="GADGET shot noise")
        ax.set_title(f"{'gas' if name == 'gas' else 'dark matter'} P(k), z = {strata.redshift:.2f}")
        ax.set_ylabel("P(k) [(Mpc/h)$^3$]")
        ax.legend(fontsize=8)
        rx.semilogx(ps["k_mean"], ps[f"P_{name}"] / pg[f"P_{name}"], "C0-o", ms=3)
        rx.axhline(1, color="k", lw=0.8)
        rx.set_ylabel("Strata / GADGET")
        rx.set_xlabel("k [h/Mpc]")
    fig.tight_layout()
    files["power"] = _save(fig, os.path.join(outdir, "power_spectrum_sph.png"))
    write_power_csv(os.path.join(outdir, "power_spectrum_strata.csv"), ps, strata)
    # rho-T
    hs = phase_histogram(strata)
    hg = phase_histogram(gadget)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    im = _phase_axes(axes[0], hg[0], hg[1], hg[2], f"GADGET-4 SPH, z = {gadget.redshift:.2f}")
    _phase_axes(axes[1], hs[0], hs[1], hs[2], f"Strata, z = {strata.redshift:.2f} (T with GADGET's mu)")
    fig.colorbar(im, ax=axes, label="gas mass fraction per 0.1 dex$^2$")
    files["phase"] = _save(fig, os.path.join(outdir, "rho_T_sph.png"))
    # temperature history
    rows = history_rows([z0] + list(others), gadget_mu=True)
    hist_g = read_gadget_history(reference)
    files["history"] = plot_history(rows, os.path.join(outdir, "temperature_history_sph.png"), hist_g)
    # halos
    halos_s, _ = halos_of(strata, linking)
    halos_g, _ = halos_of(gadget, linking)
    pairs = ((gadget, halos_g, "k-"), (strata, halos_s, "C0-o"))
    files["halos"] = plot_mass_functions(pairs, linking, os.path.join(outdir, "halo_mass_function_sph.png"))
    files["profile"], profiles = plot_halo_profiles(pairs, 0.004, f"most massive FOF halo, z = {strata.redshift:.2f}",
                                                    f"{GADGET_MU:.4f}", os.path.join(outdir, "halo_profile_sph.png"))
    # table
    ts, tg = temperature_stats(strata), temperature_stats(gadget)
    rows_md = []

    def row(what, g, s, fmt="{:.4g}"):
        ratio = s / g if g not in (0, None) and np.isfinite(g) and np.isfinite(s) else float("nan")
        rows_md.append(f"| {what} | {fmt.format(g)} | {fmt.format(s)} | {ratio:.3f} |")

    for k in (0.126, 0.503, 1.005, 2.011):
        for name in ("dm", "gas"):
            g, kc = _bin_value(pg, f"P_{name}", k)
            s, _ = _bin_value(ps, f"P_{name}", k)
            row(f"P_{name}(k = {kc:.3f} h/Mpc) [(Mpc/h)^3]", g, s)
    row(f"gas mass-weighted mean T [K] (mu = {GADGET_MU:.5f})", tg["T_mean"], ts["T_mean"])
    row("gas median T [K]", tg["T_median"], ts["T_median"])
    row("gas mass-weighted mean specific internal energy [cm^2/s^2]",
        tg["T_mean"] * K_B / ((gadget.gamma - 1) * GADGET_MU * M_P), ts["T_mean"] * K_B / ((strata.gamma - 1) * GADGET_MU * M_P),
        "{:.4g}")
    row("gas mass fraction with delta > 100", tg["f_delta_gt100"], ts["f_delta_gt100"])
    row("maximum gas delta", tg["max_delta"], ts["max_delta"])
    row(f"FOF halos with >= {MIN_HALO} particles", len(halos_g["n"]), len(halos_s["n"]), "{:d}")
    row("most massive FOF halo [Msun/h]", float(halos_g["mass_msun_h"][0]) if len(halos_g["n"]) else np.nan,
        float(halos_s["mass_msun_h"][0]) if len(halos_s["n"]) else np.nan, "{:.4g}")
    for mcut in (1e13, 1e14):
        row(f"n(> {mcut:.0e} Msun/h) [(Mpc/h)^-3]", float((halos_g["mass_msun_h"] > mcut).sum()) / gadget.box**3,
            float((halos_s["mass_msun_h"] > mcut).sum()) / strata.box**3, "{:.3e}")
    text = [f"Strata `{z0}` (z = {strata.redshift:.3f}) against GADGET-4 SPH `{gadget_path}` (z = "
            f"{gadget.redshift:.3f}), both measured by tools/cosmology.py with the same conventions "
            f"(P(k): {grid}^3 grid, windows divided out (gas leaves each with their own), no shot-noise subtraction; "
            f"T of both with GADGET's mu = {GADGET_MU:.5f} and m_p).",
            "", "| quantity | GADGET-4 SPH | Strata | Strata / GADGET |", "|---|---|---|---|", *rows_md, ""]
    if ref_pk:
        text.append(f"GADGET P(k) reference file: `{ref_pk}`.")
    pg_, ps_ = profiles["GADGET"], profiles["Strata"]
    text += ["", "| r [Mpc/h] | GADGET rho_gas | Strata rho_gas | GADGET T [K] | Strata T [K] | GADGET K [keV cm^2] | "
             "Strata K |", "|---|---|---|---|---|---|---|"]
    for i in range(len(pg_["r"])):
        text.append(f"| {pg_['r'][i]:.3f} | {pg_['rho_gas'][i]:.4g} | {ps_['rho_gas'][i]:.4g} | {pg_['T_gas'][i]:.4g} | "
                    f"{ps_['T_gas'][i]:.4g} | {pg_['K'][i]:.4g} | {ps_['K'][i]:.4g} |")
    if len(rows):
        text += ["", "| z | Strata T_mean [K] | Strata T_median [K] | Strata f(delta > 100) |", "|---|---|---|---|"]
        text += [f"| {r[0]:.3f} | {r[2]:.4g} | {r[3]:.4g} | {r[4]:.4g} |" for r in rows]
    table_path = os.path.join(outdir, "comparison_table.md")
    with open(table_path, "w") as f:
        f.write("\n".join(text) + "\n")
    files["table"] = table_path
    return files


# --- the ENZO comparison ----------------------------------------------------------------------------------
def cells_per_level(data):
    """Cells per level (all cells of each level's patches/grids, covered ones included), from the file."""
    if isinstance(data, EnzoData):
        return np.asarray(data.grid_cells_per_level)
    with h5py.File(data.path, "r") as f:
        levels = f["levels"]
        return np.array([int(levels[str(L)]["offsets"][-1]) for L in range(int(levels.attrs["count"]))])


def level_densities(data):
    """Per level, the gas density of every patch (Strata) or grid (ENZO), covered cells included: a list of
    (lo, density [nz, ny, nx]) with lo the (i, j, k) of its first cell in the level's index space."""
    out = []
    if isinstance(data, EnzoData):
        handles = {}
        try:
            for g in data.grids:
                f = handles.setdefault(g["file"], h5py.File(g["file"], "r"))
                while len(out) <= g["level"]:
                    out.append([])
                lo = np.rint(g["left"] / g["dx"]).astype(np.int64)
                out[g["level"]].append((lo, np.asarray(f[f"Grid{g['id']:08d}"]["Density"][...], float)))
        finally:
            for f in handles.values():
                f.close()
        return out
    with Snapshot(data.path) as snap:
        for level in range(len(snap.levels)):
            out.append([(np.asarray(p.lo, np.int64), np.asarray(p.data, float)) for p in snap.field("density", level)])
    return out


def _cell_keys(lo, shape, n):
    k, j, i = np.meshgrid(*(np.arange(s) for s in shape), indexing="ij")
    return (((k + lo[2]) * n + (j + lo[1])) * n + (i + lo[0])).reshape(-1)


def _cic_mass_by_key(pos, mass, n):
    """Cloud-in-cell masses on the periodic n^3 lattice of cells (centres at (i + 1/2)/n): (sorted keys, masses)."""
    s = np.mod(pos, 1.0) * n - 0.5
    base = np.floor(s).astype(np.int64)
    frac = s - base
    keys, weights = [], []
    for corner in range(8):
        off = np.array([(corner >> a) & 1 for a in range(3)])
        w = np.prod(np.where(off == 1, frac, 1.0 - frac), axis=1)
        c = np.mod(base + off, n)
        keys.append((c[:, 2] * n + c[:, 1]) * n + c[:, 0])
        weights.append(w * mass)
    keys, inverse = np.unique(np.concatenate(keys), return_inverse=True)
    return keys, np.bincount(inverse, weights=np.concatenate(weights))


def _grow_keys(keys, n, buffer):
    """The cells within `buffer` cells (a cube) of `keys` on the periodic n^3 lattice."""
    i, j, k = keys % n, (keys // n) % n, keys // (n * n)
    out = []
    r = range(-buffer, buffer + 1)
    for dk in r:
        for dj in r:
            for di in r:
                out.append(((np.mod(k + dk, n) * n + np.mod(j + dj, n)) * n + np.mod(i + di, n)))
    return np.unique(np.concatenate(out))


def refinement_census(data, overdensity=8.0, buffer=1, edge=4):
    """ENZO's mass criteria (CellFlaggingMethod 2 and 4, level exponent 0) applied to every level of a Strata
    snapshot or an ENZO output as it was written: a cell of level l is flagged where its gas mass
    (density x cell volume) exceeds `overdensity` times the mean gas mass of a root cell, or its dark-matter
    mass (all particles deposited with CIC onto the level's cells) exceeds `overdensity` times the mean
    dark-matter mass of a root cell (ENZO's MinimumMassForRefinement: 8 Omega_b/Omega_m and 8 Omega_CDM/Omega_m
    of the mean matter density times the root cell volume). One row per level: its cells, the flagged cells
    (gas, dark matter, either), the flagged cells grown by `buffer` (a cube, ENZO's NumberOfBufferZones) within
    the level, the parent cells the next level covers, and of those the ones outside the grown flags (covered
    but not flagged), and the grown flags the next level leaves uncovered (of them, those within `edge` cells, a
    cube, of a cell outside the level: Strata's proper-nesting zone, 3 parent cells with PPM rounded out to its
    blocks of 2 parent cells)."""
    levels = level_densities(data)
    root = int(data.root_dims[0])
    mean_gas = float(data.gas_mass.sum()) / float(data.gas_volume.sum())
    mean_dm = float(data.dm_mass.sum())
    limit_gas = overdensity * mean_gas / root**3
    limit_dm = overdensity * mean_dm / root**3
    rows = []
    cover = None
    for level in range(len(levels) - 1, -1, -1):
        n = root << level
        dm_keys, dm_mass = _cic_mass_by_key(data.dm_pos, data.dm_mass, n)
        cells, gas_flags = [], []
        for lo, rho in levels[level]:
            keys = _cell_keys(lo, rho.shape, n)
            cells.append(keys)
            gas_flags.append(keys[rho.reshape(-1) / n**3 > limit_gas])
        cells = np.unique(np.concatenate(cells))
        flag_gas = np.unique(np.concatenate(gas_flags))
        where = np.clip(np.searchsorted(dm_keys, cells), 0, dm_keys.size - 1)
        dm = np.where(dm_keys[where] == cells, dm_mass[where], 0.0)
        flag_dm = cells[dm > limit_dm]
        flagged = np.union1d(flag_gas, flag_dm)
        grown = np.intersect1d(_grow_keys(flagged, n, buffer), cells) if flagged.size else flagged
        row = {"level": level, "cells": int(cells.size), "flag_gas": int(flag_gas.size), "flag_dm": int(flag_dm.size),
               "flagged": int(flagged.size), "grown": int(grown.size), "grown_keys": grown, "n": n}
        if cover is not None:
            extra = np.setdiff1d(cover, grown)
            missed = np.setdiff1d(grown, cover)
            inside = np.ones(missed.size, bool)
            i, j, k = missed % n, (missed // n) % n, missed // (n * n)
            r = range(-edge, edge + 1)
            for dk in r:
                for dj in r:
                    for di in r:
                        inside &= np.isin((np.mod(k + dk, n) * n + np.mod(j + dj, n)) * n + np.mod(i + di, n), cells)
            row.update(covered=int(cover.size), covered_unflagged=int(extra.size),
                       flagged_uncovered=int(missed.size), uncovered_at_edge=int((~inside).sum()))
        rows.append(row)
        cover = _coarsened_keys(cells, n)                             # this level's parent cells
    return rows[::-1]


def nested_cover(census, nest, rule):
    """The fewest cells of each level l + 1 (l = 0 ..) that hold level l's grown flags (refinement_census rows)
    when, besides, level l + 1 must nest level l + 2 by `nest` of its cells: rule "none" (ENZO: a subgrid may
    reach its parent's edge), "need" (the level-l + 1 cells within `nest` of level l + 2's footprint: Strata's
    proper nesting), "keep" (level l's cells within ceil(nest / 2) of level l + 2's footprint coarsened to level l:
    Strata's regrid keep, the need in whole cells of level l) or "keep3" (within `nest` cells of level l: the
    regrid's keep before issue 18's nesting change). No box shapes: the cells needed, cell by cell, built from the
    finest level up."""
    cover = [None] * len(census)
    below = None                                     # the footprint of level l + 2 on level l + 1
    for l in range(len(census) - 2, -1, -1):
        n = census[l]["n"]
        need = census[l]["grown_keys"]
        if below is not None and below.size and rule != "none":
            extra = (_coarsened_keys(_grow_keys(below, 2 * n, nest), 2 * n) if rule == "need"
                     else _grow_keys(_coarsened_keys(below, 2 * n), n, (nest + 1) // 2 if rule == "keep" else nest))
            need = np.union1d(need, extra)
        cover[l] = need
        below = need
    return [8 * int(c.size) if c is not None else 0 for c in cover]


def _coarsened_keys(keys, n):
    """The cells of the n/2 lattice holding the cells `keys` of the n lattice."""
    i, j, k = keys % n, (keys // n) % n, keys // (n * n)
    return np.unique(((k // 2) * (n // 2) + j // 2) * (n // 2) + i // 2)


def census_table(census, label):
    """A Markdown table of refinement_census rows."""
    out = [f"| {label}: level | cells | flagged gas | flagged DM | flagged | grown by the buffer | parent cells of "
           "the next level | of them not flagged | flagged, not refined | of those, near the level's edge |",
           "|" + "---|" * 10]
    for r in census:
        nxt = [str(r.get(k, "")) for k in ("covered", "covered_unflagged", "flagged_uncovered", "uncovered_at_edge")]
        out.append(f"| {r['level']} | {r['cells']} | {r['flag_gas']} | {r['flag_dm']} | {r['flagged']} | {r['grown']} | "
                   + " | ".join(nxt) + " |")
    return "\n".join(out)


def entropy_profile(prof, data):
    """K = k_B T / n^(2/3) [keV cm^2] per shell, n = rho_gas,proper / (mu m_H), from the shell's gas density and
    mass-weighted T (the Santa Barbara comparison's entropy, Frenk et al. 1999, up to its constant)."""
    rho_m0 = data.omega_matter * 3.0 * (data.hubble * 3.2407792894443648e-18) ** 2 / (8.0 * np.pi * 6.67430e-8)
    n = prof["rho_gas"] * rho_m0 * (1.0 + data.redshift) ** 3 / (data.mu * M_H)
    with np.errstate(invalid="ignore", divide="ignore"):
        return K_B * prof["T_gas"] / n ** (2.0 / 3.0) / 1.602176634e-9


def compare_enzo(strata_paths, enzo_paths, outdir, linking=0.2, grid=64, strata_time=None, enzo_time=None):
    """Figures and a table, Strata against ENZO from the same initial conditions: the last path of each list is
    z = 0, the others (same redshifts, any order) give the temperature history."""
    os.makedirs(outdir, exist_ok=True)
    strata = [load(p) for p in strata_paths]
    enzo = [load(p) for p in enzo_paths]
    s0, e0 = min(strata, key=lambda d: d.redshift), min(enzo, key=lambda d: d.redshift)
    mus = {d.mu for d in strata + enzo}
    if len(mus) != 1:
        raise CosmologyError(f"{s0.path}: the temperatures use different mu ({sorted(mus)}): compare with one mu")
    mu = mus.pop()
    files = {}
    ps, pe = power_spectra(s0, grid), power_spectra(e0, grid)
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    for col, name in enumerate(("dm", "gas")):
        ax, rx = axes[0, col], axes[1, col]
        ax.loglog(pe["k_mean"], pe[f"P_{name}"], "k-", label="ENZO")
        ax.loglog(ps["k_mean"], ps[f"P_{name}"], "C0-o", ms=3, label="Strata")
        ax.set_title(f"{'dark matter' if name == 'dm' else 'gas'} P(k), z = {s0.redshift:.2f} ({grid}$^3$ grid)")
        ax.set_ylabel(r"P(k) [(Mpc/h)$^3$]")
        ax.legend(fontsize=8)
        rx.semilogx(ps["k_mean"], ps[f"P_{name}"] / pe[f"P_{name}"], "C0-o", ms=3)
        rx.axhline(1, color="k", lw=0.8)
        rx.set_ylim(0.7, 1.3)
        rx.set_ylabel("Strata / ENZO")
        rx.set_xlabel("k [h/Mpc]")
    fig.tight_layout()
    files["power"] = _save(fig, os.path.join(outdir, "power_spectrum_enzo.png"))
    hs, he = phase_histogram(s0), phase_histogram(e0)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    im = _phase_axes(axes[0], he[0], he[1], he[2], f"ENZO, z = {e0.redshift:.2f} (mu = {mu})")
    _phase_axes(axes[1], hs[0], hs[1], hs[2], f"Strata, z = {s0.redshift:.2f} (mu = {mu})")
    fig.colorbar(im, ax=axes, label="gas mass fraction per 0.1 dex$^2$")
    files["phase"] = _save(fig, os.path.join(outdir, "rho_T_enzo.png"))
    rows_s = history_rows([d.path for d in strata])
    rows_e = history_rows([d.path for d in enzo])
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for rows, label, style in ((rows_e, "ENZO", "--"), (rows_s, "Strata", "-")):
        ax.semilogy(1 + rows[:, 0], rows[:, 2], style + "o", color="C0", label=f"{label} mass-weighted mean")
        ax.semilogy(1 + rows[:, 0], rows[:, 3], style + "s", color="C1", label=f"{label} median")
    ax.set_xscale("log")
    ax.invert_xaxis()
    ax.set_xlabel("1 + z")
    ax.set_ylabel(f"gas temperature [K] (mu = {mu})")
    ax.set_title("gas temperature history")
    ax.legend(fontsize=8)
    fig.tight_layout()
    files["history"] = _save(fig, os.path.join(outdir, "temperature_history_enzo.png"))
    halos_s, _ = halos_of(s0, linking)
    halos_e, _ = halos_of(e0, linking)
    pairs = ((e0, halos_e, "k-"), (s0, halos_s, "C0-o"))
    files["halos"] = plot_mass_functions(pairs, linking, os.path.join(outdir, "halo_mass_function_enzo.png"))
    files["profile"], profiles = plot_halo_profiles(pairs, 0.002, "most massive FOF halo, z = 0", mu,
                                                    os.path.join(outdir, "halo_profile_enzo.png"))
    cs, ce = cells_per_level(s0), cells_per_level(e0)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    levels = np.arange(max(cs.size, ce.size))
    ax.bar(levels - 0.2, np.pad(ce, (0, levels.size - ce.size)), 0.4, color="k", label=f"ENZO ({ce.sum()} cells)")
    ax.bar(levels + 0.2, np.pad(cs, (0, levels.size - cs.size)), 0.4, color="C0", label=f"Strata ({cs.sum()} cells)")
    ax.set_yscale("log")
    ax.set_xlabel("level")
    ax.set_ylabel("cells (covered ones included)")
    ax.set_title("cells per level at z = 0")
    ax.legend(fontsize=8)
    fig.tight_layout()
    files["levels"] = _save(fig, os.path.join(outdir, "cells_per_level_enzo.png"))
    # the table
    out = []

    def row(what, e, s, fmt="{:.4g}"):
        ratio = s / e if e not in (0, None) and np.isfinite(e) and np.isfinite(s) else float("nan")
        out.append(f"| {what} | {fmt.format(e)} | {fmt.format(s)} | {ratio:.3f} |")

    root_nyquist = np.pi * s0.root_dims[0] / s0.box
    for name, kmax in (("dm", 2.0), ("gas", root_nyquist)):
        keep = (ps["k_centre"] <= kmax * 1.0001) & np.isfinite(ps[f"P_{name}"]) & np.isfinite(pe[f"P_{name}"])
        r = ps[f"P_{name}"][keep] / pe[f"P_{name}"][keep]
        worst = int(np.argmax(np.abs(r - 1)))
        out.append(f"| P_{name} Strata/ENZO up to k = {kmax:.2f} h/Mpc | worst bin k = {ps['k_centre'][keep][worst]:.3f} | "
                   f"{r[worst]:.3f} | range {r.min():.3f}-{r.max():.3f} |")
    for k in (0.196, 0.982, 1.963, 3.142):
        for name in ("dm", "gas"):
            e, kc = _bin_value(pe, f"P_{name}", k)
            sv, _ = _bin_value(ps, f"P_{name}", k)
            row(f"P_{name}(k = {kc:.3f} h/Mpc) [(Mpc/h)^3]", e, sv)
    for zs, ze in zip(sorted(rows_s, key=lambda r: -r[0]), sorted(rows_e, key=lambda r: -r[0])):
        row(f"z = {zs[0]:.2f}: mass-weighted mean T [K] (mu = {mu})", ze[2], zs[2])
        row(f"z = {zs[0]:.2f}: median T [K]", ze[3], zs[3])
        row(f"z = {zs[0]:.2f}: gas mass fraction with delta > 100", ze[4], zs[4])
    row(f"FOF halos with >= {MIN_HALO} particles", len(halos_e["n"]), len(halos_s["n"]), "{:d}")
    row("most massive FOF halo [Msun/h]", float(halos_e["mass_msun_h"][0]), float(halos_s["mass_msun_h"][0]), "{:.4g}")
    for i in (1, 2):
        if len(halos_e["n"]) > i and len(halos_s["n"]) > i:
            row(f"FOF halo {i + 1} by mass [Msun/h]", float(halos_e["mass_msun_h"][i]), float(halos_s["mass_msun_h"][i]),
                "{:.4g}")
    matched = match_halos(e0, s0, linking)
    halo_rows = []
    if matched is not None:
        # The same particles in both codes (inits' particle index is Strata's id): each ENZO halo against the
        # Strata FOF group of any size holding most of its particles.
        halo_rows = ["| ENZO haloes with | haloes | Strata's match / ENZO's mass, median (16-84 %) | "
                     f"matched group below {MIN_HALO} particles | particles shared, median fraction |",
                     "|---|---|---|---|---|"]
        for lo, hi in ((MIN_HALO, 50), (50, 100), (100, None)):
            sel = (matched["n"] >= lo) & (matched["n"] < (hi or np.inf))
            if sel.any():
                r = matched["ratio"][sel]
                halo_rows.append(f"| {lo}{'-' + str(hi - 1) if hi else '+'} particles | {int(sel.sum())} | "
                                 f"{np.median(r):.3f} ({np.percentile(r, 16):.3f}-{np.percentile(r, 84):.3f}) | "
                                 f"{int((matched['n_match'][sel] < MIN_HALO).sum())} | "
                                 f"{np.median(matched['shared'][sel] / matched['n'][sel]):.3f} |")
        n0, m0, sh0 = int(matched["n"][0]), int(matched["n_match"][0]), int(matched["shared"][0])
        halo_rows.append(f"| the most massive ({n0} particles) | 1 | {matched['ratio'][0]:.3f} | Strata's match: {m0} "
                         f"particles | {sh0} shared: {n0 - sh0} ENZO's only, {m0 - sh0} Strata's only |")
    for L in range(max(cs.size, ce.size)):
        row(f"cells on level {L} at z = 0", int(ce[L]) if L < ce.size else 0, int(cs[L]) if L < cs.size else 0, "{:d}")
    if strata_time and enzo_time:
        row("wall time on 2 ranks [s]", enzo_time, strata_time, "{:.1f}")
    pe_, ps_ = profiles["ENZO"], profiles["Strata"]
    text = [f"Strata `{s0.path}` against ENZO `{e0.path}`, measured by tools/cosmology.py (P(k): {grid}^3 grid, "
            f"windows divided out; T with mu = {mu} for both; FOF b = {linking}).", "",
            "| quantity | ENZO | Strata | Strata / ENZO |", "|---|---|---|---|", *out, "", *halo_rows,
            *([""] if halo_rows else []),
            "ENZO's mass criteria (MinimumOverDensityForRefinement 8 for gas and dark matter, exponent 0, one buffer "
            "zone) applied to both z = 0 outputs (tools/cosmology.py refinement):", "",
            census_table(refinement_census(e0), "ENZO"), "", census_table(refinement_census(s0), "Strata"), "",
            "Cells each level l + 1 needs at least (cell by cell, no box shapes) to hold level l's grown flags: "
            "ENZO's rule (none); with Strata's proper nesting of 1 parent cell (need 1) and its regrid's keep (level "
            "l + 2 coarsened to level l, grown by 1 cell of level l: keep 1), the rules since the coarse-fine fill "
            "reads the parent's ghost cells; before that, nesting of 3 parent cells (need 3) with the keep grown by 2 "
            "cells of level l (keep 3) or, before issue 18's keep change, by 3 (keep3); nested_cover:", "",
            "| flags of | rule | " + " | ".join(f"level {L}" for L in range(1, 6)) + " |", "|---|---|" + "---|" * 5,
            *[f"| {d.source} | {rule}{'' if rule in ('none', 'keep3') else ' ' + str(nest)} | "
              + " | ".join(str(v) for v in (nested_cover(refinement_census(d), nest, rule) + [0] * 5)[:5]) + " |"
              for d in (e0, s0) for rule, nest in (("none", 1), ("need", 1), ("keep", 1), ("need", 3), ("keep", 3),
                                                   ("keep3", 3))], "",
            "| r [Mpc/h] | ENZO rho_gas | Strata rho_gas | ENZO T [K] | Strata T [K] | ENZO K [keV cm^2] | Strata K |",
            "|---|---|---|---|---|---|---|"]
    for i in range(len(pe_["r"])):
        text.append(f"| {pe_['r'][i]:.3f} | {pe_['rho_gas'][i]:.4g} | {ps_['rho_gas'][i]:.4g} | {pe_['T_gas'][i]:.4g} | "
                    f"{ps_['T_gas'][i]:.4g} | {pe_['K'][i]:.4g} | {ps_['K'][i]:.4g} |")
    table_path = os.path.join(outdir, "comparison_table_enzo.md")
    with open(table_path, "w") as f:
        f.write("\n".join(text) + "\n")
    files["table"] = table_path
    write_power_csv(os.path.join(outdir, "power_spectrum_strata_enzo_ic.csv"), ps, s0)
    write_power_csv(os.path.join(outdir, "power_spectrum_enzo.csv"), pe, e0)
    return files


# --- command line -----------------------------------------------------------------------------------------
def capped_gas(data, cap):
    """A copy of `data` whose gas cells above overdensity `cap` (rho / <rho_gas>) hold cap x their share of the mean:
    the same rule on both codes, to see which densities a gas P(k) difference comes from."""
    out = type(data).__new__(type(data))
    out.__dict__.update(data.__dict__)
    out.gas_mass = np.minimum(data.gas_mass, cap * data.gas_mass / data.gas_delta)
    return out


def shrinking_centre(pos, start, radius, mass=None, min_members=20, factor=0.9):
    """The density peak near `start` (box units, periodic) by the shrinking sphere of Power et al. (2003): the
    centre of mass of the points within `radius` of the current centre, the sphere shrunk by `factor` each
    time, until fewer than `min_members` points remain inside. A FOF group's centre of mass misses its peak
    when the group is a merger or has a tail; this does not."""
    centre = np.mod(np.asarray(start, float), 1.0)
    weight = np.ones(len(pos)) if mass is None else np.asarray(mass, float)
    r = float(radius)
    while True:
        d = pos - centre
        d -= np.rint(d)
        inside = (d**2).sum(axis=1) < r * r
        if inside.sum() < min_members:
            return centre
        w = weight[inside]
        centre = np.mod(centre + (d[inside] * w[:, None]).sum(axis=0) / w.sum(), 1.0)
        r *= factor


def knn_overdensity(pos, k=16):
    """Each point's number overdensity from its k nearest neighbours (periodic unit box): k / (4/3 pi r_k^3)
    over the mean number density, r_k the distance to the k-th neighbour (the point itself not counted)."""
    p = np.mod(np.asarray(pos, float), 1.0)
    p[p >= 1.0] = 0.0
    r, _ = cKDTree(p, boxsize=1.0).query(p, k=k + 1)
    return k / (4.0 / 3.0 * np.pi * r[:, -1] ** 3) / len(p)


def dense_gas(strata, enzo, caps=(3000.0, 1000.0, 300.0), thresholds=(100.0, 1000.0), radii=(0.05, 0.1, 0.2, 0.4),
              haloes=10, knn_thresholds=(1e3, 3e3, 1e4, 3e4)):
    """Where a gas P(k) difference between two z = 0 outputs sits (Markdown lines): the gas P(k) ratio up to the
    root Nyquist with the gas capped at each overdensity (capped_gas); the gas mass fraction above each threshold
    by the level of its leaf cells; the fraction of the dark-matter particles above each kNN overdensity
    (knn_overdensity, 16 neighbours; no centre needed); the gas and dark-matter mass within each comoving radius
    [Mpc/h] of the density peaks (shrinking_centre from the FOF centre of mass, 0.3 Mpc/h) of each output's
    `haloes` most massive FOF haloes (b = 0.2)."""
    lines = ["| gas capped at delta | gas P(k) Strata/ENZO, k <= root Nyquist | at k = 1.96 h/Mpc |", "|---|---|---|"]
    for cap in (None,) + tuple(caps):
        ps, pe = (power_spectra(capped_gas(d, cap) if cap else d) for d in (strata, enzo))
        k, ratio = ps["k_centre"], ps["P_gas"] / pe["P_gas"]
        nyquist = np.pi * float(strata.root_dims[0]) / strata.box
        keep = (k <= nyquist * 1.0001) & np.isfinite(ratio)
        lines.append(f"| {'none' if cap is None else f'{cap:g}'} | {ratio[keep].min():.3f}-{ratio[keep].max():.3f} | "
                     f"{np.interp(1.963, k, ratio):.3f} |")
    lines += ["", "| output | level | leaf cells | " + " | ".join(f"gas mass fraction, delta > {t:g}" for t in thresholds)
              + " |", "|---|---|---|" + "---|" * len(thresholds)]
    for d in (strata, enzo):
        root = float(d.root_dims[0]) if hasattr(d, "root_dims") else round(1.0 / float(d.gas_dx.max()))
        level = np.rint(np.log2(1.0 / (d.gas_dx[:, 0] * root))).astype(int)
        total = float(d.gas_mass.sum())
        for l in range(int(level.max()) + 1):
            pick = level == l
            lines.append(f"| {d.source} | {l} | {int(pick.sum())} | " + " | ".join(
                f"{d.gas_mass[pick & (d.gas_delta > t)].sum() / total:.4f}" for t in thresholds) + " |")
        lines.append(f"| {d.source} | all | {d.gas_mass.size} | " + " | ".join(
            f"{d.gas_mass[d.gas_delta > t].sum() / total:.4f}" for t in thresholds) + " |")
    lines += ["", "Dark-matter particles above a kNN overdensity (16 neighbours), fraction of all:", "",
              "| output | " + " | ".join(f"delta_knn > {t:g}" for t in knn_thresholds) + " |",
              "|---|" + "---|" * len(knn_thresholds)]
    for d in (strata, enzo):
        delta = knn_overdensity(d.dm_pos)
        lines.append(f"| {d.source} | " + " | ".join(f"{np.mean(delta > t):.4f}" for t in knn_thresholds) + " |")
    lines += ["", f"Mass within r [comoving Mpc/h] of the density peaks of the {haloes} most massive haloes (box mass 1):",
              "", f"| output | " + " | ".join(f"gas, r < {r:g} | DM, r < {r:g}" for r in radii) + " |",
              "|---|" + "---|---|" * len(radii)]
    for d in (strata, enzo):
        halos, _ = halos_of(d)
        centres = [shrinking_centre(d.dm_pos, c, 0.3 / d.box, d.dm_mass) for c in halos["centre"][:haloes]]
        cells = []
        for r in radii:
            gas = dm = 0.0
            for centre in centres:
                for pos, mass, kind in ((d.gas_pos, d.gas_mass, "gas"), (d.dm_pos, d.dm_mass, "dm")):
                    x = pos - centre
                    x -= np.rint(x)
                    m = float(mass[np.sqrt((x**2).sum(axis=1)) * d.box < r].sum())
                    if kind == "gas":
                        gas += m
                    else:
                        dm += m
            cells += [f"{gas:.5f}", f"{dm:.5f}"]
        lines.append(f"| {d.source} | " + " | ".join(cells) + " |")
    return lines


def _ngp_delta_k(pos, mass, n):
    """FFT of the overdensity of `mass` at `pos` (box units) assigned to the nearest of n^3 cells ([z][y][x])."""
    idx = np.floor(np.mod(pos, 1.0) * n).astype(np.int64) % n
    rho = np.bincount((idx[:, 2] * n + idx[:, 1]) * n + idx[:, 0], weights=mass, minlength=n**3).reshape(n, n, n)
    return np.fft.fftn(rho / rho.mean() - 1.0)


def linear_growth(a, omega_m, omega_l):
    """Linear growth factor D(a) of a flat LCDM model (Heath 1977), D = a in the matter era."""
    e = lambda x: np.sqrt(omega_m / x**3 + omega_l)
    return 2.5 * omega_m * e(a) * quad(lambda x: 1.0 / (x * e(x)) ** 3, 0.0, a)[0]


def ic_growth(ic_dir, outputs, initial_redshift, bins=(1, 2, 3, 4, 6, 8)):
    """How much each output's gas and dark matter grew from ENZO-format initial conditions (Markdown lines).
    The initial fields: GridDensity (the gas, cell values) and ParticlePositions (CIC on the same grid); each
    output's gas (leaf-cell masses, nearest grid point) and particles (CIC) on that grid. Per shell of integer
    wave number |m| (k = 2 pi |m| / box), the growth of each component is the projection of its output modes
    on its own initial modes, Re sum(d d_i*) / sum|d_i|^2, given over the linear D(a)/D(a_i); the last column
    is gas growth / dark-matter growth (1 in linear theory: both start in the same growing mode, and pressure
    is negligible on these scales). `outputs`: paths, or data sets as load() returns them."""
    with h5py.File(os.path.join(ic_dir, "GridDensity"), "r") as f:
        grid = np.asarray(f["GridDensity"], dtype=float).reshape(f["GridDensity"].shape[-3:])  # [z][y][x]
    with h5py.File(os.path.join(ic_dir, "ParticlePositions"), "r") as f:
        pos0 = np.asarray(f["ParticlePositions"], dtype=float).T
    n = grid.shape[0]
    gas0 = np.fft.fftn(grid / grid.mean() - 1.0)
    rho = cic_deposit(np.mod(pos0 - 0.5 / n, 1.0), np.ones(len(pos0)), n)  # nodes at cell centres
    dm0 = np.fft.fftn(rho / rho.mean() - 1.0)
    m = mode_numbers(n)
    kz, ky, kx = np.meshgrid(m, m, m, indexing="ij")
    shell = np.rint(np.sqrt(kx**2 + ky**2 + kz**2)).astype(int)
    lines = ["| output | z | k [h/Mpc] | gas growth / (D/D_i) | DM growth / (D/D_i) | gas / DM growth |", "|---|---|---|---|---|---|"]
    for path in outputs:
        d = load(path) if isinstance(path, str) else path
        a, ai = 1.0 / (1.0 + d.redshift), 1.0 / (1.0 + initial_redshift)
        growth = linear_growth(a, d.omega_matter, d.omega_lambda) / linear_growth(ai, d.omega_matter, d.omega_lambda)
        gas = _ngp_delta_k(d.gas_pos, d.gas_mass, n)
        rho = cic_deposit(np.mod(d.dm_pos - 0.5 / n, 1.0), d.dm_mass, n)
        dm = np.fft.fftn(rho / rho.mean() - 1.0)
        for b in bins:
            pick = shell == b
            g = np.real((gas[pick] * np.conj(gas0[pick])).sum()) / (np.abs(gas0[pick]) ** 2).sum()
            c = np.real((dm[pick] * np.conj(dm0[pick])).sum()) / (np.abs(dm0[pick]) ** 2).sum()
            name = os.path.basename(path) if isinstance(path, str) else ""
            lines.append(f"| {d.source} {name} | {d.redshift:.2f} | {2 * np.pi * b / d.box:.3f} | "
                         f"{g / growth:.4f} | {c / growth:.4f} | {g / c:.4f} |")
    return lines


def latest_snapshot(outdir):
    if not os.path.isdir(outdir):
        raise CosmologyError(f"{outdir}: no such directory")
    snaps = sorted(glob.glob(os.path.join(outdir, "snapshot_[0-9]*.h5")))
    if not snaps:
        raise CosmologyError(f"{outdir}: no snapshot_NNNN.h5 files")
    return snaps[-1]


def main(argv=None):
    parser = argparse.ArgumentParser(prog="cosmology.py", description=__doc__.split("\n\n")[0],
                                     epilog="See the module docstring (pydoc tools/cosmology.py) for the conventions.")
    sub = parser.add_subparsers(dest="command", required=True)

    def add(name, help_text, many=False):
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument("snapshot", nargs="+" if many else None, help="Strata (or GADGET HDF5) snapshot" +
                       ("s" if many else ""))
        p.add_argument("-o", "--output", required=True, help="output PNG")
        return p

    p = add("project", "projected gas density (column / mean) or mass-weighted temperature, log colour scale")
    p.add_argument("--field", choices=("density", "temperature"), default="density")
    p.add_argument("--axis", choices=("x", "y", "z"), default="z")
    p = add("power", "gas, dark-matter and total-matter P(k) (CIC, window divided out, bins of k_f)")
    p.add_argument("--csv", help="also write the spectra to this CSV")
    p.add_argument("--grid", type=int, default=64, help="FFT grid per axis (default 64, even)")
    p.add_argument("--reference", help="folder with GADGET powerspec_z*.csv files to overplot (matching z)")
    p = add("phase", "gas-mass-weighted log10(rho/<rho_gas>) x log10(T/K) distribution, 0.1-dex cells")
    p.add_argument("--csv", help="also write the non-empty cells to this CSV")
    p = add("halos", "friends-of-friends halos of the dark matter and the cumulative mass function n(>M)")
    p.add_argument("--csv", help="also write the halo catalogue to this CSV")
    p.add_argument("--linking", type=float, default=0.2, help="b in units of the mean interparticle spacing")
    add("profile", "radial gas/DM density and gas temperature about the most massive FOF halo")
    p = add("history", "mass-weighted mean and median gas temperature against redshift", many=True)
    p.add_argument("--csv", help="also write the table to this CSV")
    p.add_argument("--reference", help="folder with GADGET's gas_temperature_vs_z.csv to overplot")
    p = sub.add_parser("compare-sph", help="figures and table comparing with the GADGET-4 SPH reference",
                       description="figures and comparison_table.md against the GADGET-4 lcdm_gas reference")
    p.add_argument("snapshot", help="Strata snapshot at z = 0")
    p.add_argument("others", nargs="*", help="further Strata snapshots for the temperature history")
    p.add_argument("--reference", required=True, help="the reference folder (shared/reference/sph/lcdm_gas)")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--linking", type=float, default=0.2)
    p = sub.add_parser("compare-enzo", help="figures and table comparing Strata with ENZO from the same ICs",
                       description="figures and comparison_table_enzo.md: Strata snapshots against ENZO outputs "
                                   "(the parameter file of each, e.g. RD0003/RD0003) at the same redshifts")
    p.add_argument("--strata", nargs="+", required=True, help="Strata snapshots (z = 0 and the history)")
    p.add_argument("--enzo", nargs="+", required=True, help="ENZO outputs at the same redshifts")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--linking", type=float, default=0.2)
    p.add_argument("--strata-time", type=float, help="Strata's wall time on 2 ranks [s], for the table")
    p.add_argument("--enzo-time", type=float, help="ENZO's wall time on 2 ranks [s], for the table")
    p = sub.add_parser("refinement", help="ENZO's mass criteria applied to every level of a snapshot: flagged cells "
                       "against the cells the next level covers", description="for each Strata snapshot or ENZO output "
                       "(its parameter file), the cells each level flags by ENZO's gas and dark-matter mass criteria "
                       "and how the next level covers them (refinement_census), as a Markdown table")
    p.add_argument("snapshot", nargs="+")
    p.add_argument("--overdensity", type=float, default=8.0, help="MinimumOverDensityForRefinement (both species)")
    p.add_argument("--buffer", type=int, default=1, help="NumberOfBufferZones")
    p.add_argument("--edge", type=int, default=4, help="the distance from a level's edge the last column counts")
    p = sub.add_parser("dense-gas", help="where a gas P(k) difference sits: P(k) with the gas capped, dense gas by "
                       "level, dense dark matter (kNN), gas and DM about the haloes' density peaks",
                       description="Markdown tables (dense_gas) for a Strata "
                       "snapshot against an ENZO output (its parameter file) at the same redshift")
    p.add_argument("strata")
    p.add_argument("enzo")
    p = sub.add_parser("ic-growth", help="growth of the gas and dark matter of outputs from ENZO-format initial "
                       "conditions, per wave-number shell, against linear theory", description="Markdown table (ic_growth)")
    p.add_argument("ic_dir", help="the directory of GridDensity and ParticlePositions")
    p.add_argument("outputs", nargs="+", help="Strata snapshots or ENZO outputs (their parameter files)")
    p.add_argument("--initial-redshift", type=float, required=True, help="the redshift of the initial conditions")
    p = sub.add_parser("mainjob", help="OUTDIR/projection.png and OUTDIR/power_spectrum.png from the last snapshot",
                       description="from the last snapshot_NNNN.h5 in OUTDIR, write projection.png and "
                                   "power_spectrum.png there")
    p.add_argument("outdir")
    args = parser.parse_args(argv)
    try:
        return run(args)
    except CosmologyError as err:
        print(f"cosmology.py: {err}", file=sys.stderr)
        return 2


def run(args):
    c = args.command
    if c == "project":
        png, image = plot_projection(args.snapshot, args.output, args.field, args.axis)
        print(f"{png}: {image.shape[1]} x {image.shape[0]} pixels, range {np.nanmin(image):.4g} .. {np.nanmax(image):.4g}")
    elif c == "power":
        if args.grid < 4 or args.grid % 2:
            raise CosmologyError(f"--grid must be an even number >= 4 (got {args.grid})")
        data = load(args.snapshot)
        spec = power_spectra(data, args.grid)
        ref = None
        if args.reference:
            if not os.path.isdir(args.reference):
                raise CosmologyError(f"{args.reference}: no such directory")
            ref = reference_file(args.reference, "powerspec_z{z}.csv", data.redshift)
            if ref is None:
                print(f"cosmology.py: {args.reference}: no powerspec_z*.csv near z = {data.redshift:.3g}; not overplotted",
                      file=sys.stderr)
        plot_power(spec, data, args.output, ref)
        if args.csv:
            write_power_csv(args.csv, spec, data)
        i = int(np.argmin(np.abs(spec["k_centre"] - 0.5)))
        print(f"{args.output}: P_dm, P_gas at k = {spec['k_centre'][i]:.4g} h/Mpc: {spec['P_dm'][i]:.4g}, "
              f"{spec['P_gas'][i]:.4g} (Mpc/h)^3")
    elif c == "phase":
        data = load(args.snapshot)
        _, (hist, de, te, outside) = plot_phase(data, args.output)
        if args.csv:
            write_phase_csv(args.csv, hist, de, te, outside, data)
        print(f"{args.output}: {np.count_nonzero(hist)} cells, mass outside the grid {outside:.3g}")
    elif c == "halos":
        data = load(args.snapshot)
        halos, _ = halos_of(data, args.linking)
        plot_halos(halos, data, args.output)
        if args.csv:
            write_halo_csv(args.csv, halos, data)
        top = f", most massive {halos['mass_msun_h'][0]:.4g} Msun/h ({halos['n'][0]} particles)" if len(halos["n"]) else ""
        print(f"{args.output}: {len(halos['n'])} FOF halos with >= {MIN_HALO} particles{top}")
    elif c == "profile":
        data = load(args.snapshot)
        halos, _ = halos_of(data)
        if not len(halos["n"]):
            raise CosmologyError(f"{args.snapshot}: no FOF halo with >= {MIN_HALO} particles")
        prof = radial_profiles(data, halos["centre"][0])
        plot_profile(prof, data, halos["mass_msun_h"][0], args.output)
        print(f"{args.output}: centre {np.round(halos['centre'][0] * data.box, 4)} Mpc/h")
    elif c == "history":
        rows = history_rows(args.snapshot)
        gadget = read_gadget_history(args.reference) if args.reference else None
        plot_history(rows, args.output, gadget)
        if args.csv:
            np.savetxt(args.csv, rows, delimiter=",", fmt="%.6e",
                       header="z,a,T_mw_mean_K,T_median_K,f_mass_delta_gt100")
        print(f"{args.output}: {len(rows)} snapshots")
    elif c == "compare-sph":
        files = compare_sph(args.snapshot, args.others, args.reference, args.output, args.linking)
        for path in files.values():
            print(path)
    elif c == "compare-enzo":
        files = compare_enzo(args.strata, args.enzo, args.output, args.linking, strata_time=args.strata_time,
                             enzo_time=args.enzo_time)
        for path in files.values():
            print(path)
    elif c == "refinement":
        for path in args.snapshot:
            data = load(path)
            print(f"{path} ({data.source}, z = {data.redshift:.3f})\n")
            print(census_table(refinement_census(data, args.overdensity, args.buffer, args.edge), data.source) + "\n")
    elif c == "ic-growth":
        print("\n".join(ic_growth(args.ic_dir, args.outputs, args.initial_redshift)))
    elif c == "dense-gas":
        print("\n".join(dense_gas(load(args.strata), load(args.enzo))))
    elif c == "mainjob":
        snap = latest_snapshot(args.outdir)
        data = load(snap)
        plot_projection(data, os.path.join(args.outdir, "projection.png"))
        print(os.path.join(args.outdir, "projection.png"))
        if getattr(data, "dimensionality", 3) == 3:
            plot_power(power_spectra(data), data, os.path.join(args.outdir, "power_spectrum.png"))
            print(os.path.join(args.outdir, "power_spectrum.png"))
        else:
            print(f"cosmology.py: {snap}: {data.dimensionality}D, no power spectrum", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
