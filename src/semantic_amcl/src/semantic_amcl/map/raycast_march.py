"""Fast ray caster: an exact grid traversal of all rays at once, in numpy.

All rays advance in lock step, one numpy pass per step. A ray whose direction is closer to
the x axis ("x-major") walks *row by row*, a y-major one column by column (it is handled in
the transposed grid, so the same code serves both). Each step takes the larger of

* a **row step**: the ray leaves its current row at the next horizontal cell boundary, and
  a precomputed run length says how many free cells follow the current one along the row,
  so whether the ray meets a blocking cell in this row, and where, is known in one lookup;
  the next row's entry cell is checked when the ray lands in it (exact, Amanatides & Woo
  visited cell by cell, a row at a time);
* a **safe jump**: a distance no ray starting anywhere in the current cell, in the ray's octant
  of directions, can travel without leaving free space: the larger of the isotropic one
  (sphere tracing, range_libc's "ray marching": the distance transform of the blocking mask
  dilated by one cell) and a directional one (a chamfer distance transform restricted to the
  45 deg cone of the octant, made conservative for the whole cell, see ``_octant_safe``),
  which carries a ray leaving a wall's side across a room in one step.

So no blocking cell is ever skipped and the range is the exact entry distance into the first
blocking cell, the same as :mod:`.raycast_reference` up to rounding (1e-9 m) and, with
probability ~1e-6 per beam, where a beam clips a blocking cell's corner by less than 1e-6
cell. A beam grazing a corridor wall costs one step per row it crosses, not per cell; the
average beam of a 2 000 x 60 AMCL update on the Willow map takes 7 passes (12 with the
isotropic jump only).

Tables (built in ~0.5 s for the 1324 x 644 sample building; ``cache_dir`` keeps them on disk
keyed by the SensorMap's content hash, i.e. grid.digest() + the transparent classes): per cell
and per octant one float64 packing the safe distance (1/32 cell; codes for "blocking" and
"outside": a one-cell border ring) and the run length along the octant's major axis. 8 x 8
bytes per cell: 55 MB for the sample building at 0.05 m, 256 MB for 2000 x 2000 cells (a
2000 x 2000 x 360-bin uint16 range table would be 2.9 GB).

Why not a giant lookup table of ranges (range_libc's GLT) with angle bins? Its answers are
exact only from cell centres at bin angles; from the true particle position the error on
walls hit at a grazing angle is the lateral offset / tan(incidence), which is more than a cell
on ~12 % of the beams of a corridor map at 360 bins (6 % at 1440 bins, measured while
designing this on the synthetic building of the tests; trilinear interpolation with an exact
fallback reaches 99.3 % but falls back on 16 % of beams), and its build is a cast from every
free cell at every bin: ~2e8 rays for the sample building.
"""
import math

import numpy as np

from birs_planner.common.cache_files import load_or_build

#: safe-distance codes (low 16 bits of a table entry); distances stay below SAFE_CAP
BLOCK = 65535
OUTSIDE = 65534
SAFE_SCALE = 32.0  #: safe-distance units per cell
SAFE_CAP = 65000  #: (in table units)
RUN_UNIT = 65536.0  #: a table entry is run * RUN_UNIT + code (float64, exact)
COMPACT_BELOW = 0.5  #: compact the ray arrays when fewer than this fraction is still travelling
EPS = 1e-6  #: cells: how far past a cell boundary a step lands (well above float64 rounding)


def _safe_distance(obstacles):
    """Distance (cells) between the closest points of each cell's square and any obstacle square."""
    from scipy import ndimage
    dilated = ndimage.binary_dilation(obstacles, structure=np.ones((3, 3), dtype=bool))
    return ndimage.distance_transform_edt(~dilated)


def _octant_safe(obstacles):
    """Free distance (cells) of rays from anywhere in a cell with a direction between +a (columns)
    and +a +b (45 deg towards increasing rows): a directional distance transform.

    P = chamfer distance to the nearest obstacle in the lattice cone {m (1, 0) + n (1, 1)}, by one
    sweep from the last column (path length m + n sqrt 2, at most sec(22.5 deg) times the Euclidean
    distance). Every cell such a ray can enter lies in the lattice cone of the cell *behind*
    (c - (1, 0)); from there, an obstacle square is at least P cos(22.5 deg) - 1 - sqrt 2 away
    from any point of the cell's square (triangle inequality, half-diagonals)."""
    H, W = obstacles.shape
    P = np.empty((H, W))
    nxt = np.zeros(H)  # beyond the last column: outside, an obstacle
    diag = np.zeros(H)
    for i in range(W - 1, -1, -1):
        diag[:-1] = nxt[1:]
        col = np.minimum(nxt + 1.0, diag + math.sqrt(2.0))
        col[obstacles[:, i]] = 0.0
        P[:, i] = col
        nxt = col
    behind = np.zeros((H, W))
    behind[:, 1:] = P[:, :-1]
    return np.maximum(behind * math.cos(math.pi / 8) - 1.0 - math.sqrt(2.0), 0.0)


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


