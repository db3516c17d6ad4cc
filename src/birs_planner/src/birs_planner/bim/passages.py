"""Door-less passages between rooms: unfilled openings, virtual boundaries, open boundaries.

A door joins two rooms by construction. Real buildings also join rooms without one: an opening
with no door leaf, a virtual space boundary (a room separation line), or two open-plan spaces
whose footprints simply meet. This module turns such places into :class:`~birs_planner.bim.Passage`.

Every candidate is a :class:`Stretch`: points along the boundary between two rooms of one
storey, each with the direction across the boundary and how far to look into either room. A
point is *passable* when the BIM grid at lidar height has no occupied cell on the short segment
crossing the boundary there, and both ends of that segment are free (inside the two rooms).
Each run of passable points at least ``min_width`` long (the robot's width plus clearance)
becomes one passage, centred on the run, as wide as the run. A wall, a party wall included,
is occupied at lidar height, so it is never a passage.

Candidates are taken in order: door openings first (they only *claim* their stretch: the door
is the hyperedge there), then unfilled openings, virtual boundaries and, last, the open
boundaries found here from the footprints. A point already claimed by an earlier passage is not
used again, so a door or an opening never doubles as an open boundary, and the same virtual
boundary seen from both rooms gives one passage.

Pure numpy/shapely; the IFC reader collects the opening and virtual-boundary stretches, this
module adds the geometric ones and decides.
"""
from dataclasses import asdict, dataclass
import hashlib
import math

import numpy as np

from birs_planner.bim import Passage
from birs_planner.grid.gridmap import FREE, OCCUPIED

#: Human names of the kinds, for passage names and reports.
KIND_LABELS = {"door": "door", "opening": "opening", "virtual": "virtual boundary",
               "open_boundary": "open boundary"}
#: Order in which candidates claim the boundary.
KIND_ORDER = ("opening", "virtual", "open_boundary")
#: How far (m) a crossing must reach into each room.
PROBE_DEPTH = 0.2
#: A door claims its opening plus this margin (m) either way along the wall.
DOOR_CLAIM_MARGIN = 0.1


@dataclass(frozen=True)
class PassageParams:
    """How door-less passages are found (stored with them in the database)."""

    #: Narrowest passage, metres: the robot's width plus clearance (Jackal 0.43 m + 2 x 0.135 m).
    min_width: float = 0.7
    lidar_height: float = 0.3  #: the grid is sliced this high above the storey floor, metres
    resolution: float = 0.05  #: grid cell and sampling step along a boundary, metres
    #: Footprints at most this far apart (m) may share an open boundary: about the thickest wall,
    #: so the gap a missing wall leaves still counts.
    max_gap: float = 0.4

    def __post_init__(self):
        for name in ("min_width", "lidar_height", "resolution", "max_gap"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"passage parameter {name} must be a finite number, got {value!r}")
        if self.min_width <= 0:
            raise ValueError(f"passage min_width must be > 0 m, got {self.min_width}")
        if not 0.005 <= self.resolution <= 0.5:
            raise ValueError(f"passage resolution must be within 0.005..0.5 m, got {self.resolution}")
        if self.lidar_height <= 0:
            raise ValueError(f"passage lidar_height must be > 0 m, got {self.lidar_height}")
        if self.max_gap < 0:
            raise ValueError(f"passage max_gap must be >= 0 m, got {self.max_gap}")

    def to_dict(self):
        return {k: float(v) for k, v in asdict(self).items()}


@dataclass
class Stretch:
    """Candidate boundary between ``room_a`` and ``room_b``: ordered points along it."""

    kind: str  #: "opening", "virtual" or "open_boundary"
    storey: str
    room_a: str
    room_b: str
    points: np.ndarray  #: (N, 2) along the boundary, one resolution step apart
    normals: np.ndarray  #: (N, 2) unit vectors across it, from room_a towards room_b
    reach_a: np.ndarray  #: (N,) metres to look from each point into room_a
    reach_b: np.ndarray  #: (N,) metres to look into room_b
    source_id: str = ""  #: the IFC entity it comes from

    def __post_init__(self):
        self.points = np.asarray(self.points, dtype=float).reshape(-1, 2)
        n = len(self.points)
        self.normals = np.broadcast_to(np.asarray(self.normals, dtype=float), (n, 2)).copy()
        self.reach_a = np.broadcast_to(np.asarray(self.reach_a, dtype=float), (n,)).copy()
        self.reach_b = np.broadcast_to(np.asarray(self.reach_b, dtype=float), (n,)).copy()


def segment_stretch(kind, storey, room_a, room_b, p0, p1, normal, reach_a, reach_b, step, source_id=""):
    """A straight stretch from p0 to p1 sampled every ``step`` (cell centres of the segment)."""
    p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    length = float(np.hypot(*(p1 - p0)))
    count = max(1, int(round(length / step)))
    t = (np.arange(count) + 0.5) / count
    return Stretch(kind, storey, room_a, room_b, p0 + t[:, None] * (p1 - p0), normal, reach_a, reach_b, source_id)


