"""Exact grid traversal of laser beams (Amanatides & Woo 1987), one beam or all beams at once.

A beam from cell coordinates (sx, sy) to (ex, ey) (metres / resolution, relative to the map
origin, so cell (c, r) covers [c, c+1) x [r, r+1)) visits every cell its segment passes through,
in order, with 4-connected steps: at each step it crosses either a vertical grid line (column
changes) or a horizontal one (row changes). When both are crossed at the same parameter t (the
beam goes exactly through a grid corner) the row steps first, as in Amanatides-Woo's
``if tMaxX < tMaxY: step x else: step y``. Because consecutive cells always share an edge, a beam
cannot slip between two diagonal neighbours: a one-cell wall drawn with 8-connected cells (a
diagonal staircase) stops every beam, which a Bresenham line or sampling at sub-cell steps
would not guarantee.

:func:`traverse_loop` is the textbook algorithm for one beam (the reference in tests);
:func:`traverse` computes all cells of all beams with numpy in closed form: a beam with
nx = |c1 - c0| column crossings and ny = |r1 - r0| row crossings visits exactly 1 + nx + ny
cells. The k-th column crossing happens at t_k = (x_k - sx) / dx; the row there is the row
*after* any row crossing at the same t (the tie rule), i.e. floor(y(t_k)) going up and
ceil(y(t_k)) - 1 going down, and symmetrically for row crossings (the column *before* a
simultaneous column crossing). The two agree cell for cell except when a crossing falls within
rounding error (~1e-15 cells) of a grid corner.
"""
import math

import numpy as np


def traverse_loop(sx, sy, ex, ey):
    """Cells (col, row) from the cell of (sx, sy) to the cell of (ex, ey), Amanatides-Woo, in order."""
    c0, r0 = math.floor(sx), math.floor(sy)
    c1, r1 = math.floor(ex), math.floor(ey)
    dx, dy = ex - sx, ey - sy
    step_c = 1 if dx > 0 else -1
    step_r = 1 if dy > 0 else -1
    nx, ny = abs(c1 - c0), abs(r1 - r0)
    c, r = c0, r0
    cells = [(c, r)]
    kx = ky = 1  # index of the next column / row boundary to cross
    for _ in range(nx + ny):
        # parameter t of the next boundary crossing on each axis (inf once that axis is done)
        tx = ty = math.inf
        if kx <= nx:
            tx = ((c0 + kx if step_c > 0 else c0 + 1 - kx) - sx) / dx
        if ky <= ny:
            ty = ((r0 + ky if step_r > 0 else r0 + 1 - ky) - sy) / dy
        if tx < ty:
            c += step_c
            kx += 1
        else:
            r += step_r
            ky += 1
        cells.append((c, r))
    return cells


def _crossings(n, a0, a_dir, sa, sb, slope, fold, a_out, b_out, pos, beam_out=None, beam_ids=None):
    """Cells entered at the grid-line crossings of one axis ("a"), for beams of one quadrant.

    Per beam: ``n`` crossings of lines a = const, start cell ``a0`` on that axis, start
    coordinates ``sa``, ``sb`` on both axes, ``slope`` = db/da; ``a_dir`` (+1/-1, the direction
    along a) and ``fold`` (+1/-1) are the same for all these beams. The other axis' cell at a
    crossing is floor(b) for fold = +1 and ceil(b) - 1 = -floor(-b) - 1 for fold = -1, which
    decides which side of a grid corner the beam is on when it crosses both lines at once (see
    the module docstring). Writes the cells into ``a_out``/``b_out`` (and the beam ids into
    ``beam_out``) from index ``pos`` on; returns the index after the last one written.
    (b is not clipped to the beam's extent: in exact arithmetic it lies within it, and a rounding
    slip can only happen at a grid corner, where either neighbour is a cell the beam touches.)
    """
    N = int(n.sum())
    if N == 0:
        return pos
    local = np.repeat(np.arange(n.size, dtype=np.int64), n)
    j = np.arange(N, dtype=np.int64)
    first = np.cumsum(n) - n  # index of each beam's first crossing
    # k-th crossing (k = j - first + 1): cell a0 + a_dir * k, at the line a0 + (a_dir < 0) + a_dir * k
    out = a_out[pos:pos + N]
    np.add((a0 + a_dir * (1 - first))[local], a_dir * j, out=out)
    k = j - (first - 1)[local]
    p = fold * (sb + (a0 + (a_dir < 0) - sa) * slope)  # fold * b at the k-th line: p + q * k
    q = fold * a_dir * slope
    z = np.floor(p[local] + q[local] * k)
    if fold < 0:
        np.negative(z, out=z)
        z -= 1.0
    b_out[pos:pos + N] = z
    if beam_out is not None:
        beam_out[pos:pos + N] = beam_ids[local]
    return pos + N


