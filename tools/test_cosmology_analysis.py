#!/usr/bin/python3
"""Validation of tools/cosmology.py's gas statistics on AMR snapshots against independent computations
(issue 18): run with Debian's /usr/bin/python3 tools/test_cosmology_analysis.py (ctest unit.cosmology_analysis).

- P(k): a synthetic AMR snapshot (16^3 root, two nested refined levels, finest 64^3 in the central region)
  of one continuous field: a large-scale part everywhere and, inside the finest region only, small-scale
  fluctuations that carry the power near and above the root Nyquist wave number. Every level holds the
  exact cell averages of the field (the finest cells' values, restricted). The reference is independent of
  the tool: the same field's finest cell averages on a uniform 64^3 grid, FFT'd with numpy and divided by
  the 64^3 cells' top hat. The tool's P_gas of the AMR snapshot must agree up to the root Nyquist; the
  previous correction (every mode divided by the root cell's window) is shown to miss there.
- Temperature statistics and the density PDF over leaf cells: a snapshot whose leaves hold values constant
  over each leaf, so that the same field on the uniform finest grid (each leaf's value copied into the fine
  cells it covers) has exactly the same mass- and volume-weighted statistics; computed here with numpy on
  the uniform array, and by the tool on a uniform snapshot of it.
- ENZO outputs (EnzoData, on ENZO's reference run when present): the leaves tile the box, the gas holds
  Omega_b/Omega_m and the particles Omega_CDM/Omega_m of the box's mass, and the temperature from GasEnergy
  agrees with ENZO's own Temperature field; ENZO's mass criteria applied by refinement_census to its own
  z = 0 output give its MinimumMassForRefinement and flag cells its hierarchy refines; match_halos pairs
  haloes by particle id.

Shared helpers (the Strata and ENZO snapshot writers) live here, not in tools/test_tools.py.
"""

import os
import shutil
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import h5py  # noqa: E402

import cosmology  # noqa: E402

COSMO = dict(omega_matter=0.3, omega_lambda=0.7, omega_baryon=0.04, hubble=0.7, box_size_mpc_h=50.0,
             mean_molecular_weight=0.6)
BOX_CM = 50.0 * cosmology.MPC_CM / 0.7
TIME_UNIT_S = 4e17
FB = 0.04 / 0.3


def restrict(fine, factor):
    """Block means of a cubic [z][y][x] array by `factor` per axis (exact averages of averages)."""
    n = fine.shape[0] // factor
    return fine.reshape(n, factor, n, factor, n, factor).mean(axis=(1, 3, 5))


def write_strata_amr(path, root, levels, density, energy, redshift=0.0):
    """A 3D cosmological format-v1 Strata snapshot on the unit cube (docs/output-format.md). `levels` lists
    per level its (lo, hi) inclusive boxes; density[L] and energy[L] are the full level-L arrays [z][y][x]
    (only the cells inside the boxes are stored)."""
    with h5py.File(path, "w") as f:
        attrs = dict(code="strata", format_version=1, time=1.0, cycle=1, scale_factor=1.0 / (1.0 + redshift),
                     redshift=redshift, dimensionality=3, gamma=5.0 / 3.0, problem="analysis_test", parameters="",
                     domain_lo=np.zeros(3), domain_hi=np.ones(3), root_dims=np.full(3, root, np.int64),
                     periodic=np.ones(3, np.int64), length_unit_cm=BOX_CM, mass_unit_g=1e48, time_unit_s=TIME_UNIT_S,
                     **COSMO)
        for key, value in attrs.items():
            f.attrs[key] = value
        group = f.create_group("levels")
        group.attrs["count"] = len(levels)
        group.attrs["refinement_ratio"] = 2
        for level, boxes in enumerate(levels):
            g = group.create_group(str(level))
            g.attrs["dx"] = np.full(3, 1.0 / (root * 2**level))
            boxes = np.asarray(boxes, np.int64).reshape(-1, 2, 3)
            g["boxes"] = boxes
            g["offsets"] = np.concatenate([[0], np.cumsum(np.prod(boxes[:, 1] - boxes[:, 0] + 1, axis=1))])
            rho, e = [], []
            for lo, hi in boxes:
                sl = tuple(slice(lo[a], hi[a] + 1) for a in (2, 1, 0))
                rho.append(density[level][sl].ravel())
                e.append(energy[level][sl].ravel())
            rho, e = np.concatenate(rho), np.concatenate(e)
            g["density"] = rho
            g["internal_energy"] = e
            g["pressure"] = (2.0 / 3.0) * rho * e
            for name in ("velocity_x", "velocity_y", "velocity_z"):
                g[name] = np.zeros_like(rho)
    return path


