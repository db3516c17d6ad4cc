"""Where to stand in a room so that the lidar sees enough of its floor (scan campaigns).

A room's floor is the cells of the BIM grid inside its footprint that the BIM has free, as the
merger measures coverage (bim_map_merge.coverage). A cell is seen from a spot when a ray from
the spot reaches it within ``lidar_range`` before it enters a cell that stops the lidar:
occupied cells stop it, except the ``transparent`` classes (glass), which it sees through, as
semantic AMCL's ray casting has it. Rays are cast on the grid, ``rays`` of them round the spot,
in steps of half a cell.

Candidate spots are free cells of the room on a lattice of ``spacing`` metres (wider in a large
room, at most ``max_candidates`` spots) at least ``clearance`` from anything occupied (where the
robot's centre can stand). The plan is greedy
set cover (Chvatal, "A greedy heuristic for the set-covering problem", 1979: within a factor
ln n of the fewest spots): take the spot that adds the most unseen floor, until the target share
is seen, no spot adds more than ``min_gain`` of the floor, or ``max_viewpoints`` are taken; then
visit them nearest first from the entry point.
"""
from dataclasses import dataclass
import math

import numpy as np

from birs_planner.grid.gridmap import OCCUPIED
from birs_planner.grid.rasterize import room_floor


#: Cells between a ray's samples (half a cell: a diagonal ray cannot slip between two cells).
RAY_STEP = 0.5


