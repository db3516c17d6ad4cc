"""Map changes with stable ids over time, and their place in the BIRS database.

Each detection round (:func:`bim_map_merge.change_detection.detect`) gives anonymous regions;
the tracker matches them with the changes it already knows (from earlier rounds, or read from
the BIRS database at start-up):

* a region of the same kind whose bounding box overlaps a known change's box grown by
  ``match_distance``, or whose centre is within ``match_distance`` of it, *is* that change: it
  keeps its id and ``first_seen``; its geometry, room and ``last_seen`` are updated;
* any other region is a new change with a fresh id (``<prefix><n>``, n one more than the
  largest in use), ``first_seen = last_seen = now``;
* a known change no region matches is **cleared** (removed) only when its area has been seen
  agreeing with the BIM again (:func:`~bim_map_merge.change_detection.agrees_with_bim`); a change
  whose area no scan reached this session is kept unchanged.

Storeys: each change may carry the storey it is on (:attr:`ChangeTracker.storeys`: of a known one
from its room, of a new one the storey of the map it was detected on). A round on one storey
matches and clears only that storey's changes (and those of no known storey), so a change upstairs
is never cleared by the free floor below it; ids stay unique over the building.

:func:`merge_into` and :func:`commit` write the result into a building / BIRS database without
losing changes recorded there by someone else meanwhile.
"""
from dataclasses import dataclass, field, replace
import math
import os
import re
from typing import List

from birs_planner import bim

from . import change_detection as cd


@dataclass(frozen=True)
class TrackerParams:
    """How detections are matched to known changes and when a change is cleared."""

    #: A detection within this distance (m) of a known change of the same kind is that change.
    match_distance: float = 0.5
    #: Fraction of a known change's area that must have been observed before it can be cleared.
    clear_observed_fraction: float = 0.5
    #: Ids of new changes are this prefix and a number.
    id_prefix: str = "chg"

    def __post_init__(self):
        if not (self.match_distance >= 0 and math.isfinite(self.match_distance)):
            raise ValueError(f"TrackerParams.match_distance must be >= 0, got {self.match_distance}")
        if not 0.0 < self.clear_observed_fraction <= 1.0:
            raise ValueError(f"TrackerParams.clear_observed_fraction must be in (0, 1], got "
                             f"{self.clear_observed_fraction}")
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.-]*", self.id_prefix):
            raise ValueError(f"TrackerParams.id_prefix must be a plain name, got {self.id_prefix!r}")


@dataclass
class UpdateResult:
    added: List[bim.MapChange] = field(default_factory=list)
    updated: List[bim.MapChange] = field(default_factory=list)
    cleared: List[bim.MapChange] = field(default_factory=list)

    @property
    def changed(self):
        return bool(self.added or self.updated or self.cleared)


def _boxes_touch(a_center, a_size, b_center, b_size, margin):
    return (abs(a_center[0] - b_center[0]) <= (a_size[0] + b_size[0]) / 2.0 + margin
            and abs(a_center[1] - b_center[1]) <= (a_size[1] + b_size[1]) / 2.0 + margin)


