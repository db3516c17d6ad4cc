"""A* on the BIM grid: 8-connected, inflated by the robot radius, kept away from walls and
further from glass (the lidar barely sees it, so the robot should not rely on it).

Costmap (like ROS costmap_2d's inflation layer, computed with numpy distance transforms):

* lethal: occupied (and unknown, unless ``allow_unknown``) cells, cells closer than
  ``robot_radius`` to any obstacle, and cells closer than ``glass_radius`` (> robot_radius)
  to glass;
* every other cell has a cost factor ``1 + wall_cost * exp(-cost_scaling * (d - robot_radius))``
  within ``inflation_radius`` of an obstacle, plus the same term with the glass parameters.

A step between neighbouring cells costs its length times the mean factor of its two cells
(diagonals may not cut a lethal corner). The octile distance is a consistent heuristic
(factors are >= 1), so A* is run as Dijkstra on the heuristic-reduced costs
``c'(u,v) = c(u,v) - h(u) + h(v)`` in scipy's C implementation, bounded by an f-limit that
doubles until the goal is reached: exactly the nodes A* would expand, at C speed.
"""
from dataclasses import dataclass
import math
import threading
import warnings

import numpy as np
import scipy.sparse as sp
from scipy.ndimage import distance_transform_edt
from scipy.sparse.csgraph import dijkstra

SQRT2 = math.sqrt(2.0)
#: (d_row, d_col, length in cells) of the 8 moves
MOVES = ((0, 1, 1.0), (0, -1, 1.0), (1, 0, 1.0), (-1, 0, 1.0),
         (1, 1, SQRT2), (1, -1, SQRT2), (-1, 1, SQRT2), (-1, -1, SQRT2))


class PathError(Exception):
    """No path: the message says why (goal occupied, outside the map, unreachable...)."""


