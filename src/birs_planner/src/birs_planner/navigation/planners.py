"""The follower's A* planners: one on the BIM costmap, one on the costmap with the merged map's
scans folded in, and the path checks the drive loop asks of them (blocked ahead, room to back
up, a path around other robots).

No ROS: the waypoint follower converts the maps and injects the clock and the log
(``log.info/warn/warn_throttle/error``: rospy's, called from here so each call site throttles alone).
"""
import os
import threading
import time

import numpy as np

from birs_planner.common.native import release_free_heap
from birs_planner.navigation.astar import AStar, Costmap, PathError
from birs_planner.navigation.follower import backup_is_clear, mark_robots


class Planners:
    """The planners of the current maps, swapped under a lock (the costmap worker and the
    landmark thread replace them while goals run)."""

    def __init__(self, cost, log, cache_dir=None, landmarks=0):
        self.cost = cost
        self.log = log
        self.cache_dir = cache_dir
        self.landmarks = landmarks
        self.lock = threading.Lock()
        self.semantic = None  # GridMap from /semantic_map
        self.storey = None  # ... of this storey
        self.astar = None  # plans on the merged map once there is one
        self.bim_astar = None  # plans on the BIM map alone

    def current(self):
        with self.lock:
            return self.astar

    def resolution(self):
        """m per cell of the current planner (0.05 before there is one)."""
        with self.lock:
            return self.astar.res if self.astar is not None else 0.05

    def costmap(self):
        with self.lock:
            return self.astar.costmap if self.astar is not None else None

    def use_semantic(self, grid):
        """Plan on the BIM grid ``grid`` (GridMap) from now on; ValueError for a bad one. Returns
        the new planner (its landmarks come later: :meth:`add_landmarks`)."""
        planner = AStar(Costmap(grid, self.cost, cache_dir=self.cache_dir))
        with self.lock:
            self.semantic, self.astar, self.bim_astar = grid, planner, planner
        return planner

    def take_semantic(self, msg, to_gridmap):
        """A /semantic_map message (``to_gridmap(msg)``: its GridMap, ValueError for a bad one):
        plan on it from now on, its landmarks computed in a background thread."""
        try:
            grid = to_gridmap(msg)
            planner = self.use_semantic(grid)
        except ValueError as exc:
            self.log.error("waypoint_follower: bad /semantic_map: %s", exc)
            return
        self.storey = getattr(msg, "storey", "")
        self.log.info("waypoint_follower: costmap %d x %d ready%s", grid.width, grid.height,
                      f" (storey {self.storey})" if self.storey else "")
        release_free_heap()  # the costmap's temporaries
        if self.landmarks:
            threading.Thread(target=self.add_landmarks, args=(planner,), daemon=True).start()

    def add_landmarks(self, planner):
        """ALT landmarks for ``planner`` (seconds on a large floor: the robot plans meanwhile
        with the octile heuristic alone; the kernel runs without the GIL). The thread runs at the
        lowest priority (Linux nice is per thread): on a busy onboard computer the localization
        and the simulator come first."""
        try:
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 19)
        except OSError:
            pass
        t0 = time.monotonic()
        try:
            planner.compute_landmarks(self.landmarks, self.cache_dir)
        except (MemoryError, RuntimeError) as exc:
            self.log.warn("waypoint_follower: no A* landmarks (%s); planning with the octile heuristic", exc)
            return
        with self.lock:
            if self.astar is not planner and self.astar is not None:
                self.astar.adopt_landmarks(planner)
        self.log.info("waypoint_follower: %d A* landmarks ready in %.1f s", self.landmarks, time.monotonic() - t0)

    def fold_merged(self, merged):
        """Fold the merged map ``merged`` (GridMap) into the costmap (BIM classes are kept): only
        the cells near those that changed since the current costmap are recomputed (Costmap.updated)."""
        if merged.occupancy.shape != self.semantic.occupancy.shape:
            self.log.warn_throttle(30, "waypoint_follower: /merged_map shape differs from /semantic_map; ignored")
            return
        grid = self.semantic.copy()
        grid.occupancy = merged.occupancy
        with self.lock:
            current = self.astar
        planner = AStar(current.costmap.updated(grid))  # not cached on disk: the merged map keeps changing
        planner.adopt_landmarks(self.bim_astar)
        with self.lock:
            self.astar = planner
        release_free_heap()  # the update's temporaries and the costmap it replaced

    def planner_around(self, planner, others, radius):
        """``planner`` with the other robots as obstacles (a disc of ``radius`` each): a path around them."""
        grid = mark_robots(planner.costmap.grid, list(others.values()), radius)
        around = AStar(planner.costmap.updated(grid))
        around.adopt_landmarks(self.bim_astar)  # still lower bounds: obstacles only add cost
        return around

    def plan_path(self, start, goal, tolerance, clock, map_wait, others_radius=0.35, avoid=None,
                  no_way_around=None):
        """A* from ``start`` to ``goal``; ``avoid`` ({name: (x, y)}): other robots to go around
        (when there is no way around them, the usual path, and ``no_way_around``, a dict, gets them).
        Waits up to ``map_wait`` s (``clock``: now(), sleep(s), is_shutdown()) for the first map."""
        deadline = clock.now() + map_wait
        while self.astar is None and clock.now() < deadline and not clock.is_shutdown():
            clock.sleep(0.1)  # a goal sent while the costmap is still being built
        with self.lock:
            planner, bim_planner = self.astar, self.bim_astar
        if planner is None:
            raise PathError(f"no map after {map_wait:.0f} s (is anything publishing /semantic_map?)")
        if avoid:
            try:
                return self.planner_around(planner, avoid, others_radius).plan(
                    start, goal, goal_tolerance_m=max(tolerance, 0.0))
            except PathError as exc:  # no way around (a narrow corridor): wait on the usual path
                self.log.info("waypoint_follower: no path around the other robot(s) (%s): waiting", exc)
                if no_way_around is not None:
                    no_way_around.update(avoid)
        try:
            return planner.plan(start, goal, goal_tolerance_m=max(tolerance, 0.0))
        except PathError as exc:
            if planner is bim_planner or "unreachable" not in str(exc):
                raise
            # scanned obstacles (or scans merged while badly localized) close every way: the BIM
            # map still has one, and the robot re-plans on the merged map as it goes
            self.log.warn("waypoint_follower: %s on the merged map; planning on the BIM map", exc)
            return bim_planner.plan(start, goal, goal_tolerance_m=max(tolerance, 0.0))

    def path_blocked(self, follower):
        """Is the path ahead (next 3 m) now lethal in the current costmap?"""
        with self.lock:
            planner = self.astar
        pts = follower.points[follower.progress:]
        ahead = pts[: max(1, int(3.0 / max(planner.res, 1e-3)))]
        col, row = planner.costmap.grid.world_to_cell(ahead[:, 0], ahead[:, 1])
        inside = planner.costmap.grid.inside(col, row)
        return bool(np.any(planner.costmap.obstacle[row[inside], col[inside]]))

    def backup_is_clear(self, pose, distance, half_width):
        """Is there a planner, and is the way behind ``pose`` clear for ``distance`` m?"""
        with self.lock:
            planner = self.astar
        return planner is not None and backup_is_clear(planner.costmap, pose, distance, half_width)


