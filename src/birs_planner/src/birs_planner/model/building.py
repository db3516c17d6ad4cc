"""The building model: plain dataclasses every BIRS package reads.

IFC (:mod:`birs_planner.bim.ifc`) and the BIRS XML database (:mod:`birs_planner.bim.xml`)
are two readers/writers of this one model. Coordinates are metres in the map frame
(IFC world coordinates, x east, y north); times are timezone-aware UTC datetimes.
"""
from dataclasses import dataclass, field
import datetime as _dt
import math
from typing import List, Optional, Tuple

import numpy as np

from birs_planner.model.equipment import quality as _position_quality
from birs_planner.model.weights import Weights

#: What to tell people about a building whose ``passage_params`` is None.
OLD_DATABASE = ("written before BIRS stored passages: only its doors join rooms; re-import the IFC "
                "(birs_import -o, or reset_database:=true) to find openings and open boundaries")

#: Pseudo-room on the far side of an exterior door.
OUTSIDE = "outside"
HAZARD_LEVELS = ("none", "low", "high")

#: Material classes of the BIM grid, in class-id order (0 is free/unknown).
MATERIAL_CLASSES = ("free", "concrete", "drywall", "glass", "door", "furniture", "other")

#: Element categories kept from IFC.
CATEGORIES = ("wall", "curtain_wall", "window", "door", "column", "furniture", "other")


class BuildingError(Exception):
    """Bad building input: the message names the file and what was wrong."""


def parse_time(text, what="time"):
    """ISO 8601 date or date-time -> aware UTC datetime. A bare date is midnight UTC."""
    if isinstance(text, _dt.datetime):
        return text if text.tzinfo else text.replace(tzinfo=_dt.timezone.utc)
    if isinstance(text, _dt.date):
        return _dt.datetime(text.year, text.month, text.day, tzinfo=_dt.timezone.utc)
    s = str(text).strip()
    try:
        if len(s) == 10:
            d = _dt.date.fromisoformat(s)
            return _dt.datetime(d.year, d.month, d.day, tzinfo=_dt.timezone.utc)
        t = _dt.datetime.fromisoformat(s[:-1] + "+00:00" if s.endswith("Z") else s)
    except ValueError:
        raise ValueError(f"{what}: expected an ISO 8601 date (YYYY-MM-DD) or date-time, got {text!r}")
    return t if t.tzinfo else t.replace(tzinfo=_dt.timezone.utc)


def format_time(t):
    """Aware datetime -> ISO 8601 text in UTC ('' for None)."""
    if t is None:
        return ""
    return t.astimezone(_dt.timezone.utc).isoformat()


def now_utc():
    return _dt.datetime.now(_dt.timezone.utc)


@dataclass(eq=False)
class Mesh:
    """A triangle mesh in world coordinates (metres)."""

    vertices: np.ndarray  # (N, 3) float64
    faces: np.ndarray  # (M, 3) int32 indices into vertices

    def __post_init__(self):
        self.vertices = np.asarray(self.vertices, dtype=np.float64).reshape(-1, 3)
        self.faces = np.asarray(self.faces, dtype=np.int32).reshape(-1, 3)

    def __eq__(self, other):
        return (isinstance(other, Mesh) and np.array_equal(self.vertices, other.vertices)
                and np.array_equal(self.faces, other.faces))

    @property
    def z_range(self):
        return float(self.vertices[:, 2].min()), float(self.vertices[:, 2].max())

    def crosses_height(self, z):
        """Whether the horizontal plane at height ``z`` cuts through the mesh (strictly: a mesh
        that only touches it, as a floor slab's top touches the floor, does not)."""
        lo, hi = self.z_range
        return lo < z < hi

    def bounds_xy(self):
        lo = self.vertices[:, :2].min(axis=0)
        hi = self.vertices[:, :2].max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def triangles(self):
        """(M, 3, 3) array of triangle corner coordinates."""
        return self.vertices[self.faces]


@dataclass
class Storey:
    id: str
    name: str
    elevation: float = 0.0  #: metres


@dataclass
class Element:
    """A physical building element: wall, curtain wall, window, door leaf, furniture..."""

    id: str  #: IFC GlobalId
    name: str
    ifc_class: str
    category: str  #: one of CATEGORIES
    material_class: str  #: one of MATERIAL_CLASSES (never "free")
    materials: List[str] = field(default_factory=list)
    storey: str = ""
    parent_id: str = ""  #: aggregate parent (e.g. the IfcCurtainWall of a plate)
    mesh: Optional[Mesh] = None

    @property
    def is_curtain_wall(self):
        return self.category == "curtain_wall"


