"""A* on the BIM grid: 8-connected, inflated by the robot radius, kept away from walls and
further from glass (the lidar barely sees it, so the robot should not rely on it).

Costmap (like ROS costmap_2d's inflation layer, computed with exact distance transforms clipped
at the largest radius, ``bounded_distance``, in the same C library as the search):

* lethal: occupied (and unknown, unless ``allow_unknown``) cells, cells closer than
  ``robot_radius`` to any obstacle, and cells closer than ``glass_radius`` (> robot_radius)
  to glass;
* every other cell has a cost factor ``1 + wall_cost * exp(-cost_scaling * (d - robot_radius))``
  within ``inflation_radius`` of an obstacle, plus the same term with the glass parameters.

A step between neighbouring cells costs its length times the mean factor of its two cells
(diagonals may not cut a lethal corner). The octile distance is a consistent heuristic
(factors are >= 1). The search itself runs in a small C kernel (src/birs_astar.c, built by
catkin_make into libbirs_astar.so and called through ctypes): a binary-heap A* that computes
step costs on the fly from the factor grid, so a query touches only the cells it expands.

On a large floor the octile bound is weak (corridors make the way 1.4x longer than the straight
line, so A* floods most of the floor), and ``AStar.compute_landmarks`` adds the ALT bound.
With ``cache_dir`` both the cost layers and the landmark distances are kept on disk, keyed by
the grid's content and the cost parameters, and memory-mapped: a warm start builds neither.
"""
import ctypes
from dataclasses import astuple, dataclass
import math

import numpy as np

from birs_planner.common.cache_files import cached_array, key_of
from birs_planner.common.native import load_library

#: File families (and format versions) of the disk cache; the most recent few of each are kept.
COSTMAP_FORMAT = "costmap_v1"
LANDMARKS_FORMAT = "astar_landmarks_v1"
KEEP_CACHED = 4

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


def bounded_distance(blocked, bound_cells):
    """Euclidean distance (cells, float32) from each cell to the nearest True cell of
    ``blocked``: exact up to ``bound_cells``, and ``bound_cells`` wherever the nearest is
    farther (or there is none). The C kernel (Felzenszwalb & Huttenlocher's transform) works on
    a few rows at a time: no transient the size of the map, and no scipy in the nodes."""
    blocked = np.ascontiguousarray(blocked, dtype=np.uint8)
    if blocked.ndim != 2:
        raise ValueError(f"bounded_distance needs a 2-D mask, got shape {blocked.shape}")
    out = np.empty(blocked.shape, dtype=np.float32)
    if blocked.size:
        rc = _kernel().birs_distance_transform(blocked.shape[0], blocked.shape[1], blocked.ctypes.data,
                                               float(bound_cells), out.ctypes.data)
        if rc != _OK:
            raise RuntimeError(f"distance kernel failed with code {rc} ({_KERNEL_ERRORS.get(rc, 'unknown')})")
    return out


def obstacles(grid, params):
    """Cells that are obstacles for the costmap: occupied, and unknown unless allow_unknown."""
    obstacle = grid.occupancy >= params.occupied_threshold
    return obstacle if params.allow_unknown else obstacle | (grid.occupancy < 0)


def distance_bound(params, resolution):
    """Cells up to which obstacle distances matter (the farthest any costmap rule looks)."""
    return max(params.inflation_radius, params.robot_radius, params.glass_radius,
               params.glass_inflation_radius) / resolution + 1.0


def cost_layers(obstacle, classes, class_names, resolution, params):
    """(2, H, W) float32: the cost factor (inf = lethal) and the distance to obstacles (m)."""
    glass_ids = [i for i, n in enumerate(class_names) if n == "glass"]
    glass = obstacle & np.isin(classes, glass_ids) if glass_ids else np.zeros_like(obstacle)
    bound = distance_bound(params, resolution)
    layers = np.empty((2,) + obstacle.shape, dtype=np.float32)
    factor, d_obstacle = layers
    d_obstacle[...] = bounded_distance(obstacle, bound) * np.float32(resolution)
    d_glass = bounded_distance(glass, bound) * np.float32(resolution)
    lethal = obstacle | (d_obstacle < params.robot_radius) | (d_glass < params.glass_radius)
    factor.fill(1.0)
    near = d_obstacle < params.inflation_radius
    factor[near] += params.wall_cost * np.exp(-params.cost_scaling * np.maximum(
        0.0, d_obstacle[near] - params.robot_radius))
    near_glass = d_glass < params.glass_inflation_radius
    factor[near_glass] += params.glass_cost * np.exp(-params.cost_scaling * np.maximum(
        0.0, d_glass[near_glass] - params.glass_radius))
    factor[lethal] = np.inf
    return layers