def check_table_size(h, w):
    """The tables index cells with 16-bit runs: ValueError past 65533 cells a side."""
    if max(h, w) + 2 > 65535:
        raise ValueError(f"grid of {w} x {h} cells is too large for the march caster (max 65533 per side)")


def build_tables(blocking, packed=False):
    """(8, Hp * Wp) float64 tables of a bool blocking mask, Hp, Wp = H + 2, W + 2 (module docstring).

    One block per octant of ray directions: block 4 f + 2 sa + sb is for rays of frame f (0: the
    padded grid, x-major rays; 1: its transpose, y-major rays) going towards -a if sa else +a
    and towards -b if sb else +b (a = the frame's columns, b = its rows). An entry packs
    ``run * RUN_UNIT + code``: the signed run length along a, and the safe distance for that
    octant (max of the isotropic and the octant's directional one, 1/32 cell) or BLOCK / OUTSIDE.

    ``packed``: the native kernel's uint32 form instead, ``|run| << 16 | code`` (the sign of a
    run is its octant's, which the kernel knows): the reference for the C build, raycast_native.native_tables."""
    H, W = blocking.shape
    check_table_size(H, W)
    obstacles = np.ones((H + 2, W + 2), dtype=bool)
    obstacles[1:-1, 1:-1] = blocking
    iso = _safe_distance(obstacles)
    blocks = []
    for frame_iso, frame_obst in ((iso, obstacles), (iso.T, obstacles.T)):
        special = np.zeros(frame_obst.shape)
        special[frame_obst] = OUTSIDE
        inner = np.zeros(frame_obst.shape, dtype=bool)
        inner[1:-1, 1:-1] = True
        special[frame_obst & inner] = BLOCK
        for sa in (False, True):
            fa = (slice(None), slice(None, None, -1)) if sa else (slice(None), slice(None))
            run = _runs_forward(frame_obst[fa])[fa]
            signed_run = None if packed else (-1.0 if sa else 1.0) * run  # runs towards -a are negative
            for sb in (False, True):
                f = (slice(None, None, -1) if sb else slice(None), fa[1])
                octant = _octant_safe(frame_obst[f])[f]
                safe = np.minimum(np.floor(np.maximum(frame_iso, octant) * SAFE_SCALE), SAFE_CAP)
                code = np.where(frame_obst, special, safe)
                if packed:
                    blocks.append(((run << np.uint32(16)) | code.astype(np.uint32)).ravel())
                else:
                    blocks.append((signed_run * RUN_UNIT + code).ravel())
    return np.stack(blocks)


def table_shape(smap):
    """(8, Hp * Wp): one block per octant over the padded grid (Hp, Wp = H + 2, W + 2)."""
    return 8, (smap.shape[0] + 2) * (smap.shape[1] + 2)


def march_tables(smap, cache_dir=None):
    """The (8, Hp * Wp) tables of a SensorMap (see build_tables), from the disk cache when there."""
    tables = load_or_build("march_tables_v3_" + smap.key, lambda: build_tables(smap.blocking), cache_dir,
                           table_shape(smap), np.float64)
    return np.ascontiguousarray(tables)


