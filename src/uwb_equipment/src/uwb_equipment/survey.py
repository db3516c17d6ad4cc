"""Survey geometry: which tag positions to use, and a winding path for the robot to drive.

Trilateration needs positions spread in two dimensions (see
:func:`uwb_equipment.trilateration.geometry_problem`). The paper drives a winding trajectory
and uses 70 positions at least 10 cm apart:

* :func:`select_positions` picks those positions from the stream of (x, y, range) samples the
  robot produces while it drives;
* :func:`survey_path` plans a boustrophedon (lawn-mower) path over a room's free space, at
  least ``clearance`` from every obstacle and from the room's outline, for the robot to drive.

Run this file to plan a survey of a small synthetic room with a desk in it.
"""
import math

import numpy as np

# scipy is imported in the functions that use it: the locator node starts without it


#: Narrowest free space (m, across the lanes, after the clearance) a survey is planned in: two
#: lanes this far apart put the positions' spread across the path at the solver's 0.10 m floor
#: (GeometryLimits.min_spread) at best; anything narrower is a straight line to the solver.
MIN_LANE_SEPARATION = 0.4
#: Shortest stretch of a lane worth driving (m; half the longest one in very small rooms).
MIN_LANE_LENGTH = 1.0


class SpacingFilter:
    """Accepts a 2-D point only if it is at least ``min_spacing`` from every point kept so far.

    A hash grid with cells of ``min_spacing`` makes each test look at 9 cells only, so a
    stream of any length is filtered in linear time.
    """

    def __init__(self, min_spacing):
        if not (min_spacing > 0 and math.isfinite(min_spacing)):
            raise ValueError(f"min_spacing must be a positive number of metres, got {min_spacing!r}")
        self.min_spacing = float(min_spacing)
        self._cells = {}

    def _key(self, x, y):
        return math.floor(x / self.min_spacing), math.floor(y / self.min_spacing)

    def far_enough(self, x, y):
        cx, cy = self._key(x, y)
        limit2 = self.min_spacing ** 2
        for kx in (cx - 1, cx, cx + 1):
            for ky in (cy - 1, cy, cy + 1):
                for px, py in self._cells.get((kx, ky), ()):
                    if (px - x) ** 2 + (py - y) ** 2 < limit2:
                        return False
        return True

    def add(self, x, y):
        self._cells.setdefault(self._key(x, y), []).append((x, y))

    def remove(self, x, y):
        cell = self._cells.get(self._key(x, y))
        if cell:
            cell.remove((x, y))

    def clear(self):
        self._cells.clear()


def select_positions(samples, min_spacing=0.10, count=70):
    """Pick up to ``count`` samples whose positions are at least ``min_spacing`` (m) apart.

    ``samples`` is a stream (any iterable) of rows ``(x, y, range)`` or ``(x, y, z, range)``;
    rows holding a non-finite value are skipped. A sample is kept when it is ``min_spacing``
    from every sample kept before it (the robot standing still or coming back gives no
    duplicates). When more than ``count`` are kept, ``count`` of them are taken evenly along
    the stream, so they spread over the whole path rather than its first metres.
    ``count=None`` keeps all. Returns an (M, width) array of the selected rows, in stream order.
    """
    if count is not None and count < 1:
        raise ValueError(f"count must be at least 1, got {count}")
    spacing = SpacingFilter(min_spacing)
    kept = []
    width = None
    for row in samples:
        row = tuple(float(v) for v in row)
        if width is None:
            width = len(row)
            if width not in (3, 4):
                raise ValueError(f"samples must be rows (x, y, range) or (x, y, z, range), got {width} values")
        elif len(row) != width:
            raise ValueError(f"samples mix rows of {width} and {len(row)} values")
        if not all(math.isfinite(v) for v in row) or not spacing.far_enough(row[0], row[1]):
            continue
        spacing.add(row[0], row[1])
        kept.append(row)
    kept = np.asarray(kept, dtype=float).reshape(-1, width or 3)
    if count is not None and len(kept) > count:
        kept = kept[np.round(np.linspace(0, len(kept) - 1, count)).astype(int)]
    return kept


