"""The building model: plain dataclasses every BIRS package reads (a :class:`Building` of the
parts in :mod:`birs_planner.model.elements`), and the check both readers apply to it.

IFC (:mod:`birs_planner.bim.ifc`) and the BIRS XML database (:mod:`birs_planner.bim.xml`)
are two readers/writers of this one model. Coordinates are metres in the map frame
(IFC world coordinates, x east, y north); times are timezone-aware UTC datetimes.
"""
from dataclasses import dataclass, field
import datetime as _dt
import math
from typing import List, Optional

import numpy as np

from birs_planner.model.elements import (OUTSIDE, PASSAGE_KINDS, Door, Element, Equipment, MapChange, Mesh, Mission,
                                         Passage, Room, Storey, on_storey)
from birs_planner.model.campaign import Campaign
from birs_planner.model.weights import Weights

#: What to tell people about a building whose ``passage_params`` is None.
OLD_DATABASE = ("written before BIRS stored passages: only its doors join rooms; re-import the IFC "
                "(birs_import -o, or reset_database:=true) to find openings and open boundaries")


class BuildingError(Exception):
    """Bad building input: the message names the file and what was wrong."""


@dataclass
class Building:
    name: str
    source: str = ""  #: file the model was read from (for a database: its source IFC, see bim.source)
    source_sha256: str = ""  #: SHA-256 of that IFC's bytes ("" unknown): a moved copy is checked against it
    schema: str = ""  #: IFC schema of the origin, e.g. IFC4
    storeys: List[Storey] = field(default_factory=list)
    rooms: List[Room] = field(default_factory=list)
    doors: List[Door] = field(default_factory=list)
    passages: List[Passage] = field(default_factory=list)  #: door-less passages (openings, ...)
    #: How the passages were found (e.g. {"min_width": 0.7, ...}); None when they never were
    #: (a database written before BIRS stored passages: only its doors join rooms; see OLD_DATABASE).
    passage_params: Optional[dict] = None
    elements: List[Element] = field(default_factory=list)
    equipment: List[Equipment] = field(default_factory=list)
    changes: List[MapChange] = field(default_factory=list)
    missions: List[Mission] = field(default_factory=list)
    campaigns: List[Campaign] = field(default_factory=list)  #: scan campaigns, in the order they started
    weights: Weights = field(default_factory=Weights)
    #: Non-fatal import notes for people (not persisted, not compared).
    warnings: List[str] = field(default_factory=list, repr=False)
    #: Where a database's source IFC may be, best first (bim.source.candidates; not persisted).
    source_candidates: List[str] = field(default_factory=list, repr=False)

    def __eq__(self, other):
        if not isinstance(other, Building):
            return NotImplemented
        keys = ("name", "schema", "storeys", "rooms", "doors", "passages", "passage_params", "elements",
                "equipment", "changes", "missions", "campaigns", "weights")
        return all(getattr(self, k) == getattr(other, k) for k in keys)

    # -- lookups -------------------------------------------------------------
    def room(self, key):
        """Find a room by GlobalId, Name or LongName (exact, then case-insensitive).

        Raises KeyError with the known names when nothing or more than one room matches.
        """
        key = str(key).strip()
        for exact in (True, False):
            norm = (lambda s: s) if exact else (lambda s: s.casefold())
            hits = [r for r in self.rooms if norm(key) in (norm(r.id), norm(r.name), norm(r.long_name))]
            unique = {r.id: r for r in hits}
            if len(unique) == 1:
                return hits[0]
            if len(unique) > 1:
                raise KeyError(f"room {key!r} is ambiguous: matches "
                               + ", ".join(f"{r.name} ({r.id})" for r in unique.values())
                               + "; use the GlobalId")
        known = ", ".join(sorted(r.name for r in self.rooms))
        raise KeyError(f"unknown room {key!r} (known: {known})")

    def room_by_id(self, room_id):
        for r in self.rooms:
            if r.id == room_id:
                return r
        raise KeyError(f"unknown room id {room_id!r}")

    def element_by_id(self, element_id):
        for e in self.elements:
            if e.id == element_id:
                return e
        raise KeyError(f"unknown element id {element_id!r}")

    # -- storeys -------------------------------------------------------------------------------
    def storey(self, name=""):
        """The active storey: the one named (Name or GlobalId), else the one holding the most rooms;
        on a tie the one with an entrance (a door to outside), then the lowest. None for a building
        without storeys. Every node resolves its ``storey`` parameter through this, so they all agree."""
        name = str(name or "").strip()
        if name:
            for s in self.storeys:
                if name in (s.name, s.id):
                    return s
            known = ", ".join(s.name for s in self.storeys) or "none"
            raise ValueError(f"unknown storey {name!r} (known: {known})")
        return self.default_storey()[0]

    def default_storey(self):
        """(the storey chosen without a name, why: e.g. "most rooms (12)" or "most rooms (12, tied
        with Level 2), has an entrance"); (None, "no storeys") for a building without storeys."""
        if not self.storeys:
            return None, "no storeys"
        counts = {s.name: 0 for s in self.storeys}
        for r in self.rooms:
            if r.storey in counts:
                counts[r.storey] += 1
        entrances = {d.storey for d in self.doors if OUTSIDE in d.rooms}
        chosen = max(self.storeys, key=lambda s: (counts[s.name], s.name in entrances, -s.elevation))
        tied = [s for s in self.storeys if s is not chosen and counts[s.name] == counts[chosen.name]]
        if not tied:
            return chosen, f"most rooms ({counts[chosen.name]})"
        why = f"most rooms ({counts[chosen.name]}, tied with {', '.join(s.name for s in tied)})"
        if chosen.name in entrances and any(s.name not in entrances for s in tied):
            return chosen, why + ", has an entrance"
        return chosen, why + (", the lowest with an entrance" if chosen.name in entrances else ", the lowest")

    def storey_name(self, name=""):
        """Name of :meth:`storey` ("" for a building without storeys)."""
        level = self.storey(name)
        return level.name if level is not None else ""

    def elements_on(self, storey):
        """Elements of storey ``storey`` (see :func:`on_storey`). The grid, the simulator and the
        merger's prior all slice the same set."""
        return [e for e in self.elements if on_storey(e.storey, storey)]

    def rooms_on(self, storey):
        """Rooms of storey ``storey`` (a name; "" = rooms with no storey)."""
        return [r for r in self.rooms if r.storey == storey]

    def room_at(self, x, y, storey):
        """The room of storey ``storey`` whose footprint contains (x, y), or None; the smallest
        wins when rooms nest. Rooms of other storeys never match: a point in the plan lies in
        one room per storey, so the storey is always needed. This is the one room lookup every
        node uses (the robot's room, rooms crossed, the room of a map change or of equipment)."""
        hits = [r for r in self.rooms if r.storey == storey and r.contains(x, y)]
        return min(hits, key=lambda r: r.area_m2) if hits else None

    def room_or_nearest(self, x, y, storey, within):
        """room_at, else the room of ``storey`` whose footprint is nearest to (x, y) within
        ``within`` m (ties: the smaller name), else None: where a point lies just outside every
        room (a missing wall between rooms, a lift shaft that is no room of the storey)."""
        room = self.room_at(x, y, storey)
        if room is not None:
            return room
        near = [(r.distance_to(x, y), r.name, r) for r in self.rooms_on(storey) if len(r.footprint) >= 3]
        near = [n for n in near if n[0] <= within]
        return min(near, key=lambda n: n[:2])[2] if near else None

    def links(self):
        """Every way between two rooms: the doors, then the door-less passages."""
        return list(self.doors) + list(self.passages)

    def link_names(self, link_ids):
        """The name of each door or passage id (its id when it has no name or is unknown)."""
        names = {link.id: link.name or link.id for link in self.links()}
        return [names.get(i, i) for i in link_ids]

    def islands(self, storey):
        """Connected components of the rooms of ``storey`` joined by doors and passages, indoors
        (not through "outside"): lists of rooms, largest first, then by first room name."""
        rooms = self.rooms_on(storey)
        parent = {r.id: r.id for r in rooms}

        def find(i):
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i
        for link in self.links():
            a, b = link.rooms
            if a in parent and b in parent and a != b:
                parent[find(a)] = find(b)
        groups = {}
        for r in rooms:
            groups.setdefault(find(r.id), []).append(r)
        islands = [sorted(g, key=lambda r: r.name) for g in groups.values()]
        return sorted(islands, key=lambda g: (-len(g), g[0].name))

    def walls_of(self, room):
        index = {e.id: e for e in self.elements}
        return [index[w] for w in room.wall_ids if w in index]

    def wall_materials(self, room):
        names = []
        for wall in self.walls_of(room):
            for m in wall.materials or [wall.material_class]:
                if m not in names:
                    names.append(m)
        return names

    def curtain_wall_ids(self):
        return {e.id for e in self.elements if e.is_curtain_wall}

    def has_curtain_wall(self, room, curtain_wall_ids=None):
        """Is the room bounded by a curtain wall? Pass ``curtain_wall_ids()`` when asking for many rooms."""
        ids = self.curtain_wall_ids() if curtain_wall_ids is None else curtain_wall_ids
        return any(w in ids for w in room.wall_ids)

    def doors_of(self, room_id):
        return [d for d in self.doors if room_id in d.rooms]

    def passages_by_kind(self, storey=None):
        """{kind: count} of the links (doors and passages) joining two rooms, optionally of one storey."""
        counts = {k: 0 for k in PASSAGE_KINDS}
        for link in self.links():
            if link.joins() and (storey is None or link.storey == storey):
                counts[link.kind] += 1
        return counts

    def summary(self):
        """Counts for people: rooms, doors, walls by material, curtain walls, storeys."""
        walls = [e for e in self.elements if e.category in ("wall", "curtain_wall")]
        by_material = {}
        for w in walls:
            for m in (w.materials or ["(no material)"]):
                by_material[m] = by_material.get(m, 0) + 1
        return {
            "name": self.name,
            "schema": self.schema,
            "storeys": [s.name for s in self.storeys],
            "rooms": len(self.rooms),
            "doors": len(self.doors),
            "doors_joining_rooms": sum(1 for d in self.doors if d.joins()),
            "passages": self.passages_by_kind(),
            "walls": len(walls),
            "walls_by_material": dict(sorted(by_material.items())),
            "curtain_walls": sum(1 for w in walls if w.is_curtain_wall),
            "rooms_with_curtain_wall": sum(1 for r in self.rooms if self.has_curtain_wall(r)),
            "elements": len(self.elements),
            "equipment": len(self.equipment),
            "changes": len(self.changes),
        }


