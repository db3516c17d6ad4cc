"""Storeys, rooms (IfcSpace) and doors of an IFC model: the storey of a product, a room's
footprint and site knowledge (Pset_BIRS), the walls that bound it, and the rooms a door joins."""
import math

from birs_planner.bim.ifc_file import reading
from birs_planner.bim.ifc_geometry import footprint, largest_polygon, placement_matrix
from birs_planner.model.building import BuildingError
from birs_planner.model.elements import OUTSIDE, Door, Room, on_storey, parse_time, polygon_area, unit

#: Steps (m) tried either side of a door along its Y axis to find the room there.
DOOR_PROBE_STEPS = (0.3, 0.5, 0.8, 1.2)
#: A wall bounds a room when its footprint (grown by this tolerance, m) covers at least
#: WALL_CONTACT_MIN_M of the room's outline.
WALL_CONTACT_TOL_M = 0.15
WALL_CONTACT_MIN_M = 0.5


def storey_of_product(product, cache):
    """The IfcBuildingStorey above a product through containment/aggregation/nesting."""
    import ifcopenshell.util.element as ue
    key = product.id()
    if key in cache:
        return cache[key]
    result = None
    node, seen = product, set()
    while node is not None and node.id() not in seen:
        seen.add(node.id())
        if node.is_a("IfcBuildingStorey"):
            result = node
            break
        parent = ue.get_container(node) or ue.get_aggregate(node) or ue.get_nest(node)
        if parent is None and node.is_a("IfcOpeningElement"):
            voids = getattr(node, "VoidsElements", None)
            parent = voids[0].RelatingBuildingElement if voids else None
        node = parent
    cache[key] = result
    return result


def _door_operation(door):
    import ifcopenshell.util.element as ue
    op = getattr(door, "OperationType", None)
    if op and op not in ("NOTDEFINED", "USERDEFINED"):
        return op
    door_type = ue.get_type(door)
    type_op = getattr(door_type, "OperationType", None) if door_type is not None else None
    return type_op or op or "NOTDEFINED"


def _pset_birs(space, path, label):
    """Pset_BIRS -> (last_scan, hazard, activity, coverage), with entity-specific errors."""
    import ifcopenshell.util.element as ue
    props = ue.get_pset(space, "Pset_BIRS") or {}
    last_scan = None
    raw = props.get("LastScanDate")
    if raw not in (None, ""):
        try:
            last_scan = parse_time(raw, "LastScanDate")
        except ValueError:
            raise BuildingError(f"{path}: {label}: Pset_BIRS.LastScanDate: expected an ISO date "
                                f"(YYYY-MM-DD), got {raw!r}") from None
    hazard = str(props.get("HazardLevel") or "none").strip().lower()
    if hazard not in ("none", "low", "high"):
        raise BuildingError(f"{path}: {label}: Pset_BIRS.HazardLevel: expected none, low or high, "
                            f"got {props.get('HazardLevel')!r}")
    activity = str(props.get("ConstructionActivity") or "").strip()
    coverage = props.get("ScanCoverage")
    if coverage is not None:
        try:
            coverage = float(coverage)
        except (TypeError, ValueError):
            coverage = math.nan
        if not 0.0 <= coverage <= 1.0:
            raise BuildingError(f"{path}: {label}: Pset_BIRS.ScanCoverage: expected a fraction in [0, 1], "
                                f"got {props.get('ScanCoverage')!r}")
    return last_scan, hazard, activity, coverage


def _space_area(space, area_scale):
    import ifcopenshell.util.element as ue
    qtos = ue.get_psets(space, qtos_only=True) or {}
    for key in ("NetFloorArea", "GrossFloorArea"):
        for props in qtos.values():
            value = props.get(key)
            if isinstance(value, (int, float)) and value > 0:
                return float(value) * area_scale
    return None


def read_rooms(building, spaces, meshes, path, area_scale, storey_of):
    """Append a :class:`Room` to ``building`` for every IfcSpace with usable geometry; returns
    room id -> its footprint (shapely Polygon)."""
    room_shapes = {}
    for space in reading(spaces):
        label = f"IfcSpace #{space.id()} {space.Name or space.LongName or ''}".rstrip()
        mesh = meshes.get(space.GlobalId)
        poly = largest_polygon(footprint(mesh)) if mesh is not None else None
        if poly is None:
            building.warnings.append(f"{path}: {label}: no usable geometry, skipped")
            continue
        poly = poly.simplify(0.005)
        ring = list(poly.exterior.coords)[:-1]
        if polygon_area(ring) < 0:
            ring.reverse()
        centroid = poly.centroid
        center = centroid if poly.contains(centroid) else poly.representative_point()
        last_scan, hazard, activity, coverage = _pset_birs(space, path, label)
        area = _space_area(space, area_scale)
        room = Room(id=space.GlobalId, name=space.Name or space.LongName or f"space-{space.id()}",
                    long_name=space.LongName or "", storey=storey_of(space),
                    footprint=[(float(x), float(y)) for x, y in ring],
                    center=(float(center.x), float(center.y)),
                    area_m2=float(area if area is not None else poly.area),
                    last_scan=last_scan, hazard_level=hazard, construction_activity=activity,
                    coverage=coverage)
        building.rooms.append(room)
        room_shapes[room.id] = poly
    if not building.rooms:
        raise BuildingError(f"{path}: none of the {len(spaces)} IfcSpace has usable geometry")
    return room_shapes


def space_boundaries(model, room_ids):
    """element GlobalId -> set of room ids, and room id -> set of element ids, from IfcRelSpaceBoundary."""
    by_element, by_room = {}, {}
    for rel in reading(model.by_type("IfcRelSpaceBoundary")):
        space, element = rel.RelatingSpace, rel.RelatedBuildingElement
        if space is None or element is None or not space.is_a("IfcSpace") or space.GlobalId not in room_ids:
            continue
        by_element.setdefault(element.GlobalId, set()).add(space.GlobalId)
        by_room.setdefault(space.GlobalId, set()).add(element.GlobalId)
    return by_element, by_room


