#!/usr/bin/python3
# The one shared reader of Strata snapshots (and checkpoints) for the Python tools: metadata, patches, assembled grids.
# Follows snapshot format version 1 as specified in DESIGN.md §4 "Snapshots" (HDF5 layout, attributes, cell centres).
"""Read a Strata snapshot (HDF5, format version 1).

    from strata_snapshot import Snapshot, SnapshotError

    with Snapshot("out/snapshot_0010.h5") as snap:
        print(snap.problem, snap.time, snap.dimensionality)
        rho = snap.uniform("density")            # level 0 as one array [nz, ny, nx]; error unless it covers the domain
        x, y, z = snap.cell_centres(0)           # cell-centre coordinates of level 0 along each axis
        for patch in snap.field("pressure", 1):  # the patches of level 1: patch.lo, patch.hi (i, j, k), patch.data [nz, ny, nx]
            ...
        fine = snap.composite("density")         # the finest data everywhere, at the finest level's resolution
        leaves = snap.leaf_cells(["density"])    # the uncovered cells of every level: centre, dx, volume, level, density
        image, extent = snap.slice("density", normal="z")   # a plane of the composite (2D array, [x0, x1, y0, y1])
        centres, values = snap.line("density", axis="x")    # a line-out of the composite through the domain centre

Arrays are indexed [k][j][i] (x fastest), as in the file. Cell (i, j, k) of level L has centre
domain_lo + (index + 0.5) * dx_L. Values are in code units; `units` converts them to cgs.

Run as a program (``/usr/bin/python3 tools/strata_snapshot.py FILE``) it prints a summary of the file.
"""

import collections
import os
import sys

import numpy as np

try:
    import h5py
except ImportError:  # pragma: no cover - depends on the interpreter
    sys.exit("strata_snapshot.py: h5py is missing; run the tools with Debian's /usr/bin/python3 (python3-h5py)")

FORMAT_VERSION = 1
AXES = "xyz"

Patch = collections.namedtuple("Patch", "lo hi data")
Patch.__doc__ = "One patch of a field: lo and hi (inclusive) cell indices (i, j, k) and the data [nz, ny, nx]."


class SnapshotError(Exception):
    """A file that cannot be read as a Strata snapshot; the message is one line naming the file."""


def _text(value):
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _text(value[()])
    return str(value)


def _axis_index(axis):
    if isinstance(axis, (int, np.integer)):
        if 0 <= axis < 3:
            return int(axis)
    elif isinstance(axis, str) and axis.lower() in AXES:
        return AXES.index(axis.lower())
    raise ValueError(f"axis must be x, y or z (got {axis!r})")


class Level:
    """One refinement level: cell size, index-space extent and its patches."""

    def __init__(self, index, dx, dims, boxes, offsets, field_names):
        self.index = index
        self.dx = dx                  # float64 [3]: cell size along x, y, z
        self.dims = dims              # int [3]: cells of the whole domain at this resolution along x, y, z
        self.boxes = boxes            # int64 [npatch, 2, 3]: lo and hi (inclusive) (i, j, k) of each patch
        self.offsets = offsets        # int64 [npatch + 1]: start of each patch in the field datasets
        self.field_names = field_names

    @property
    def num_patches(self):
        return int(self.boxes.shape[0])

    @property
    def num_cells(self):
        return int(self.offsets[-1])

    def patch_shape(self, p):
        """Shape [nz, ny, nx] of patch p."""
        lo, hi = self.boxes[p]
        return tuple(int(n) for n in (hi - lo + 1)[::-1])

    def __repr__(self):
        return f"Level({self.index}, dx={list(self.dx)}, dims={list(self.dims)}, patches={self.num_patches})"


