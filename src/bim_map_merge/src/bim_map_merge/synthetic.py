"""Synthetic BIM grids, drives and laser scans, for tests and benchmarks.

    world = synthetic.floor(width=12.0, height=8.0)       # rooms, walls, a glass wall, doors
    truth = synthetic.with_box(world, center=(3.0, 2.0), size=(0.6, 0.4))
    for pose in synthetic.drive(truth):
        ranges = synthetic.scan(truth, pose, angles, range_max=10.0, noise=0.01, rng=rng)

Scans are exact ray casts (:func:`bim_map_merge.raycasting.cast_ranges`) against the "true" grid,
in which glass does not stop a beam, plus Gaussian range noise.
"""
import numpy as np

from birs_planner.bim import MATERIAL_CLASSES
from birs_planner.grid.gridmap import GridMap

from . import raycasting

CONCRETE, DRYWALL, GLASS, DOOR, FURNITURE = (MATERIAL_CLASSES.index(n) for n in
                                             ("concrete", "drywall", "glass", "door", "furniture"))


def _fill(grid, x0, y0, x1, y1, cls, occupied=True):
    c0, r0 = grid.world_to_cell(x0 + 1e-9, y0 + 1e-9)
    c1, r1 = grid.world_to_cell(x1 - 1e-9, y1 - 1e-9)
    sl = (slice(max(int(r0), 0), int(r1) + 1), slice(max(int(c0), 0), int(c1) + 1))
    grid.occupancy[sl] = 100 if occupied else 0
    grid.classes[sl] = cls if occupied else 0


def floor(width=12.0, height=8.0, resolution=0.05, wall=0.1, margin=1.0):
    """A small floor: outer concrete walls, a drywall partition with an open doorway (the BIM
    has it as an open door, i.e. free), a glass wall with a gap, unknown outside the building.

    The building spans [0, width] x [0, height]; the grid adds ``margin`` all round.
    """
    W = int(round((width + 2 * margin) / resolution))
    H = int(round((height + 2 * margin) / resolution))
    grid = GridMap(np.full((H, W), -1, dtype=np.int8), resolution, (-margin, -margin))
    _fill(grid, 0.0, 0.0, width, height, 0, occupied=False)
    t = wall
    for x0, y0, x1, y1 in ((0, 0, width, t), (0, height - t, width, height), (0, 0, t, height),
                           (width - t, 0, width, height)):
        _fill(grid, x0, y0, x1, y1, CONCRETE)
    # partition at x = width/2 with a 1 m doorway at y in [1, 2]; the door leaf is modelled open
    xm = width / 2.0
    _fill(grid, xm - t / 2, 0, xm + t / 2, 1.0, DRYWALL)
    _fill(grid, xm - t / 2, 2.0, xm + t / 2, height, DRYWALL)
    # a glass wall across the right half at y = height/2, leaving 1 m open at the far end
    ym = height / 2.0
    _fill(grid, xm, ym - t / 2, width - 1.0, ym + t / 2, GLASS)
    return grid


def offices(size=100.0, room=5.0, resolution=0.05, wall=0.1, door=1.0):
    """A ``size`` x ``size`` m floor of ``room`` x ``room`` m offices, a ``door`` m opening in the
    middle of every wall: ``size / resolution`` cells square (2 000 x 2 000 by default)."""
    n = int(round(size / resolution))
    grid = GridMap(np.zeros((n, n), dtype=np.int8), resolution, (0.0, 0.0))
    for k in np.arange(0.0, size + 1e-9, room):
        lo, hi = max(k - wall / 2, 0.0), min(k + wall / 2, size)
        _fill(grid, lo, 0.0, hi, size, DRYWALL)  # walls x = k, then y = k
        _fill(grid, 0.0, lo, size, hi, DRYWALL)
    for k in np.arange(room, size - 1e-9, room):
        for m in np.arange(room / 2, size, room):  # door openings, mid-wall
            _fill(grid, k - wall, m - door / 2, k + wall, m + door / 2, 0, occupied=False)
            _fill(grid, m - door / 2, k - wall, m + door / 2, k + wall, 0, occupied=False)
    return grid


def with_box(grid, center, size, cls=FURNITURE):
    """A copy of ``grid`` with an occupied axis-aligned box (the "true" world with a new obstacle)."""
    out = grid.copy()
    _fill(out, center[0] - size[0] / 2, center[1] - size[1] / 2, center[0] + size[0] / 2,
          center[1] + size[1] / 2, cls)
    return out


def without_cells(grid, x0, y0, x1, y1):
    """A copy of ``grid`` with a rectangle made free (a removed wall: the missing element)."""
    out = grid.copy()
    _fill(out, x0, y0, x1, y1, 0, occupied=False)
    return out


def blocking(grid, transparent=(GLASS,)):
    """Cells that stop a laser beam: occupied and not transparent."""
    return (grid.occupancy >= 50) & ~np.isin(grid.classes, transparent)


def scan(true_grid, pose, angles, range_max, noise=0.0, rng=None, transparent=(GLASS,)):
    """Simulated ranges from ``pose`` (x, y, yaw): exact ray cast + N(0, noise^2); inf = no return."""
    ranges = raycasting.cast_ranges(blocking(true_grid, transparent), true_grid.resolution, true_grid.origin,
                                    pose, angles, range_max)
    if noise > 0:
        rng = rng or np.random.default_rng(0)
        finite = np.isfinite(ranges)
        ranges[finite] += rng.normal(0.0, noise, int(finite.sum()))
        ranges[finite] = np.maximum(ranges[finite], 0.0)
    return ranges


def drive(true_grid, step=0.75, clearance=0.4, yaw_step=0.7):
    """Laser poses (x, y, yaw) on a lawn-mower lattice over the free space of ``true_grid``.

    Lattice points closer than ``clearance`` to any occupied or unknown cell are left out; the
    heading turns by ``yaw_step`` from one pose to the next so every side of things gets seen.
    """
    from scipy import ndimage
    free = (true_grid.occupancy >= 0) & (true_grid.occupancy < 50)
    dist = ndimage.distance_transform_edt(free) * true_grid.resolution
    x0, y0 = true_grid.origin
    xs = np.arange(x0 + step / 2, x0 + true_grid.width * true_grid.resolution, step)
    ys = np.arange(y0 + step / 2, y0 + true_grid.height * true_grid.resolution, step)
    poses, yaw = [], 0.0
    for i, y in enumerate(ys):
        for x in (xs if i % 2 == 0 else xs[::-1]):
            c, r = true_grid.world_to_cell(x, y)
            if true_grid.inside(c, r) and dist[r, c] >= clearance:
                poses.append((float(x), float(y), float(yaw)))
                yaw = (yaw + yaw_step + np.pi) % (2 * np.pi) - np.pi
    return poses
