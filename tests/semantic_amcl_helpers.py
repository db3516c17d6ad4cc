"""Test helpers of the semantic_amcl tests: a synthetic building with glass, drives, simulated data.

Not a test module (no test_ prefix); imported by tests/test_semantic_amcl_*.py and bench/.
"""
import math
import time

import numpy as np

from birs_planner.grid.gridmap import GridMap
from birs_planner.bim import MATERIAL_CLASSES
from semantic_amcl.transforms import compose, map_to_odom

CONCRETE, DRYWALL, GLASS, FURNITURE = (MATERIAL_CLASSES.index(n) for n in ("concrete", "drywall", "glass", "furniture"))


def _box(grid, x0, y0, x1, y1, cls):
    """Mark the cells whose centres lie in [x0, x1] x [y0, y1] occupied with class ``cls``."""
    c0, r0 = grid.world_to_cell(x0, y0)
    c1, r1 = grid.world_to_cell(x1, y1)
    grid.occupancy[max(r0, 0):r1 + 1, max(c0, 0):c1 + 1] = 100
    grid.classes[max(r0, 0):r1 + 1, max(c0, 0):c1 + 1] = cls


def _clear(grid, x0, y0, x1, y1):
    c0, r0 = grid.world_to_cell(x0, y0)
    c1, r1 = grid.world_to_cell(x1, y1)
    grid.occupancy[r0:r1 + 1, c0:c1 + 1] = 0
    grid.classes[r0:r1 + 1, c0:c1 + 1] = 0


def synthetic_building(resolution=0.05):
    """A 24 x 16 m floor like the sample building, small enough for fast tests.

    Concrete outline [0, 24] x [0, 13]; a north corridor y 10..13 whose north side, x 2..22, is a
    glass curtain wall (concrete beyond x 2..22); 2 m north of the glass, a concrete garden wall
    (y 15..15.2) that a lidar sees *through* the glass. South of the corridor three drywall
    rooms with doors, furniture in them, a free strip outside. Cells outside the outline
    (y 13..16 between the glass and the garden wall) are free: outdoors."""
    W, H = int(round(24.0 / resolution)), int(round(16.0 / resolution))
    g = GridMap(np.zeros((H, W), dtype=np.int8), resolution, (0.0, 0.0))
    t = 0.2
    _box(g, 0, 0, 24, t, CONCRETE)  # south
    _box(g, 0, 0, t, 13, CONCRETE)  # west
    _box(g, 24 - t, 0, 24, 13, CONCRETE)  # east
    _box(g, 0, 13 - t, 2, 13, CONCRETE)  # north, west of the glass
    _box(g, 22, 13 - t, 24, 13, CONCRETE)  # north, east of the glass
    _box(g, 2, 13 - 0.1, 22, 13, GLASS)  # curtain wall
    _box(g, 0, 15.0, 24, 15.2, CONCRETE)  # garden wall beyond the glass
    _box(g, 0, 10, 24, 10 + t, DRYWALL)  # corridor / rooms
    for x in (8, 16):
        _box(g, x, 0, x + t, 10, DRYWALL)
    for x in (3, 11, 19):  # doors into the corridor
        _clear(g, x, 10, x + 1.0, 10 + t)
    _box(g, 2, 3, 3.5, 3.8, FURNITURE)
    _box(g, 12, 5, 12.6, 7, FURNITURE)
    _box(g, 19, 2, 21, 2.6, FURNITURE)
    _box(g, 5, 6.5, 5.4, 6.9, FURNITURE)
    return g


