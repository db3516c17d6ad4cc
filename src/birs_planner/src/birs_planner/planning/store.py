"""The building database as the planner server keeps it: one owner, every change persisted.

:class:`BuildingStore` holds the building model, its planner and the path of the BIRS XML
database. Every mutation is validated first, then applied and written atomically; if the
write fails the in-memory model is put back, so memory and disk never disagree. It is
thread-safe (ROS services run concurrently). The ROS node is a thin layer over it.
"""
import contextlib
import copy
import math
import os
import threading

from birs_planner import bim
from birs_planner.model.building import OLD_DATABASE

from birs_planner.model import equipment
from birs_planner.model.transitions import find_transitions
from birs_planner.bim.site_file import read_site_file, with_site_lifts
from birs_planner.planning.planner import Planner, mark_visited
from birs_planner.planning.clock import DateClock
from birs_planner.planning.fleet import check_robot_name
from birs_planner.planning.hypergraph import resolve_now
from birs_planner.common.params import ros_home


def default_database_path(building_path):
    """A BIRS database is its own database; an IFC gets ``$ROS_HOME/birs/<name>.birs.xml``."""
    if bim.is_database(building_path):
        return os.path.abspath(building_path)
    stem = os.path.splitext(os.path.basename(building_path))[0]
    return os.path.join(ros_home(), "birs", stem + ".birs.xml")


def _add_passages(building, imported, database_path):
    """Give an old database the passages of a fresh import of its IFC; returns a note."""
    room_ids = {r.id for r in building.rooms}
    if not all(p.room_a in room_ids and p.room_b in room_ids for p in imported.passages):
        return (f"{database_path}: written before BIRS stored passages, and its rooms differ from the IFC's: "
                "only doors join rooms (reset_database:=true re-imports, discarding what the robot learned)")
    building.passages, building.passage_params = list(imported.passages), imported.passage_params
    bim.save(building, database_path)
    return f"{database_path}: added {len(imported.passages)} door-less passage(s) from the IFC (older database)"


def in_start_order(missions, mission):
    """``missions`` with ``mission`` inserted after the last one that started no later than it
    (at the end when it has no start time, or missions after it have none)."""
    position = len(missions)
    if mission.started is not None:
        start = bim.parse_time(mission.started)
        while position and missions[position - 1].started is not None and \
                bim.parse_time(missions[position - 1].started) > start:
            position -= 1
    return missions[:position] + [mission] + missions[position:]


def _raise_coverage(rooms, measured):
    """Raise rooms[id].coverage to each (id, value) of ``measured`` where larger; the rooms raised."""
    raised = []
    for room_id, value in measured:
        r = rooms.get(room_id)
        if r is not None and (r.coverage is None or value > r.coverage):
            r.coverage = min(1.0, float(value))
            raised.append(r)
    return raised