@dataclass(frozen=True)
class ViewpointParams:
    lidar_range: float = 8.0  #: m, as the merger's max_range: farther cells do not count as seen
    target: float = 0.8  #: share of the room's floor to see
    spacing: float = 0.5  #: m between candidate spots (at least; wider in large rooms, see max_candidates)
    #: the lattice widens until at most this many; planning time grows with them: on the sample
    #: building 100 plan as many spots, seeing as much (85 %), as 300 in a third of the time
    max_candidates: int = 100
    clearance: float = 0.4  #: m from the spot to anything occupied
    rays: int = 360  #: rays cast round each spot (1 degree: 180 left gaps 5 m away, missing 10 % of a 10 m room)
    min_gain: float = 0.02  #: stop when the best spot adds less than this share of the floor
    max_viewpoints: int = 8
    transparent: tuple = ("glass",)  #: classes the lidar sees through

    def __post_init__(self):
        for name in ("lidar_range", "spacing", "clearance"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if not 0.0 < self.target <= 1.0:
            raise ValueError(f"target must be in (0, 1], got {self.target}")
        if self.rays < 8 or self.max_viewpoints < 1 or self.max_candidates < 1:
            raise ValueError("rays must be >= 8, max_viewpoints and max_candidates >= 1")


@dataclass
class ViewpointPlan:
    room_id: str
    viewpoints: list  #: [(x, y)] in visiting order
    predicted: float  #: share of the floor seen from all of them (0-1)
    floor_cells: int
    reason: str = ""  #: why the target is not predicted ("" when it is)


def visible_from(blocking, row, col, radius_cells, rays):
    """(H, W) bool of the cells of ``blocking``'s window seen from its cell (row, col): along
    ``rays`` rays in steps of RAY_STEP cells, up to ``radius_cells`` (or the window's diagonal),
    each ray stopping in the first blocking cell (seen itself) or where it leaves the window."""
    h, w = blocking.shape
    angles = np.linspace(0.0, 2.0 * math.pi, rays, endpoint=False)
    steps = np.arange(0.0, min(radius_cells, math.hypot(h, w) + 1.0), RAY_STEP)
    # a border of blocking cells round the window ends every ray that leaves it (never seen)
    padded = np.ones((h + 2, w + 2), dtype=bool)
    padded[1:-1, 1:-1] = blocking
    rr = np.clip(np.floor(row + 1.5 + np.sin(angles)[:, None] * steps[None, :]).astype(np.intp), 0, h + 1)
    cc = np.clip(np.floor(col + 1.5 + np.cos(angles)[:, None] * steps[None, :]).astype(np.intp), 0, w + 1)
    hit = padded[rr, cc]
    # each ray's first blocking sample (seen itself), or its end within range
    first = np.where(hit.any(axis=1), hit.argmax(axis=1), steps.size - 1)
    seen = np.arange(steps.size)[None, :] <= first[:, None]
    out = np.zeros((h + 2, w + 2), dtype=bool)
    out[rr[seen], cc[seen]] = True
    return out[1:-1, 1:-1]


def _seen_from(grid, window, spot_cells, params):
    """The floor cells of the room window (r0, c0, floor) seen from each spot (row, col)."""
    r0, c0, floor = window
    h, w = floor.shape
    # rays cast in the room's bounding box only: a straight ray that leaves a box never comes back
    box = grid.blocking_mask(params.transparent)[r0:r0 + h, c0:c0 + w]
    radius = params.lidar_range / grid.resolution
    return [visible_from(box, r - r0, c - c0, radius, params.rays) & floor for r, c in spot_cells]


def predicted_coverage(grid, room, spots, params=ViewpointParams()):
    """The share of ``room``'s floor the lidar is predicted to see from the spots [(x, y)]."""
    window = room_floor(grid, room)
    if window is None or not window[2].any():
        return 0.0
    res, (ox, oy) = grid.resolution, grid.origin
    cells = [(int(math.floor((y - oy) / res)), int(math.floor((x - ox) / res))) for x, y in spots]
    seen = np.zeros_like(window[2])
    for s in _seen_from(grid, window, cells, params):
        seen |= s
    return float(seen.sum()) / int(window[2].sum())


def plan_viewpoints(grid, room, entry, params=ViewpointParams()):
    """The spots to scan ``room`` (a bim.Room on ``grid``'s storey) from, nearest first from
    ``entry`` (x, y: where the robot comes in, e.g. the door)."""
    window = room_floor(grid, room)
    if window is None:
        return ViewpointPlan(room.id, [], 0.0, 0, "the room is not on the map")
    r0, c0, floor = window
    h, w = floor.shape
    n = int(floor.sum())
    if n == 0:
        return ViewpointPlan(room.id, [], 0.0, 0, "the room has no free floor on the map")
    res = grid.resolution
    rows, cols = np.nonzero(floor & _clear_of_obstacles(grid, r0, c0, h, w, params.clearance / res))
    step = max(1, int(round(params.spacing / res)), int(math.ceil(math.sqrt(rows.size / params.max_candidates))))
    keep = ((rows % step) == (step // 2)) & ((cols % step) == (step // 2))
    candidates = list(zip((rows[keep] + r0).tolist(), (cols[keep] + c0).tolist()))
    if not candidates:
        return ViewpointPlan(room.id, [], 0.0, n, f"no spot in the room {params.clearance} m clear of obstacles")
    sees = _seen_from(grid, window, candidates, params)
    seen = np.zeros_like(floor)
    chosen = []
    while len(chosen) < params.max_viewpoints and seen.sum() < params.target * n:
        gains = [int(np.count_nonzero(s & ~seen)) for s in sees]
        best = int(np.argmax(gains))  # the first among equals: the lattice's order, deterministic
        if gains[best] < params.min_gain * n:
            break
        chosen.append(candidates[best])
        seen |= sees[best]
    predicted = float(seen.sum()) / n
    reason = "" if predicted >= params.target else (
        f"{predicted:.0%} of the floor is visible from {len(chosen)} spot(s) "
        f"(walls or furniture hide the rest, or max_viewpoints {params.max_viewpoints})")
    spots = [(grid.origin[0] + (c + 0.5) * res, grid.origin[1] + (r + 0.5) * res) for r, c in chosen]
    return ViewpointPlan(room.id, _nearest_first(spots, entry), predicted, n, reason)


def _clear_of_obstacles(grid, r0, c0, h, w, radius_cells):
    """(h, w) bool over the window at (r0, c0): cells farther than ``radius_cells`` from every
    occupied cell (the distance transform of the window and a margin of that radius only)."""
    from scipy import ndimage  # here: only a campaign's planning needs it
    pad = int(math.ceil(radius_cells)) + 1
    a0, b0 = max(r0 - pad, 0), max(c0 - pad, 0)
    occupied = grid.occupancy[a0:r0 + h + pad, b0:c0 + w + pad] == OCCUPIED
    clear = ndimage.distance_transform_edt(~occupied) > radius_cells
    return clear[r0 - a0:r0 - a0 + h, c0 - b0:c0 - b0 + w]


def _nearest_first(spots, start):
    order, here, left = [], tuple(start), list(spots)
    while left:
        k = min(range(len(left)), key=lambda i: (math.hypot(left[i][0] - here[0], left[i][1] - here[1]), i))
        here = left.pop(k)
        order.append(here)
    return order