def traverse(sx, sy, ex, ey, with_beam=True):
    """All cells of many beams at once.

    ``sx, sy`` (scalars or arrays) and ``ex, ey`` (arrays of B beams) are cell coordinates.
    Returns ``(beam, col, row)`` int64 arrays: every cell of every beam (unordered within a
    beam), ``beam`` telling which beam it belongs to. Each beam includes its start and end cells.
    With ``with_beam=False`` only ``(col, row)`` is returned (cheaper).
    """
    ex = np.asarray(ex, dtype=np.float64).ravel()
    ey = np.asarray(ey, dtype=np.float64).ravel()
    B = ex.size
    sx = np.broadcast_to(np.asarray(sx, dtype=np.float64).ravel(), (B,))
    sy = np.broadcast_to(np.asarray(sy, dtype=np.float64).ravel(), (B,))
    c0, r0 = np.floor(sx).astype(np.int64), np.floor(sy).astype(np.int64)
    c1, r1 = np.floor(ex).astype(np.int64), np.floor(ey).astype(np.int64)
    nx, ny = np.abs(c1 - c0), np.abs(r1 - r0)
    dx, dy = ex - sx, ey - sy
    with np.errstate(divide="ignore", invalid="ignore"):
        # a beam only has crossings on an axis it moves along, so inf/nan slopes are never used
        slope_yx = np.where(dx != 0, dy / dx, 0.0)
        slope_xy = np.where(dy != 0, dx / dy, 0.0)
    total = B + int(nx.sum()) + int(ny.sum())
    col = np.empty(total, dtype=np.int64)
    row = np.empty(total, dtype=np.int64)
    beam = np.empty(total, dtype=np.int64) if with_beam else None
    col[:B], row[:B] = c0, r0
    if with_beam:
        beam[:B] = np.arange(B)
    pos = B
    right, up = dx > 0, dy > 0
    for qx in (1, -1):  # one quadrant of directions at a time: the signs are then constants
        for qy in (1, -1):
            sel = np.flatnonzero((right if qx > 0 else ~right) & (up if qy > 0 else ~up))
            if sel.size == 0:
                continue
            # column crossings: the row is the one *after* a simultaneous row crossing (rows step first)
            pos = _crossings(nx[sel], c0[sel], qx, sx[sel], sy[sel], slope_yx[sel], qy, col, row, pos, beam, sel)
            # row crossings: the column is the one *before* a simultaneous column crossing
            pos = _crossings(ny[sel], r0[sel], qy, sy[sel], sx[sel], slope_xy[sel], -qx, row, col, pos, beam, sel)
    if not with_beam:
        return col, row
    return beam, col, row


def cast_ranges(blocking, resolution, origin, pose, angles, range_max, first_step=2.0):
    """Ranges a perfect laser at ``pose`` (x, y, yaw) would measure in a grid.

    ``blocking`` is an (H, W) bool array of cells that stop a beam (occupied and not transparent).
    The range is the distance to where the beam *enters* the first blocking cell, or ``inf``
    when nothing blocks it within ``range_max``. Cells outside the grid do not block.
    Beams are traversed in growing pieces (``first_step`` metres, then doubling) and only those
    still unblocked go on, so short beams cost little. Used to simulate scans in tests and benchmarks.
    """
    angles = np.asarray(angles, dtype=np.float64).ravel()
    x, y, yaw = (float(v) for v in pose)
    sx = (x - origin[0]) / resolution
    sy = (y - origin[1]) / resolution
    ux, uy = np.cos(yaw + angles), np.sin(yaw + angles)
    H, W = blocking.shape
    ranges = np.full(angles.shape, np.inf)
    todo = np.arange(angles.size)
    t0, step = 0.0, first_step / resolution
    reach = range_max / resolution
    while todo.size and t0 < reach:
        t1 = min(t0 + step, reach)
        bx, by = ux[todo], uy[todo]
        beam, col, row = traverse(sx + t0 * bx, sy + t0 * by, sx + t1 * bx, sy + t1 * by)
        inside = (col >= 0) & (col < W) & (row >= 0) & (row < H)
        hit = np.zeros(beam.shape, dtype=bool)
        hit[inside] = blocking[row[inside], col[inside]]
        if hit.any():
            b, c, r = beam[hit], col[hit], row[hit]
            vx, vy = bx[b], by[b]
            # entry parameter of a cell along its ray: the later of its two axis entry times
            with np.errstate(divide="ignore", invalid="ignore"):
                tx = np.where(vx > 0, (c - sx) / vx, np.where(vx < 0, (c + 1 - sx) / vx, -np.inf))
                ty = np.where(vy > 0, (r - sy) / vy, np.where(vy < 0, (r + 1 - sy) / vy, -np.inf))
            t_enter = np.maximum(np.maximum(tx, ty), 0.0)
            first = np.full(todo.size, np.inf)
            np.minimum.at(first, b, t_enter)
            done = np.isfinite(first)
            ranges[todo[done]] = first[done] * resolution
            todo = todo[~done]
        t0, step = t1, 2 * step
    ranges[ranges > range_max] = np.inf
    return ranges
