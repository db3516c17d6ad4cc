"""The parts of the building model (:mod:`birs_planner.model.building` holds them in a
:class:`~birs_planner.model.building.Building`): storeys, rooms, doors, passages, elements and
their meshes, equipment, map changes, missions; the time and polygon helpers they share.

Coordinates are metres in the map frame (IFC world coordinates, x east, y north); times are
timezone-aware UTC datetimes.
"""
from dataclasses import dataclass, field
import datetime as _dt
import math
from typing import List, Optional, Tuple

import numpy as np

from birs_planner.model.equipment import quality as _position_quality

#: Pseudo-room on the far side of an exterior door.
OUTSIDE = "outside"
HAZARD_LEVELS = ("none", "low", "high")

#: Material classes of the BIM grid, in class-id order (0 is free/unknown).
MATERIAL_CLASSES = ("free", "concrete", "drywall", "glass", "door", "furniture", "other")

#: Element categories kept from IFC.
#: "lift": a lift's car or machine as the model has it (model.transitions); it moves, so neither
#: the BIM grid nor the simulator makes it an obstacle (the shaft's walls are walls).
CATEGORIES = ("wall", "curtain_wall", "window", "door", "column", "furniture", "other", "lift")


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

    def distance_to(self, x, y):
        """m from (x, y) to the footprint (0 inside)."""
        return 0.0 if self.contains(x, y) else point_to_polyline_distance(x, y, list(self.footprint) + [self.footprint[0]])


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


def point_to_polyline_distance(x, y, points):
    """m from (x, y) to the nearest point of the polyline ``points``."""
    p = np.asarray(points, dtype=float)
    a, b = p[:-1], p[1:]
    ab = b - a
    t = np.clip(((x - a[:, 0]) * ab[:, 0] + (y - a[:, 1]) * ab[:, 1]) / np.maximum((ab ** 2).sum(axis=1), 1e-12), 0, 1)
    return float(np.min(np.hypot(a[:, 0] + t * ab[:, 0] - x, a[:, 1] + t * ab[:, 1] - y)))


def polyline_length(points):
    """Metres along the points [(x, y)] in order."""
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(points, points[1:]))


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