@dataclass
class Room:
    id: str  #: IFC GlobalId
    name: str  #: IfcSpace Name
    long_name: str = ""
    storey: str = ""
    footprint: List[Tuple[float, float]] = field(default_factory=list)  #: CCW polygon
    center: Tuple[float, float] = (0.0, 0.0)
    area_m2: float = 0.0
    wall_ids: List[str] = field(default_factory=list)
    last_scan: Optional[_dt.datetime] = None
    last_scan_by: str = ""  #: the robot whose visit set last_scan ("" = unnamed, or never)
    hazard_level: str = "none"
    construction_activity: str = ""
    equipment_ids: List[str] = field(default_factory=list)
    #: Fraction (0-1) of the room's free area the lidar has observed, over every mission so far
    #: (the largest a mission reported: bim_map_merge.coverage); None = never measured.
    coverage: Optional[float] = None

    @property
    def label(self):
        """What people call the room: its LongName, else its Name."""
        return self.long_name or self.name

    def contains(self, x, y):
        return point_in_polygon(x, y, self.footprint)


#: IfcDoorTypeOperationEnum values whose leaf does not swing one way (pushed both ways).
_NO_SWING_MARKERS = ("SLIDING", "FOLDING", "REVOLVING", "ROLLINGUP", "DOUBLE_SWING", "OPENING", "SWING_FIXED")


@dataclass
class Door:
    id: str
    name: str
    storey: str = ""
    center: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    swing_direction: Tuple[float, float] = (0.0, 1.0)  #: unit +Y of the placement, into swing_room
    operation_type: str = "NOTDEFINED"
    width: float = 0.0
    back_room: str = ""  #: room id on the -Y side, OUTSIDE, or "" if unknown
    swing_room: str = ""  #: room id on the +Y side (the leaf swings into it), OUTSIDE, or ""

    @property
    def has_swing(self):
        """Sliding, folding, revolving, double-acting doors and openings have no one-way swing.

        NOTDEFINED/USERDEFINED doors are taken to be ordinary single-swing doors.
        """
        op = (self.operation_type or "NOTDEFINED").upper()
        return not any(marker in op for marker in _NO_SWING_MARKERS)

    kind = "door"

    @property
    def opening_width(self):
        """The width of the opening, metres: ``width``, or a common door's 0.9 m when the model
        does not give one."""
        return self.width if self.width > 0 else 0.9

    @property
    def rooms(self):
        return self.back_room, self.swing_room

    def joins(self):
        """True when the door joins two different known rooms (or a room and outside)."""
        a, b = self.rooms
        return bool(a) and bool(b) and a != b and not (a == OUTSIDE and b == OUTSIDE)

    def is_pushed_entering(self, room_id):
        """Is the door pushed when travelling into ``room_id``? (It swings away from the robot.)"""
        return (not self.has_swing) or room_id == self.swing_room

    def other_side(self, room_id):
        a, b = self.rooms
        if room_id == a:
            return b
        if room_id == b:
            return a
        raise ValueError(f"door {self.name} ({self.id}) does not join room {room_id}")


#: Kinds of passage between two rooms. Doors are :class:`Door` (they have a swing); the
#: others are :class:`Passage`: an unfilled opening in a wall, a virtual space boundary
#: (IfcVirtualElement or a VIRTUAL IfcRelSpaceBoundary), or an open boundary found from the
#: geometry (two footprints sharing a free stretch at lidar height).
PASSAGE_KINDS = ("door", "opening", "virtual", "open_boundary")


@dataclass
class Passage:
    """A door-less place where the robot can pass between two rooms of one storey."""

    id: str  #: the IFC GlobalId it comes from, or a derived id for open boundaries
    name: str
    kind: str  #: one of PASSAGE_KINDS except "door"
    storey: str = ""
    center: Tuple[float, float] = (0.0, 0.0)  #: the waypoint, between the two rooms
    normal: Tuple[float, float] = (1.0, 0.0)  #: unit vector across the passage, from room_a to room_b
    width: float = 0.0  #: free width along the boundary, metres
    depth: float = 0.0  #: extent across the boundary (wall thickness plus a probe either side), metres
    room_a: str = ""
    room_b: str = ""
    source_id: str = ""  #: IfcOpeningElement / IfcVirtualElement / IfcRelSpaceBoundary GlobalId, "" if geometric

    @property
    def rooms(self):
        return self.room_a, self.room_b

    def joins(self):
        return bool(self.room_a) and bool(self.room_b) and self.room_a != self.room_b