# -- open boundaries from the footprints ---------------------------------------------------------
def open_boundary_stretches(rooms, params):
    """Stretches where two footprints of one storey come within ``max_gap`` of each other.

    Each stretch lies on room A's outline; its normal points out of A (towards B) and the
    crossing reaches across the gap into B. Both directions are produced (A->B on A's outline,
    B->A on B's): the first to be passable claims the boundary.
    """
    from shapely.geometry import Polygon
    from shapely.strtree import STRtree
    import shapely

    polys, kept = [], []
    for r in rooms:
        if len(r.footprint) < 3:
            continue
        poly = Polygon(r.footprint)
        if not poly.is_valid:
            poly = poly.buffer(0)
        if poly.is_empty or poly.geom_type != "Polygon":
            continue
        polys.append(poly)
        kept.append(r)
    if len(polys) < 2:
        return []
    tree = STRtree(polys)
    step = params.resolution
    stretches = []
    for i, (room, poly) in enumerate(zip(kept, polys)):
        grown = poly.buffer(params.max_gap)
        for j in tree.query(grown):
            j = int(j)
            if j == i or kept[j].id == room.id:
                continue
            other = polys[j]
            shared = poly.exterior.intersection(other.buffer(params.max_gap, join_style=2))
            for line in _lines(shared):
                if line.length < params.min_width:
                    continue
                count = max(2, int(math.floor(line.length / step)))
                d = (np.arange(count) + 0.5) * (line.length / count)

                def at(dist):
                    return shapely.get_coordinates(shapely.line_interpolate_point(line, dist))
                pts = at(d)
                tangent = at(np.minimum(d + 0.01, line.length)) - at(np.maximum(d - 0.01, 0.0))
                tangent /= np.maximum(np.hypot(tangent[:, 0], tangent[:, 1]), 1e-12)[:, None]
                normal = np.stack([tangent[:, 1], -tangent[:, 0]], axis=1)
                # outward: a short step along the normal must leave the footprint
                probe = pts + 0.02 * normal
                inside = shapely.contains_xy(poly, probe[:, 0], probe[:, 1])
                normal[inside] *= -1.0
                gap = shapely.distance(shapely.points(pts), other)
                stretches.append(Stretch("open_boundary", room.storey, room.id, kept[j].id, pts, normal,
                                         PROBE_DEPTH, gap + PROBE_DEPTH))
    return stretches


def _lines(geom):
    """The LineStrings of a (multi)line intersection result, merged where they touch."""
    from shapely.ops import linemerge
    if geom.is_empty:
        return []
    if geom.geom_type == "LineString":
        return [geom]
    parts = [g for g in getattr(geom, "geoms", []) if g.geom_type in ("LineString", "MultiLineString")]
    if not parts:
        return []
    merged = linemerge(parts) if len(parts) > 1 else parts[0]
    return [merged] if merged.geom_type == "LineString" else list(merged.geoms)


# -- deciding on the grid -------------------------------------------------------------------------------
def passable(grid, stretch):
    """(N,) bool: no occupied cell on the crossing at each point, and both its ends free."""
    res = grid.resolution
    lengths = stretch.reach_a + stretch.reach_b
    samples = max(2, int(math.ceil(float(lengths.max(initial=0.0)) / (0.5 * res))) + 1)
    t = np.linspace(0.0, 1.0, samples)
    start = stretch.points - stretch.normals * stretch.reach_a[:, None]
    vec = stretch.normals * lengths[:, None]
    xy = start[:, None, :] + t[None, :, None] * vec[:, None, :]
    col, row = grid.world_to_cell(xy[..., 0], xy[..., 1])
    inside = grid.inside(col, row)
    occ = np.full(col.shape, OCCUPIED, dtype=np.int16)
    occ[inside] = grid.occupancy[row[inside], col[inside]]
    clear = np.all(occ < 50, axis=1)
    ends_free = (occ[:, 0] == FREE) & (occ[:, -1] == FREE)
    return clear & ends_free & np.all(inside, axis=1)


def _claimed(points, claims, radius, overhang):
    """(N,) bool: points within ``radius`` across a claimed segment ((M, 2, 2) array) and at most
    ``overhang`` beyond its ends along it."""
    if not len(claims) or not len(points):
        return np.zeros(len(points), dtype=bool)
    # only claims near the points can hold one: a point that counts lies within radius across
    # and overhang along of a segment, so inside its box grown by both (the rest cost N x M work)
    pad = radius + overhang
    lo, hi = points.min(axis=0) - pad, points.max(axis=0) + pad
    near = np.all(np.maximum(claims[:, 0], claims[:, 1]) >= lo, axis=1) & \
        np.all(np.minimum(claims[:, 0], claims[:, 1]) <= hi, axis=1)
    claims = claims[near]
    if not len(claims):
        return np.zeros(len(points), dtype=bool)
    a, b = claims[:, 0], claims[:, 1]
    ab = b - a
    length = np.maximum(np.hypot(ab[:, 0], ab[:, 1]), 1e-12)
    u = ab / length[:, None]
    ap = points[:, None, :] - a[None, :, :]
    along = (ap * u[None]).sum(axis=2)
    across = np.abs(ap[..., 0] * u[None, :, 1] - ap[..., 1] * u[None, :, 0])
    return ((across < radius) & (along > -overhang) & (along < length[None] + overhang)).any(axis=1)