# -- survey path -----------------------------------------------------------------------------------
def points_in_polygon(x, y, polygon):
    """Even-odd test of arrays of points against one polygon [(x, y), ...]; boolean array."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    inside = np.zeros(np.broadcast(x, y).shape, dtype=bool)
    poly = np.asarray(polygon, dtype=float)
    x0, y0 = poly[-1]
    for x1, y1 in poly:
        crosses = (y1 > y) != (y0 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (x < xc)
        x0, y0 = x1, y1
    return inside


class _SafeRegion:
    """The cells of one room window where the robot's centre may go, with path queries."""

    def __init__(self, grid, polygon, clearance):
        from scipy import ndimage
        res = grid.resolution
        xs, ys = polygon[:, 0], polygon[:, 1]
        c0, r0 = grid.world_to_cell(xs.min(), ys.min())
        c1, r1 = grid.world_to_cell(xs.max(), ys.max())
        self.col0, self.row0 = int(c0) - 1, int(r0) - 1
        cols = np.arange(self.col0, int(c1) + 2)
        rows = np.arange(self.row0, int(r1) + 2)
        cc, rr = np.meshgrid(cols, rows)
        on_grid = grid.inside(cc, rr)
        free = np.zeros(cc.shape, dtype=bool)
        free[on_grid] = grid.free_mask()[rr[on_grid], cc[on_grid]]
        wx, wy = grid.cell_to_world(cc, rr)
        region = free & points_in_polygon(wx, wy, polygon)
        # Distance from a cell centre to the nearest cell that is not free room space; that
        # cell's edge is half a cell nearer than its centre.
        distance = ndimage.distance_transform_edt(np.pad(region, 1))[1:-1, 1:-1] * res - res / 2.0
        self.safe = region & (distance >= clearance)
        self.grid = grid
        self._graph = None

    def world(self, cell):
        r, c = cell
        x, y = self.grid.cell_to_world(c + self.col0, r + self.row0)
        return float(x), float(y)

    def cell(self, x, y):
        c, r = self.grid.world_to_cell(x, y)
        return int(r) - self.row0, int(c) - self.col0

    def is_safe(self, r, c):
        return 0 <= r < self.safe.shape[0] and 0 <= c < self.safe.shape[1] and bool(self.safe[r, c])

    def segment_is_safe(self, a, b):
        (xa, ya), (xb, yb) = self.world(a), self.world(b)
        steps = max(2, int(math.ceil(math.hypot(xb - xa, yb - ya) / (self.grid.resolution / 2.0))) + 1)
        for t in np.linspace(0.0, 1.0, steps):
            if not self.is_safe(*self.cell(xa + t * (xb - xa), ya + t * (yb - ya))):
                return False
        return True

    def detour(self, a, b):
        """Cells of a shortest 8-connected path a -> b over safe cells (both ends included)."""
        from scipy.sparse.csgraph import dijkstra
        if self._graph is None:
            self._graph = self._build_graph()
        width = self.safe.shape[1]
        _, pred = dijkstra(self._graph, indices=a[0] * width + a[1], return_predecessors=True)
        node, path = b[0] * width + b[1], []
        while node >= 0:
            path.append(divmod(node, width))
            node = pred[node]
        if path[-1] != tuple(a):
            return None
        return path[::-1]

    def _build_graph(self):
        """Sparse graph of the safe cells, each joined to its 8 neighbours (cost = step length)."""
        from scipy.sparse import csr_matrix
        h, w = self.safe.shape
        index = np.arange(h * w).reshape(h, w)
        src, dst, cost = [], [], []
        for dr, dc in ((0, 1), (1, -1), (1, 0), (1, 1)):  # each neighbour pair once
            c0, c1 = max(0, -dc), w - max(0, dc)
            a = (slice(0, h - dr), slice(c0, c1))
            b = (slice(dr, h), slice(c0 + dc, c1 + dc))
            both = self.safe[a] & self.safe[b]
            ia, ib = index[a][both], index[b][both]
            src += [ia, ib]
            dst += [ib, ia]
            cost += [np.full(ia.size, math.hypot(dr, dc))] * 2
        return csr_matrix((np.concatenate(cost), (np.concatenate(src), np.concatenate(dst))), shape=(h * w, h * w))

    def shortcut(self, cells):
        """Drop the intermediate cells of a path that straight safe segments can skip."""
        kept, i = [cells[0]], 0
        while i < len(cells) - 1:
            j = len(cells) - 1
            while j > i + 1 and not self.segment_is_safe(cells[i], cells[j]):
                j -= 1
            kept.append(cells[j])
            i = j
        return kept


def _runs(line):
    """(first, last) indices of the runs of True in a 1-D boolean array."""
    edges = np.flatnonzero(np.diff(np.concatenate([[False], line, [False]]).astype(np.int8)))
    return list(zip(edges[::2], edges[1::2] - 1))


def _lane_runs(safe, lane_rows, min_run_cells):
    """For each lane (a row of ``safe``), its safe runs at least ``min_run_cells`` long, as
    ((row, first column), (row, last column)) pairs."""
    lanes = []
    for row in lane_rows:
        runs = [(s, e) for s, e in _runs(safe[row]) if e - s + 1 >= min_run_cells]
        lanes.append([((row, s), (row, e)) for s, e in runs])
    return lanes


