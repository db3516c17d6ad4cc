"""Fast ray caster: an exact grid traversal of all rays at once, in numpy.

All rays advance in lock step, one numpy pass per step. A ray whose direction is closer to
the x axis ("x-major") walks *row by row*, a y-major one column by column (it is handled in
the transposed grid, so the same code serves both). Each step takes the larger of

* a **row step**: the ray leaves its current row at the next horizontal cell boundary, and
  a precomputed run length says how many free cells follow the current one along the row,
  so whether the ray meets a blocking cell in this row, and where, is known in one lookup;
  the next row's entry cell is checked when the ray lands in it (exact, Amanatides & Woo
  visited cell by cell, a row at a time);
* a **safe jump**: the distance from the current cell to the nearest blocking cell (any
  direction, from anywhere in the cell: sphere tracing, range_libc's "ray marching"), which
  carries diagonal rays across open space in a few steps.

So no blocking cell is ever skipped and the range is the exact entry distance into the first
blocking cell, the same as :mod:`.raycast_reference` up to rounding (1e-9 m) and, with
probability ~1e-6 per beam, where a beam clips a blocking cell's corner by less than 1e-6
cell. A beam grazing a corridor wall costs one step per row it crosses, not per cell.

Tables (built in ~0.1 s for a 1300 x 650 grid; ``cache_dir`` keeps them on disk keyed by the
SensorMap's content hash): per cell and per run direction (+x, -x, +y, -y) one uint32 packing
the safe distance (low 16 bits, 1/32 cell; codes for "blocking" and "outside": a one-cell
border ring) and the run length (high 16 bits). 4 x 4 bytes per cell: 14 MB for the sample
building at 0.05 m, 3 GB would be 2000 x 2000 x 360 angle bins x uint16 of a lookup table.

Why not a giant lookup table of ranges (range_libc's GLT) with angle bins? Its answers are
exact only from cell centres at bin angles; from the true particle position the error on
walls hit at a grazing angle is the lateral offset / tan(incidence), which is more than a cell
on ~12 % of the beams of a corridor map at 360 bins (7 % at 1440 bins, measured while
designing this on the synthetic building of the tests; trilinear interpolation with an exact
fallback reaches 99.3 % but falls back on 16 % of beams), and its build is a cast from every
free cell at every bin: ~2e8 rays for the sample building.
"""
import os

import numpy as np

#: safe-distance codes (low 16 bits of a table entry); distances stay below SAFE_CAP
BLOCK = 65535
OUTSIDE = 65534
SAFE_SCALE = 32.0  #: safe-distance units per cell
SAFE_CAP = 65000  #: (in table units)
RUN_UNIT = 65536.0  #: a table entry is run * RUN_UNIT + code (float64, exact)
EPS = 1e-6  #: cells: how far past a cell boundary a step lands (well above float64 rounding)


def _safe_distance(obstacles):
    """uint16 distance (1/32 cell) between the closest points of each cell's square and any obstacle square."""
    from scipy import ndimage
    dilated = ndimage.binary_dilation(obstacles, structure=np.ones((3, 3), dtype=bool))
    dist = ndimage.distance_transform_edt(~dilated)
    return np.minimum(np.floor(dist * SAFE_SCALE), SAFE_CAP).astype(np.uint32)


def _runs_forward(obstacles):
    """Per cell, how many consecutive non-obstacle cells follow it along +x (columns), uint32."""
    H, W = obstacles.shape
    cols = np.arange(W, dtype=np.int64)
    nxt = np.where(obstacles, cols[None, :], W)
    nxt = np.minimum.accumulate(nxt[:, ::-1], axis=1)[:, ::-1]  # first obstacle at or after each column
    after = np.empty_like(nxt)
    after[:, :-1] = nxt[:, 1:]
    after[:, -1] = W
    return np.minimum(after - cols[None, :] - 1, 65535).astype(np.uint32)


