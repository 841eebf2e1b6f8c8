#!/usr/bin/python3
# Self-contained test of the Python tools: writes small format-v1 snapshots with h5py in a temporary folder and
# checks strata_snapshot.composite(), plot.py's PNGs (profile, slice with patch outlines, 3D slice), strata_yt and
# the cosmology statistics of cosmology.py (P(k), FOF, phase histogram, projection) against analytic answers and the
# GADGET-4 reference's own P(k) (shared/reference/sph/lcdm_gas; absent, it fails, or with
# STRATA_ALLOW_MISSING_INPUTS=1 the run reports "not run" through exit status 77).
"""Run as ``/usr/bin/python3 tools/test_tools.py`` (unittest; add -v for names). Takes well under a minute.

The snapshots hold density = 7 + x + 2y + 3z sampled at cell centres (a linear field, so every cell value
is also the cell average and any composite or projection has an analytic answer), pressure = 2 everywhere
and a passive scalar "tag" equal to the level number (so the finest data is recognisable).
"""

import contextlib
import io
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import h5py  # noqa: E402
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.image as mimage  # noqa: E402

import cosmology  # noqa: E402
import plot  # noqa: E402
from strata_snapshot import Snapshot  # noqa: E402

UNITS = {"length_unit_cm": 3.0e18, "mass_unit_g": 2.0e33, "time_unit_s": 5.0e13}
TIME = 0.375


def density_of(x, y, z):
    return 7.0 + x + 2.0 * y + 3.0 * z


def write_snapshot(path, lo, hi, root_dims, levels, ratio=2, periodic=(1, 1, 1), dimensionality=None):
    """A format-v1 snapshot. `levels` is a list of lists of (lo, hi) inclusive (i, j, k) boxes, level 0 first;
    level L has ratio**L times the root cells along each axis with more than one root cell."""
    lo, hi, root_dims = np.asarray(lo, float), np.asarray(hi, float), np.asarray(root_dims, np.int64)
    active = root_dims > 1
    if dimensionality is None:
        dimensionality = int(np.count_nonzero(active))
    with h5py.File(path, "w") as f:
        attrs = dict(code="strata", format_version=1, time=TIME, cycle=42, scale_factor=1.0, redshift=0.0,
                     dimensionality=dimensionality, gamma=5.0 / 3.0, problem="tooltest",
                     parameters='[problem]\nname = "tooltest"\n', domain_lo=lo, domain_hi=hi,
                     root_dims=root_dims, periodic=np.asarray(periodic, np.int64), **UNITS)
        for key, value in attrs.items():
            f.attrs[key] = value
        group = f.create_group("levels")
        group.attrs["count"] = len(levels)
        group.attrs["refinement_ratio"] = ratio
        for level, boxes in enumerate(levels):
            factor = np.where(active, ratio**level, 1)
            dx = (hi - lo) / (root_dims * factor)
            g = group.create_group(str(level))
            g.attrs["dx"] = dx
            boxes = np.asarray(boxes, np.int64).reshape(-1, 2, 3)
            sizes = np.prod(boxes[:, 1] - boxes[:, 0] + 1, axis=1)
            g["boxes"] = boxes
            g["offsets"] = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
            fields = {"density": [], "pressure": [], "tag": [], "velocity_x": [], "velocity_y": [], "velocity_z": [],
                      "internal_energy": []}
            for b_lo, b_hi in boxes:
                centres = [lo[a] + (np.arange(b_lo[a], b_hi[a] + 1) + 0.5) * dx[a] for a in range(3)]
                z, y, x = np.meshgrid(centres[2], centres[1], centres[0], indexing="ij")  # [k][j][i]
                rho = density_of(x, y, z)
                fields["density"].append(rho)
                fields["pressure"].append(np.full_like(rho, 2.0))
                fields["tag"].append(np.full_like(rho, float(level)))
                fields["velocity_x"].append(0.5 + 0.0 * x)
                fields["velocity_y"].append(-0.25 + 0.0 * x)
                fields["velocity_z"].append(0.0 * x)
                fields["internal_energy"].append(2.0 / (rho * (5.0 / 3.0 - 1.0)))
            for name, parts in fields.items():
                g[name] = np.concatenate([p.reshape(-1) for p in parts])
    return path


def code_density(value):
    return float(value.to("code_mass/code_length**3"))


def red_pixels(png, colour):
    """Pixels of a PNG within 0.08 of an RGB colour."""
    image = mimage.imread(png)[..., :3]
    return int(np.count_nonzero(np.all(np.abs(image - np.asarray(colour)) < 0.08, axis=-1)))


class TempDirCase(unittest.TestCase):
    """A temporary folder per test class (kept in $STRATA_TEST_KEEP if that is set): cls.dir, out(name)."""

    prefix = "strata_tools_"

    @classmethod
    def setUpClass(cls):
        cls.keep = os.environ.get("STRATA_TEST_KEEP")
        cls.dir = cls.keep or tempfile.mkdtemp(prefix=cls.prefix)
        os.makedirs(cls.dir, exist_ok=True)

    @classmethod
    def tearDownClass(cls):
        if not cls.keep:
            shutil.rmtree(cls.dir, ignore_errors=True)

    def out(self, name):
        return os.path.join(self.dir, name)


class SnapshotCase(TempDirCase):
    """Writes the test snapshots into the temporary folder."""

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        d = cls.dir
        # 1D: 32 root cells on [0, 1], a refined patch on [0.25, 0.5).
        cls.one = write_snapshot(os.path.join(d, "one_d.h5"), (0, 0, 0), (1, 1, 1), (32, 1, 1),
                                 [[((0, 0, 0), (31, 0, 0))], [((16, 0, 0), (31, 0, 0))]], periodic=(0, 1, 1))
        # 2D, one level of two patches on a 16 x 8 root over [0, 2] x [0, 1].
        cls.uniform = write_snapshot(os.path.join(d, "uniform_2d.h5"), (0, 0, 0), (2, 1, 1), (16, 8, 1),
                                     [[((0, 0, 0), (7, 7, 0)), ((8, 0, 0), (15, 7, 0))]])
        # 2D, three levels on a 16 x 16 root: level 1 covers [0.25, 0.75)^2 in two patches, level 2 [0.375, 0.625)^2
        # (straddling both level-1 patches, which yt.load_amr_grids alone mishandles).
        cls.amr2 = write_snapshot(os.path.join(d, "amr_2d.h5"), (0, 0, 0), (1, 1, 1), (16, 16, 1), [
            [((0, 0, 0), (7, 15, 0)), ((8, 0, 0), (15, 15, 0))],
            [((8, 8, 0), (15, 23, 0)), ((16, 8, 0), (23, 23, 0))],
            [((24, 24, 0), (39, 39, 0))],
        ], periodic=(1, 0, 1))
        # 3D, two levels on an 8^3 root over [-1, 1]^3: level 1 covers [-0.5, 0.5)^3 in two patches.
        cls.amr3 = write_snapshot(os.path.join(d, "amr_3d.h5"), (-1, -1, -1), (1, 1, 1), (8, 8, 8), [
            [((0, 0, 0), (7, 7, 7))],
            [((4, 4, 4), (7, 11, 11)), ((8, 4, 4), (11, 11, 11))],
        ])