class MergedMaps:
    """Folds merged maps (/merged_map) into the costmap of ``planners`` in its own thread
    (:meth:`run`), at most every ``period`` s (~merged_map_period): the control loop keeps
    commanding the robot meanwhile (a large floor's rebuild takes a while even when only the
    cells near the scans are recomputed). ``to_gridmap(msg)``: the message as a GridMap
    (ValueError for a bad one); ``clock``: now() s, sleep(s) (raising one of ``interrupted`` at
    shutdown), is_shutdown(); ``log``: warn, error."""

    def __init__(self, planners, period, to_gridmap, clock, log, interrupted=()):
        self.planners = planners
        self.period = period
        self.to_gridmap = to_gridmap
        self.clock = clock
        self.log = log
        self.interrupted = interrupted
        self.pending = None  # the latest merged map not folded in yet
        self.arrived = threading.Event()
        self.last_rebuild = 0.0  # clock time of the last fold

    def on_map(self, msg):
        self.pending = msg
        self.arrived.set()

    def run(self):
        while not self.clock.is_shutdown():
            if not self.arrived.wait(timeout=1.0):
                continue
            wait = self.period - (self.clock.now() - self.last_rebuild)
            if wait > 0:
                try:
                    self.clock.sleep(wait)
                except self.interrupted:
                    return
            self.arrived.clear()
            try:
                self.refresh()
            except Exception as exc:  # noqa: BLE001  (a bad map must not end the worker)
                self.log.error("waypoint_follower: costmap update failed: %s", exc)

    def refresh(self):
        """Fold the latest merged map into the costmap (Planners.fold_merged)."""
        msg = self.pending
        if msg is None or self.planners.semantic is None:
            return
        self.pending = None
        self.last_rebuild = self.clock.now()
        try:
            merged = self.to_gridmap(msg)
        except ValueError as exc:
            self.log.warn("waypoint_follower: ignoring bad /merged_map: %s", exc)
            return
        self.planners.fold_merged(merged)