def assign_walls(building, boundaries, room_shapes):
    from shapely.strtree import STRtree
    _, by_room = boundaries
    walls = [e for e in building.elements if e.category in ("wall", "curtain_wall")]
    wall_ids = {w.id for w in walls}
    # A curtain wall's plates stand for it: report the IfcCurtainWall, not each plate.
    owner = {w.id: (w.parent_id if w.parent_id in wall_ids and w.ifc_class != "IfcCurtainWall" else w.id)
             for w in walls}
    shapes, shape_owner = [], []
    for w in walls:
        fp = footprint(w.mesh) if w.mesh is not None else None
        if fp is not None:
            shapes.append(fp.buffer(WALL_CONTACT_TOL_M))
            shape_owner.append(w)
    tree = STRtree(shapes) if shapes else None
    for room in building.rooms:
        found = []
        if room.id in by_room:
            found = [owner[e] for e in by_room[room.id] if e in owner]
        elif tree is not None:
            outline = room_shapes[room.id].exterior
            for i in tree.query(room_shapes[room.id].buffer(WALL_CONTACT_TOL_M)):
                wall = shape_owner[int(i)]
                if wall.storey and room.storey and wall.storey != room.storey:
                    continue
                if outline.intersection(shapes[int(i)]).length >= WALL_CONTACT_MIN_M:
                    found.append(owner[wall.id])
        room.wall_ids = sorted(set(found), key=[w.id for w in walls].index)


class RoomFinder:
    """Which room of a storey lies at a point, or a short step either side of one."""

    def __init__(self, building, room_shapes):
        from shapely.strtree import STRtree
        self.rooms = {r.id: r for r in building.rooms}
        self.ids = list(room_shapes)
        self.shapes = [room_shapes[i] for i in self.ids]
        self.tree = STRtree(self.shapes)

    def at(self, x, y, storey):
        """Smallest room covering (x, y) on ``storey`` (rooms or storey unknown match), or ""."""
        from shapely.geometry import Point
        pt = Point(x, y)
        hits = [self.ids[int(i)] for i in self.tree.query(pt) if self.shapes[int(i)].covers(pt)]
        hits = [rid for rid in hits if on_storey(self.rooms[rid].storey, storey)]
        return min(hits, key=lambda rid: self.rooms[rid].area_m2) if hits else ""

    def probe(self, cx, cy, dx, dy, storey, offset=0.0):
        """The first room found stepping DOOR_PROBE_STEPS beyond ``offset`` along (dx, dy)."""
        for step in DOOR_PROBE_STEPS:
            rid = self.at(cx + (offset + step) * dx, cy + (offset + step) * dy, storey)
            if rid:
                return rid
        return ""


def read_doors(building, model, scale, meshes, boundaries, finder, storey_of):
    by_element, _ = boundaries
    rooms = finder.rooms
    for door in reading(model.by_type("IfcDoor")):
        mesh = meshes.get(door.GlobalId)
        placement = placement_matrix(door, scale)
        if mesh is not None:
            x0, y0, x1, y1 = mesh.bounds_xy()
            center = (0.5 * (x0 + x1), 0.5 * (y0 + y1), mesh.z_range[0])
        elif placement is not None:
            center = tuple(float(v) for v in placement[:3, 3])
        else:
            building.warnings.append(f"door #{door.id()} {door.Name or ''}: no placement or geometry, skipped")
            continue
        swing = (0.0, 1.0)
        if placement is not None:
            try:
                swing = unit(placement[0, 1], placement[1, 1])
            except ValueError:
                building.warnings.append(f"door #{door.id()} {door.Name or ''}: vertical Y axis, swing unknown")
        storey = storey_of(door)
        cx, cy = center[0], center[1]
        plus = finder.probe(cx, cy, swing[0], swing[1], storey)
        minus = finder.probe(cx, cy, -swing[0], -swing[1], storey)
        listed = sorted(by_element.get(door.GlobalId, ()))
        if len(listed) > 2 and plus in listed and minus in listed and plus != minus:
            # a door listed by more than two spaces (a leaf in a corner): probing says which two
            swing_room, back_room = plus, minus
        elif len(listed) >= 2:
            # Boundaries are authoritative for *which* rooms; geometry decides the side.
            pair = listed[:2]
            if plus in pair:
                swing_room, back_room = plus, pair[1 - pair.index(plus)]
            elif minus in pair:
                back_room, swing_room = minus, pair[1 - pair.index(minus)]
            else:
                def along(rid):
                    rx, ry = rooms[rid].center
                    return (rx - cx) * swing[0] + (ry - cy) * swing[1]
                back_room, swing_room = sorted(pair, key=along)
        else:
            swing_room, back_room = plus, minus
            if len(listed) == 1 and listed[0] not in (plus, minus):
                # trust the boundary for the room we could not find by probing
                if not swing_room:
                    swing_room = listed[0]
                elif not back_room:
                    back_room = listed[0]
        if swing_room or back_room:
            swing_room = swing_room or OUTSIDE
            back_room = back_room or OUTSIDE
        width = getattr(door, "OverallWidth", None)
        building.doors.append(Door(
            id=door.GlobalId, name=door.Name or f"door-{door.id()}", storey=storey,
            center=tuple(float(v) for v in center), swing_direction=(float(swing[0]), float(swing[1])),
            operation_type=str(_door_operation(door)), width=float(width) * scale if width else 0.0,
            back_room=back_room, swing_room=swing_room))