def build_tables(blocking):
    """(4, Hp * Wp) uint32 tables of a bool blocking mask, Hp, Wp = H + 2, W + 2 (see module docstring).

    Blocks 0, 1 are rows of the padded grid (run along +x, -x); blocks 2, 3 are rows of its
    transpose (run along +y, -y)."""
    H, W = blocking.shape
    if max(H, W) + 2 > 65535:
        raise ValueError(f"grid of {W} x {H} cells is too large for the march caster (max 65533 per side)")
    obstacles = np.ones((H + 2, W + 2), dtype=bool)
    obstacles[1:-1, 1:-1] = blocking
    code = _safe_distance(obstacles)
    code[1:-1, 1:-1][blocking] = BLOCK
    code[0, :] = code[-1, :] = OUTSIDE
    code[:, 0] = code[:, -1] = OUTSIDE
    blocks = []
    for frame_code, frame_obst in ((code, obstacles), (code.T, obstacles.T)):
        fwd = _runs_forward(frame_obst).astype(np.float64)
        bwd = _runs_forward(frame_obst[:, ::-1])[:, ::-1].astype(np.float64)
        blocks.append((fwd * RUN_UNIT + frame_code).ravel())
        blocks.append((-bwd * RUN_UNIT + frame_code).ravel())  # runs towards -x are negative
    return np.stack(blocks)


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
        Hp, Wp = smap.shape[0] + 2, smap.shape[1] + 2
        tables = load_or_build("march_tables_v2_" + smap.key, lambda: build_tables(smap.blocking), cache_dir)
        if tables.shape != (4, Hp * Wp) or tables.dtype != np.float64:  # stale or foreign cache file
            tables = build_tables(smap.blocking)
        self.table = np.ascontiguousarray(tables).ravel()
        self.padded_shape = (Hp, Wp)
        self.last_iterations = 0  #: numpy passes of the last cast (for benchmarks)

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
        table = self.table
        Hp, Wp = self.padded_shape
        n = gx.size
        out = np.full(n, reach)
        with np.errstate(invalid="ignore"):
            cx, cy = np.floor(gx), np.floor(gy)
            inside = (cx >= 1) & (cx < Wp - 1) & (cy >= 1) & (cy < Hp - 1) & np.isfinite(angle)
        idx = np.flatnonzero(inside)
        code = np.mod(table.take((cy[idx] * Wp + cx[idx]).astype(np.int64)), RUN_UNIT)
        out[idx[code == BLOCK]] = 0.0
        idx = idx[code < OUTSIDE]
        if idx.size == 0:
            return out
        ux, uy = np.cos(angle[idx]), np.sin(angle[idx])
        # Each ray in its own frame: (a, b) = (x, y) for x-major rays, (y, x) for y-major ones
        # (which then use the tables of the transposed grid); a is the major axis.
        xmaj = np.abs(ux) >= np.abs(uy)
        a0 = np.where(xmaj, gx[idx], gy[idx])
        b0 = np.where(xmaj, gy[idx], gx[idx])
        ua = np.where(xmaj, ux, uy)
        ub = np.where(xmaj, uy, ux)
        ia = 1.0 / ua  # |ua| >= 1/sqrt(2)
        with np.errstate(divide="ignore"):
            ib = np.where(ub != 0.0, 1.0 / ub, 1e30)
        fwd = ua > 0
        # blocking cell in the row at ca + sgn (r + 1): its entry boundary, EPS inside it
        ba = np.where(fwd, 1.0 + EPS, -EPS) - a0
        # exit of the current row: the next boundary of b, EPS past it
        bb = np.where(ub > 0, 1.0 + EPS, np.where(ub < 0, -EPS, 1.0)) - b0
        stride = np.where(xmaj, float(Wp), float(Hp))
        block_size = float(Hp * Wp)
        doff = np.where(xmaj, 0.0, 2 * block_size) + np.where(fwd, 0.0, block_size)
        ca, cb = np.floor(a0), np.floor(b0)
        t = np.zeros(idx.size)
        alive = np.ones(idx.size, dtype=bool)
        n_alive = idx.size
        scale = 1.0 / SAFE_SCALE
        max_iterations = 2 * int(reach) + 16  # at worst one cell per pass
        it = 0
        while it < max_iterations:
            it += 1
            w = table.take((cb * stride + ca + doff).astype(np.int64))
            run = np.floor(w * (1.0 / RUN_UNIT))
            v = w - run * RUN_UNIT
            done = v >= OUTSIDE
            if it % 4 == 0:
                done |= t >= reach
            done &= alive
            if done.any():
                d = np.flatnonzero(done)
                hit = (v[d] == BLOCK) & (t[d] < reach)
                dh = d[hit]
                if dh.size:  # exact entry into the hit cell: the later of its two slab entries
                    ea = (ca[dh] + (ua[dh] < 0) - a0[dh]) * ia[dh]
                    with np.errstate(invalid="ignore"):
                        eb = np.where(ub[dh] != 0.0, (cb[dh] + (ub[dh] < 0) - b0[dh]) * ib[dh], -np.inf)
                    out[idx[dh]] = np.maximum(np.maximum(ea, eb), 0.0)
                alive[d] = False
                n_alive -= d.size
                if n_alive == 0:
                    break
                # park finished rays in their start cell (free, in range) until the next compaction
                ua[d] = ub[d] = t[d] = 0.0
                ca[d], cb[d] = np.floor(a0[d]), np.floor(b0[d])
                v[d] = run[d] = 0.0
                if n_alive < alive.size // 2:
                    k = np.flatnonzero(alive)
                    a0, b0, ua, ub, ia, ib, ba, bb, stride, doff, t, ca, cb, v, run, idx = (
                        arr.take(k) for arr in (a0, b0, ua, ub, ia, ib, ba, bb, stride, doff, t, ca, cb, v, run, idx))
                    alive = np.ones(k.size, dtype=bool)
            t_row = (ca + run + ba) * ia  # reaching the next blocking cell of this row
            np.minimum(t_row, (cb + bb) * ib, out=t_row)  # or leaving the row first
            jump = v * scale
            jump += t
            np.maximum(jump, t_row, out=t)
            np.floor(a0 + t * ua, out=ca)
            np.floor(b0 + t * ub, out=cb)
        self.last_iterations = it
        if n_alive and it >= max_iterations:  # numerically stuck rays (never seen): finish them one by one
            from .raycast_reference import _Traversal
            trav = _Traversal.of(self.smap)
            res = float(self.smap.resolution)
            ox, oy = self.smap.origin
            for j in idx[alive]:
                out[j] = trav.cast((gx[j] - 1) * res + ox, (gy[j] - 1) * res + oy, float(angle[j]), reach * res) / res
        return out