class Snapshot:
    """An open Strata snapshot. Use as a context manager or call close()."""

    def __init__(self, path):
        self.path = str(path)
        if not os.path.exists(self.path):
            raise SnapshotError(f"{self.path}: no such file")
        if os.path.isdir(self.path):
            raise SnapshotError(f"{self.path}: is a directory, not a snapshot file")
        try:
            self._file = h5py.File(self.path, "r")
        except OSError as err:
            raise SnapshotError(f"{self.path}: not a readable HDF5 file ({str(err).splitlines()[0]})") from None
        try:
            self._read_metadata()
        except SnapshotError:
            self._file.close()
            raise
        except (KeyError, ValueError, TypeError) as err:
            self._file.close()
            raise SnapshotError(f"{self.path}: malformed Strata snapshot ({err})") from None

    # --- metadata ---------------------------------------------------------------------------
    def _attr(self, obj, name, where="/"):
        if name not in obj.attrs:
            raise SnapshotError(f"{self.path}: missing attribute {name} on {where}")
        return obj.attrs[name]

    def _read_metadata(self):
        f = self._file
        if "code" not in f.attrs:
            raise SnapshotError(f'{self.path}: not a Strata snapshot (no code="strata" attribute)')
        if _text(f.attrs["code"]) != "strata":
            raise SnapshotError(f'{self.path}: not a Strata snapshot (code="{_text(f.attrs["code"])}", not "strata")')
        version = int(self._attr(f, "format_version"))
        if version != FORMAT_VERSION:
            raise SnapshotError(
                f"{self.path}: unsupported snapshot format_version {version} (this reader knows {FORMAT_VERSION})")
        self.format_version = version
        self.time = float(self._attr(f, "time"))
        self.cycle = int(self._attr(f, "cycle"))
        self.scale_factor = float(self._attr(f, "scale_factor"))
        self.redshift = float(self._attr(f, "redshift"))
        self.dimensionality = int(self._attr(f, "dimensionality"))
        self.gamma = float(self._attr(f, "gamma"))
        self.problem = _text(self._attr(f, "problem"))
        self.parameters = _text(self._attr(f, "parameters"))
        self.units = {
            "length_unit_cm": float(self._attr(f, "length_unit_cm")),
            "mass_unit_g": float(self._attr(f, "mass_unit_g")),
            "time_unit_s": float(self._attr(f, "time_unit_s")),
        }
        length, mass, time = self.units["length_unit_cm"], self.units["mass_unit_g"], self.units["time_unit_s"]
        self.units["velocity_unit_cm_s"] = length / time
        self.units["density_unit_g_cm3"] = mass / length**3
        self.units["pressure_unit_barye"] = mass / (length * time**2)
        self.units["specific_energy_unit_erg_g"] = (length / time) ** 2
        self.domain_lo = np.asarray(self._attr(f, "domain_lo"), dtype=float).reshape(3)
        self.domain_hi = np.asarray(self._attr(f, "domain_hi"), dtype=float).reshape(3)
        self.root_dims = np.asarray(self._attr(f, "root_dims"), dtype=np.int64).reshape(3)
        self.periodic = tuple(bool(v) for v in np.asarray(self._attr(f, "periodic")).reshape(3))
        if "levels" not in f:
            raise SnapshotError(f"{self.path}: missing group /levels")
        group = f["levels"]
        count = int(self._attr(group, "count", "/levels"))
        self.refinement_ratio = int(self._attr(group, "refinement_ratio", "/levels"))
        self.levels = []
        extent = self.domain_hi - self.domain_lo
        for index in range(count):
            name = str(index)
            if name not in group:
                raise SnapshotError(f"{self.path}: /levels has count {count} but no group /levels/{name}")
            g = group[name]
            where = f"/levels/{name}"
            dx = np.asarray(self._attr(g, "dx", where), dtype=float).reshape(3)
            dims = np.rint(extent / dx).astype(np.int64)
            for key in ("boxes", "offsets"):
                if key not in g:
                    raise SnapshotError(f"{self.path}: missing dataset {where}/{key}")
            boxes = np.asarray(g["boxes"][...], dtype=np.int64).reshape(-1, 2, 3)
            offsets = np.asarray(g["offsets"][...], dtype=np.int64).reshape(-1)
            if offsets.size != boxes.shape[0] + 1:
                raise SnapshotError(f"{self.path}: {where}: offsets has {offsets.size} entries for "
                                    f"{boxes.shape[0]} patches (needs npatch + 1)")
            sizes = np.prod(boxes[:, 1, :] - boxes[:, 0, :] + 1, axis=1)
            if np.any(offsets[1:] - offsets[:-1] != sizes):
                raise SnapshotError(f"{self.path}: {where}: offsets do not match the box sizes")
            fields = sorted(k for k, v in g.items() if isinstance(v, h5py.Dataset) and k not in ("boxes", "offsets"))
            for k in fields:
                if g[k].shape != (int(offsets[-1]),):
                    raise SnapshotError(f"{self.path}: {where}/{k} has shape {g[k].shape}, expected ({offsets[-1]},)")
            self.levels.append(Level(index, dx, dims, boxes, offsets, fields))
        if not self.levels:
            raise SnapshotError(f"{self.path}: the snapshot has no levels")

    def close(self):
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return (f"Snapshot({self.path!r}: problem={self.problem!r}, t={self.time:g}, cycle={self.cycle}, "
                f"{self.dimensionality}D, levels={len(self.levels)})")

    # --- geometry ---------------------------------------------------------------------------
    @property
    def active_axes(self):
        """The axes (0 = x, 1 = y, 2 = z) with more than one root cell."""
        return [a for a in range(3) if self.root_dims[a] > 1] or [0]

    def level(self, level):
        if not isinstance(level, (int, np.integer)) or not 0 <= level < len(self.levels):
            raise SnapshotError(f"{self.path}: no level {level} (the file has levels 0..{len(self.levels) - 1})")
        return self.levels[level]

    def cell_centres(self, level=0):
        """(x, y, z): the cell-centre coordinates of level `level` across the whole domain, per axis."""
        lv = self.level(level)
        return tuple(self.domain_lo[a] + (np.arange(lv.dims[a]) + 0.5) * lv.dx[a] for a in range(3))

    def field_names(self, level=0):
        return list(self.level(level).field_names)

    # --- data -------------------------------------------------------------------------------
    def _dataset(self, name, level):
        lv = self.level(level)
        if name not in lv.field_names:
            raise SnapshotError(f"{self.path}: no field '{name}' on level {level} "
                                f"(has: {', '.join(lv.field_names) or 'none'})")
        return self._file["levels"][str(level)][name]

    def field(self, name, level=0):
        """The patches of one field on one level: a list of Patch(lo, hi, data[nz, ny, nx])."""
        lv = self.level(level)
        values = self._dataset(name, level)[...]
        patches = []
        for p in range(lv.num_patches):
            start, stop = lv.offsets[p], lv.offsets[p + 1]
            lo, hi = lv.boxes[p]
            patches.append(Patch(lo.copy(), hi.copy(), values[start:stop].reshape(lv.patch_shape(p))))
        return patches

    def uniform(self, name, level=0):
        """One level that covers the whole domain as a single array [nz, ny, nx]."""
        lv = self.level(level)
        shape = tuple(int(n) for n in lv.dims[::-1])
        out = np.empty(shape)
        covered = np.zeros(shape, dtype=bool)
        for patch in self.field(name, level):
            region = self._region(patch.lo, patch.hi, lv.dims, level)
            out[region] = patch.data
            covered[region] = True
        missing = covered.size - int(np.count_nonzero(covered))
        if missing:
            raise SnapshotError(f"{self.path}: level {level} does not cover the domain "
                                f"({missing} of {covered.size} cells missing); use composite() for AMR data")
        return out

    def _region(self, lo, hi, dims, level):
        if np.any(lo < 0) or np.any(hi >= dims) or np.any(hi < lo):
            raise SnapshotError(f"{self.path}: level {level} has a patch {list(lo)}..{list(hi)} outside the "
                                f"level's index space 0..{list(dims - 1)}")
        return tuple(slice(int(lo[a]), int(hi[a]) + 1) for a in (2, 1, 0))

    def _finest(self, max_level):
        top = len(self.levels) - 1 if max_level is None else min(int(max_level), len(self.levels) - 1)
        if top < 0:
            raise SnapshotError(f"{self.path}: max_level must be >= 0 (got {max_level})")
        return top

    def cell_index(self, level, axis, coordinate):
        """The index along `axis` of the level-`level` cell containing `coordinate` (clamped to the domain)."""
        lv = self.level(level)
        axis = _axis_index(axis)
        i = int(np.floor((coordinate - self.domain_lo[axis]) / lv.dx[axis]))
        return min(max(i, 0), int(lv.dims[axis]) - 1)

    def _assemble(self, name, max_level=None, fixed=None):
        """The composite of levels 0..max_level at the finest of them, finer data over coarser and
        each coarse cell injected into the fine cells it contains. `fixed` maps an axis to a
        coordinate: that axis is reduced to the one plane of cells containing it. Returns the array
        [nz, ny, nx] (size 1 along fixed axes) and the finest level used."""
        fixed = {_axis_index(a): float(c) for a, c in (fixed or {}).items()}
        for a, c in fixed.items():
            if not self.domain_lo[a] <= c <= self.domain_hi[a]:
                raise SnapshotError(f"{self.path}: {AXES[a]} = {c:g} is outside the domain "
                                    f"[{self.domain_lo[a]:g}, {self.domain_hi[a]:g}]")
        top = self._finest(max_level)
        fine = self.levels[top]
        shape_xyz = [1 if a in fixed else int(fine.dims[a]) for a in range(3)]
        out = np.full(shape_xyz[::-1], np.nan)
        covered = np.zeros(out.shape, dtype=bool)
        for level in range(top + 1):
            lv = self.levels[level]
            ratio = fine.dims // lv.dims
            if np.any(ratio * lv.dims != fine.dims):
                raise SnapshotError(f"{self.path}: level {level} does not nest in level {top} (dims "
                                    f"{list(lv.dims)} and {list(fine.dims)})")
            plane = {a: self.cell_index(level, a, c) for a, c in fixed.items()}
            for patch in self.field(name, level):
                self._region(patch.lo, patch.hi, lv.dims, level)
                if any(not patch.lo[a] <= i <= patch.hi[a] for a, i in plane.items()):
                    continue
                data = patch.data
                target = [None, None, None]
                for a in range(3):
                    axis_in_array = 2 - a
                    if a in plane:
                        data = np.take(data, [plane[a] - patch.lo[a]], axis=axis_in_array)
                        target[a] = slice(0, 1)
                    else:
                        if ratio[a] > 1:
                            data = np.repeat(data, ratio[a], axis=axis_in_array)
                        target[a] = slice(int(patch.lo[a] * ratio[a]), int((patch.hi[a] + 1) * ratio[a]))
                region = tuple(target[::-1])
                out[region] = data
                covered[region] = True
        missing = covered.size - int(np.count_nonzero(covered))
        if missing:
            raise SnapshotError(f"{self.path}: levels 0..{top} leave {missing} of {covered.size} cells uncovered")
        return out, top

    def composite(self, name, max_level=None):
        """The finest data wherever it exists (levels up to max_level), resampled to the finest
        level's resolution by injection; an array [nz, ny, nx] over the whole domain."""
        return self._assemble(name, max_level)[0]

    def slice(self, name, normal="z", position=None, max_level=None):
        """The composite on the plane normal to `normal` through `position` (default: the domain centre).
        Returns (image, extent): image[row][column] with rows along the plane's second axis and columns
        along its first ((x, y) for normal z, (x, z) for y, (y, z) for x), and extent =
        [first_lo, first_hi, second_lo, second_hi] for matplotlib's imshow(origin="lower")."""
        n = _axis_index(normal)
        if position is None:
            position = 0.5 * (self.domain_lo[n] + self.domain_hi[n])
        data, _ = self._assemble(name, max_level, {n: position})
        first, second = [a for a in range(3) if a != n]
        image = np.squeeze(data, axis=2 - n)  # remaining array axes: (second, first) in [z][y][x] order
        extent = [self.domain_lo[first], self.domain_hi[first], self.domain_lo[second], self.domain_hi[second]]
        return image, extent

    def line(self, name, axis="x", through=None, max_level=None):
        """The composite along `axis` through the point `through` (3 coordinates; default: the domain
        centre). Returns (centres, values) at the finest level's resolution."""
        a = _axis_index(axis)
        point = 0.5 * (self.domain_lo + self.domain_hi) if through is None else np.asarray(through, dtype=float)
        data, top = self._assemble(name, max_level, {b: point[b] for b in range(3) if b != a})
        centres = self.cell_centres(top)[a]
        return centres, data.reshape(-1)

    def leaf_cells(self, names, max_level=None):
        """The leaf cells of levels 0..max_level (cells not covered by a finer level), each at its own
        resolution: a dict with centre [n, 3], dx [n, 3], volume [n], level [n] and one array [n] per
        field in `names`. Unlike composite(), memory grows with the stored cells, not the finest grid."""
        top = self._finest(max_level)
        parts = {key: [] for key in ("centre", "dx", "level", *names)}
        for level in range(top + 1):
            lv = self.levels[level]
            covered = None
            if level < top:
                fine = self.levels[level + 1]
                ratio = fine.dims // lv.dims
                covered = np.zeros(tuple(int(n) for n in lv.dims[::-1]), dtype=bool)
                for lo, hi in fine.boxes:
                    covered[self._region(lo // ratio, hi // ratio, lv.dims, level)] = True
            values = {n: self._dataset(n, level)[...] for n in names}
            for p in range(lv.num_patches):
                lo, hi = lv.boxes[p]
                region = self._region(lo, hi, lv.dims, level)
                shape = lv.patch_shape(p)
                keep = np.ones(shape, dtype=bool) if covered is None else ~covered[region]
                flat = np.flatnonzero(keep)
                k, j, i = np.unravel_index(flat, shape)
                index = np.stack([i, j, k], axis=1) + lo
                parts["centre"].append(self.domain_lo + (index + 0.5) * lv.dx)
                parts["dx"].append(np.broadcast_to(lv.dx, (flat.size, 3)))
                parts["level"].append(np.full(flat.size, level))
                start = lv.offsets[p]
                for n in names:
                    parts[n].append(values[n][start + flat])
        out = {key: np.concatenate(v) if v else np.empty(0) for key, v in parts.items()}
        out["volume"] = np.prod(out["dx"], axis=1)
        return out

    @property
    def particles(self):
        """Dictionary id, mass, position [n, 3], velocity [n, 3] (plus any other datasets), or None."""
        if "particles" not in self._file:
            return None
        group = self._file["particles"]
        return {k: v[...] for k, v in group.items() if isinstance(v, h5py.Dataset)}

    def summary(self):
        """A few lines describing the file, as `strata info` prints them."""
        lines = [
            f"{self.path}: Strata snapshot format {self.format_version}",
            f"  problem {self.problem}, {self.dimensionality}D, gamma {self.gamma:g}",
            f"  time {self.time:.10g}, cycle {self.cycle}, scale factor {self.scale_factor:g}, redshift {self.redshift:g}",
            f"  domain ({', '.join(f'{v:g}' for v in self.domain_lo)}) .. ({', '.join(f'{v:g}' for v in self.domain_hi)}),"
            f" root {' x '.join(str(n) for n in self.root_dims)}, periodic {''.join('xyz'[a] for a in range(3) if self.periodic[a]) or 'none'}",
        ]
        for lv in self.levels:
            lines.append(f"  level {lv.index}: {lv.num_patches} patches, {lv.num_cells} cells, "
                         f"dx ({', '.join(f'{v:g}' for v in lv.dx)}), "
                         f"fields {', '.join(lv.field_names)}")
        parts = self.particles
        if parts is not None:
            count = len(next(iter(parts.values()))) if parts else 0
            lines.append(f"  particles: {count}")
        return "\n".join(lines)


def main(argv=None):
    import argparse

    parser = argparse.ArgumentParser(description="Print a summary of a Strata snapshot (format v1).")
    parser.add_argument("snapshot", nargs="+", help="snapshot or checkpoint file(s)")
    parser.add_argument("--parameters", action="store_true", help="also print the resolved parameter file")
    args = parser.parse_args(argv)
    status = 0
    for path in args.snapshot:
        try:
            with Snapshot(path) as snap:
                print(snap.summary())
                if args.parameters:
                    print(snap.parameters)
        except SnapshotError as err:
            print(f"strata_snapshot.py: {err}", file=sys.stderr)
            status = 2
    return status


if __name__ == "__main__":
    sys.exit(main())