def polyline_poses(waypoints, step=0.1, turn_step=math.radians(10)):
    """Poses (T, 3) driving along waypoints at ``step`` m, turning on the spot at corners."""
    out = []
    pts = [np.asarray(p, dtype=float) for p in waypoints]
    yaw = math.atan2(*(pts[1] - pts[0])[::-1])
    for a, b in zip(pts[:-1], pts[1:]):
        target = math.atan2(b[1] - a[1], b[0] - a[0])
        d = (target - yaw + math.pi) % (2 * math.pi) - math.pi
        for k in range(int(abs(d) // turn_step)):
            yaw += math.copysign(turn_step, d)
            out.append((a[0], a[1], yaw))
        yaw = target
        n = max(int(np.linalg.norm(b - a) / step), 1)
        for k in range(n):
            p = a + (b - a) * (k / n)
            out.append((p[0], p[1], yaw))
    out.append((pts[-1][0], pts[-1][1], yaw))
    return np.array(out)


def noisy_odometry(poses, rng, trans_sigma=0.05, rot_sigma=0.02, start=(0.0, 0.0, 0.0)):
    """Odometry poses (T, 3) in an odom frame: the true increments (in the robot frame) plus
    Gaussian noise, trans_sigma per metre and rot_sigma per radian (and 0.2 * rot_sigma rad per
    metre), accumulated, so the odometry drifts like a real one."""
    odom = [np.asarray(start, dtype=float)]
    for p, q in zip(poses[:-1], poses[1:]):
        c, s = math.cos(p[2]), math.sin(p[2])
        dx, dy = q[0] - p[0], q[1] - p[1]
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        dth = (q[2] - p[2] + math.pi) % (2 * math.pi) - math.pi
        dist = math.hypot(lx, ly)
        lx += rng.normal(0, trans_sigma * dist + 1e-4)
        ly += rng.normal(0, trans_sigma * dist * 0.3 + 1e-4)
        dth += rng.normal(0, rot_sigma * abs(dth) + 0.2 * rot_sigma * dist + 1e-4)
        o = odom[-1]
        co, so = math.cos(o[2]), math.sin(o[2])
        odom.append(np.array([o[0] + co * lx - so * ly, o[1] + so * lx + co * ly, o[2] + dth]))
    return np.array(odom)


def simulate_scan(caster, pose, angles, max_range, rng, sigma=0.01, laser=(0.0, 0.0)):
    """Ranges a lidar at ``pose`` would measure: exact ranges of ``caster`` + N(0, sigma); max_range = no return."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    ox, oy = pose[0] + c * laser[0] - s * laser[1], pose[1] + s * laser[0] + c * laser[1]
    r = caster.cast(np.full(angles.size, ox), np.full(angles.size, oy), pose[2] + angles, max_range)
    hit = r < max_range
    r = np.where(hit, r + rng.normal(0, sigma, r.size), max_range)
    return np.clip(r, 0.0, max_range)


def random_free_poses(grid, n, rng, clearance_cells=0):
    """(n, 3) poses uniform over free cells (optionally ``clearance_cells`` from any occupied cell)."""
    free = grid.free_mask()
    if clearance_cells:
        from scipy import ndimage
        free &= ~ndimage.binary_dilation(grid.occupied_mask(), iterations=clearance_cells)
    rows, cols = np.nonzero(free)
    k = rng.integers(0, rows.size, n)
    x = grid.origin[0] + (cols[k] + rng.random(n)) * grid.resolution
    y = grid.origin[1] + (rows[k] + rng.random(n)) * grid.resolution
    return np.column_stack([x, y, rng.uniform(-math.pi, math.pi, n)])


def bresenham_ranges(smap, x, y, angles, max_range):
    """ROS amcl's ``map_calc_range``: Bresenham from the start cell to the cell max_range away,
    stopping at the first blocking cell; the range is the distance between the two cell centres.
    Here only to show what the exact traversal fixes (one-pixel diagonal walls)."""
    res = smap.resolution
    H, W = smap.shape
    out = np.empty(len(angles))
    for i, a in enumerate(angles):
        x0, y0 = int(math.floor((x - smap.origin[0]) / res)), int(math.floor((y - smap.origin[1]) / res))
        x1 = int(math.floor((x + max_range * math.cos(a) - smap.origin[0]) / res))
        y1 = int(math.floor((y + max_range * math.sin(a) - smap.origin[1]) / res))
        steep = abs(y1 - y0) > abs(x1 - x0)
        if steep:
            x0, y0, x1, y1 = y0, x0, y1, x1
        dx, dy = abs(x1 - x0), abs(y1 - y0)
        err, xs, ys = 0, (1 if x1 > x0 else -1), (1 if y1 > y0 else -1)
        cx, cy, r = x0, y0, max_range
        for _ in range(dx + 1):
            col, row = (cy, cx) if steep else (cx, cy)
            if not (0 <= col < W and 0 <= row < H):
                break
            if smap.blocking[row, col]:
                sx, sy = (y0, x0) if steep else (x0, y0)
                r = math.hypot(col - sx, row - sy) * res
                break
            cx += xs
            err += dy
            if 2 * err >= dx:
                cy += ys
                err -= dx
        out[i] = r
    return out


#: the real CARMEN logs of ../shared/data/logs the AMCL tests and benches run on
REAL_LOGS = {"intel": "intel-corrected.log.gz", "freiburg": "freiburg-079-corrected.log.gz"}
REAL_LOG_MAX_RANGE = 40.0  #: m; readings at or beyond (the SICK's 81.83 m "no return" too) are max readings


def real_log(path):
    """(log, grid, scans) of a CARMEN log: the log (bim_map_merge.carmen), the map built from it
    (log-odds mapper, 0.05 m) and its scans as semantic_amcl Scans."""
    from bim_map_merge import carmen, mapping
    from semantic_amcl.sensors import Scan
    log = carmen.read(str(path))
    grid = mapping.map_from_log(log, resolution=0.05).to_gridmap()
    scans = [Scan.from_ranges(r, log.angles, 0.0, REAL_LOG_MAX_RANGE) for r in log.ranges]
    return log, grid, scans


def real_logs(names, log_dir, who):
    """(name, log, grid, scans) of each log named (comma-separated, of REAL_LOGS) found in log_dir;
    SystemExit on an unknown name, a line saying so for a missing file (``who``: the bench)."""
    wanted = [n.strip() for n in names.split(",") if n.strip()]
    unknown = [n for n in wanted if n not in REAL_LOGS]
    if unknown:  # before any work
        raise SystemExit(f"{who}: unknown log {unknown[0]!r} (known: {', '.join(REAL_LOGS)})")
    return _found_logs(wanted, log_dir, who)


def _found_logs(wanted, log_dir, who):
    import os
    for name in wanted:
        path = os.path.join(log_dir, REAL_LOGS[name])
        if not os.path.exists(path):
            print(f"{who}: {path} not found (needs ../shared beside the repo): skipping {name}")
            continue
        yield (name, *real_log(path))


def position_errors(amcl, truth, odom, scans):
    """Feed every scan with its odometry to ``amcl``; the distance (m) of its estimate from the
    true pose after each one."""
    out = []
    for p, o, s in zip(truth, odom, scans):
        amcl.update(o, s)
        m = amcl.estimate.mean
        out.append(math.hypot(m[0] - p[0], m[1] - p[1]))
    return np.array(out)


def replay(amcl, truth, odom, scans):
    """Feed every scan with its odometry to ``amcl`` (the benches' tracking runs): the held and
    carried-forward position errors (m) per scan, and the CPU seconds of each filter update."""
    held, carried, times = [], [], []
    map_odom = None
    for p, o, s in zip(truth, odom, scans):
        t0 = time.process_time()
        r = amcl.update(o, s)
        if r.updated:
            times.append(time.process_time() - t0)
        if r.updated or map_odom is None:
            map_odom = map_to_odom(amcl.estimate.mean, o)
        m = amcl.estimate.mean
        c = compose(map_odom, o)
        held.append(math.hypot(m[0] - p[0], m[1] - p[1]))
        carried.append(math.hypot(c[0] - p[0], c[1] - p[1]))
    return np.array(held), np.array(carried), np.array(times)


def crowd_moments(poses, rng, count=4, length=(15, 30), max_travel=1.0, min_turn=math.radians(30), gap=10):
    """Where a crowd stands around the robot: up to ``count`` windows of ``length`` (a range, drawn
    per window) scans in which the robot turns or stands (it travels less than ``max_travel`` m and
    turns at least ``min_turn`` rad, so the filter updates during it), the stillest first, at least
    ``gap`` scans apart. List of (first, last + 1) scan indices, in log order."""
    poses = np.asarray(poses, dtype=np.float64)
    yaw = np.unwrap(poses[:, 2])
    chosen = []
    for _ in range(count):
        n = int(rng.integers(length[0], length[1] + 1))
        if len(poses) <= n:
            break
        travel = np.hypot(*(poses[n:, :2] - poses[:-n, :2]).T)
        turn = np.abs(yaw[n:] - yaw[:-n])
        ok = (travel < max_travel) & (turn >= min_turn)
        for a, b in chosen:  # no overlap, and a gap between crowds
            ok[max(a - n - gap, 0):b + gap] = False
        if not ok.any():
            break
        start = int(np.flatnonzero(ok)[np.argmin(travel[ok])])
        chosen.append((start, start + n))
    return sorted(chosen)


def crowd_ranges(ranges, angles, poses, moments, rng, fraction=(0.4, 0.7), distance=(0.4, 1.5), radius=0.25,
                 laser=(0.0, 0.0)):
    """Ranges (T, K) with a synthetic crowd at each moment of ``crowd_moments``: people (discs of
    ``radius`` m) stand with their near side ``distance`` m from the robot at fixed bearings in the world (so the beams
    of a turning robot sweep across them), and keep that place around it if it edges along. People
    join, at random distances and bearings, until they hide ``fraction`` (drawn per crowd in that
    range) of the directions all around the robot; every beam that meets one returns the distance
    to that person instead of what the log measured (if nearer). The map knows none of them.
    Returns (ranges, share of beams replaced per moment)."""
    out = np.array(ranges, dtype=np.float64, copy=True)
    angles = np.asarray(angles, dtype=np.float64)
    poses = np.asarray(poses, dtype=np.float64)

    def hits(offsets, t):
        """Range (K,) at which each beam of scan t meets a person (inf: none)."""
        x, y, yaw = poses[t]
        c, s = math.cos(yaw), math.sin(yaw)
        ox, oy = c * laser[0] - s * laser[1], s * laser[0] + c * laser[1]  # laser from the robot's centre
        ux, uy = np.cos(yaw + angles), np.sin(yaw + angles)
        rx, ry = offsets[:, 0, None] - ox, offsets[:, 1, None] - oy  # (P, 1)
        along = rx * ux + ry * uy  # (P, K)
        miss2 = rx * rx + ry * ry - along * along
        with np.errstate(invalid="ignore"):
            r = along - np.sqrt(radius * radius - miss2)
        return np.where((miss2 <= radius * radius) & (r > 0), r, np.inf).min(axis=0, initial=np.inf)

    shares = []
    bearings = np.linspace(-math.pi, math.pi, 720, endpoint=False)
    for first, end in moments:
        target = rng.uniform(*fraction)
        offsets, hidden = [], np.zeros(bearings.size, dtype=bool)
        while hidden.mean() < target:
            d, b = rng.uniform(*distance) + radius, rng.uniform(-math.pi, math.pi)  # d: to the person's centre
            hidden |= np.abs((bearings - b + math.pi) % (2 * math.pi) - math.pi) <= math.asin(min(radius / d, 1.0))
            offsets.append((d * math.cos(b), d * math.sin(b)))
        offsets = np.array(offsets)
        replaced = 0
        for t in range(first, end):
            h = hits(offsets, t)
            nearer = h < out[t]
            out[t, nearer] = h[nearer]
            replaced += int(nearer.sum())
        shares.append(replaced / max((end - first) * angles.size, 1))
    return out, shares