def _runs(mask):
    """(start, stop) index pairs of the True runs of a 1-D bool array."""
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return list(zip(edges[0::2], edges[1::2]))


def door_claims(doors):
    """(M, 2, 2) segments of the door openings (along the wall, through the door centre)."""
    segs = []
    for d in doors:
        sx, sy = d.swing_direction
        ax, ay = -sy, sx
        half = 0.5 * d.opening_width + DOOR_CLAIM_MARGIN
        cx, cy = d.center[0], d.center[1]
        segs.append([(cx - ax * half, cy - ay * half), (cx + ax * half, cy + ay * half)])
    return np.asarray(segs, dtype=float).reshape(-1, 2, 2)


def find_on_storey(grid, building, storey, stretches, params):
    """Passages of one storey from its candidate stretches, decided on ``grid`` (its BIM grid)."""
    rooms = {r.id: r for r in building.rooms}
    doors = [d for d in building.doors if d.storey == storey and d.joins()]
    claims = [door_claims(doors)]
    radius = 0.5 * params.max_gap + params.resolution
    candidates = list(stretches) + open_boundary_stretches(building.rooms_on(storey), params)
    candidates.sort(key=lambda s: KIND_ORDER.index(s.kind))  # stable: IFC order within a kind
    passages, names, ids = [], {}, set()
    for st in candidates:
        if st.room_a not in rooms or st.room_b not in rooms or st.room_a == st.room_b or not len(st.points):
            continue
        ok = passable(grid, st) & ~_claimed(st.points, np.concatenate(claims), radius, params.resolution)
        spacing = _spacing(st.points)
        for i0, i1 in _runs(ok):
            width = (i1 - i0) * spacing
            if width < params.min_width - 1e-9:
                continue
            # the middle of the run (points are evenly spaced; an even run has two middle points),
            # moved across to halfway between the two rooms
            k = (i0 + i1) // 2
            base = 0.5 * (st.points[(i0 + i1 - 1) // 2] + st.points[k])
            normal = st.normals[k]
            center = base + normal * 0.5 * (st.reach_b[k] - st.reach_a[k])
            run = st.points[i0:i1] + st.normals[i0:i1] * (0.5 * (st.reach_b[i0:i1] - st.reach_a[i0:i1]))[:, None]
            claims.append(np.array([[run[0], run[-1]]]))
            a, b = rooms[st.room_a], rooms[st.room_b]
            pair = tuple(sorted((a.name, b.name)))
            names[(st.kind, pair)] = names.get((st.kind, pair), 0) + 1
            n = names[(st.kind, pair)]
            name = f"{KIND_LABELS[st.kind]} {pair[0]}/{pair[1]}" + (f" #{n}" if n > 1 else "")
            pid = _passage_id(st, storey, center, ids)
            ids.add(pid)
            passages.append(Passage(
                id=pid, name=name, kind=st.kind, storey=storey,
                center=(float(center[0]), float(center[1])), normal=(float(normal[0]), float(normal[1])),
                width=float(width), depth=float(st.reach_a[k] + st.reach_b[k]), room_a=st.room_a,
                room_b=st.room_b, source_id=st.source_id))
    return passages


def _spacing(points):
    if len(points) < 2:
        return 0.0
    return float(np.median(np.hypot(*np.diff(points, axis=0).T)))


def _passage_id(stretch, storey, center, taken):
    """The IFC entity's GlobalId (":2", ":3"... for its further runs), else a hash of where it is."""
    if stretch.source_id:
        base = stretch.source_id
    else:
        key = f"{storey}|{stretch.room_a}|{stretch.room_b}|{center[0]:.2f}|{center[1]:.2f}"
        base = "open-" + hashlib.sha1(key.encode()).hexdigest()[:16]
    pid, n = base, 1
    while pid in taken:
        n += 1
        pid = f"{base}:{n}"
    return pid


def find_passages(building, stretches=(), params=None, progress=None, cache_dir=None):
    """Door-less passages of every storey with rooms.
    ``cache_dir``: the grid cache (the map server then finds the storey's grid there)."""
    from birs_planner.grid.rasterize import rasterize
    params = params or PassageParams()
    by_storey = {}
    for st in stretches:
        by_storey.setdefault(st.storey, []).append(st)
    # rooms with no storey in a building that has storeys are left out: their floor is unknown
    storeys = [s.name for s in building.storeys if building.rooms_on(s.name)] if building.storeys else [""]
    passages = []
    for name in storeys:
        if progress:
            progress(f"finding passages on storey {name or '(none)'}")
        grid = rasterize(building, resolution=params.resolution, lidar_height=params.lidar_height, storey=name,
                         cache_dir=cache_dir)
        passages += find_on_storey(grid, building, name, by_storey.get(name, []), params)
    return passages
