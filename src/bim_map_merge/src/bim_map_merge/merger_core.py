"""What the merger node decides, without ROS: the prior and its merged map, the tracked changes
and what is reported of them, the laser coverage per room, the respawn snapshots.

One MergerCore per node; its ``lock`` guards the merged map and the tracker (scans, change
detection and the services run on different threads). ``log`` has info / warn / error (rospy's).

Respawn: every snapshot period (and at once when a change appears or clears) the merged map and
the tracked changes are written to ``snapshot_file``; a respawned merger of the same launch (same
``session``) continues from it over the same prior, so a change is neither lost nor given a
second id. A snapshot period of 0 turns it off.

Storeys (bim_map_merge.storeys): the merger works on one storey, :attr:`MergerCore.storey`. A prior
of another storey (set_prior's ``storey``) switches: the storey left is kept aside (its snapshot in
its own file, storeys.storey_file of ``snapshot_file``), the new one continues from what was kept
of it, else starts from its grid. The merged map, the coverage, the changes published and detected
are the active storey's; the tracker holds every storey's changes (each labelled with its storey),
so a commit writes them all. ``storey_listeners``: callables (storey, had_map) told of a switch
before it happens (the mission watches: coverage of the storey left, rooms of the new one).
"""
import os
import threading

from birs_planner import bim
from birs_planner.grid import gridmap

from bim_map_merge import change_detection as cd
from bim_map_merge import change_tracker as ct
from bim_map_merge import coverage
from bim_map_merge import snapshot
from bim_map_merge.merged_map import MAX_TAGGED_ROBOTS, MergedMap
from bim_map_merge.storeys import KeptStoreys, ScanGate


#: what bad input (a file, a parameter, a map) raises: reported, not fatal
EXPECTED = (bim.BuildingError, gridmap.MapFileError, ValueError, KeyError, OSError)