def energy_for(temperature, mu=0.6, gamma=5.0 / 3.0):
    """Code specific energy of a temperature in these snapshots' units (the inverse of cosmology.py's T)."""
    return temperature * cosmology.K_B / ((gamma - 1) * mu * cosmology.M_H * (BOX_CM / TIME_UNIT_S) ** 2)


def cosine_average(m, lo, hi):
    """Exact average of cos(2 pi m x) over [lo, hi]."""
    k = 2 * np.pi * m
    return (np.sin(k * hi) - np.sin(k * lo)) / (k * (hi - lo))


# The AMR layout of both tests: 16^3 root, level 1 over root cells 4..11, level 2 over level-1 cells 12..19
# (the central eighth of the box at 64^3).
ROOT, FINEST = 16, 64
LEVELS = [[((0, 0, 0), (15, 15, 15))], [((8, 8, 8), (23, 23, 23))], [((24, 24, 24), (39, 39, 39))]]
FINE_REGION = slice(24, 40)


def pk_field():
    """The finest (64^3) cell averages of the field of the P(k) test: a large-scale part (exact averages of
    cosines, m = 1 and 3) and small-scale fluctuations (Gaussian-filtered white noise, piecewise constant on
    the finest cells) inside the finest region only."""
    edges = np.arange(FINEST + 1) / FINEST
    cx = cosine_average(1, edges[:-1], edges[1:])
    cy = cosine_average(3, edges[:-1], edges[1:])
    large = 1.0 + 0.3 * cx[None, None, :] + 0.2 * cy[None, :, None] + 0.0 * edges[:-1, None, None]
    rng = np.random.default_rng(18)
    noise = rng.standard_normal((FINEST,) * 3)
    m = cosmology.mode_numbers(FINEST)
    mz, my, mx = np.meshgrid(m, m, m, indexing="ij")
    sigma = 1.5                                                   # finest cells
    smooth = np.real(np.fft.ifftn(np.fft.fftn(noise) * np.exp(-0.5 * (2 * np.pi * sigma / FINEST) ** 2
                                                             * (mx**2 + my**2 + mz**2))))
    small = np.zeros_like(large)
    region = (FINE_REGION,) * 3
    small[region] = 0.6 * smooth[region] / smooth[region].std()
    return FB * (large + small)


