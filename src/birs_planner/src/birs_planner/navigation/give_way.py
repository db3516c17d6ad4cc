"""Giving way: how two robots that meet head-on where they cannot pass get out of each other's way.

Door reservations (birs_planner.planning.fleet) keep two robots out of one narrow door, but a corridor
is a room: nothing reserves it, and one too narrow to pass in (Office A's corridor 121 with
two Jackals) ends with both robots stopped nose to nose, each waiting for the other, until
both goals time out. The rule here, which every follower applies on its own from what it knows
(the others' poses on /birs/fleet and their published plans):

1. A robot stopped for another one, with no path around it, and whose spot that other robot's
   path goes through, is in a *head-on block* (:func:`blocks_path`).
2. Of the two, the one whose name sorts later gives way (:func:`gives_way`): a fixed priority
   that both compute alike without talking, as a traffic rule does (Open-RMF's traffic
   negotiation settles conflicts by priority too). The other keeps its place. If the robot due
   to give way finds no refuge, the other one tries after ``robot_yield_timeout``.
3. Giving way: drive to the nearest reachable spot that is clear of the other robot's remaining
   path by a margin (:func:`find_refuge`): a recess, a wider part of the corridor, a room
   through its door; then wait there until the other robot's path no longer conflicts with
   this robot's own (:func:`paths_conflict`), and carry on.

Pure functions on numpy arrays (no ROS): the waypoint follower calls them.
"""
import math

import numpy as np


def gives_way(me, other):
    """Does robot ``me`` give way to ``other`` in a head-on block? The later name does."""
    return str(me) > str(other)


def remaining_path(points, xy):
    """The part of ``points`` ((N, 2) path) from its point nearest ``xy`` on: what is left of a
    robot's published plan where it stands now."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if not len(pts):
        return pts
    k = int(np.argmin(np.hypot(pts[:, 0] - xy[0], pts[:, 1] - xy[1])))
    return pts[k:]


def distance_to_path(points, xy):
    """Shortest distance (m) from ``xy`` to the points of a path (inf for an empty path)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if not len(pts):
        return math.inf
    return float(np.min(np.hypot(pts[:, 0] - xy[0], pts[:, 1] - xy[1])))


def blocks_path(other_path, xy, clearance):
    """Is ``xy`` within ``clearance`` of ``other_path`` (what is left of the other's plan)?"""
    return distance_to_path(other_path, xy) < clearance


def paths_conflict(path_a, path_b, clearance, step=0.1):
    """Do two paths come within ``clearance`` of each other anywhere (each resampled at ``step``
    m so that sparse plans are compared along their segments)?"""
    a, b = _densify(path_a, step), _densify(path_b, step)
    if not len(a) or not len(b):
        return False
    from scipy.spatial import cKDTree
    d, _ = cKDTree(b).query(a, k=1, distance_upper_bound=clearance)
    return bool(np.any(np.isfinite(d)))


def _densify(points, step):
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(pts) < 2:
        return pts
    out = [pts[:1]]
    for p, q in zip(pts[:-1], pts[1:]):
        n = max(int(math.ceil(math.hypot(*(q - p)) / step)), 1)
        t = np.arange(1, n + 1)[:, None] / n
        out.append(p + (q - p) * t)
    return np.concatenate(out)


def find_refuge(free, origin, resolution, start, keep_clear, clearance, avoid=(), avoid_radius=0.0,
                max_distance=10.0, depth=0.3):
    """The spot (x, y) to give way at, or None when there is none within ``max_distance``.

    ``free`` (H, W) bool: cells the robot's centre may be on (not the costmap's lethal cells), of a grid
    with ``origin`` (x, y of cell (0, 0)'s corner) and ``resolution``. The spot is reachable from
    ``start`` through free cells without coming within ``avoid_radius`` of any of ``avoid``
    [(x, y)] (the other robots; closer than that already, without getting closer), at least ``clearance`` from every point of ``keep_clear``
    ((N, 2): the other robot's remaining path), and the nearest such spot by path length, taken
    up to ``depth`` m further in when that moves it farther from the path (not on the edge of
    the region that is clear, where the other robot would brush past)."""
    from scipy import ndimage  # here, not at the top: a follower that never gives way runs without scipy (12 MiB)
    free = np.asarray(free, dtype=bool)
    h, w = free.shape
    res = float(resolution)

    def cell(x, y):
        return int(math.floor((x - origin[0]) / res)), int(math.floor((y - origin[1]) / res))
    c0, r0 = cell(*start)
    reach = int(math.ceil(max_distance / res))
    rows = slice(max(r0 - reach, 0), min(r0 + reach + 1, h))
    cols = slice(max(c0 - reach, 0), min(c0 + reach + 1, w))
    if not (rows.start <= r0 < rows.stop and cols.start <= c0 < cols.stop):
        return None
    window = free[rows, cols].copy()
    yy, xx = np.mgrid[rows, cols]
    cx, cy = origin[0] + (xx + 0.5) * res, origin[1] + (yy + 0.5) * res
    for ax, ay in avoid:
        # a robot already closer than avoid_radius may still move away from it, not towards it
        radius = min(avoid_radius, 0.9 * math.hypot(start[0] - ax, start[1] - ay))
        window &= np.hypot(cx - ax, cy - ay) >= radius
    path = _densify(keep_clear, 0.5 * res)
    on_path = np.zeros(window.shape, dtype=bool)
    if len(path):
        pc = np.floor((path[:, 0] - origin[0]) / res).astype(int) - cols.start
        pr = np.floor((path[:, 1] - origin[1]) / res).astype(int) - rows.start
        ok = (pc >= 0) & (pc < window.shape[1]) & (pr >= 0) & (pr < window.shape[0])
        on_path[pr[ok], pc[ok]] = True
    d_path = ndimage.distance_transform_edt(~on_path) * res if on_path.any() else np.full(window.shape, np.inf)
    target = window & (d_path >= clearance)
    # geodesic flood from the start, one ring of cells per step (8-connected)
    seen = np.zeros(window.shape, dtype=bool)
    seen[r0 - rows.start, c0 - cols.start] = True
    ring = np.ones((3, 3), dtype=bool)
    found_at, extra = None, int(math.ceil(depth / res))
    for step in range(reach):
        grown = ndimage.binary_dilation(seen, ring) & window
        grown[r0 - rows.start, c0 - cols.start] = True
        if found_at is None and (grown & target).any():
            found_at = step
        if (grown == seen).all() or (found_at is not None and step - found_at >= extra):
            seen = grown
            break
        seen = grown
    hits = seen & target
    if not hits.any():
        return None
    score = np.where(hits, np.minimum(d_path, clearance + depth), -np.inf)
    best = np.flatnonzero(score == score.max())
    # of the deepest cells, the nearest to the start (straight line: they are all one ring apart)
    d_start = np.hypot(cx.ravel()[best] - start[0], cy.ravel()[best] - start[1])
    k = best[int(np.argmin(d_start))]
    return float(cx.ravel()[k]), float(cy.ravel()[k])