def survey_path(grid, room_polygon, clearance=0.5, lane_spacing=2.0, start=None):
    """A boustrophedon survey path over a room's free space: list of (x, y) waypoints.

    ``grid`` is a :class:`birs_planner.grid.gridmap.GridMap`; ``room_polygon`` the room's outline
    [(x, y), ...] in the map frame. Every waypoint, and every straight leg between two of them,
    stays on free cells inside the room at least ``clearance`` (m) from any occupied or unknown
    cell and from the outline. Lanes run along the longer side of the room's free space,
    ``lane_spacing`` (m) apart (at least two lanes, so the path is never colinear; trilateration
    needs spread positions rather than full coverage, hence 2 m by default); a lane cut
    by furniture is driven piece by piece, with detours found on the free cells. When
    ``start`` (x, y) is given the path begins at the lane end nearest to it. Only the largest
    connected piece of free space is surveyed. Raises ValueError when the room has no free
    space at that clearance, or too little to drive a non-colinear path.
    """
    polygon = np.asarray(room_polygon, dtype=float)
    if polygon.ndim != 2 or polygon.shape[1] != 2 or len(polygon) < 3:
        raise ValueError(f"room_polygon must be at least 3 (x, y) vertices, got shape {polygon.shape}")
    if not np.isfinite(polygon).all():
        raise ValueError("room_polygon must hold finite coordinates")
    if not (clearance >= 0 and math.isfinite(clearance)):
        raise ValueError(f"clearance must be a non-negative number of metres, got {clearance!r}")
    if not (lane_spacing > 0 and math.isfinite(lane_spacing)):
        raise ValueError(f"lane_spacing must be a positive number of metres, got {lane_spacing!r}")
    from scipy import ndimage
    region = _SafeRegion(grid, polygon, clearance)
    labels, n = ndimage.label(region.safe, structure=np.ones((3, 3)))
    if n == 0:
        raise ValueError(f"no free cell of the room is at least {clearance:g} m from obstacles and walls")
    sizes = ndimage.sum_labels(np.ones_like(labels), labels, index=np.arange(1, n + 1))
    region.safe = labels == (1 + int(np.argmax(sizes)))

    # Work with lanes as rows: transpose when the free space is taller than it is wide.
    rows, cols = np.nonzero(region.safe)
    transposed = (rows.max() - rows.min()) > (cols.max() - cols.min())
    safe = region.safe.T if transposed else region.safe
    # Lanes go between the first and last rows holding a long enough run: the rows of a door
    # niche or of a gap beside furniture hold short runs only and would waste a lane.
    longest = np.array([max((e - s + 1 for s, e in _runs(line)), default=0) for line in safe])
    min_run_cells = max(2, int(min(math.ceil(MIN_LANE_LENGTH / grid.resolution), longest.max() // 2)))
    rows = np.flatnonzero(longest >= min_run_cells)
    across = (rows.max() - rows.min()) * grid.resolution
    n_lanes = max(2, int(across // lane_spacing) + 1)
    lane_rows = np.unique(np.round(np.linspace(rows.min(), rows.max(), n_lanes)).astype(int))
    lanes = [lane for lane in _lane_runs(safe, lane_rows, min_run_cells) if lane]
    if len(lanes) < 2 or across < MIN_LANE_SEPARATION:
        raise ValueError(f"the room's free space at {clearance:g} m clearance is a strip {across:.2f} m "
                         f"wide: too narrow for a non-colinear survey path (needs {MIN_LANE_SEPARATION} m)")

    def to_cell(rc):
        return (rc[1], rc[0]) if transposed else tuple(rc)

    def ordering(lanes_in_order, first_forward):
        cells = []
        for k, lane in enumerate(lanes_in_order):
            forward = (k % 2 == 0) == first_forward
            for a, b in (lane if forward else [(b, a) for a, b in reversed(lane)]):
                cells += [to_cell(a), to_cell(b)]
        return cells

    candidates = [ordering(order, forward) for order in (lanes, lanes[::-1]) for forward in (True, False)]
    if start is not None:
        sx, sy = float(start[0]), float(start[1])
        cells = min(candidates, key=lambda c: math.hypot(region.world(c[0])[0] - sx, region.world(c[0])[1] - sy))
    else:
        cells = candidates[0]

    waypoints = [cells[0]]
    for cell in cells[1:]:
        if region.segment_is_safe(waypoints[-1], cell):
            waypoints.append(cell)
            continue
        path = region.detour(waypoints[-1], cell)
        if path is None:  # cannot happen within one connected piece; kept as a guard
            continue
        waypoints += region.shortcut(path)[1:]
    xy = [region.world(c) for c in waypoints]
    return [p for i, p in enumerate(xy) if i == 0 or p != xy[i - 1]]


def main():
    from birs_planner.grid.gridmap import GridMap
    occupancy = np.zeros((160, 240), dtype=np.int8)  # 12 x 8 m at 5 cm
    occupancy[[0, -1], :] = occupancy[:, [0, -1]] = 100
    occupancy[60:100, 80:140] = 100  # a 3 x 2 m desk
    grid = GridMap(occupancy, 0.05)
    room = [(0, 0), (12, 0), (12, 8), (0, 8)]
    path = survey_path(grid, room, clearance=0.5, lane_spacing=1.0, start=(1, 1))
    length = sum(math.dist(a, b) for a, b in zip(path, path[1:]))
    print(f"{len(path)} waypoints, {length:.1f} m:")
    print("  " + " -> ".join(f"({x:.2f}, {y:.2f})" for x, y in path))


if __name__ == "__main__":
    main()
