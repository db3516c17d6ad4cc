"""Fast ray caster: an exact grid traversal of all rays at once, accelerated by a distance field.

Every ray advances in lock step, one numpy pass per step, by the larger of

* a *safe jump*: the distance from its current cell to the nearest blocking cell, which no
  ray starting anywhere in the cell can cross in any direction (sphere tracing, as in
  range_libc's "ray marching"), and
* an *exact cell step*: to the next cell boundary along the ray (Amanatides & Woo), after
  which the newly entered cell is checked.

Far from walls rays fly in a few jumps; near walls they walk cell by cell, so no blocking
cell is ever skipped and the range is the exact entry distance into the first blocking cell,
the same as :mod:`.raycast_reference` (they differ by rounding, ~1e-5 cell, and, with
probability ~1e-5 per beam, where a beam clips a blocking cell's corner by less than that).

The safe distance of a cell is the Euclidean distance between the closest points of its
square and of any blocking square (or of the grid's border), i.e. the distance transform of
the blocking mask dilated by one cell. It is stored as uint16 in 1/32 cell, with two codes
for "blocking" and "outside the grid" (a one-cell border ring), so one gather per step
tells a ray all it needs. Building it takes one scipy EDT (~0.1 s for a 1300 x 650 grid);
``cache_dir`` keeps it on disk keyed by the SensorMap's content hash anyway.

Why not a giant lookup table of ranges (range_libc's GLT) with angle bins? Its answers are
exact only from cell centres at bin angles; from the true particle position the error on
walls hit at a grazing angle is the lateral offset / tan(incidence), which is more than a cell
on ~12 % of the beams of a corridor map at 360 bins (7 % at 1440 bins, measured on the
synthetic building of the tests) and its build is a cast from every free cell at every bin:
~2e8 rays for the sample building.
"""
import os

import numpy as np

#: field codes (uint16): distances are below SAFE_CAP
BLOCK = np.uint16(65535)
OUTSIDE = np.uint16(65534)
SAFE_SCALE = 32.0  #: field units per cell
SAFE_CAP = 65000
EPS = 1e-5  #: cells: how far past a cell boundary a step lands
TINY_DIRECTION = 1e-6  #: direction components below this are snapped to 0 (see _prepare)


def build_safe_field(blocking):
    """(H+2, W+2) uint16 field of a bool blocking mask (see module docstring)."""
    from scipy import ndimage
    H, W = blocking.shape
    obstacles = np.ones((H + 2, W + 2), dtype=bool)
    obstacles[1:-1, 1:-1] = blocking
    dilated = ndimage.binary_dilation(obstacles, structure=np.ones((3, 3), dtype=bool))
    dist = ndimage.distance_transform_edt(~dilated)
    field = np.minimum(np.floor(dist * SAFE_SCALE), SAFE_CAP).astype(np.uint16)
    field[1:-1, 1:-1][blocking] = BLOCK
    field[0, :] = field[-1, :] = OUTSIDE
    field[:, 0] = field[:, -1] = OUTSIDE
    return field


def load_or_build(path_key, builder, cache_dir):
    """``builder()`` cached as ``cache_dir/path_key.npy`` (written atomically; unreadable = rebuilt)."""
    if not cache_dir:
        return builder()
    path = os.path.join(cache_dir, path_key + ".npy")
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError):
        pass
    value = builder()
    try:
        os.makedirs(cache_dir, exist_ok=True)
        tmp = f"{path}.{os.getpid()}.tmp"
        with open(tmp, "wb") as f:
            np.save(f, value, allow_pickle=False)
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only cache directory only costs the rebuild next time
    return value