@dataclass
class Equipment:
    id: str
    name: str = ""
    position: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    room_id: str = ""
    covariance_xy: Tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    n_ranges: int = 0
    source: str = "manual"
    stamp: Optional[_dt.datetime] = None
    robots: List[str] = field(default_factory=list)  #: the robots whose ranges located it (fleet)

    @property
    def quality(self):
        """'good' / 'fair' / 'poor' from the covariance ('' when not measured): birs_planner.model.equipment."""
        return _position_quality(self.covariance_xy)


CHANGE_KINDS = ("new_obstacle", "missing_element")


@dataclass
class MapChange:
    id: str
    kind: str  #: one of CHANGE_KINDS
    center: Tuple[float, float] = (0.0, 0.0)
    size: Tuple[float, float] = (0.0, 0.0)
    room_id: str = ""
    cells: int = 0
    first_seen: Optional[_dt.datetime] = None
    last_seen: Optional[_dt.datetime] = None
    seen_by: List[str] = field(default_factory=list)  #: the robots whose scans observed it (fleet)


MISSION_KINDS = ("navigate", "survey")
MISSION_OUTCOMES = ("succeeded", "failed", "aborted")


@dataclass
class RoomVisit:
    """The robot was in ``room_id`` from ``entered`` to ``exited`` (None: still there at the end)."""

    room_id: str
    entered: Optional[_dt.datetime] = None
    exited: Optional[_dt.datetime] = None


@dataclass
class RoomCoverage:
    """Fractions (0-1) of a room's free area the lidar observed during a mission, and in total
    at its end (this merge's scans; see bim_map_merge.coverage)."""

    room_id: str
    mission: float = 0.0
    total: float = 0.0


@dataclass
class Mission:
    """One NavigateToRoom goal or one survey, as birs_planner.planning.mission recorded it."""

    id: str
    kind: str  #: one of MISSION_KINDS
    goal: str  #: the room asked for, as the operator named it
    outcome: str  #: one of MISSION_OUTCOMES
    message: str = ""
    robot: str = ""  #: the robot that drove it ("" = the only robot)
    started: Optional[_dt.datetime] = None
    ended: Optional[_dt.datetime] = None
    distance_m: float = 0.0  #: driven, from the localized pose
    visits: List[RoomVisit] = field(default_factory=list)  #: in order; a room entered twice is listed twice
    coverage: List[RoomCoverage] = field(default_factory=list)  #: rooms the lidar saw during the mission
    #: Localization quality: AMCL's largest position standard deviation (m), mean and worst over
    #: the mission, and in simulation the error against the true pose (m); None = not measured.
    position_std_mean: Optional[float] = None
    position_std_max: Optional[float] = None
    error_mean: Optional[float] = None
    error_max: Optional[float] = None

    @property
    def duration_s(self):
        if self.started is None or self.ended is None:
            return 0.0
        return max(0.0, (self.ended - self.started).total_seconds())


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
    weights: Weights = field(default_factory=Weights)
    #: Non-fatal import notes for people (not persisted, not compared).
    warnings: List[str] = field(default_factory=list, repr=False)
    #: Where a database's source IFC may be, best first (bim.source.candidates; not persisted).
    source_candidates: List[str] = field(default_factory=list, repr=False)

    def __eq__(self, other):
        if not isinstance(other, Building):
            return NotImplemented
        keys = ("name", "schema", "storeys", "rooms", "doors", "passages", "passage_params", "elements",
                "equipment", "changes", "missions", "weights")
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


def on_storey(item_storey, storey):
    """Does an item (element, door, passage) of storey ``item_storey`` stand on ``storey``? An
    item of unknown storey may stand on any, and "" (a building without storeys) takes every
    item. Rooms are the exception: a room is on its own storey only (``rooms_on``, ``room_at``)."""
    return not storey or not item_storey or item_storey == storey


# -- small polygon helpers (pure numpy/python, shared by the model users) -----
def point_in_polygon(x, y, polygon):
    """Even-odd rule; points exactly on an edge may go either way."""
    inside = False
    n = len(polygon)
    if n < 3:
        return False
    x0, y0 = polygon[-1]
    for x1, y1 in polygon:
        if (y1 > y) != (y0 > y):
            xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
            if x < xc:
                inside = not inside
        x0, y0 = x1, y1
    return inside


def polygon_area(polygon):
    """Signed area (positive when counter-clockwise)."""
    if len(polygon) < 3:
        return 0.0
    p = np.asarray(polygon, dtype=float)
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def unit(vx, vy):
    n = math.hypot(vx, vy)
    if n < 1e-12:
        raise ValueError("zero-length direction")
    return vx / n, vy / n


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