class ToolsTest(SnapshotCase):
    # --- the shared reader -------------------------------------------------------------------
    def test_composite_uniform(self):
        with Snapshot(self.uniform) as snap:
            rho = snap.composite("density")
            self.assertEqual(rho.shape, (1, 8, 16))
            x, y, z = snap.cell_centres(0)
            np.testing.assert_allclose(rho[0], density_of(x[None, :], y[:, None], z[0]), rtol=1e-14)
            np.testing.assert_array_equal(snap.uniform("density"), rho)

    def test_composite_finest(self):
        with Snapshot(self.amr2) as snap:
            tag = snap.composite("tag")[0]
            rho = snap.composite("density")[0]
            self.assertEqual(tag.shape, (64, 64))
            expected = np.zeros((64, 64))
            expected[16:48, 16:48] = 1.0  # level 1: cells 8..23 of 32 -> 16..47 of 64
            expected[24:40, 24:40] = 2.0  # level 2: cells 24..39 of 64
            np.testing.assert_array_equal(tag, expected)
            x, y, z = snap.cell_centres(2)
            np.testing.assert_allclose(rho[24:40, 24:40], density_of(x[None, 24:40], y[24:40, None], z[0]),
                                       rtol=1e-14)
            # A level-0 cell injected into 4 x 4 fine cells: all equal its own centre value.
            np.testing.assert_allclose(rho[0:4, 0:4], density_of(1 / 32, 1 / 32, 0.5), rtol=1e-14)
            self.assertEqual(float(snap.composite("tag", max_level=1)[0].max()), 1.0)
        with Snapshot(self.amr3) as snap:
            tag = snap.composite("tag")
            self.assertEqual(tag.shape, (16, 16, 16))
            self.assertEqual(float(tag[4:12, 4:12, 4:12].min()), 1.0)
            self.assertEqual(float(tag.sum()), 8.0**3)
            image, extent = snap.slice("density", "y", 0.1)
            self.assertEqual(extent, [-1.0, 1.0, -1.0, 1.0])
            self.assertAlmostEqual(float(image[8, 8]), density_of(0.0625, 0.0625, 0.0625), places=12)

    def test_leaf_cells(self):
        """leaf_cells(): the uncovered cells tile the domain once (volumes sum to it), each with its own level's value."""
        for path, count, volume in ((self.amr2, 16 * 16 - 8 * 8 + 16 * 16 - 8 * 8 + 16 * 16, 1.0),
                                    (self.amr3, 8**3 - 4**3 + 8**3, 8.0), (self.one, 32 - 8 + 16, 1.0)):
            with Snapshot(path) as snap:
                leaves = snap.leaf_cells(["density", "tag"])
                self.assertEqual(leaves["density"].size, count, path)
                self.assertAlmostEqual(float(leaves["volume"].sum()), volume, places=12)
                np.testing.assert_array_equal(leaves["tag"], leaves["level"])
                c = leaves["centre"]
                np.testing.assert_allclose(leaves["density"], density_of(c[:, 0], c[:, 1], c[:, 2]), rtol=1e-14)

    # --- plot.py -------------------------------------------------------------------------------
    def run_plot(self, *argv):
        with contextlib.redirect_stdout(io.StringIO()):
            status = plot.main([str(a) for a in argv])
        self.assertEqual(status, 0, f"plot.py {' '.join(map(str, argv))}")
        png = argv[argv.index("-o") + 1]
        self.assertTrue(os.path.getsize(png) > 1000, png)
        with open(png, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        return png

    def test_plot_profile_1d(self):
        png = self.run_plot(self.one, "--field", "density", "--patches", "-o", self.out("plot_profile_1d.png"))
        self.assertGreater(mimage.imread(png).shape[1], 300)
        self.run_plot(self.one, "--field", "sound_speed", "-o", self.out("plot_profile_1d_cs.png"))

    def test_plot_slice_patches(self):
        plain = self.run_plot(self.amr2, "--field", "density", "-o", self.out("plot_amr2d.png"))
        outlined = self.run_plot(self.amr2, "--field", "density", "--patches", "-o", self.out("plot_amr2d_patches.png"))
        for level, colour in ((1, (1.0, 0.0, 0.0)), (2, (1.0, 0.647, 0.0))):
            self.assertEqual(plot.LEVEL_COLOURS[level], {1: "red", 2: "orange"}[level])
            self.assertGreater(red_pixels(outlined, colour), 50, f"level {level} outlines")
            self.assertLess(red_pixels(plain, colour), 5)
        self.run_plot(self.uniform, "--field", "pressure", "--patches", "-o", self.out("plot_uniform2d.png"))

    def test_plot_slice_3d(self):
        png = self.run_plot(self.amr3, "--normal", "x", "--position", "0.2", "--patches", "--log",
                            "-o", self.out("plot_amr3d_x.png"))
        self.assertGreater(red_pixels(png, (1.0, 0.0, 0.0)), 50)
        # A slice outside the refined region crosses no level-1 patch: no red outlines.
        png = self.run_plot(self.amr3, "--normal", "z", "--position", "-0.8", "--patches",
                            "-o", self.out("plot_amr3d_z.png"))
        self.assertLess(red_pixels(png, (1.0, 0.0, 0.0)), 5)


class YtTest(SnapshotCase):
    @classmethod
    def setUpClass(cls):
        import yt
        import strata_yt

        yt.set_log_level("error")
        cls.yt, cls.strata_yt = yt, strata_yt
        super().setUpClass()

    def check_values(self, ds, data):
        """Every cell of a yt data object: density is the linear field at its centre and tag its grid level."""
        rho = data["stream", "density"].to("code_mass/code_length**3").d
        x, y, z = (data["index", a].to("code_length").d for a in "xyz")
        self.assertGreater(rho.size, 0)
        np.testing.assert_allclose(rho, density_of(x, y, z), rtol=1e-12)
        np.testing.assert_array_equal(data["stream", "tag"].d, data["index", "grid_level"].d)

    def test_load_2d(self):
        ds = self.strata_yt.load(self.amr2)
        self.assertEqual(ds.dimensionality, 2)
        self.assertEqual(ds.index.num_grids, 5)
        self.assertEqual(ds.index.max_level, 2)
        self.assertEqual(list(ds.domain_dimensions), [16, 16, 1])
        self.assertEqual(tuple(ds.periodicity), (True, False, True))
        self.assertAlmostEqual(float(ds.current_time.to("s")), TIME * UNITS["time_unit_s"], delta=1e-3)
        self.assertAlmostEqual(float(ds.length_unit.to("cm")) / UNITS["length_unit_cm"], 1.0, places=12)
        self.assertAlmostEqual(float(ds.mass_unit.to("g")) / UNITS["mass_unit_g"], 1.0, places=12)
        velocity = UNITS["length_unit_cm"] / UNITS["time_unit_s"]
        self.assertAlmostEqual(float(ds.velocity_unit.to("cm/s")) / velocity, 1.0, places=12)
        self.assertEqual(ds.parameters["cycle"], 42)
        ad = ds.all_data()
        # Leaf cells only, so the volume is the domain's and the mean the analytic one (7 + 0.5 + 1 + 1.5).
        self.assertEqual(ad["index", "ones"].size, 16 * 16 - 8 * 8 + 16 * 16 - 8 * 8 + 16 * 16)
        self.assertAlmostEqual(float(ad["index", "cell_volume"].sum().to("code_length**3")), 1.0, places=12)
        mean = ad.mean(("stream", "density"), weight=("index", "cell_volume"))
        self.assertAlmostEqual(float(mean.to("code_mass/code_length**3")), 10.0, places=12)
        self.check_values(ds, ad)
        pressure = UNITS["mass_unit_g"] / (UNITS["length_unit_cm"] * UNITS["time_unit_s"] ** 2)
        np.testing.assert_allclose(ad["gas", "pressure"].to("dyne/cm**2").d, 2.0 * pressure, rtol=1e-12)
        np.testing.assert_allclose(ad["stream", "velocity_y"].to("code_length/code_time").d, -0.25, rtol=1e-12)
        cgs = UNITS["mass_unit_g"] / UNITS["length_unit_cm"] ** 3
        self.assertAlmostEqual(float(ad["gas", "density"].to("g/cm**3").max()) / cgs, 11.5 - 3 / 32,
                               places=10)
        sl = ds.slice("z", 0.5)
        self.check_values(ds, sl)
        self.assertEqual(float(sl["stream", "tag"].max()), 2.0)

    def test_load_uniform_and_1d(self):
        ds = self.strata_yt.load(self.uniform)
        self.assertEqual((ds.index.num_grids, ds.index.max_level, ds.dimensionality), (2, 0, 2))
        ad = ds.all_data()
        self.check_values(ds, ad)
        self.assertAlmostEqual(code_density(ad.mean(("stream", "density"), weight=("index", "cell_volume"))),
                               7 + 1 + 1 + 1.5, places=12)
        ds = self.strata_yt.load(self.one)
        self.assertEqual((ds.index.num_grids, ds.index.max_level, ds.dimensionality), (2, 1, 1))
        ad = ds.all_data()
        self.check_values(ds, ad)
        self.assertEqual(ad["index", "ones"].size, 32 - 8 + 16)
        self.assertAlmostEqual(code_density(ad.mean(("stream", "density"), weight=("index", "cell_volume"))), 10.0,
                               places=12)

    def test_load_3d(self):
        ds = self.strata_yt.load(self.amr3)
        self.assertEqual((ds.index.num_grids, ds.index.max_level, ds.dimensionality), (3, 1, 3))
        ad = ds.all_data()
        self.assertEqual(ad["index", "ones"].size, 8**3 - 4**3 + 8**3)
        self.check_values(ds, ad)
        self.assertAlmostEqual(code_density(ad.mean(("stream", "density"), weight=("index", "cell_volume"))), 7.0,
                               places=12)
        self.check_values(ds, ds.slice("x", 0.1))
        # Projection along z of 7 + x + 2y + 3z over [-1, 1]: 2 (7 + x + 2y); its mean over the image is 14.
        proj = ds.proj(("stream", "density"), "z")
        frb = proj.to_frb((2.0, "code_length"), 256, center=[0.0, 0.0, 0.0])
        column = frb["stream", "density"].to("code_mass/code_length**2").d
        self.assertAlmostEqual(float(column.mean()), 14.0, places=10)
        # A pixel's column crosses level 0 for |z| > 0.5 and level 1 inside (x, y in [-0.5, 0.5)): each part
        # is 7 + x_c + 2 y_c at that level's cell centre (the 3z terms cancel), so the two are summed.
        row, col = 128 + 10, 128 + 20
        x, y = -1 + (col + 0.5) / 128, -1 + (row + 0.5) / 128
        expected = sum(7 + (np.floor(x * n) + 0.5) / n + 2 * (np.floor(y * n) + 0.5) / n for n in (4, 8))
        self.assertAlmostEqual(float(column[row, col]), expected, places=10)
        weighted = ds.proj(("stream", "density"), "z", weight_field=("index", "ones"))
        value = weighted.to_frb((2.0, "code_length"), 64)["stream", "density"]
        self.assertAlmostEqual(code_density(value.mean()), 7.0, places=10)

    def test_plots(self):
        yt = self.yt
        ds = self.strata_yt.load(self.amr3)
        slc = yt.SlicePlot(ds, "z", ("stream", "density"))
        slc.annotate_grids()
        png = slc.save(self.out("yt_slice_3d.png"))[0]
        self.assertGreater(os.path.getsize(png), 1000)
        prj = yt.ProjectionPlot(ds, "x", ("stream", "density"))
        png = prj.save(self.out("yt_projection_3d.png"))[0]
        self.assertGreater(os.path.getsize(png), 1000)
        ds = self.strata_yt.load(self.amr2)
        png = yt.SlicePlot(ds, "z", ("gas", "density")).annotate_grids().save(self.out("yt_slice_2d.png"))[0]
        self.assertGreater(os.path.getsize(png), 1000)

    def test_command_line(self):
        tool = os.path.join(HERE, "strata_yt.py")
        out = self.out("yt_cli_slice.png")
        done = subprocess.run([sys.executable, tool, self.amr2, "--slice", "z", "--field", "density", "--grids",
                               "-o", out], capture_output=True, text=True, timeout=120)
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertTrue(os.path.getsize(out) > 1000)
        for argv, name in (([self.amr3, "--projection", "y", "--field", "pressure", "--weight", "density"],
                            "yt_cli_projection.png"),
                           ([self.one, "--line", "x", "--field", "density"], "yt_cli_line.png")):
            with contextlib.redirect_stdout(io.StringIO()):
                self.assertEqual(self.strata_yt.main(argv + ["-o", self.out(name)]), 0)
            self.assertTrue(os.path.getsize(self.out(name)) > 1000)
        with contextlib.redirect_stdout(io.StringIO()) as text:
            self.assertEqual(self.strata_yt.main([self.amr3]), 0)
        self.assertIn("3 grids", text.getvalue())
        with contextlib.redirect_stderr(io.StringIO()) as text:
            self.assertEqual(self.strata_yt.main([self.one, "--slice", "z"]), 2)
            self.assertEqual(self.strata_yt.main([self.amr3, "--slice", "z", "--field", "nonsense"]), 2)
        self.assertIn("no field", text.getvalue())
        with contextlib.redirect_stdout(io.StringIO()) as text, self.assertRaises(SystemExit):
            self.strata_yt.main(["--help"])
        self.assertIn("--projection", text.getvalue())


# --- cosmology.py ------------------------------------------------------------------------------------------
REFERENCE = os.environ.get("STRATA_SPH_REFERENCE", "/work/shared/reference/sph/lcdm_gas")
COSMO = dict(omega_matter=0.3, omega_lambda=0.7, omega_baryon=0.04, hubble=0.7, box_size_mpc_h=50.0,
             mean_molecular_weight=0.6)
BOX_CM = 50.0 * cosmology.MPC_CM / 0.7


def write_cosmo_snapshot(path, root, levels, density, energy=None, particles=None, redshift=0.0, mass_unit_g=1e48,
                         time_unit_s=4e17, gas=True):
    """A 3D cosmological format-v1 snapshot on the unit cube with `root`^3 root cells. `levels` lists the
    (lo, hi) boxes of each level (level 0 first; refinement ratio 2); density(lo, hi) and energy(lo, hi)
    give the cell averages of a cell with corners lo, hi (arrays [..., 3]); particles: dict of arrays.
    gas=False writes what a particles-only run (hydro.enabled = false) writes: no gas datasets."""
    with h5py.File(path, "w") as f:
        attrs = dict(code="strata", format_version=1, time=1.0, cycle=7, scale_factor=1.0 / (1.0 + redshift),
                     redshift=redshift, dimensionality=3, gamma=5.0 / 3.0, problem="cosmotest",
                     parameters="", domain_lo=np.zeros(3), domain_hi=np.ones(3),
                     root_dims=np.full(3, root, np.int64), periodic=np.ones(3, np.int64),
                     length_unit_cm=BOX_CM, mass_unit_g=mass_unit_g, time_unit_s=time_unit_s, **COSMO)
        for key, value in attrs.items():
            f.attrs[key] = value
        group = f.create_group("levels")
        group.attrs["count"] = len(levels)
        group.attrs["refinement_ratio"] = 2
        for level, boxes in enumerate(levels):
            dx = 1.0 / (root * 2**level)
            g = group.create_group(str(level))
            g.attrs["dx"] = np.full(3, dx)
            boxes = np.asarray(boxes, np.int64).reshape(-1, 2, 3)
            g["boxes"] = boxes
            g["offsets"] = np.concatenate([[0], np.cumsum(np.prod(boxes[:, 1] - boxes[:, 0] + 1, axis=1))])
            if not gas:
                g["potential"] = np.zeros(int(g["offsets"][-1]))
                continue
            rho, e = [], []
            for b_lo, b_hi in boxes:
                k, j, i = np.meshgrid(*[np.arange(b_lo[a], b_hi[a] + 1) for a in (2, 1, 0)], indexing="ij")
                lo = np.stack([i, j, k], axis=-1) * dx
                rho.append(density(lo, lo + dx).ravel())
                e.append((np.ones_like(rho[-1]) if energy is None else energy(lo, lo + dx)).ravel())
            rho, e = np.concatenate(rho), np.concatenate(e)
            g["density"] = rho
            g["internal_energy"] = e
            g["pressure"] = (2.0 / 3.0) * rho * e
            for name in ("velocity_x", "velocity_y", "velocity_z"):
                g[name] = np.zeros_like(rho)
        if particles is not None:
            p = f.create_group("particles")
            n = len(particles["mass"])
            p["id"] = np.arange(n, dtype=np.int64)
            p["mass"] = np.asarray(particles["mass"], float)
            p["position"] = np.asarray(particles["position"], float)
            p["velocity"] = np.zeros((n, 3))
    return path


def sine_average(m, amplitude, mean):
    """Exact cell average of mean (1 + amplitude cos(2 pi m x)) over [lo, hi] (x component)."""
    def density(lo, hi):
        k = 2 * np.pi * m
        return mean * (1 + amplitude * (np.sin(k * hi[..., 0]) - np.sin(k * lo[..., 0])) / (k * (hi[..., 0] - lo[..., 0])))
    return density


def energy_for(temperature, mu=0.6, gamma=5.0 / 3.0, time_unit_s=4e17):
    """Code specific energy of a temperature (the inverse of cosmology.py's T)."""
    return temperature * cosmology.K_B / ((gamma - 1) * mu * cosmology.M_H * (BOX_CM / time_unit_s) ** 2)


def whole(root):
    return [((0, 0, 0), (root - 1,) * 3)]


class CosmologyTest(TempDirCase):
    prefix = "strata_cosmo_"

    def cli(self, *argv):
        with contextlib.redirect_stdout(io.StringIO()) as text:
            status = cosmology.main([str(a) for a in argv])
        self.assertEqual(status, 0, " ".join(map(str, argv)))
        png = argv[argv.index("-o") + 1] if "-o" in argv else None
        if png and png.endswith(".png"):
            with open(png, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        return text.getvalue()

    def test_power_grid_sine(self):
        """A sinusoid stored as exact cell averages: its power is recovered in bin m with the window of the
        cell average divided out (root = N, root = N/2 and an AMR root + finer patch); every other bin is empty."""
        fb = 0.04 / 0.3
        box3 = 50.0**3
        for root, m, levels, name in ((64, 5, [whole(64)], "sine64"), (32, 12, [whole(32)], "sine32"),
                                      (64, 7, [whole(64), [((0, 0, 0), (63, 63, 63))]], "sine64amr")):
            path = write_cosmo_snapshot(self.out(f"{name}.h5"), root, levels, sine_average(m, 0.3, fb))
            data = cosmology.load(path)
            spec = cosmology.power_spectra(data, 64)
            expected = 2 * box3 * 0.15**2 / spec["n_modes"][m - 1]      # two modes (+-m) of amplitude A/2
            self.assertAlmostEqual(spec["P_gas"][m - 1] / expected, 1.0, places=10, msg=name)
            others = np.delete(spec["P_gas"], m - 1)
            self.assertEqual(int(np.count_nonzero(np.isfinite(others))), root // 2 - 1, name)  # NaN beyond root k_Ny
            self.assertLess(float(np.nanmax(others)), 1e-20 * expected, name)
            self.assertTrue(np.all(np.isnan(spec["P_dm"])))
            np.testing.assert_allclose(spec["P_total"], spec["P_gas"], rtol=1e-12)
            # The window matters: without it the amplitude is short by the cell-average factor.
            delta_k, window = data.gas_delta_k(64)
            raw = box3 * abs(delta_k[0, 0, m]) ** 2 * 2 / spec["n_modes"][m - 1]
            self.assertLess(raw / expected, 0.99 if root == 64 else 0.8, name)

    def test_power_particles_sine_cic(self):
        """Random particles with masses 1 + A cos(2 pi m x): the CIC-deconvolved P(k) recovers (A/2)^2 L^3 per mode
        at m = 20 of 64 (where the CIC window is 0.51 in P), the deconvolution is checked against no correction."""
        rng = np.random.default_rng(3)
        pos = rng.random((400000, 3))
        m, amplitude, n = 20, 0.5, 64
        mass = 1 + amplitude * np.cos(2 * np.pi * m * pos[:, 0])
        delta_k, window = cosmology.cic_delta_k(pos, mass, n)
        spec = cosmology.bin_spectrum(np.abs(delta_k / window) ** 2, n, 1.0)
        measured = abs(delta_k[0, 0, m] / window[0, 0, m]) ** 2
        self.assertAlmostEqual(measured / (amplitude / 2) ** 2, 1.0, delta=0.03)
        # The bin of the mode stands out: the rest of its modes only hold the shot noise (~ 1.1 / N_p / W^2).
        excess = (spec["P"] - np.median(spec["P"][m + 2:])) * spec["n_modes"]
        self.assertEqual(int(np.argmax(excess[2:])) + 3, m)
        self.assertAlmostEqual(excess[m - 1] / (2 * (amplitude / 2) ** 2), 1.0, delta=0.1)
        self.__class__.sine_figure = measured / (amplitude / 2) ** 2
        raw = abs(delta_k[0, 0, m]) ** 2 / (amplitude / 2) ** 2
        self.assertAlmostEqual(float(window[0, 0, m]) ** 2, np.sinc(m / n) ** 4, places=12)
        self.assertAlmostEqual(raw / np.sinc(m / n) ** 4, 1.0, delta=0.03)

    def test_particles_only_snapshot(self):
        """A snapshot without gas datasets (a particles-only run): it loads with no gas, and its dark-matter P(k)
        recovers a planted mode as with gas present; the total is the dark matter's."""
        rng = np.random.default_rng(5)
        pos = rng.random((200000, 3))
        m, amplitude = 3, 0.5
        mass = (1 + amplitude * np.cos(2 * np.pi * m * pos[:, 0])) / len(pos)
        path = write_cosmo_snapshot(self.out("dm_only.h5"), 16, [whole(16)], None,
                                    particles={"mass": mass, "position": pos}, gas=False)
        data = cosmology.load(path)
        self.assertFalse(data.has_gas)
        self.assertTrue(data.has_dm)
        spec = cosmology.power_spectra(data, 32)
        self.assertTrue(np.all(np.isnan(spec["P_gas"])))
        np.testing.assert_allclose(spec["P_total"], spec["P_dm"], rtol=1e-12)
        expected = 2 * data.box**3 * (amplitude / 2) ** 2 / spec["n_modes"][m - 1]
        self.assertAlmostEqual(spec["P_dm"][m - 1] / expected, 1.0, delta=0.1)

    def test_power_poisson_shot_noise(self):
        """Poisson particles (DM-only snapshot): P(k) = L^3/N_p at low k and, at every k, the aliased CIC shot noise
        (L^3/N) prod_i [1 - (2/3) sin^2(pi m_i/N)] / W^2 (Jing 2005, ApJ 620, 559, eq. 20) mode-averaged per bin."""
        rng = np.random.default_rng(11)
        npart = 32768
        path = write_cosmo_snapshot(self.out("poisson.h5"), 8, [whole(8)], lambda lo, hi: 0.0 * lo[..., 0],
                                    particles={"mass": np.full(npart, 1.0 / npart), "position": rng.random((npart, 3))})
        data = cosmology.load(path)
        self.assertFalse(data.has_gas)
        spec = cosmology.power_spectra(data, 64)
        shot = 50.0**3 / npart
        self.assertAlmostEqual(spec["shot_dm"] / shot, 1.0, places=12)
        n = 64
        mz, my, mx = np.meshgrid(*[cosmology.mode_numbers(n)] * 3, indexing="ij")
        alias = np.prod([1 - 2 / 3 * np.sin(np.pi * a / n) ** 2 for a in (mx, my, mz)], axis=0)
        expected = cosmology.bin_spectrum(shot * alias / cosmology.cic_window(n) ** 2, n, 50.0)["P"]
        ratio = spec["P_dm"] / expected
        sigma = 1 / np.sqrt(spec["n_modes"] / 2)                       # independent modes: half of +-k
        self.assertLess(float(np.max(np.abs(ratio - 1) / sigma)), 4.5)
        low = slice(1, 8)                                              # k < 0.1 k_Ny: the window is 1 to 2 %
        low_mean = np.average(spec["P_dm"][low], weights=spec["n_modes"][low]) / shot
        self.assertAlmostEqual(low_mean, 1.0, delta=0.05)
        self.assertAlmostEqual(float(np.average(ratio, weights=spec["n_modes"])), 1.0, delta=0.01)
        self.__class__.poisson_figures = (low_mean, float(np.max(np.abs(ratio - 1) / sigma)))

    def test_fof_planted_clumps(self):
        """Three planted clumps of 200, 50 and 19 particles, the first across the corner of the periodic box, in a
        sparse background: FOF finds exactly the members of the first two (19 < 20 is dropped), their masses,
        periodic centres of mass and n(>M)."""
        rng = np.random.default_rng(5)
        background = rng.random((3000, 3))
        centres = np.array([[0.0, 0.0, 0.0], [0.5, 0.4, 0.6], [0.25, 0.75, 0.25]])
        d = background - centres[:, None, :]
        d -= np.rint(d)
        background = background[np.all(np.sqrt((d**2).sum(-1)) > 0.1, axis=0)]
        sizes = (200, 50, 19)
        clumps = [np.mod(c + 0.002 * rng.standard_normal((k, 3)), 1.0) for c, k in zip(centres, sizes)]
        pos = np.concatenate(clumps + [background])
        owner = np.concatenate([np.full(k, i) for i, k in enumerate(sizes)] + [np.full(len(background), -1)])
        mass = np.full(len(pos), 1.0 / len(pos))
        self.assertGreater(float(np.ptp(clumps[0][:, 0])), 0.9)   # the first clump really straddles the boundary
        path = write_cosmo_snapshot(self.out("fof.h5"), 8, [whole(8)], lambda lo, hi: 0.1 + 0 * lo[..., 0],
                                    particles={"mass": mass, "position": pos}, mass_unit_g=3e48)
        data = cosmology.load(path)
        halos, labels = cosmology.halos_of(data, 0.2)
        self.assertEqual(list(halos["n"]), [200, 50])
        np.testing.assert_array_equal(labels, np.where(owner < 2, owner, -1))
        unit = 3e48 * 0.7 / cosmology.MSUN_G
        np.testing.assert_allclose(halos["mass_msun_h"], np.array([200, 50]) / len(pos) * unit, rtol=1e-12)
        for h in range(2):
            truth = centres[h] + np.mean(np.mod(clumps[h] - centres[h] + 0.5, 1.0) - 0.5, axis=0)
            err = halos["centre"][h] - np.mod(truth, 1.0)
            self.assertLess(float(np.abs(err - np.rint(err)).max()), 1e-12)
        m, n = cosmology.mass_function(halos["mass_msun_h"], data.box)
        np.testing.assert_allclose(n, np.array([1, 2]) / 50.0**3)
        csv = self.out("halos.csv")
        text = self.cli("halos", path, "-o", self.out("halos.png"), "--csv", csv)
        self.assertIn("2 FOF halos", text)
        self.assertEqual(np.loadtxt(csv, delimiter=",", ndmin=2).shape, (2, 5))
        self.cli("profile", path, "-o", self.out("profile.png"))

    def test_phase_histogram_and_projection(self):
        """AMR snapshot (8^3 root, a refined octant): the phase histogram sums to 1 with the analytic mass fractions
        per cell; a uniform field projects to a uniform image (density and mass-weighted T) and the projection of a
        field varying along the line of sight only is its mean."""
        fb = 0.04 / 0.3
        levels = [whole(8), [((0, 0, 0), (7, 7, 7))]]
        inside = lambda lo: np.all(lo < 0.5 - 1e-12, axis=-1)  # noqa: E731  the refined octant
        rho = lambda lo, hi: fb * np.where(inside(lo), 10.0**1.55, 10.0**-0.45)  # noqa: E731
        e = lambda lo, hi: energy_for(np.where(inside(lo), 10.0**6.25, 10.0**3.65))  # noqa: E731
        path = write_cosmo_snapshot(self.out("phase.h5"), 8, levels, rho, e)
        data = cosmology.load(path)
        self.assertEqual(len(data.gas_mass), 8**3 - 4**3 + 8**3)
        self.assertAlmostEqual(float(data.gas_volume.sum()), 1.0, places=12)
        hist, de, te, outside = cosmology.phase_histogram(data)
        self.assertAlmostEqual(float(hist.sum()), 1.0, places=12)
        self.assertAlmostEqual(outside, 0.0, places=12)
        mean = (10.0**1.55 + 7 * 10.0**-0.45) / 8
        i_hi, j_hi = int(round((np.log10(10.0**1.55 / mean) - 0.05 - de[0]) / 0.1)), int(round((6.2 - te[0]) / 0.1))
        self.assertAlmostEqual(float(hist[i_hi, j_hi]), 10.0**1.55 / 8 / mean, places=12)
        self.assertEqual(np.count_nonzero(hist), 2)
        csv = self.out("phase.csv")
        self.cli("phase", path, "-o", self.out("phase.png"), "--csv", csv)
        back, _, _ = cosmology.read_phase_csv(csv)
        np.testing.assert_allclose(back, hist, rtol=1e-6, atol=1e-12)
        stats = cosmology.temperature_stats(data)
        f_hi = 10.0**1.55 / 8 / mean
        self.assertAlmostEqual(stats["T_mean"], f_hi * 10**6.25 + (1 - f_hi) * 10**3.65, delta=1e-9 * 10**6.25)
        self.assertAlmostEqual(stats["T_median"], 10**6.25 if f_hi > 0.5 else 10**3.65, delta=1e-6)
        # Uniform gas on the same AMR mesh: uniform projections.
        uni = write_cosmo_snapshot(self.out("uniform.h5"), 8, levels, lambda lo, hi: fb + 0 * lo[..., 0],
                                   lambda lo, hi: energy_for(2e4) + 0 * lo[..., 0])
        for axis in "xyz":
            image, extent, _, _ = cosmology.projection(uni, "density", axis)
            self.assertEqual(image.shape, (16, 16))
            np.testing.assert_allclose(image, 1.0, rtol=1e-13)
            self.assertEqual(extent, [0, 50.0, 0, 50.0])
        image = cosmology.projection(uni, "temperature", "y")[0]
        np.testing.assert_allclose(image, 2e4, rtol=1e-10)
        # Density varying along z only (exact cell averages of 1 + 0.5 sin(2 pi z)): every column has the mean.
        wave = lambda lo, hi: fb * (1 + 0.5 * (np.cos(2 * np.pi * lo[..., 2]) - np.cos(2 * np.pi * hi[..., 2]))  # noqa
                                    / (2 * np.pi * (hi[..., 2] - lo[..., 2])))
        zs = write_cosmo_snapshot(self.out("zwave.h5"), 8, levels, wave)
        np.testing.assert_allclose(cosmology.projection(zs, "density", "z")[0], 1.0, rtol=1e-12)
        self.assertGreater(float(np.ptp(cosmology.projection(zs, "density", "x")[0])), 0.5)
        self.cli("project", path, "-o", self.out("project.png"))
        self.cli("project", path, "-o", self.out("project_t.png"), "--field", "temperature", "--axis", "x")
        hist_csv = self.out("history.csv")
        self.cli("history", path, uni, "-o", self.out("history.png"), "--csv", hist_csv)
        self.assertEqual(np.loadtxt(hist_csv, delimiter=",", ndmin=2).shape, (2, 5))

    def test_command_line_errors_and_mainjob(self):
        with contextlib.redirect_stderr(io.StringIO()) as text:
            self.assertEqual(cosmology.main(["power", self.out("missing.h5"), "-o", self.out("x.png")]), 2)
            bad = self.out("bad.h5")
            with open(bad, "w") as f:
                f.write("not hdf5")
            self.assertEqual(cosmology.main(["phase", bad, "-o", self.out("x.png")]), 2)
            self.assertEqual(cosmology.main(["mainjob", self.out("nowhere")]), 2)
        lines = text.getvalue().strip().splitlines()
        self.assertEqual(len(lines), 3)
        self.assertIn("missing.h5: no such file", lines[0])
        self.assertIn("bad.h5: not a readable HDF5 file", lines[1])
        run = self.out("mainjob")
        os.makedirs(run, exist_ok=True)
        rng = np.random.default_rng(2)
        for i, amp in ((0, 0.1), (3, 0.3)):
            write_cosmo_snapshot(os.path.join(run, f"snapshot_{i:04d}.h5"), 16, [whole(16)],
                                 sine_average(2, amp, 0.04 / 0.3),
                                 particles={"mass": np.full(4096, 0.26 / 0.3 / 4096), "position": rng.random((4096, 3))})
        out = self.cli("mainjob", run)
        self.assertIn("power_spectrum.png", out)
        for name in ("projection.png", "power_spectrum.png"):
            self.assertGreater(os.path.getsize(os.path.join(run, name)), 1000)
        with contextlib.redirect_stdout(io.StringIO()) as text, self.assertRaises(SystemExit):
            cosmology.main(["--help"])
        self.assertIn("compare-sph", text.getvalue())


def write_single_patch(f, n, dx, fields):
    """The /levels group of a snapshot whose one level is a single n^3 patch, with the given fields."""
    group = f.create_group("levels")
    group.attrs["count"] = 1
    group.attrs["refinement_ratio"] = 2
    g = group.create_group("0")
    g.attrs["dx"] = dx
    g["boxes"] = np.array([[[0, 0, 0], [n - 1, n - 1, n - 1]]], np.int64)
    g["offsets"] = np.array([0, n**3], np.int64)
    for name, value in fields.items():
        g[name] = value.reshape(-1)


def write_evrard_snapshot(path, n=32, shock=0.3, ambient=1e-5):
    """A uniform n^3 snapshot of problem "evrard" on [-2, 2]^3: rho = 1/(2 pi r) inside r = 1 plus the ambient,
    v_r = -1 outside `shock` and -0.2 inside, P = rho / 30 (u = 0.05), phi = -1/r (an arbitrary test field)."""
    lo, hi = np.full(3, -2.0), np.full(3, 2.0)
    dx = (hi - lo) / n
    params = ('[problem]\nname = "evrard"\n\n[problem.evrard]\nmass = 1.0\nradius = 1.0\n'
              f'centre = [0.0, 0.0, 0.0]\ninternal_energy = 0.05\nambient_density = {ambient}\n')
    c = lo[0] + (np.arange(n) + 0.5) * dx[0]
    z, y, x = np.meshgrid(c, c, c, indexing="ij")
    r = np.sqrt(x * x + y * y + z * z)
    rho = np.where(r < 1.0, 1.0 / (2.0 * np.pi * r), 0.0) + ambient
    vr = np.where(r < shock, -0.2, -1.0)
    fields = {"density": rho, "pressure": rho / 30.0, "velocity_x": vr * x / r, "velocity_y": vr * y / r,
              "velocity_z": vr * z / r, "internal_energy": np.full_like(rho, 0.05), "potential": -1.0 / r}
    with h5py.File(path, "w") as f:
        attrs = dict(code="strata", format_version=1, time=0.8, cycle=7, scale_factor=1.0, redshift=0.0,
                     dimensionality=3, gamma=5.0 / 3.0, problem="evrard", parameters=params, domain_lo=lo,
                     domain_hi=hi, root_dims=np.full(3, n, np.int64), periodic=np.zeros(3, np.int64), **UNITS)
        for key, value in attrs.items():
            f.attrs[key] = value
        out = f.create_group("outflow")
        for key, value in dict(mass=0.0, energy=0.001, potential=-0.002, momentum_x=0.0, momentum_y=0.0,
                               momentum_z=0.0).items():
            out.attrs[key] = value
        write_single_patch(f, n, dx, fields)
    return {"rho": rho, "vr": vr, "r": r, "volume": dx.prod()}


class EvrardToolTest(TempDirCase):
    """tools/evrard.py on a synthetic snapshot: shell averages, the shock radius, the energy sums."""

    def test_profile_shock_and_energies(self):
        import evrard
        path = self.out("evrard.h5")
        truth = write_evrard_snapshot(path)
        cells = evrard.strata_cells(path)
        prof = evrard.strata_profile(cells, np.geomspace(0.05, 2.0, 41))
        # v_r is the prescribed step; the largest jump sits at the shell boundary nearest r = 0.3.
        rs, inside, outside = evrard.shock_radius(prof)
        self.assertLess(abs(rs - 0.3), 0.3 * 0.1)
        self.assertAlmostEqual(inside, -0.2, places=10)
        self.assertAlmostEqual(outside, -1.0, places=10)
        # The shell density is the shell's mass over its cells' volume.
        ok = np.isfinite(prof["rho"]) & (prof["r"] > 0.3) & (prof["r"] < 0.9)
        self.assertLess(np.max(np.abs(prof["rho"][ok] * 2 * np.pi * prof["r"][ok] - 1.0)), 0.15)
        # Energies: K = sum rho v^2 / 2 dV, U = sum P/(gamma-1) dV, W = sum (rho - rho_a) phi / 2 dV, + outflow.
        printed = io.StringIO()
        with contextlib.redirect_stdout(printed):
            self.assertEqual(evrard.main(["energies", path, "-o", self.out("energies.png")]), 0)
        row = printed.getvalue().splitlines()[1].split(",")
        volume = truth["volume"]
        self.assertAlmostEqual(float(row[3]), float((0.5 * truth["rho"] * truth["vr"] ** 2).sum() * volume), places=6)
        self.assertAlmostEqual(float(row[1]), float((truth["rho"] * 0.05).sum() * volume), places=6)
        W = float((0.5 * (truth["rho"] - 1e-5) * (-1.0 / truth["r"])).sum() * volume)
        self.assertAlmostEqual(float(row[2]), W, places=6)
        self.assertAlmostEqual(float(row[4]), -0.001, places=9)
        self.assertGreater(os.path.getsize(self.out("energies.png")), 10000)

    def test_wrong_problem_is_one_line_error(self):
        import evrard
        path = write_snapshot(self.out("other.h5"), [0, 0, 0], [1, 1, 1], [4, 4, 4], [[((0, 0, 0), (3, 3, 3))]])
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            self.assertEqual(evrard.main(["profiles", path, "--reference", self.dir]), 1)
        self.assertIn("not 'evrard'", err.getvalue())
        self.assertEqual(len(err.getvalue().strip().splitlines()), 1)


def write_shell_snapshot(path, n, radius, stretch_z=1.0):
    """A uniform n^3 snapshot on [-0.5, 0.5]^3 whose density is a thin Gaussian shell of the given
    radius (an ellipsoid stretched by stretch_z along z), over a uniform background of 1."""
    lo, hi = np.full(3, -0.5), np.full(3, 0.5)
    dx = (hi - lo) / n
    c = lo[0] + (np.arange(n) + 0.5) * dx[0]
    z, y, x = np.meshgrid(c, c, c, indexing="ij")
    r = np.sqrt(x * x + y * y + (z / stretch_z) ** 2)
    rho = 1.0 + 4.0 * np.exp(-0.5 * ((r - radius) / (1.5 * dx[0])) ** 2)
    with h5py.File(path, "w") as f:
        attrs = dict(code="strata", format_version=1, time=0.065, cycle=7, scale_factor=1.0, redshift=0.0,
                     dimensionality=3, gamma=1.4, problem="sedov", parameters='[problem]\nname = "sedov"\n',
                     domain_lo=lo, domain_hi=hi, root_dims=np.full(3, n, np.int64), periodic=np.zeros(3, np.int64),
                     **UNITS)
        for key, value in attrs.items():
            f.attrs[key] = value
        write_single_patch(f, n, dx, {"density": rho})
    return dx[0]


class SedovRadiusTest(TempDirCase):
    """tools/sedov_radius.py: the radius of a known shell, and its spread over direction."""

    def test_sphere_and_ellipsoid(self):
        import sedov_radius
        dx = write_shell_snapshot(self.out("sphere.h5"), 64, 0.3)
        with Snapshot(self.out("sphere.h5")) as snap:
            radius, spread, cell = sedov_radius.measure(snap)
        self.assertEqual(cell, dx)
        self.assertLess(abs(radius - 0.3), 0.1 * dx)
        self.assertLess(spread, 0.2 * dx)
        # Stretched by 10% along z: the per-direction radii range over 0.3 .. 0.33, so the spread
        # is a sizeable fraction of that range and the all-direction radius lies inside it.
        write_shell_snapshot(self.out("ellipsoid.h5"), 64, 0.3, stretch_z=1.1)
        with Snapshot(self.out("ellipsoid.h5")) as snap:
            radius, spread, _ = sedov_radius.measure(snap)
        self.assertGreater(spread, 0.005)
        self.assertLess(spread, 0.03)
        self.assertGreater(radius, 0.3 - dx)
        self.assertLess(radius, 0.33 + dx)
        printed = io.StringIO()
        with contextlib.redirect_stdout(printed):
            sedov_radius.main([self.out("sphere.h5"), "--exact", "0.3"])
        self.assertIn("shock radius 0.30", printed.getvalue())


REFERENCE_PRESENT = os.path.exists(os.path.join(REFERENCE, "snapshot_z0.hdf5"))
# The reference is an input from outside the checkout: its absence fails these tests, unless
# STRATA_ALLOW_MISSING_INPUTS=1 opts out; they are then skipped and the run exits with NOT_RUN_STATUS,
# which ctest reports as "not run" (tests/support/not_run.hpp).
MISSING_ALLOWED = os.environ.get("STRATA_ALLOW_MISSING_INPUTS") == "1"
NOT_RUN_STATUS = 77


@unittest.skipUnless(REFERENCE_PRESENT or not MISSING_ALLOWED,
                     f"not run: the GADGET-4 reference {REFERENCE} is absent (STRATA_ALLOW_MISSING_INPUTS=1)")
class GadgetReferenceTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not REFERENCE_PRESENT:
            raise AssertionError(f"the GADGET-4 reference {REFERENCE} is absent (set STRATA_SPH_REFERENCE to its folder, "
                                 "or STRATA_ALLOW_MISSING_INPUTS=1 to report these tests as not run)")
        cls.gadget = cosmology.GadgetData(os.path.join(REFERENCE, "snapshot_z0.hdf5"))

    def test_power_matches_reference(self):
        """The reader + P(k) on the GADGET z = 0 snapshot reproduce the reference's powerspec_z0.00.csv (same
        conventions) in every bin: gas, DM, total, k_mean and n_modes."""
        spec = cosmology.power_spectra(self.gadget, 64)
        ref = cosmology.read_reference_power(os.path.join(REFERENCE, "powerspec_z0.00.csv"))
        np.testing.assert_array_equal(spec["n_modes"], ref["n_modes"].astype(int))
        np.testing.assert_allclose(spec["k_mean"], ref["k_mean_h_per_Mpc"], rtol=1e-5)
        for name in ("gas", "dm", "total"):
            np.testing.assert_allclose(spec[f"P_{name}"], ref[f"P_{name}_Mpc3_h3"], rtol=1e-5, err_msg=name)  # measured 4e-7
        self.assertAlmostEqual(spec["shot_dm"], 3.8147, places=3)

    def test_gas_statistics_match_reference(self):
        """T statistics and the mass fraction above delta = 100 (SPH Density) against gas_temperature_vs_z.csv,
        the rho-T histogram against rho_T_hist_z0.00.csv."""
        stats = cosmology.temperature_stats(self.gadget)
        ref = cosmology.read_gadget_history(REFERENCE)
        z0 = int(np.argmin(ref["z"]))
        self.assertAlmostEqual(stats["T_mean"] / ref["T_mw_mean_K"][z0], 1.0, delta=1e-4)
        self.assertAlmostEqual(stats["T_median"] / ref["T_median_K"][z0], 1.0, delta=1e-4)
        self.assertAlmostEqual(stats["f_delta_gt100"], ref["f_mass_delta_gt100"][z0], delta=1e-6)
        self.assertAlmostEqual(stats["max_delta"] / ref["max_delta_gas"][z0], 1.0, delta=1e-4)
        hist, _, _, outside = cosmology.phase_histogram(self.gadget)
        back, _, _ = cosmology.read_phase_csv(os.path.join(REFERENCE, "rho_T_hist_z0.00.csv"))
        self.assertAlmostEqual(float(back.sum()), 1.0, places=4)
        self.assertLess(float(np.abs(hist - back).sum()), 1e-5)  # measured 1.2e-7 (CSV rounding)
        halos, _ = cosmology.halos_of(self.gadget)
        self.assertGreater(len(halos["n"]), 10)
        self.assertGreaterEqual(int(halos["n"].min()), cosmology.MIN_HALO)

    def test_compare_sph(self):
        """compare-sph with a Strata snapshot made from the GADGET z = 0 data (DM particles as they are, the gas
        mass and energy CIC-free binned onto a 64^3 grid): the DM P(k) and the halos agree exactly, and every
        figure and the table are written."""
        g = self.gadget
        n = 64
        cell = np.floor(g.gas_pos * n).astype(int) % n
        flat = (cell[:, 2] * n + cell[:, 1]) * n + cell[:, 0]
        total = float(g.gas_mass.sum() + g.dm_mass.sum())
        gas = np.bincount(flat, weights=g.gas_mass, minlength=n**3) / total * n**3
        u = np.bincount(flat, weights=g.gas_mass * g.gas_temperature, minlength=n**3)
        temperature = np.where(gas > 0, u / np.maximum(np.bincount(flat, weights=g.gas_mass, minlength=n**3), 1e-300), 1e4)
        floor = 1e-6 * gas.max()
        gas = np.maximum(gas, floor)

        def index(lo):
            i = np.rint(lo * n).astype(int)
            return (i[..., 2] * n + i[..., 1]) * n + i[..., 0]

        mass_unit = total * 1e10 * cosmology.MSUN_G / 0.7
        path = write_cosmo_snapshot(os.path.join(tempfile.gettempdir(), f"strata_from_gadget_{os.getpid()}.h5"), n,
                                    [whole(n)], lambda lo, hi: gas[index(lo)],
                                    lambda lo, hi: energy_for(temperature[index(lo)]), mass_unit_g=mass_unit,
                                    particles={"mass": g.dm_mass / total, "position": g.dm_pos})
        outdir = tempfile.mkdtemp(prefix="strata_compare_")
        try:
            files = cosmology.compare_sph(path, [], REFERENCE, outdir)
            for key in ("power", "phase", "history", "halos", "table"):
                self.assertGreater(os.path.getsize(files[key]), 500, key)
            strata = cosmology.load(path)
            np.testing.assert_allclose(cosmology.power_spectra(strata)["P_dm"], cosmology.power_spectra(g)["P_dm"],
                                       rtol=1e-9)
            # The gas mass binned into cells (a top-hat cell average) with its window divided out, and the total with
            # the half-cell phase shift, reproduce GADGET's CIC spectra up to k_Ny/2 (measured: 0.45 % gas, 0.09 % total).
            ps, pg = cosmology.power_spectra(strata), cosmology.power_spectra(g)
            for name in ("gas", "total"):
                np.testing.assert_allclose(ps[f"P_{name}"][:16], pg[f"P_{name}"][:16], rtol=0.015, err_msg=name)
            hs, hg = cosmology.halos_of(strata)[0], cosmology.halos_of(g)[0]
            np.testing.assert_array_equal(hs["n"], hg["n"])
            np.testing.assert_allclose(hs["mass_msun_h"], hg["mass_msun_h"], rtol=1e-6)
            with open(files["table"]) as f:
                table = f.read()
            self.assertIn("| FOF halos with >= 20 particles | 86 | 86 | 1.000 |", table)
        finally:
            shutil.rmtree(outdir, ignore_errors=True)
            os.remove(path)


if __name__ == "__main__":
    result = unittest.main(exit=False).result
    if not result.wasSuccessful():
        sys.exit(1)
    if result.skipped:
        for case, why in result.skipped:
            print(f"test_tools.py: NOT RUN {case.id()}: {why}", file=sys.stderr)
        sys.exit(NOT_RUN_STATUS)