class MarchCaster:
    """Class-aware exact ray casting of many rays at once (pure numpy).

    ``MarchCaster(SensorMap.from_grid(grid)).cast(x, y, angle, max_range)``: arrays of world
    coordinates (m) and angles (rad) broadcast together; returns ranges (m) of that shape."""

    name = "march"

    def __init__(self, smap, cache_dir=None):
        self.smap = smap
        Hp, Wp = smap.shape[0] + 2, smap.shape[1] + 2
        self.table = march_tables(smap, cache_dir).ravel()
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

    def _cast_grid(self, gx, gy, angle, reach, ux=None, uy=None):
        table = self.table
        Hp, Wp = self.padded_shape
        n = gx.size
        out = np.full(n, reach)
        with np.errstate(invalid="ignore"):
            cx, cy = np.floor(gx), np.floor(gy)
            inside = (cx >= 1) & (cx < Wp - 1) & (cy >= 1) & (cy < Hp - 1) & np.isfinite(angle)
        idx = np.flatnonzero(inside)
        w = table.take((cy[idx] * Wp + cx[idx]).astype(np.int64)) if idx.size < n else \
            table.take((cy * Wp + cx).astype(np.int64))
        code = w - np.floor(w * (1.0 / RUN_UNIT)) * RUN_UNIT
        start_blocked = code == BLOCK
        if start_blocked.any():
            out[idx[start_blocked]] = 0.0
        free = code < OUTSIDE
        if idx.size < n or not free.all():  # the usual case, every ray from a free cell, skips this
            idx = idx[free]
            gx, gy, angle = gx[idx], gy[idx], angle[idx]
            ux = None if ux is None else ux[idx]
            uy = None if uy is None else uy[idx]
        else:
            idx = None
        if gx.size == 0:
            return out
        if ux is None:
            ux, uy = np.cos(angle), np.sin(angle)
        # Each ray in its own frame: (a, b) = (x, y) for x-major rays, (y, x) for y-major ones
        # (which then use the tables of the transposed grid); a is the major axis.
        xmaj = np.abs(ux) >= np.abs(uy)
        a0 = np.where(xmaj, gx, gy)
        b0 = np.where(xmaj, gy, gx)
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
        doff = np.where(xmaj, 0.0, 4 * block_size) + np.where(fwd, 0.0, 2 * block_size) + \
            np.where(ub < 0, block_size, 0.0)
        if idx is None:
            idx = np.arange(n)
        ca, cb = np.floor(a0), np.floor(b0)
        v, run = np.empty(idx.size), np.empty(idx.size)
        t = np.zeros(idx.size)
        alive = np.ones(idx.size, dtype=bool)
        n_alive = idx.size
        scale = 1.0 / SAFE_SCALE
        max_iterations = 2 * int(reach) + 16  # at worst one cell per pass
        inv_unit = 1.0 / RUN_UNIT
        # work buffers, reallocated at each compaction (numpy passes write into them in place)
        f1, f2, w, fi, done = np.empty(t.size), np.empty(t.size), np.empty(t.size), np.empty(t.size, np.int64), \
            np.empty(t.size, bool)
        np.multiply(cb, stride, out=f1)
        f1 += ca
        f1 += doff
        it = 0
        while it < max_iterations:
            it += 1
            fi[...] = f1  # flat table index of each ray's cell (exact: < 2^53)
            table.take(fi, out=w, mode="clip")  # indices are valid; "raise" with out= buffers
            np.multiply(w, inv_unit, out=run)
            np.floor(run, out=run)
            np.multiply(run, RUN_UNIT, out=v)
            np.subtract(w, v, out=v)
            np.greater_equal(v, OUTSIDE, out=done)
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
                if n_alive < COMPACT_BELOW * alive.size:
                    k = np.flatnonzero(alive)
                    a0, b0, ua, ub, ia, ib, ba, bb, stride, doff, t, ca, cb, v, run, idx = (
                        arr.take(k) for arr in (a0, b0, ua, ub, ia, ib, ba, bb, stride, doff, t, ca, cb, v, run, idx))
                    alive = np.ones(k.size, dtype=bool)
                    f1, f2, w, fi, done = np.empty(k.size), np.empty(k.size), np.empty(k.size), \
                        np.empty(k.size, np.int64), np.empty(k.size, bool)
            # reaching the next blocking cell of this row, or leaving the row first ...
            np.add(ca, run, out=f1)
            f1 += ba
            f1 *= ia
            np.add(cb, bb, out=f2)
            f2 *= ib
            np.minimum(f1, f2, out=f1)
            # ... or a safe jump, whichever goes further
            np.multiply(v, scale, out=f2)
            f2 += t
            np.maximum(f2, f1, out=t)
            np.multiply(t, ua, out=f1)
            f1 += a0
            np.floor(f1, out=ca)
            np.multiply(t, ub, out=f1)
            f1 += b0
            np.floor(f1, out=cb)
            np.multiply(cb, stride, out=f1)
            f1 += ca
            f1 += doff
        self.last_iterations = it
        if n_alive and it >= max_iterations:  # numerically stuck rays (never seen): finish them one by one
            from .raycast_reference import _Traversal
            trav = _Traversal.of(self.smap)
            res = float(self.smap.resolution)
            ox, oy = self.smap.origin
            for j in idx[alive]:
                out[j] = trav.cast((gx[j] - 1) * res + ox, (gy[j] - 1) * res + oy, float(angle[j]), reach * res) / res
        return out