@dataclass(frozen=True)
class CostParams:
    robot_radius: float = 0.34  #: m; a Jackal's 0.51 x 0.43 m footprint has a 0.334 m half-diagonal
    inflation_radius: float = 1.0  #: m from an obstacle beyond which there is no extra cost
    cost_scaling: float = 4.0  #: 1/m, exponential decay of the wall cost
    wall_cost: float = 4.0  #: extra cost factor next to an obstacle
    glass_radius: float = 0.6  #: m; closer than this to glass is lethal
    glass_inflation_radius: float = 2.0  #: m
    glass_cost: float = 8.0  #: extra cost factor next to glass
    allow_unknown: bool = False  #: plan through unknown cells
    occupied_threshold: int = 50  #: occupancy >= this is an obstacle

    def __post_init__(self):
        for name in ("robot_radius", "inflation_radius", "cost_scaling", "wall_cost", "glass_radius",
                     "glass_inflation_radius", "glass_cost"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")


class Costmap:
    """Lethal mask and per-cell cost factor of a GridMap."""

    def __init__(self, grid, params=CostParams()):
        self.grid = grid
        self.params = params
        res = grid.resolution
        occ = grid.occupancy
        obstacle = occ >= params.occupied_threshold
        if not params.allow_unknown:
            obstacle = obstacle | (occ < 0)
        glass_ids = [i for i, n in enumerate(grid.class_names) if n == "glass"]
        glass = obstacle & np.isin(grid.classes, glass_ids) if glass_ids else np.zeros_like(obstacle)
        d_obstacle = distance_transform_edt(~obstacle) * res if obstacle.any() else np.full(occ.shape, np.inf)
        d_glass = distance_transform_edt(~glass) * res if glass.any() else np.full(occ.shape, np.inf)
        self.obstacle = obstacle
        self.lethal = obstacle | (d_obstacle < params.robot_radius) | (d_glass < params.glass_radius)
        factor = np.ones(occ.shape)
        near = d_obstacle < params.inflation_radius
        factor[near] += params.wall_cost * np.exp(-params.cost_scaling * np.maximum(
            0.0, d_obstacle[near] - params.robot_radius))
        near_glass = d_glass < params.glass_inflation_radius
        factor[near_glass] += params.glass_cost * np.exp(-params.cost_scaling * np.maximum(
            0.0, d_glass[near_glass] - params.glass_radius))
        factor[self.lethal] = np.inf
        self.factor = factor
        self.d_obstacle = d_obstacle

    def is_free(self, col, row):
        return self.grid.inside(col, row) and not self.lethal[row, col]


@dataclass
class GridPath:
    points: list  #: [(x, y), ...] world metres, start pose first, goal last
    cost: float  #: sum of step costs (metres x cost factor)
    cells: list  #: [(col, row), ...]
    expanded: int = 0  #: nodes settled by the search

    @property
    def length(self):
        p = np.asarray(self.points)
        return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0


class AStar:
    """8-connected A* over a Costmap; the graph is built once, queries only re-weight it."""

    def __init__(self, costmap, landmarks=0):
        """``landmarks`` > 0 adds the ALT heuristic (Goldberg & Harrelson): exact distances from
        that many landmark cells, computed once here, bound the remaining cost far better than
        the octile distance in a maze of rooms, so A* settles fewer nodes. Worth it for grids
        planned on many times; each landmark costs one full Dijkstra at construction."""
        self.costmap = costmap
        h, w = costmap.lethal.shape
        self.shape = (h, w)
        rows, cols, costs = [], [], []
        ok = ~costmap.lethal
        f = costmap.factor
        for dr, dc, length in MOVES:
            r0, r1 = max(0, -dr), h - max(0, dr)
            c0, c1 = max(0, -dc), w - max(0, dc)
            src = ok[r0:r1, c0:c1] & ok[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
            if dr and dc:  # no cutting a lethal corner
                src &= ok[r0 + dr:r1 + dr, c0:c1] & ok[r0:r1, c0 + dc:c1 + dc]
            rr, cc = np.nonzero(src)
            rr += r0
            cc += c0
            u = rr * w + cc
            v = (rr + dr) * w + (cc + dc)
            rows.append(u)
            cols.append(v)
            costs.append(length * 0.5 * (f[rr, cc] + f[rr + dr, cc + dc]))
        rows = np.concatenate(rows)
        cols = np.concatenate(cols)
        costs = np.concatenate(costs)
        order = np.argsort(rows, kind="stable")
        self.rows, self.cols, self.costs = rows[order], cols[order].astype(np.int32), costs[order]
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(self.rows, minlength=h * w))]).astype(np.int64)
        self.res = costmap.grid.resolution
        # one CSR matrix for every query: only its data (the reduced costs) changes
        self.graph = sp.csr_matrix((self.costs.copy(), self.cols, self.indptr), shape=(h * w, h * w))
        self._graph_lock = threading.Lock()  # queries share self.graph.data
        self.coarse = _coarse_planner(costmap) if max(h, w) > 400 else None
        self.landmark_dist = self._landmark_distances(landmarks) if landmarks > 0 else None

    def _landmark_distances(self, count):
        """(count, cells) exact costs from free cells near the map's corners and edge midpoints."""
        h, w = self.shape
        free = np.argwhere(~self.costmap.lethal)
        if not len(free):
            return None
        anchors = [(0, 0), (h - 1, w - 1), (0, w - 1), (h - 1, 0), (0, w // 2), (h - 1, w // 2),
                   (h // 2, 0), (h // 2, w - 1)][:count]
        picks = sorted({int(np.argmin(((free - a) ** 2).sum(axis=1))) for a in anchors})
        sources = [int(free[k, 0] * w + free[k, 1]) for k in picks]
        self.graph.data[:] = self.costs
        dist = dijkstra(self.graph, directed=True, indices=sources)
        return np.where(np.isfinite(dist), dist, np.nan)

    def _heuristic(self, goal_cell):
        """Octile distance, raised by the landmark bound |d(L, v) - d(L, goal)| when available
        (both are lower bounds of the remaining cost on this symmetric graph, so is their max)."""
        heur = self._octile(goal_cell)
        if self.landmark_dist is not None:
            gi = goal_cell[1] * self.shape[1] + goal_cell[0]
            to_goal = self.landmark_dist[:, gi]
            usable = np.isfinite(to_goal)
            if usable.any():
                with np.errstate(invalid="ignore"), warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)  # cells no landmark reaches
                    bound = np.nanmax(np.abs(self.landmark_dist[usable] - to_goal[usable, None]), axis=0)
                heur = np.fmax(heur, np.nan_to_num(bound, nan=0.0))
        return heur

    def _octile(self, goal_cell):
        h, w = self.shape
        gc, gr = goal_cell
        rr, cc = np.divmod(np.arange(h * w), w)
        dx, dy = np.abs(cc - gc), np.abs(rr - gr)
        return (np.maximum(dx, dy) + (SQRT2 - 1.0) * np.minimum(dx, dy)).astype(np.float64)

    def nearest_free(self, cell, radius_m):
        """The non-lethal cell nearest to ``cell`` within ``radius_m`` (or None)."""
        col, row = cell
        r = int(math.ceil(radius_m / self.res))
        h, w = self.shape
        r0, r1, c0, c1 = max(0, row - r), min(h, row + r + 1), max(0, col - r), min(w, col + r + 1)
        window = ~self.costmap.lethal[r0:r1, c0:c1]
        if not window.any():
            return None
        rr, cc = np.nonzero(window)
        d2 = (rr + r0 - row) ** 2 + (cc + c0 - col) ** 2
        k = int(np.argmin(d2))
        if d2[k] > r * r:
            return None
        return int(cc[k] + c0), int(rr[k] + r0)

    def plan(self, start, goal, start_escape_m=1.0, goal_tolerance_m=0.0):
        """Lowest-cost path from world (x, y) ``start`` to ``goal``.

        A start inside the inflation (robot pressed to a wall) escapes to the nearest free cell
        within ``start_escape_m``; a lethal goal is replaced by the nearest free cell within
        ``goal_tolerance_m``, else PathError.
        """
        grid, cm = self.costmap.grid, self.costmap
        if not all(math.isfinite(v) for v in (*start, *goal)):
            raise PathError(f"start {start} and goal {goal} must be finite")
        s = tuple(int(v) for v in grid.world_to_cell(*start))
        g = tuple(int(v) for v in grid.world_to_cell(*goal))
        if not grid.inside(*g):
            raise PathError(f"goal ({goal[0]:.2f}, {goal[1]:.2f}) is outside the map")
        if not grid.inside(*s):
            raise PathError(f"start ({start[0]:.2f}, {start[1]:.2f}) is outside the map")
        if cm.lethal[g[1], g[0]]:
            near = self.nearest_free(g, goal_tolerance_m) if goal_tolerance_m > 0 else None
            if near is None:
                what = "occupied" if cm.obstacle[g[1], g[0]] else "too close to an obstacle for the robot"
                raise PathError(f"goal ({goal[0]:.2f}, {goal[1]:.2f}) is {what}")
            g = near
        if cm.lethal[s[1], s[0]]:
            near = self.nearest_free(s, start_escape_m)
            if near is None:
                raise PathError(f"start ({start[0]:.2f}, {start[1]:.2f}) is inside an obstacle with no free "
                                f"cell within {start_escape_m} m")
            s = near
        h, w = self.shape
        si, gi = s[1] * w + s[0], g[1] * w + g[0]
        if si == gi:
            return GridPath([tuple(start), tuple(goal)], 0.0, [s], 0)
        with self._graph_lock:
            return self._search(start, goal, s, g, si, gi)

    def _search(self, start, goal, s, g, si, gi):
        grid, (h, w) = self.costmap.grid, self.shape
        heur = self._heuristic(g)
        graph = self.graph
        np.add(self.costs, heur[self.cols], out=graph.data)
        graph.data -= heur[self.rows]
        np.maximum(graph.data, 0.0, out=graph.data)
        limit = self._first_limit(start, goal, heur[si])
        while True:
            dist, pred = dijkstra(graph, directed=True, indices=si, return_predecessors=True, limit=limit)
            if np.isfinite(dist[gi]):
                break
            if not np.isfinite(limit):
                raise PathError(f"goal ({goal[0]:.2f}, {goal[1]:.2f}) is unreachable from "
                                f"({start[0]:.2f}, {start[1]:.2f})")
            limit = limit * (2.0 if self.landmark_dist is not None else 4.0) if limit < 1e6 else np.inf
        cells = [gi]
        while cells[-1] != si:
            cells.append(int(pred[cells[-1]]))
        cells.reverse()
        cost = float(dist[gi] + heur[si] - heur[gi]) * self.res
        cr = [(c % w, c // w) for c in cells]
        xs, ys = grid.cell_to_world(np.array([c for c, _ in cr]), np.array([r for _, r in cr]))
        points = [tuple(start)] + list(zip(xs.tolist(), ys.tolist()))[1:-1] + [tuple(goal) if g == tuple(
            int(v) for v in grid.world_to_cell(*goal)) else (float(xs[-1]), float(ys[-1]))]
        return GridPath(points, cost, cr, int(np.isfinite(dist).sum()))

    def _first_limit(self, start, goal, h_start):
        """An f-bound for the first search: from a quick plan on a coarse copy of the grid when
        the grid is large (so one pass usually suffices), else half the heuristic."""
        if self.landmark_dist is not None:
            return max(40.0, 0.1 * h_start)  # a tight heuristic leaves little slack: grow from small
        if self.coarse is not None:
            try:
                estimate = self.coarse.plan(start, goal, goal_tolerance_m=1.0).cost / self.res
            except PathError:
                return np.inf  # the coarse grid found no way: search everything
            return max(8.0, estimate - h_start + 40.0)
        return max(8.0, 0.5 * h_start)


def _coarse_planner(costmap, target=250):
    """An AStar on a block-averaged copy of the costmap (about target cells a side)."""
    from .gridmap import GridMap
    h, w = costmap.lethal.shape
    k = int(math.ceil(max(h, w) / target))
    hh, ww = int(math.ceil(h / k)), int(math.ceil(w / k))
    lethal = np.ones((hh * k, ww * k), dtype=bool)
    lethal[:h, :w] = costmap.lethal
    blocks = lethal.reshape(hh, k, ww, k)
    coarse_lethal = blocks.all(axis=(1, 3))  # optimistic: a door gap narrower than a block stays open
    factor = np.where(np.isfinite(costmap.factor), costmap.factor, np.nan)
    padded = np.full((hh * k, ww * k), np.nan)
    padded[:h, :w] = factor
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-lethal blocks average to NaN
        coarse_factor = np.nanmean(padded.reshape(hh, k, ww, k), axis=(1, 3))
    g = costmap.grid
    coarse = GridMap(np.where(coarse_lethal, 100, 0).astype(np.int8), g.resolution * k, g.origin)
    cm = Costmap.__new__(Costmap)
    cm.grid, cm.params = coarse, costmap.params
    cm.obstacle = cm.lethal = coarse_lethal
    cm.factor = np.where(coarse_lethal | ~np.isfinite(coarse_factor), np.inf, coarse_factor)
    cm.d_obstacle = None
    return AStar(cm)