class ChangeTracker:
    """The current list of map changes, kept consistent across detection rounds."""

    def __init__(self, known=(), params=TrackerParams(), detection=cd.ChangeDetectionParams(), storey_of=None):
        """``storey_of(change)``: the storey of a known change (None: not known: it is matched on
        every storey)."""
        self.params = params
        self.detection = detection
        self._changes = {}
        #: change id (cleared ones too) -> its storey; absent: none known
        self.storeys = {}
        for c in known:
            if c.kind not in bim.CHANGE_KINDS:
                raise ValueError(f"change {c.id!r}: unknown kind {c.kind!r} (expected one of {bim.CHANGE_KINDS})")
            self._changes[c.id] = replace(c)
            storey = storey_of(c) if storey_of else None
            if storey is not None:
                self.storeys[c.id] = storey
        #: Ids cleared since start (so a commit removes them from the database too).
        self.cleared_ids = set()

    @property
    def changes(self):
        """Known changes (of every storey), in id order of creation."""
        return list(self._changes.values())

    def _on(self, change_id, storey):
        known = self.storeys.get(change_id)
        return storey is None or known is None or known == storey

    def changes_on(self, storey):
        """The known changes of ``storey`` and those of no known storey (None: all)."""
        return [c for c in self._changes.values() if self._on(c.id, storey)]

    def cleared_on(self, storey):
        """Sorted ids cleared on ``storey`` (or of no known storey; None: all)."""
        return sorted(i for i in self.cleared_ids if self._on(i, storey))

    def _next_id(self):
        pattern = re.compile(re.escape(self.params.id_prefix) + r"(\d+)$")
        used = [int(m.group(1)) for m in (pattern.match(i) for i in list(self._changes) + list(self.cleared_ids)) if m]
        return f"{self.params.id_prefix}{max(used, default=0) + 1}"

    def update(self, merged, regions, building=None, now=None, storey=None):
        """Match ``regions`` (from change_detection.detect on ``merged``) with the known changes
        of ``storey`` (see the module docstring).

        A change's room is the room of ``storey`` (the map's storey; default: the building's active
        storey) containing its centre."""
        now = now or bim.now_utc()
        if building is not None and storey is None:
            storey = building.storey_name()
        result = UpdateResult()
        matched = set()
        margin = self.params.match_distance
        here = self.changes_on(storey)
        for region in sorted(regions, key=lambda r: -r.cells):
            best, best_d = None, math.inf
            for c in here:
                if c.kind != region.kind or c.id in matched:
                    continue
                d = math.hypot(c.center[0] - region.center[0], c.center[1] - region.center[1])
                if (d <= margin or _boxes_touch(c.center, c.size, region.center, region.size, margin)) and d < best_d:
                    best, best_d = c, d
            room = building.room_at(*region.center, storey) if building is not None else None
            room_id = room.id if room is not None else ""
            seen_by = merged.robots_observing(region.bbox)
            if best is not None:  # who saw it before (this session or a snapshot's) still did
                seen_by = [r for r in merged.robots if r in set(seen_by) | set(best.seen_by)] + \
                    sorted(set(best.seen_by) - set(merged.robots))
            geometry = dict(center=(float(region.center[0]), float(region.center[1])),
                            size=(float(region.size[0]), float(region.size[1])), cells=int(region.cells),
                            room_id=room_id, last_seen=now, seen_by=seen_by)
            if best is None:
                change = bim.MapChange(id=self._next_id(), kind=region.kind, first_seen=now, **geometry)
                self._changes[change.id] = change
                result.added.append(change)
            else:
                change = replace(best, **geometry)
                if change.first_seen is None:
                    change.first_seen = now
                self._changes[change.id] = change
                result.updated.append(change)
            matched.add(change.id)
            if storey:  # "" = a map of no storey: the change is of none
                self.storeys[change.id] = storey
        for c in here:
            if c.id in matched:
                continue
            if cd.agrees_with_bim(merged, c.kind, c.center, c.size, self.detection,
                                  self.params.clear_observed_fraction):
                del self._changes[c.id]
                self.cleared_ids.add(c.id)
                result.cleared.append(c)
        return result

    def restore(self, changes, cleared_ids, storey=None):
        """Continue from a snapshot of an earlier run of this tracker: its ``changes`` (pending or
        committed) replace the known ones of the same id, its ``cleared_ids`` are dropped again, so
        a commit after a restart neither repeats nor resurrects a change. ``storey``: the storey
        the snapshot is of (None or "": not said): its changes are of it."""
        for c in changes:
            if c.kind not in bim.CHANGE_KINDS:
                raise ValueError(f"change {c.id!r}: unknown kind {c.kind!r} (expected one of {bim.CHANGE_KINDS})")
            self._changes[c.id] = replace(c)
        for cleared in cleared_ids:
            self._changes.pop(cleared, None)
            self.cleared_ids.add(cleared)
        if storey:
            self.storeys.update((i, storey) for i in [c.id for c in changes] + list(cleared_ids))

    def merge_into(self, building):
        """Replace ``building.changes`` by the tracker's, keeping changes recorded there by others.

        Changes with an id the tracker knows are replaced by the tracker's version; ids it cleared
        are dropped; any other change already in the building is kept as it is.
        """
        mine = dict(self._changes)
        merged = []
        for c in building.changes:
            if c.id in mine:
                merged.append(mine.pop(c.id))
            elif c.id not in self.cleared_ids:
                merged.append(c)
        merged.extend(mine.values())
        building.changes = merged
        return building


def commit(tracker, database, building=None):
    """Write the tracker's changes into the BIRS XML database at ``database`` (atomic).

    Re-reads the database first (other nodes may have updated rooms or equipment), merges (see
    :meth:`ChangeTracker.merge_into`) and saves with ``bim.save``. When the file does not exist
    yet and ``building`` is given, the database is created from that building. Returns the number
    of changes in the database afterwards. Raises ``bim.BuildingError`` when the file is missing
    (and no building is given) or is not a BIRS database (an IFC file is never overwritten).
    """
    database = str(database)
    if not database:
        raise bim.BuildingError("no database path given (set the 'database' parameter to a .birs.xml file)")
    if os.path.exists(database):
        if not bim.is_database(database):
            raise bim.BuildingError(f"{database}: not a BIRS XML database (refusing to overwrite it); "
                                    f"convert it with birs_import -o FILE.birs.xml")
        target = bim.read(database)
    elif building is not None:
        target = replace(building, changes=list(building.changes))
    else:
        raise bim.BuildingError(f"{database}: no such file (create it with birs_import BUILDING.ifc -o {database})")
    tracker.merge_into(target)
    bim.save(target, database)
    return len(target.changes)