# -- validation shared by both readers --------------------------------------------------------------
#: Building list attribute -> what its items are called in messages.
_ITEM_KINDS = (("storeys", "storey"), ("rooms", "room"), ("doors", "door"), ("passages", "passage"),
               ("elements", "element"), ("equipment", "equipment"), ("changes", "map change"))


def _is_number(v):
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and math.isfinite(v)


def _problem(value, hint):
    """What is wrong with ``value`` for a field annotated ``hint`` (None when nothing is)."""
    origin = getattr(hint, "__origin__", None)
    args = getattr(hint, "__args__", ())
    if hint is str:
        return None if isinstance(value, str) else "text"
    if hint in (float, int):
        return None if _is_number(value) else "a finite number"
    if origin is tuple:
        ok = isinstance(value, (tuple, list)) and len(value) == len(args) and all(_is_number(v) for v in value)
        return None if ok else f"{len(args)} finite numbers"
    if origin is list and args == (str,):
        return None if isinstance(value, list) and all(isinstance(v, str) for v in value) else "a list of text"
    if origin is list and getattr(args[0], "__origin__", None) is tuple:  # a polygon
        ok = isinstance(value, list) and all(_problem(p, args[0]) is None for p in value)
        return None if ok else "a list of finite (x, y) points"
    if hint == Optional[Mesh]:
        if value is None:
            return None
        ok = (isinstance(value, Mesh) and np.isfinite(value.vertices).all()
              and (value.faces.size == 0 or (0 <= value.faces.min() and value.faces.max() < len(value.vertices))))
        return None if ok else "a mesh of finite vertices and faces indexing them"
    if hint == Optional[_dt.datetime]:
        return None if value is None or (isinstance(value, _dt.datetime) and value.tzinfo) else "a UTC date"
    return None  # not checked here (e.g. nested dicts, validated where they are parsed)