class BuildingStore:
    """``storey`` is the active storey (a name or GlobalId; "" = the one with the most rooms):
    the room of registered equipment is looked up on it; set_storey changes it. ``clock`` (a
    clock.DateClock) dates what is written and is the "now" of scan ages; default: ``now``
    fixed, else the wall clock. ``transitions``: the lifts, stairs and ramps routes may take
    (default: the model's; model.transitions, bim.site_file)."""

    def __init__(self, building, database_path, now=None, storey="", clock=None, transitions=None):
        self.building = building
        self.database_path = os.path.abspath(database_path)
        self.clock = clock or (DateClock.fixed(now) if now else DateClock.wall())
        self.storey = building.storey_name(storey)  # ValueError naming the known storeys
        self.planner = Planner(building, transitions)
        self.lock = threading.RLock()
        self.notes = list(building.warnings)  #: for the log: how the database was opened

    @classmethod
    def open(cls, building_path, database_path=None, reset=False, now=None, progress=None, storey="",
             cache_dir=None, clock=None, site_file=""):
        """Load the database when it exists (it holds what the robot learned), else import the
        building and create the database. ``reset`` re-imports and overwrites it. ``cache_dir``:
        the model cache for an IFC (see ``bim.read``). ``site_file``: lifts and hoists the model
        lacks (bim.site_file).

        A database written before BIRS stored door-less passages gets them from the IFC it was
        imported from (when ``building_path`` is that IFC), keeping what the robot learned."""
        database_path = database_path or default_database_path(building_path)
        notes = []
        stale = bim.xml.stale_temp_files(database_path)
        for tmp in stale:  # the store is the database's one writer: these are from a killed one
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        if stale:
            notes.append(f"{database_path}: removed {len(stale)} unfinished write(s) left by a killed process "
                         "(the database holds every acknowledged write)")
        if os.path.exists(database_path) and not reset:
            building = bim.read(database_path)
            if building.passage_params is None and bim.is_database(building_path):
                notes.append(f"{database_path}: {OLD_DATABASE}")
            elif building.passage_params is None:
                notes.append(_add_passages(building, bim.read(building_path, progress=progress, cache_dir=cache_dir),
                                           database_path))
        else:
            building = bim.read(building_path, progress=progress, cache_dir=cache_dir)
            bim.save(building, database_path)
        transitions = None
        if site_file:  # SiteFileError (a ValueError) naming the file and the entry
            transitions = with_site_lifts(find_transitions(building), read_site_file(site_file, building))
        store = cls(building, database_path, now=now, storey=storey, clock=clock, transitions=transitions)
        store.notes += notes
        return store

    @property
    def transitions(self):
        return self.planner.transitions

    def set_storey(self, storey):
        """Make ``storey`` (name or GlobalId) the active one; its name. ValueError naming the known
        storeys for an unknown one, and nothing changes."""
        with self.lock:
            self.storey = self.building.storey_name(storey)
            return self.storey

    def now(self, when=None):
        """``when`` (ISO text or datetime) if given, else the clock's date now."""
        return resolve_now(when) if when else self.clock.now()

    def _commit(self, undo):
        """Persist; on failure run ``undo`` so memory matches the file, then re-raise."""
        try:
            bim.save(self.building, self.database_path)
        except BaseException:
            undo()
            raise

    # -- queries ---------------------------------------------------------------------------
    def plan(self, start, goal, now=None, busy=()):
        """``busy``: narrow links other robots use (birs_planner.planning.fleet), weighed w_busy more."""
        with self.lock:
            return self.planner.plan(start, goal, now=self.now(now), busy=busy)

    def snapshot(self):
        """A copy safe to read outside the lock (for GetBuilding)."""
        with self.lock:
            b = self.building
            return bim.Building(name=b.name, source=b.source, source_sha256=b.source_sha256,
                                source_candidates=list(b.source_candidates), schema=b.schema, storeys=list(b.storeys),
                                rooms=copy.deepcopy(b.rooms), doors=list(b.doors), passages=list(b.passages),
                                passage_params=b.passage_params, elements=b.elements,
                                equipment=copy.deepcopy(b.equipment), changes=copy.deepcopy(b.changes),
                                missions=list(b.missions),  # record_mission replaces, never edits, a record
                                campaigns=list(b.campaigns),  # so does record_campaign
                                weights=b.weights)

    def equipment(self, item_id):
        """A copy of the stored equipment item ``item_id`` (None if unknown), without copying the
        whole building as snapshot() does."""
        with self.lock:
            return copy.deepcopy(next((q for q in self.building.equipment if q.id == item_id), None))

    # -- changes ---------------------------------------------------------------------------
    def set_weights(self, weights):
        with self.lock:
            old = self.building.weights
            self.building.weights = weights

            def undo():
                self.building.weights = old
            self._commit(undo)

    def set_room_attributes(self, room, last_scan="", hazard_level="", construction_activity="",
                            clear_construction_activity=False):
        with self.lock:
            r = self.building.room(room)
            new_scan = r.last_scan
            if last_scan.strip().lower() == "never":
                new_scan = None
            elif last_scan.strip():
                new_scan = bim.parse_time(last_scan, "last_scan")
            hazard = hazard_level.strip().lower() or r.hazard_level
            if hazard not in bim.HAZARD_LEVELS:
                raise ValueError(f"hazard_level must be one of {', '.join(bim.HAZARD_LEVELS)}, got {hazard_level!r}")
            activity = r.construction_activity
            if clear_construction_activity:
                activity = ""
            elif construction_activity.strip():
                activity = construction_activity.strip()
            old = (r.last_scan, r.hazard_level, r.construction_activity)
            r.last_scan, r.hazard_level, r.construction_activity = new_scan, hazard, activity

            def undo():
                r.last_scan, r.hazard_level, r.construction_activity = old
            self._commit(undo)
            return r

    def mark_visited(self, rooms, when=None, robot=""):
        """``robot``: the fleet robot that scanned them, kept with each room ("" = unnamed)."""
        robot = check_robot_name(robot, "mark_visited robot", empty_ok=True)
        with self.lock:
            when = self.now(when)
            found = [self.building.room(x) for x in rooms]  # KeyError before any change
            old = [(r, r.last_scan, r.last_scan_by) for r in found]
            mark_visited(self.building, [r.id for r in found], when, robot)

            def undo():
                for r, t, by in old:
                    r.last_scan, r.last_scan_by = t, by
            self._commit(undo)
            return found

    def register_equipment(self, item, storey=""):
        """Add or update (same id) an equipment item; its room is the one of ``storey`` (where it
        was located; "" = the active storey) containing it. An item already stored is replaced only by a better estimate (see
        birs_planner.model.equipment.replaces). Returns (the item's room, replaced, why)."""
        with self.lock:
            b = self.building
            stored = next((q for q in b.equipment if q.id == item.id), None)
            replace_it, why = equipment.replaces(item, stored)
            if not replace_it:
                return next((r for r in b.rooms if r.id == stored.room_id), None), False, why
            room = b.room_at(item.position[0], item.position[1], b.storey_name(storey) if storey else self.storey)
            item.room_id = room.id if room is not None else ""
            old_equipment = list(b.equipment)
            old_rooms = [(r, list(r.equipment_ids)) for r in b.rooms if item.id in r.equipment_ids]
            b.equipment = [q for q in b.equipment if q.id != item.id] + [item]
            for r, _ in old_rooms:
                r.equipment_ids.remove(item.id)
            added_to = None
            if room is not None and item.id not in room.equipment_ids:
                room.equipment_ids.append(item.id)
                added_to = room

            def undo():
                b.equipment = old_equipment
                if added_to is not None:
                    added_to.equipment_ids.remove(item.id)
                for r, ids in old_rooms:
                    r.equipment_ids = ids
            self._commit(undo)
            return room, True, why

    def set_map_changes(self, changes):
        with self.lock:
            for c in changes:
                if c.kind not in bim.CHANGE_KINDS or not all(math.isfinite(v) for v in (*c.center, *c.size)):
                    raise ValueError(f"map change {c.id!r}: bad kind or non-finite geometry")
            old = self.building.changes
            self.building.changes = list(changes)

            def undo():
                self.building.changes = old
            self._commit(undo)

    def record_mission(self, mission):
        """Add a finished mission (bim.Mission; one of the same id is replaced) in the order the
        missions started, and raise each room's stored coverage to the mission's total where that
        is larger (a new merge starts from nothing, so the stored value is the best any merge
        saw). Returns the rooms raised.

        Missions end in any order (a survey's end can be heard after the next goal's, on another
        topic): the new one goes after every mission that started before it, so the database and
        the mission report read in the order the missions began."""
        with self.lock:
            missions = in_start_order([m for m in self.building.missions if m.id != mission.id], mission)
            return self._record("missions", missions, [(c.room_id, c.total) for c in mission.coverage])

    def record_campaign(self, campaign):
        """Keep a scan campaign's state (bim.Campaign; one of the same id is replaced, in place):
        written after every room, so a restarted campaign server resumes it. Each room's stored
        coverage becomes its coverage after the turn where that is larger. Returns the rooms raised."""
        with self.lock:
            known = {r.id for r in self.building.rooms}
            unknown = [c.room_id for c in campaign.rooms if c.room_id not in known]
            if unknown:
                raise KeyError(f"campaign {campaign.id}: unknown room(s) {', '.join(unknown)}")
            campaigns = list(self.building.campaigns)
            ids = [c.id for c in campaigns]
            if campaign.id in ids:
                campaigns[ids.index(campaign.id)] = campaign
            else:
                campaigns.append(campaign)
            return self._record("campaigns", campaigns, [(c.room_id, c.coverage_after) for c in campaign.rooms
                                                         if c.coverage_after is not None])

    def _record(self, records, new_list, measured):
        """The building's ``records`` list ("missions", "campaigns") becomes ``new_list`` and each
        room's coverage rises to the ``measured`` [(room id, share)] where larger; persisted, or
        undone when the write fails. Returns the rooms raised. The caller holds the lock."""
        b = self.building
        old_list, old_coverage = getattr(b, records), [(r, r.coverage) for r in b.rooms]
        setattr(b, records, new_list)
        raised = _raise_coverage({r.id: r for r in b.rooms}, measured)

        def undo():
            setattr(b, records, old_list)
            for r, value in old_coverage:
                r.coverage = value
        self._commit(undo)
        return raised