def costmap_key(grid, params):
    """Key of everything a Costmap depends on: the grid's content and the cost parameters."""
    return key_of(COSTMAP_FORMAT, grid.digest(), astuple(params))


class Costmap:
    """Lethal mask and per-cell cost factor of a GridMap.

    ``cache_dir``: the two float32 layers (factor, distance to obstacles) are memory-mapped from
    a file keyed by ``costmap_key`` (built and written the first time). A costmap made by
    :meth:`updated` keeps the factor only (4 bytes a cell less: 47 MiB on a 12 M cell floor);
    :meth:`clearance` works on either."""

    def __init__(self, grid, params=CostParams(), cache_dir=None):
        self.grid = grid
        self.params = params
        self.obstacle = obstacles(grid, params)
        self.key = costmap_key(grid, params) if cache_dir else ""
        layers = cached_array(cache_dir, COSTMAP_FORMAT, self.key,
                              lambda: cost_layers(self.obstacle, grid.classes, grid.class_names, grid.resolution,
                                                  params),
                              (2,) + grid.occupancy.shape, np.float32, KEEP_CACHED)
        self._set_layers(layers[0], layers[1])

    def _set_layers(self, factor, d_obstacle):
        self.factor = factor  # float32: 4 bytes a cell (the kernel reads float); inf = lethal
        self.d_obstacle = d_obstacle  # m, exact up to the largest radius of the parameters; or None
        self.lethal = ~np.isfinite(self.factor)

    def clearance(self, rows, cols):
        """Distance (m, float32) from cells (rows, cols) to the nearest obstacle, exact up to the
        largest radius of the parameters (and that radius beyond it). Without a distance layer
        it is computed in the window around those cells only."""
        rows, cols = np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)
        if self.d_obstacle is not None:
            return self.d_obstacle[rows, cols]
        if not rows.size:
            return np.zeros(0, dtype=np.float32)
        bound = distance_bound(self.params, self.grid.resolution)
        reach = int(math.ceil(bound)) + 1  # every obstacle within the bound of a cell is in the window
        h, w = self.obstacle.shape
        r0, r1 = max(0, int(rows.min()) - reach), min(h, int(rows.max()) + 1 + reach)
        c0, c1 = max(0, int(cols.min()) - reach), min(w, int(cols.max()) + 1 + reach)
        window = bounded_distance(self.obstacle[r0:r1, c0:c1], bound) * np.float32(self.grid.resolution)
        return window[rows - r0, cols - c0]

    def updated(self, grid):
        """The costmap of ``grid``, a grid of this one's geometry and classes that differs in a
        few cells (a merged map a few scans later): the layers are recomputed only within reach
        of the changed cells, with the same result as a full build (distances matter only up to
        the largest radius). A new Costmap; this one is left as it is (planners may be using it)."""
        old = self.grid
        if (grid.occupancy.shape != old.occupancy.shape or list(grid.class_names) != list(old.class_names)
                or grid.resolution != old.resolution or tuple(grid.origin) != tuple(old.origin)):
            return Costmap(grid, self.params)
        new = object.__new__(Costmap)
        new.grid, new.params, new.key = grid, self.params, ""
        new.obstacle = obstacles(grid, self.params)
        changed = (new.obstacle != self.obstacle) | (grid.classes != old.classes)
        rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
        if not rows.size:
            new.factor, new.d_obstacle, new.lethal = self.factor, self.d_obstacle, self.lethal
            return new
        h, w = changed.shape
        reach = int(math.ceil(distance_bound(self.params, grid.resolution))) + 1
        inner = (max(0, rows[0] - reach), min(h, rows[-1] + 1 + reach), max(0, cols[0] - reach),
                 min(w, cols[-1] + 1 + reach))
        outer = (max(0, inner[0] - reach), min(h, inner[1] + reach), max(0, inner[2] - reach),
                 min(w, inner[3] + reach))
        window = (slice(outer[0], outer[1]), slice(outer[2], outer[3]))
        part = cost_layers(new.obstacle[window], grid.classes[window], grid.class_names, grid.resolution, self.params)
        factor = self.factor.copy()  # the distance layer is not carried: clearance() computes it
        factor[inner[0]:inner[1], inner[2]:inner[3]] = part[0, inner[0] - outer[0]:inner[1] - outer[0],
                                                             inner[2] - outer[2]:inner[3] - outer[2]]
        new._set_layers(factor, None)
        return new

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
    """8-connected A* over a Costmap, searched by the C kernel ``libbirs_astar.so``."""

    def __init__(self, costmap, landmarks=0, cache_dir=None):
        """``landmarks`` > 0 adds the ALT heuristic now (see ``compute_landmarks``)."""
        self.costmap = costmap
        self.shape = costmap.lethal.shape
        self.res = costmap.grid.resolution
        self._kernel = _kernel()
        # the kernel reads the costmap's factors directly (no copy): finite = traversable, inf = lethal
        self._factor = np.ascontiguousarray(costmap.factor, dtype=np.float32)
        #: (count, cells) float32 landmark distances, or None; _run reads it once per query, so
        #: another thread may set it while queries run
        self.landmark_dist = None
        if landmarks > 0:
            self.compute_landmarks(landmarks, cache_dir)

    def compute_landmarks(self, count, cache_dir=None):
        """The ALT heuristic (Goldberg & Harrelson): exact costs from ``count`` landmark cells
        bound the remaining cost far better than the octile distance in a maze of rooms, so A*
        settles fewer nodes (across the generated 200 x 150 m floor, 2 landmarks: 3x fewer).

        Each landmark costs one full Dijkstra (about 2 s on 12 M cells; the kernel releases the
        GIL, so a node can run this in a thread) and 4 bytes a cell. With ``cache_dir`` and a
        keyed costmap the distances are memory-mapped from the disk cache instead."""
        if count <= 0 or not (~self.costmap.lethal).any():
            return
        key = f"{self.costmap.key}_{count}" if self.costmap.key else ""
        self.landmark_dist = cached_array(cache_dir, LANDMARKS_FORMAT, key, lambda: self._landmark_distances(count),
                                          (count, self.shape[0] * self.shape[1]), np.float32, KEEP_CACHED)

    def adopt_landmarks(self, other):
        """Use ``other``'s landmark distances if they bound this grid's costs too, i.e. no cell
        of this costmap is cheaper than in ``other``'s (a merged map that only adds obstacles).
        Returns whether it did."""
        lm = other.landmark_dist
        if lm is None or other.shape != self.shape or not np.all(self._factor >= other._factor):
            return False
        self.landmark_dist = lm
        return True

    def _landmark_distances(self, count):
        """(count, cells) exact costs from ``count`` free cells, float32 (inf where a landmark
        does not reach): the first nearest the map's corner, each next the free cell farthest
        from those before it (the "farthest" selection: landmarks behind the ends of long ways)."""
        h, w = self.shape
        free = np.flatnonzero(~self.costmap.lethal.ravel())
        rows, cols = np.divmod(free, w)
        dist = np.empty((count, h * w), dtype=np.float32)
        g = np.empty(h * w)
        nearest = np.full(free.size, np.inf)
        pick = free[int(np.argmin(rows.astype(np.int64) ** 2 + cols.astype(np.int64) ** 2))]
        for k in range(count):
            self._run(int(pick), -1, g_out=g)  # a full Dijkstra: the kernel uses no landmarks
            dist[k] = g
            np.minimum(nearest, g[free], out=nearest)
            reached = np.isfinite(nearest)
            pick = free[int(np.argmax(np.where(reached, nearest, -1.0)))]
        return dist

    def edges(self):
        """The search graph as arrays (source cell, target cell, cost in cells x factor), cell =
        row * width + col: what the kernel searches implicitly, for tools such as networkx."""
        h, w = self.shape
        ok = ~self.costmap.lethal
        f = np.asarray(self.costmap.factor, dtype=np.float64)  # the kernel adds factors in double
        rows, cols, costs = [], [], []
        for dr, dc, length in MOVES:
            r0, r1 = max(0, -dr), h - max(0, dr)
            c0, c1 = max(0, -dc), w - max(0, dc)
            src = ok[r0:r1, c0:c1] & ok[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
            if dr and dc:  # no cutting a lethal corner
                src &= ok[r0 + dr:r1 + dr, c0:c1] & ok[r0:r1, c0 + dc:c1 + dc]
            rr, cc = np.nonzero(src)
            rr += r0
            cc += c0
            rows.append(rr * w + cc)
            cols.append((rr + dr) * w + (cc + dc))
            costs.append(length * 0.5 * (f[rr, cc] + f[rr + dr, cc + dc]))
        return np.concatenate(rows), np.concatenate(cols), np.concatenate(costs)

    def nearest_free(self, cell, radius_m, accept=None):
        """The non-lethal cell nearest to ``cell`` within ``radius_m`` (or None); with ``accept``
        (world x, y -> bool), the nearest such cell it accepts."""
        col, row = cell
        r = int(math.ceil(radius_m / self.res))
        h, w = self.shape
        r0, r1, c0, c1 = max(0, row - r), min(h, row + r + 1), max(0, col - r), min(w, col + r + 1)
        window = ~self.costmap.lethal[r0:r1, c0:c1]
        if not window.any():
            return None
        rr, cc = np.nonzero(window)
        d2 = (rr + r0 - row) ** 2 + (cc + c0 - col) ** 2
        for k in np.argsort(d2, kind="stable") if accept is not None else [int(np.argmin(d2))]:
            if d2[k] > r * r:
                return None
            found = int(cc[k] + c0), int(rr[k] + r0)
            if accept is None or accept(*self.costmap.grid.cell_to_world(*found)):
                return found
        return None

    def free_point_near(self, xy, radius_m, accept=None):
        """World (x, y) of the free cell nearest to ``xy`` (``xy`` itself when free) within
        ``radius_m`` that ``accept`` takes, or None: a room's goal when furniture stands on its centre."""
        cell = tuple(int(v) for v in self.costmap.grid.world_to_cell(*xy))
        if not self.costmap.grid.inside(*cell):
            return None
        if not self.costmap.lethal[cell[1], cell[0]]:
            return tuple(xy)
        found = self.nearest_free(cell, radius_m, accept)
        return None if found is None else tuple(self.costmap.grid.cell_to_world(*found))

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
        return self._search(start, goal, s, g, si, gi)

    def _run(self, si, gi, g_out=None):
        """One kernel call; returns (cells, cost in cells x factor, nodes expanded)."""
        h, w = self.shape
        lm = self.landmark_dist
        path = np.empty(h * w if gi >= 0 else 0, dtype=np.int32)
        path_len, cost, expanded = ctypes.c_int64(path.size), ctypes.c_double(), ctypes.c_int64()
        rc = self._kernel.birs_astar(
            h, w, self._factor.ctypes.data, si, gi,
            lm.ctypes.data if lm is not None and gi >= 0 else None, len(lm) if lm is not None and gi >= 0 else 0,
            g_out.ctypes.data if g_out is not None else None,
            path.ctypes.data, ctypes.byref(path_len), ctypes.byref(cost), ctypes.byref(expanded))
        if rc not in (_OK, _UNREACHABLE):
            raise RuntimeError(f"A* kernel failed with code {rc} ({_KERNEL_ERRORS.get(rc, 'unknown')})")
        if rc == _UNREACHABLE:
            return None, math.inf, expanded.value
        return path[:path_len.value], cost.value, expanded.value

    def _search(self, start, goal, s, g, si, gi):
        grid, (h, w) = self.costmap.grid, self.shape
        cells, cost, expanded = self._run(si, gi)
        if cells is None:
            raise PathError(f"goal ({goal[0]:.2f}, {goal[1]:.2f}) is unreachable from "
                            f"({start[0]:.2f}, {start[1]:.2f})")
        rows, cols = np.divmod(cells.astype(np.int64), w)
        xs, ys = grid.cell_to_world(cols, rows)
        cr = list(zip(cols.tolist(), rows.tolist()))
        points = [tuple(start)] + list(zip(xs.tolist(), ys.tolist()))[1:-1] + [tuple(goal) if g == tuple(
            int(v) for v in grid.world_to_cell(*goal)) else (float(xs[-1]), float(ys[-1]))]
        return GridPath(points, cost * self.res, cr, expanded)


_OK, _UNREACHABLE = 0, 1
_KERNEL_ERRORS = {2: "bad argument", 3: "out of memory", 4: "path buffer too small"}
_KERNEL_NAME = "libbirs_astar.so"


def _declare(lib):
    lib.birs_astar.restype = ctypes.c_int
    lib.birs_astar.argtypes = [
        ctypes.c_int32, ctypes.c_int32, ctypes.c_void_p, ctypes.c_int32, ctypes.c_int32,
        ctypes.c_void_p, ctypes.c_int32, ctypes.c_void_p, ctypes.c_void_p,
        ctypes.POINTER(ctypes.c_int64), ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int64)]
    lib.birs_distance_transform.restype = ctypes.c_int
    lib.birs_distance_transform.argtypes = [ctypes.c_int32, ctypes.c_int32, ctypes.c_void_p, ctypes.c_double,
                                            ctypes.c_void_p]


def _kernel():
    """The C search kernel built by catkin_make (see birs_planner.common.native)."""
    return load_library(_KERNEL_NAME, "BIRS_ASTAR_LIB", _declare)