def reference_power(fine, box, bins, n=None):
    """P(k) of the finest cell averages averaged onto an n^3 grid (default: the finest grid itself), divided by
    the n^3 cells' top hat, in the tool's bins (round(|m|) = j): numpy only, not the tool's code."""
    if n is not None and n < fine.shape[0]:
        fine = restrict(fine, fine.shape[0] // n)
    n = fine.shape[0]
    delta_k = np.fft.fftn(fine / fine.mean() - 1.0) / n**3
    m = cosmology.mode_numbers(n)
    mz, my, mx = np.meshgrid(m, m, m, indexing="ij")
    window = np.sinc(mx / n) * np.sinc(my / n) * np.sinc(mz / n)
    power = box**3 * np.abs(delta_k / window) ** 2
    index = np.rint(np.sqrt(mx**2 + my**2 + mz**2)).astype(int)
    return np.array([power[index == j].mean() for j in range(1, bins + 1)])


class TempDir(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="strata_analysis_")

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def path(self, name):
        return os.path.join(self.dir, name)


class PowerSpectrumOfAmr(TempDir):
    def test_amr_gas_power_matches_the_uniform_finest_grid(self):
        """The refined region carries the small-scale power: the AMR snapshot's P_gas matches the independent
        uniform computation (the finest cells averaged onto the same analysis grid) to the root Nyquist wave
        number on a 64^3 analysis grid (root leaves 4
        analysis cells wide, level-1 leaves 2, level-2 leaves 1) and on a 32^3 one (2, 1 and 1/2), and the
        correction of every mode by the root cell's window (the estimator before issue 18) does not."""
        fine = pk_field()
        density = [restrict(fine, 4), restrict(fine, 2), fine]
        energy = [np.ones_like(d) for d in density]
        data = cosmology.load(write_strata_amr(self.path("amr.h5"), ROOT, LEVELS, density, energy))
        uniform = cosmology.load(write_strata_amr(self.path("uniform.h5"), FINEST, [[((0, 0, 0), (63, 63, 63))]],
                                                  [fine], [np.ones_like(fine)]))
        box, nyquist = 50.0, ROOT // 2
        print("\nk bin:                 " + " ".join(f"{j:6d}" for j in range(1, nyquist + 1)))
        for n, limit, old_limit in ((64, 0.10, 3.0), (32, 0.10, 1.5)):
            spec = cosmology.power_spectra(data, n)
            reference = reference_power(fine, box, nyquist, n)     # the uniform field on the same analysis grid
            ratio = spec["P_gas"][:nyquist] / reference
            # The previous estimator: the same raw modes, every one divided by the root cell's window.
            raw, _ = data.gas_delta_k(n)
            old = cosmology.bin_spectrum(box**3 * np.abs(raw / cosmology._spread_window(n // ROOT, n)) ** 2, n, box)
            old_ratio = old["P"][:nyquist] / reference
            print(f"n = {n}: AMR / uniform: " + " ".join(f"{r:6.3f}" for r in ratio))
            print(f"n = {n}: old / uniform: " + " ".join(f"{r:6.3f}" for r in old_ratio))
            # Measured: n = 64 within 7.8% (0.985 ... 1.078, the largest at the root Nyquist), n = 32 within
            # 7.2%; limit 10%. The residual: the images of the coarse leaves near their Nyquist.
            np.testing.assert_allclose(ratio, 1.0, atol=limit, err_msg=f"n = {n}")
            self.assertTrue(np.all(np.isnan(spec["P_gas"][nyquist:])))  # beyond the root Nyquist: images only
            # Measured: the old correction is 5.3x (n = 64) and 3.9x (n = 32) too high at the root Nyquist.
            self.assertGreater(old_ratio[-1], old_limit, f"n = {n}")
            # The uniform finest grid through the tool agrees with the independent computation to round-off
            # (one leaf size: a single window, exact).
            if n == 64:
                np.testing.assert_allclose(cosmology.power_spectra(uniform, n)["P_gas"][:nyquist] / reference, 1.0,
                                           rtol=1e-9)


def leaf_field():
    """Leaf values constant over each leaf (lognormal densities, temperatures rising with density plus
    scatter), and the same field injected onto the uniform finest grid. Returns (density levels, energy
    levels, fine density, fine temperature)."""
    rng = np.random.default_rng(7)
    rho_levels, t_levels = [], []
    for level in range(3):
        n = ROOT * 2**level
        rho = FB * np.exp(rng.normal(0.0, 1.5 + level, (n, n, n)))
        t = 1e4 * (rho / FB) ** (2.0 / 3.0) * np.exp(rng.normal(0.0, 0.5, (n, n, n)))
        rho_levels.append(rho)
        t_levels.append(t)
    fine_rho = np.kron(rho_levels[0], np.ones((4, 4, 4)))
    fine_t = np.kron(t_levels[0], np.ones((4, 4, 4)))
    c1 = slice(16, 48)                                  # level 1's region at 64^3 (level-1 cells 8..23)
    fine_rho[c1, c1, c1] = np.kron(rho_levels[1][8:24, 8:24, 8:24], np.ones((2, 2, 2)))
    fine_t[c1, c1, c1] = np.kron(t_levels[1][8:24, 8:24, 8:24], np.ones((2, 2, 2)))
    r = (FINE_REGION,) * 3
    fine_rho[r] = rho_levels[2][r]
    fine_t[r] = t_levels[2][r]
    return rho_levels, [energy_for(t) for t in t_levels], fine_rho, fine_t


def weighted_median(values, weights):
    order = np.argsort(values)
    c = np.cumsum(weights[order])
    return values[order][np.searchsorted(c, 0.5 * c[-1])]


class LeafStatistics(TempDir):
    def test_temperature_statistics_and_density_pdf_over_leaves(self):
        rho_levels, e_levels, fine_rho, fine_t = leaf_field()
        amr = cosmology.load(write_strata_amr(self.path("leaves.h5"), ROOT, LEVELS, rho_levels, e_levels))
        uniform = cosmology.load(write_strata_amr(self.path("leaves_uniform.h5"), FINEST,
                                                  [[((0, 0, 0), (63, 63, 63))]], [fine_rho], [energy_for(fine_t)]))
        # Independent: numpy on the uniform array (every fine cell the same volume).
        m = fine_rho.ravel()
        t = fine_t.ravel()
        delta = m / m.mean()
        expected = {"T_mean": (m * t).sum() / m.sum(), "T_median": weighted_median(t, m),
                    "f_delta_gt100": m[delta > 100].sum() / m.sum(),
                    "T_mean_delta_lt10": (m * t)[delta < 10].sum() / m[delta < 10].sum(), "max_delta": delta.max()}
        for data in (amr, uniform):
            stats = cosmology.temperature_stats(data)
            for key, value in expected.items():
                self.assertAlmostEqual(stats[key] / value, 1.0, places=9, msg=f"{data.path} {key}")
        print(f"\nleaf statistics: T_mean {expected['T_mean']:.4e} K, T_median {expected['T_median']:.4e} K, "
              f"f(delta > 100) {expected['f_delta_gt100']:.4f}: AMR leaves and the uniform grid agree to 1e-9")
        # The density PDF, mass- and volume-weighted.
        edges = np.linspace(-3, 5, 41)
        want_mass = np.histogram(np.log10(delta), edges, weights=m)[0] / m.sum()
        want_volume = np.histogram(np.log10(delta), edges)[0] / delta.size
        for data in (amr, uniform):
            pdf = cosmology.density_pdf(data, edges)
            np.testing.assert_allclose(pdf["mass"], want_mass, atol=1e-12)
            np.testing.assert_allclose(pdf["volume"], want_volume, atol=1e-12)
        # Counting leaves instead of weighting them by their volume would not do: the check has teeth.
        counted = np.histogram(np.log10(amr.gas_delta), edges)[0] / amr.gas_delta.size
        self.assertGreater(np.abs(counted - want_volume).max(), 0.01)


ENZO_RD = os.path.join(HERE, "..", "..", "shared", "reference", "enzo", "amr_cosmology", "RD0003", "RD0003")


# The reference run is an input from outside the checkout: its absence fails the test unless
# STRATA_ALLOW_MISSING_INPUTS=1 opts out, and the run then reports "not run" (exit status 77).
ENZO_PRESENT = os.path.exists(ENZO_RD)
MISSING_ALLOWED = os.environ.get("STRATA_ALLOW_MISSING_INPUTS") == "1"
NOT_RUN_STATUS = 77


class HaloCentresAndDensities(unittest.TestCase):
    """shrinking_centre and knn_overdensity against point sets whose answer is known by construction."""

    def test_shrinking_centre_finds_the_dense_clump_that_the_centre_of_mass_misses(self):
        rng = np.random.default_rng(7)
        def ball(n, centre, radius):
            v = rng.normal(size=(n, 3))
            v *= (radius * rng.random(n) ** (1 / 3) / np.linalg.norm(v, axis=1))[:, None]
            return np.mod(v + centre, 1.0)
        clump = np.array([0.02, 0.5, 0.5])       # next to the periodic face x = 0
        # The clump at the centre of a broad halo, and a diffuse tail (a merging group) 0.12 to one side.
        pos = np.vstack([ball(400, clump, 0.004), ball(3000, clump, 0.06), ball(2000, clump + [0.0, 0.12, 0.0], 0.1)])
        d = pos - pos[0]
        d -= np.rint(d)
        com = np.mod(pos[0] + d.mean(axis=0), 1.0)
        off = lambda c: np.linalg.norm((c - clump) - np.rint(c - clump))
        self.assertGreater(off(com), 0.02)       # the centre of mass lies outside the clump
        found = cosmology.shrinking_centre(pos, com, 0.1)
        self.assertLess(off(found), 0.002)       # half the clump's radius

    def test_knn_overdensity_of_a_uniform_sphere_in_a_uniform_background(self):
        rng = np.random.default_rng(11)
        background = rng.random((20000, 3))
        radius, inside = 0.1, 20000              # 20000 more points in a sphere of volume 4.19e-3
        v = rng.normal(size=(inside, 3))
        v *= (radius * rng.random(inside) ** (1 / 3) / np.linalg.norm(v, axis=1))[:, None]
        pos = np.vstack([background, v + 0.5])
        delta = cosmology.knn_overdensity(pos, k=16)
        n = len(pos)
        expect_in = (inside / (4 / 3 * np.pi * radius**3) + 20000) / n
        expect_out = 20000 / n
        r = np.linalg.norm(pos - 0.5, axis=1)
        # Poisson points: N V_k n is Gamma(16, 1), so the median of k/(N V_k) is 16/15.67 = 1.021 times the density.
        core = np.median(delta[r < 0.5 * radius]) / expect_in
        far = np.median(delta[r > 0.3]) / expect_out
        self.assertAlmostEqual(core, 1.021, delta=0.04)
        self.assertAlmostEqual(far, 1.021, delta=0.04)


class GrowthFromInitialConditions(TempDir):
    """linear_growth against an independent integration of the growth equation; ic_growth on an output that is
    its initial conditions grown by a known factor."""

    def test_linear_growth_matches_the_growth_equation(self):
        from scipy.integrate import solve_ivp
        om, ol = 0.3, 0.7
        def rhs(lna, y):                      # delta'' + (2 + dlnH/dlna) delta' = 1.5 Omega_m(a) delta, ' = d/dlna
            a = np.exp(lna)
            e2 = om / a**3 + ol
            return [y[1], -(2.0 - 1.5 * om / a**3 / e2) * y[1] + 1.5 * om / a**3 / e2 * y[0]]
        a0 = 1e-3
        sol = solve_ivp(rhs, (np.log(a0), 0.0), [a0, a0], rtol=1e-10, atol=1e-14)
        self.assertAlmostEqual(cosmology.linear_growth(1.0, om, ol) / cosmology.linear_growth(a0, om, ol),
                               sol.y[0, -1] / a0, delta=1e-4 * sol.y[0, -1] / a0)
        self.assertAlmostEqual(cosmology.linear_growth(0.25, 1.0, 0.0), 0.25, places=8)   # D = a without Lambda

    def test_ic_growth_of_initial_conditions_grown_by_a_known_factor(self):
        n, factor, rng = 16, 3.0, np.random.default_rng(5)
        delta = np.real(np.fft.ifftn(np.fft.fftn(rng.normal(size=(n, n, n))) *
                                     (np.abs(cosmology.mode_numbers(n)) <= 3)[None, None, :]))   # smooth
        delta -= delta.mean()
        delta *= 0.01 / delta.std()
        with h5py.File(self.path("GridDensity"), "w") as f:
            f["GridDensity"] = ((1.0 + delta) * 0.15)[None]                # [1][z][y][x]
        # Particles on the cell centres displaced along x by the Zel'dovich psi of a plane wave in x.
        x = (np.arange(n) + 0.5) / n
        zz, yy, xx = np.meshgrid(x, x, x, indexing="ij")
        psi = 1e-3 * np.sin(2 * np.pi * 2 * xx)
        pos = np.stack([xx + psi, yy, zz], axis=-1).reshape(-1, 3)
        with h5py.File(self.path("ParticlePositions"), "w") as f:
            f["ParticlePositions"] = np.mod(pos, 1.0).T
        cells = np.stack([xx, yy, zz], axis=-1).reshape(-1, 3)
        class Out:                                                           # the IC grown by `factor`
            source, redshift, omega_matter, omega_lambda, box = "test", 0.0, 1.0, 0.0, 10.0
        out = Out()
        out.gas_pos, out.gas_mass = cells, (1.0 + factor * delta).reshape(-1)
        out.dm_pos, out.dm_mass = np.mod(np.stack([xx + factor * psi, yy, zz], axis=-1).reshape(-1, 3), 1.0), np.ones(n**3)
        zi = 4.0                                                             # D/D_i = 5 (no Lambda)
        rows = [r.split("|")[1:-1] for r in cosmology.ic_growth(self.dir, [out], zi, bins=(1, 2, 3))[2:]]
        gas = [float(r[3]) * 5.0 for r in rows]
        dm = {round(float(r[2]), 3): float(r[4]) * 5.0 for r in rows}
        for g in gas:
            self.assertAlmostEqual(g, factor, delta=1e-3)                   # the projection is linear in delta
        self.assertAlmostEqual(dm[round(2 * np.pi * 2 / 10.0, 3)], factor, delta=0.01 * factor)  # the wave's shell


@unittest.skipUnless(ENZO_PRESENT or not MISSING_ALLOWED,
                     f"not run: ENZO's reference run {ENZO_RD} is absent (STRATA_ALLOW_MISSING_INPUTS=1)")
class EnzoOutput(unittest.TestCase):
    def test_leaves_masses_and_temperature(self):
        if not ENZO_PRESENT:
            raise AssertionError(f"ENZO's reference run {ENZO_RD} is absent (STRATA_ALLOW_MISSING_INPUTS=1 reports "
                                 "this test as not run)")
        data = cosmology.load(ENZO_RD)
        self.assertIsInstance(data, cosmology.EnzoData)
        self.assertAlmostEqual(data.gas_volume.sum(), 1.0, places=12)             # the leaves tile the box
        # Measured: gas 0.164474 (Omega_b/Omega_m = 0.164552: ENZO's run conserves mass to 5e-4), DM exact.
        self.assertAlmostEqual(data.gas_mass.sum() / (0.0441 / 0.268), 1.0, delta=1e-3)
        self.assertAlmostEqual(data.dm_mass.sum() / (0.2239 / 0.268), 1.0, delta=1e-12)
        self.assertEqual(len(data.dm_mass), 32768)
        # ENZO's Temperature field (its own constants, floored at 1 K) against T from GasEnergy and Mu, on
        # the leaves above 10 K; measured: median ratio 0.99945 (ENZO's rounded constants), limit 1e-3.
        directory = os.path.dirname(ENZO_RD)
        with h5py.File(os.path.join(directory, "RD0003.cpu0000"), "r") as f:
            grid = f["Grid00000001"]
            t_enzo = grid["Temperature"][...].ravel()
            e = grid["GasEnergy"][...].ravel()
        theirs = t_enzo[t_enzo > 10]
        ratio = np.median(theirs / ((data.gamma - 1) * data.mu * cosmology.M_H * e[t_enzo > 10] * data.velocity_unit**2
                                    / cosmology.K_B))
        print(f"\nENZO Temperature / T(GasEnergy, Mu): median {ratio:.6f}")
        self.assertAlmostEqual(ratio, 1.0, delta=1e-3)

    def test_refinement_census_reproduces_enzos_hierarchy(self):
        if not ENZO_PRESENT:
            raise AssertionError(f"ENZO's reference run {ENZO_RD} is absent")
        data = cosmology.load(ENZO_RD)
        # The thresholds are ENZO's own MinimumMassForRefinement (its parameter file, in its mass unit, the
        # box's matter): 8 Omega_b/Omega_m / 32^3 and 8 Omega_CDM/Omega_m / 32^3; the gas's to ENZO's 5e-4 mass drift.
        written = [float(v) for v in cosmology.EnzoData._parameters(ENZO_RD)["MinimumMassForRefinement"].split()[:2]]
        self.assertAlmostEqual(8 * data.gas_mass.sum() / 32**3 / written[0], 1.0, delta=1e-3)
        self.assertAlmostEqual(8 * data.dm_mass.sum() / 32**3 / written[1], 1.0, delta=1e-8)
        # ENZO's criteria applied to its own z = 0 output: its hierarchy (rebuilt at its last step) refines all but
        # 0.3, 3.1, 2.8, 1.8 and 0 % of the grown flags of levels 0-4 (measured); limit 5 %. The census with
        # overdensity 7 instead leaves up to 31 % unrefined (measured), so the limit tells the two apart.
        for overdensity, limit in ((8.0, 0.05), (7.0, None)):
            rows = cosmology.refinement_census(data, overdensity)
            self.assertEqual([r["cells"] for r in rows], [32768, 83440, 40208, 14608, 5552, 648])
            worst = max(r["flagged_uncovered"] / r["grown"] for r in rows[:-1] if r["grown"])
            print(f"\nENZO z = 0, overdensity {overdensity}: at most {worst:.4f} of a level's grown flags unrefined")
            if limit is None:
                self.assertGreater(worst, 0.2)
            else:
                self.assertLess(worst, limit)

    def test_match_halos(self):
        if not ENZO_PRESENT:
            raise AssertionError(f"ENZO's reference run {ENZO_RD} is absent")
        data = cosmology.load(ENZO_RD)
        # The same particles in another order: every halo is its own match.
        other = cosmology.Data()
        order = np.random.default_rng(3).permutation(data.dm_id.size)
        other.dm_pos, other.dm_mass, other.dm_id = data.dm_pos[order], data.dm_mass[order], data.dm_id[order]
        m = cosmology.match_halos(data, other)
        self.assertEqual(len(m["n"]), 51)
        np.testing.assert_array_equal(m["shared"], m["n"])
        np.testing.assert_array_equal(m["n_match"], m["n"])
        np.testing.assert_allclose(m["ratio"], 1.0, rtol=1e-12)
        # Half the particles of the most massive halo moved away: its match keeps the other half.
        members = np.flatnonzero(cosmology.fof(other.dm_pos, other.dm_mass)[1] == 0)
        other.dm_pos = other.dm_pos.copy()
        other.dm_pos[members[::2]] = np.mod(other.dm_pos[members[::2]] + 0.5, 1.0)
        m = cosmology.match_halos(data, other)
        self.assertLessEqual(m["shared"][0], (m["n"][0] + 1) // 2)
        self.assertLess(m["ratio"][0], 0.6)
        other.dm_id = other.dm_id + 1                                  # different particles: no match
        self.assertIsNone(cosmology.match_halos(data, other))


if __name__ == "__main__":
    result = unittest.main(verbosity=2, exit=False).result
    if not result.wasSuccessful():
        sys.exit(1)
    if result.skipped:
        for case, why in result.skipped:
            print(f"test_cosmology_analysis.py: NOT RUN {case.id()}: {why}", file=sys.stderr)
        sys.exit(NOT_RUN_STATUS)