class MarchCaster:
    """Class-aware exact ray casting of many rays at once (pure numpy).

    ``MarchCaster(SensorMap.from_grid(grid)).cast(x, y, angle, max_range)``: arrays of world
    coordinates (m) and angles (rad) broadcast together; returns ranges (m) of that shape."""

    name = "march"

    def __init__(self, smap, cache_dir=None):
        self.smap = smap
        field = load_or_build("safe_field_" + smap.key, lambda: build_safe_field(smap.blocking), cache_dir)
        if field.shape != (smap.shape[0] + 2, smap.shape[1] + 2):  # a stale or foreign cache file
            field = build_safe_field(smap.blocking)
        self.field = np.ascontiguousarray(field).ravel()
        self.padded_width = smap.shape[1] + 2
        self.padded_height = smap.shape[0] + 2
        self.last_iterations = 0

    def cast(self, x, y, angle, max_range):
        x, y, angle = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64),
                                          np.asarray(angle, dtype=np.float64))
        shape = x.shape
        res = float(self.smap.resolution)
        ox, oy = self.smap.origin
        gx = (x.ravel() - ox) / res + 1.0  # padded grid units
        gy = (y.ravel() - oy) / res + 1.0
        ranges = self._cast_grid(gx, gy, angle.ravel(), float(max_range) / res)
        return np.minimum(ranges * res, max_range).reshape(shape)

    def _cast_grid(self, gx, gy, angle, reach):
        field, Wp, Hp = self.field, float(self.padded_width), self.padded_height
        n = gx.size
        out = np.full(n, reach)
        cx, cy = np.floor(gx), np.floor(gy)
        with np.errstate(invalid="ignore"):
            inside = (cx >= 1) & (cx < Wp - 1) & (cy >= 1) & (cy < Hp - 1) & np.isfinite(angle)
        idx = np.flatnonzero(inside)
        v = field.take((cy[idx] * Wp + cx[idx]).astype(np.int64))
        out[idx[v == BLOCK]] = 0.0
        keep = v < OUTSIDE
        idx, v = idx[keep], v[keep]
        x0, y0, cx, cy = gx[idx], gy[idx], cx[idx], cy[idx]
        ux, uy = np.cos(angle[idx]), np.sin(angle[idx])
        # A component so small that EPS * |u| is below the rounding of the coordinate would
        # make a boundary step land back in the same cell; such rays are exactly axis-parallel
        # for all practical purposes (1e-6 cell of drift per cell travelled).
        ux[np.abs(ux) < TINY_DIRECTION] = 0.0
        uy[np.abs(uy) < TINY_DIRECTION] = 0.0
        with np.errstate(divide="ignore"):
            ix = np.where(ux != 0.0, 1.0 / ux, 1e30)
            iy = np.where(uy != 0.0, 1.0 / uy, 1e30)
        bx = (ux >= 0.0) - x0  # next boundary = cx + (ux >= 0): t = (cx + bx) * ix
        by = (uy >= 0.0) - y0
        t = np.zeros(idx.size)
        alive = np.ones(idx.size, dtype=bool)
        n_alive = idx.size
        scale = 1.0 / SAFE_SCALE
        max_iterations = 2 * int(reach) + 16  # a cell step per iteration at worst
        it = 0
        while n_alive and it < max_iterations:
            it += 1
            te = np.minimum((cx + bx) * ix, (cy + by) * iy)
            te += EPS
            tj = v * scale
            tj += t
            np.maximum(tj, te, out=t)
            np.floor(x0 + t * ux, out=cx)
            np.floor(y0 + t * uy, out=cy)
            v = field.take((cy * Wp + cx).astype(np.int64))
            done = v >= OUTSIDE
            done |= t >= reach
            done &= alive
            if not done.any():
                continue
            d = np.flatnonzero(done)
            hit = (v[d] == BLOCK) & (t[d] < reach)
            out[idx[d[hit]]] = t[d[hit]] - EPS
            alive[d] = False
            n_alive -= d.size
            # park finished rays in their start cell (free, in range) until the next compaction
            ux[d] = uy[d] = t[d] = v[d] = 0
            cx[d], cy[d] = np.floor(x0[d]), np.floor(y0[d])
            if n_alive and n_alive < alive.size // 2:
                k = np.flatnonzero(alive)
                x0, y0, ux, uy, ix, iy, bx, by, t, cx, cy, v, idx = (
                    a.take(k) for a in (x0, y0, ux, uy, ix, iy, bx, by, t, cx, cy, v, idx))
                alive = np.ones(k.size, dtype=bool)
        self.last_iterations = it
        if n_alive:  # numerically stuck rays (never seen): finish them exactly, one by one
            from .raycast_reference import _Traversal
            trav = _Traversal.of(self.smap)
            res = float(self.smap.resolution)
            for i in np.flatnonzero(alive):
                j = idx[i]
                a = np.arctan2(np.sin(angle[j]), np.cos(angle[j]))
                out[j] = trav.cast((gx[j] - 1) * res + self.smap.origin[0], (gy[j] - 1) * res + self.smap.origin[1],
                                   float(a), reach * res) / res
        return out