def _field_hints(cls, cache={}):
    if cls not in cache:
        from dataclasses import fields
        from typing import get_type_hints
        hints = get_type_hints(cls)
        cache[cls] = [(f.name, hints[f.name]) for f in fields(cls)]
    return cache[cls]


def check_model(building, path):
    """Raise BuildingError when any field of any item has the wrong type or a non-finite value.

    A reader that trusts its file can still be handed a damaged one (a wrong-typed IFC attribute,
    ``NaN`` or ``1e999`` in the database): what leaves a reader is finite and typed, so every
    consumer (planner, rasterizer, writer) can rely on it. The message names the file, the item
    and the field."""
    if not isinstance(building.name, str):
        raise BuildingError(f"{path}: the building name must be text, got {building.name!r:.60}")
    for attribute, kind in _ITEM_KINDS:
        for item in getattr(building, attribute):
            for name, hint in _field_hints(type(item)):
                value = getattr(item, name)
                problem = _problem(value, hint)
                if problem:
                    raise BuildingError(f"{path}: {kind} {getattr(item, 'id', '?')!r:.60}: {name} must be {problem}, "
                                        f"got {value!r:.60}")
            if attribute == "rooms" and len(item.footprint) < 3:
                raise BuildingError(f"{path}: room {item.id!r}: its footprint has {len(item.footprint)} "
                                    "point(s), expected a polygon of at least 3")