class MergerCore:
    def __init__(self, log_odds_params, sensor_params, detection_params, tracker_params, clock, log, robots=(),
                 snapshot_file="", session="", snapshot_period=0.0, cache_dir=None, storey_settle=0.5):
        self.log_odds_params = log_odds_params
        self.sensor_params = sensor_params
        self.detection_params = detection_params
        self.tracker_params = tracker_params
        self.robots = list(robots)  # [] = a lone robot
        self.clock = clock  # first_seen / last_seen of changes
        self.log = log
        self.cache_dir = cache_dir
        self.lock = threading.RLock()
        self.merged = None
        self.map_digest = None
        self.dirty = False
        self.building = None
        self.storey = ""  # resolved with the building, then the storey of the prior
        self.tracker = ct.ChangeTracker((), self.tracker_params, self.detection_params)
        self.room_areas = None  # ((map digest, storey), [coverage.RoomArea]) of the storey's rooms, when first asked
        self.kept = KeptStoreys(snapshot_file, session)  # the storeys left
        self.scan_gate = ScanGate(self.robots, storey_settle)  # robots at a lift, scans older than a switch
        self.storey_listeners = []
        self.snapshot_period = float(snapshot_period)
        self.snapshot_file = snapshot_file
        self.session = session
        self.restore_pending = self.snapshot_period > 0
        self.snapshot_due = False
        self.snapshot_lock = threading.Lock()  # one writer of the file at a time
        self.last_snapshot = None  # its arrays are reused by the next one (guarded by snapshot_lock)

    # -- building, prior, known changes -----------------------------------------------------------
    def load_building_and_changes(self, path, database, wanted_storey, building_from_planner, planner_source):
        """Read the building (``path``, "" = none) and the known changes: from ``database`` when it
        exists, else from a .birs.xml ``path``; without a file of our own (no ``database``, no
        database ``path``) from ``building_from_planner()`` ((Building, active storey) or None),
        named ``planner_source`` in the log. A building that cannot be read is logged: then changes
        get no room."""
        try:
            self._load(path, database, wanted_storey, building_from_planner, planner_source)
        except EXPECTED as exc:
            self.log.error("merger: cannot read the building: %s (changes get no room; committing may fail)", exc)

    def _load(self, path, database, wanted_storey, building_from_planner, planner_source):
        if path:
            self.building = bim.read(path, cache_dir=self.cache_dir)
            self.storey = self.building.storey_name(wanted_storey)
        known = []
        if database and os.path.exists(database):
            known = bim.read(database).changes if path != database else self.building.changes
        elif path:
            known = self.building.changes if bim.is_database(path) else []
        source = database if database else path
        if not database and (self.building is None or not bim.is_database(path)):
            # no file of our own: the planner server owns the database, start from its changes
            from_planner = building_from_planner()
            if from_planner is not None:
                planner_building, planner_storey = from_planner
                known, source = planner_building.changes, planner_source
                if self.building is None:
                    self.building = planner_building
                    self.storey = planner_building.storey_name(wanted_storey) if wanted_storey else planner_storey
        self.tracker = ct.ChangeTracker(known, self.tracker_params, self.detection_params, self._storey_of_known())
        self.log.info("merger: %d known map change(s)%s; rooms of storey %s", len(known),
                      f" from {source}" if source else "", self.storey or "(none)")

    def rasterize_prior(self, resolution, lidar_height):
        """The prior rasterized from the building's storey (birs_planner.grid.rasterize), or None."""
        if self.building is None:
            self.log.error("merger: ~rasterize_building needs ~building (or ~database)")
            return None
        from birs_planner.grid import rasterize as bim_grid
        try:
            return bim_grid.rasterize(self.building, resolution=resolution, lidar_height=lidar_height,
                                      storey=self.storey)
        except EXPECTED as exc:
            self.log.error("merger: cannot rasterize the building: %s", exc)
            return None

    def _storey_of_known(self):
        """The storey of a change known at start: its room's; one in no room is on the storey the
        merger starts on (None without storeys: matched on every storey, as on a single floor)."""
        if self.building is None or not self.building.storeys:
            return None
        room_storeys = {r.id: r.storey for r in self.building.rooms}
        start = self.storey
        return lambda change: room_storeys.get(change.room_id) or start

    def set_prior(self, prior, what, storey="", now=None):
        """Merge over ``prior`` (a GridMap) from now on, continuing from the snapshot the first time;
        True when it is a new prior, False when it is the one merged over already or unusable.

        ``storey``: the storey the grid is of ("" = the one the merger is on); another one
        switches storeys (see the module docstring). ``now``: when it came (s, the scans' clock):
        scans older than that (and ScanGate.settle) are not merged on the new storey."""
        digest = prior.digest()
        # the snapshot lock first (write_snapshot's order): a storey left is written under both
        with self.snapshot_lock, self.lock:
            storey = storey or self.storey
            switching = storey != self.storey
            if digest == self.map_digest and not switching:
                return False
            if switching:
                self._leave_storey(storey, now)
            try:
                # each change says which robots saw it (the first MAX_TAGGED_ROBOTS of a larger fleet)
                merged = MergedMap(prior, self.log_odds_params, self.sensor_params,
                                   cache_dir=self.cache_dir, robots=self.robots[:MAX_TAGGED_ROBOTS])
            except ValueError as exc:
                self.log.error("merger: unusable prior map (%s): %s", what, exc)
                return False
            restarted = self.map_digest is not None
            self.merged, self.map_digest = merged, digest
            self.dirty = True
            self._continue_storey(switching)
        self.log.info("merger: %sprior %s: %d x %d cells at %.3f m%s", "new " if restarted else "",
                      what, prior.width, prior.height, prior.resolution,
                      " (merge restarted)" if restarted else "")
        return True

    def _leave_storey(self, storey, now):
        """Keep the active storey's state aside (lock held) and make ``storey`` the active one."""
        had_map = self.merged is not None
        for listener in self.storey_listeners:
            listener(storey, had_map)
        left = self.storey
        if had_map:
            failed = self.kept.keep(left, snapshot.take(self.merged, self.tracker, self.map_digest, self.session,
                                                        storey=left, copy=False))
            if failed is not None:
                self.log.warn("merger: cannot write %s (%s): storey %s is kept in memory", self.kept.path(left),
                              failed, left)
            self.log.info("merger: storey %s -> %s: %s kept in %s (%d scans merged)", left or "(none)", storey,
                          left or "(none)", self.kept.where(left), self.merged.scans)
            self.scan_gate.storey_switched(now)
        # nothing of the storey left stays in memory: its map, the snapshot buffers, its rooms' cells
        self.merged, self.map_digest, self.last_snapshot, self.room_areas = None, None, None, None
        self.storey, self.dirty = storey, False

    def _continue_storey(self, switched):
        """Continue the new prior from this launch's snapshot of its storey, if any (lock held)."""
        restoring = self.restore_pending or switched
        if not restoring:
            return
        respawned, self.restore_pending = self.restore_pending, False
        why_not = self.kept.restore(self.storey, self.merged, self.tracker, self.map_digest)
        if respawned:
            others = [s.name for s in self.building.storeys if s.name != self.storey] if self.building else []
            restored = self.kept.restore_changes(others, self.tracker)
            if why_not is None or restored:
                self.log.warn("merger: restarted: continuing from %s (%d scans merged, %d change(s))%s",
                              self.kept.path(self.storey) if why_not is None else "the BIM prior",
                              self.merged.scans, len(self.tracker.changes),
                              f"; the changes of storey(s) {', '.join(restored)} kept too" if restored else "")
            else:
                self.log.info("merger: starting from the BIM prior (%s)", why_not)
        elif why_not is None:
            self.log.info("merger: back on storey %s: continuing its merged map (%d scans merged)", self.storey,
                          self.merged.scans)
        else:
            self.log.info("merger: storey %s starts from its BIM prior (%s)", self.storey, why_not)

    # -- scans and the merged map -------------------------------------------------------------------
    def lift_request(self, robot, active, lift, from_storey, to_storey):
        """A birs_msgs/LiftRequest: the robot's scans wait while it is at the lift (storeys.ScanGate)."""
        with self.lock:
            gated = self.scan_gate.on_lift_request(robot, active, lift, from_storey, to_storey)
        if gated is not None:
            self.log.info("merger: scans of %s %s", gated or "the robot", f"not merged: at lift {lift} "
                          f"({from_storey} -> {to_storey})" if active else "merged again: out of the lift")

    def integrate_scan(self, pose, angles, ranges, range_max, stamp, robot=""):
        """Merge one scan (see MergedMap.integrate_scan; raises its ValueError): None when merged,
        else why not, as (format, *args): no map, or the storey gate (storeys.ScanGate) holds it."""
        with self.lock:  # the gate and the map of one storey: a switch cannot come in between
            if self.merged is None:
                return ("no map of storey %s yet", self.storey or "(none)")
            why = self.scan_gate.why_not(robot, stamp)
            if why is not None:
                return why
            self.merged.integrate_scan(pose, angles, ranges, range_max, stamp=stamp, robot=robot)
            self.dirty = self.snapshot_due = True
        return None

    def grid_to_publish(self):
        """The merged GridMap when it changed since the last call, else None."""
        with self.lock:
            if self.merged is None or not self.dirty:
                return None
            grid = self.merged.to_gridmap()
            self.dirty = False
        return grid

    def reset(self):
        """Back to the BIM prior (the changes are kept); False without a map yet."""
        with self.lock:
            if self.merged is None:
                return False
            self.merged.reset()
            self.dirty = self.snapshot_due = True
        return True

    # -- changes ------------------------------------------------------------------------------------
    @property
    def changes(self):
        """The changes of the active storey (those published and answered)."""
        with self.lock:
            return self.tracker.changes_on(self.storey)

    def detect(self):
        """The tracker's update (change_tracker) from a change detection now; None without a map."""
        with self.lock:
            if self.merged is None:
                return None
            regions = cd.detect(self.merged, self.detection_params)
            return self.tracker.update(self.merged, regions, self.building, self.clock.now(), storey=self.storey)

    def report(self, result):
        """Log the changes ``result`` (of detect) added and cleared; True when the snapshot is to be
        written at once (a kill now must not give the change a second id)."""
        for c in result.added:
            self.log.info("merger: new map change %s: %s at (%.2f, %.2f), %.2f x %.2f m, room %s", c.id, c.kind,
                          c.center[0], c.center[1], c.size[0], c.size[1], c.room_id or "-")
        for c in result.cleared:
            self.log.info("merger: map change %s (%s) cleared: the area is as the BIM has it again", c.id, c.kind)
        return bool(result.added or result.cleared)

    def commit_to_database(self, database):
        """Write the tracked changes into ``database`` (change_tracker.commit); their number."""
        with self.lock:
            return ct.commit(self.tracker, database, self.building)

    def merge_changes_into(self, holder):
        with self.lock:
            self.tracker.merge_into(holder)

    def record_in_database(self, mission, database):
        """Record ``mission`` in ``database`` (birs_planner.planning.store)."""
        from birs_planner.planning.store import BuildingStore
        try:
            with self.lock:
                store = BuildingStore(bim.read(database), database, storey=self.storey)
                store.record_mission(mission)
        except EXPECTED as exc:
            self.log.error("merger: mission %s not recorded in %s: %s", mission.id, database, exc)

    def save_map(self, directory):
        """(success, message, yaml path) of saving the merged map into ``directory`` (gridmap.save_map)."""
        with self.lock:
            if self.merged is None:
                return False, "no map yet (waiting for the BIM map)", ""
            grid = self.merged.to_gridmap()
        try:
            path = gridmap.save_map(grid, directory or ".")
        except EXPECTED as exc:
            self.log.warn("merger: save_map: %s", exc)
            return False, f"save_map: {exc}", ""
        return True, f"{grid.width} x {grid.height} cells saved", path

    # -- coverage -----------------------------------------------------------------------------------
    def room_coverage(self, since):
        """[(room_id, mission, total)] of the active storey's rooms since ``since`` (s; None: the
        start), or why there is none (text)."""
        with self.lock:
            if self.merged is None:
                return "no map yet (waiting for the BIM map)"
            if self.building is None:
                return "no building: the rooms are unknown"
            prior, areas, storey = self.merged.prior, self.room_areas, self.storey
            digest = (self.map_digest, storey)
        if areas is None or areas[0] != digest:
            # each room's cells, once per map, outside the lock: scans go on meanwhile (hundreds of
            # rooms on a large floor)
            areas = (digest, coverage.room_areas(prior, self.building.rooms_on(storey)))
        with self.lock:
            if (self.map_digest, self.storey) != areas[0]:
                return "the map changed while the rooms were measured: ask again"
            self.room_areas = areas
            return coverage.room_coverage(self.merged, areas[1], since)

    def coverage_report(self, since):
        """(success, message, [(room_id, mission, total)]) of room_coverage, for ~get_coverage."""
        result = self.room_coverage(since)
        if isinstance(result, str):
            return False, result, []
        seen = sum(1 for _, _, total in result if total > 0)
        return True, f"{seen} of {len(result)} room(s) observed", result

    # -- respawn snapshots --------------------------------------------------------------------------
    @property
    def snapshot_path(self):
        """The active storey's snapshot file (storeys.storey_file)."""
        return self.kept.path(self.storey)

    def write_snapshot(self):
        """Write the snapshot (when on and there is a map); the OSError when it could not be written
        (it stays due), else None."""
        if self.snapshot_period <= 0:
            return None
        with self.snapshot_lock:
            with self.lock:
                if self.merged is None:
                    return None
                snap = self.last_snapshot = snapshot.take(self.merged, self.tracker, self.map_digest, self.session,
                                                          reuse=self.last_snapshot, storey=self.storey)
                path = self.snapshot_path
                self.snapshot_due = False
            try:
                snapshot.write(snap, path)  # compressing outside the lock: scans go on
            except OSError as exc:
                self.snapshot_due = True
                return exc
        return None
