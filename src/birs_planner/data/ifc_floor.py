"""Write a building of storeys of axis-aligned rectangular rooms as byte-reproducible IFC4.

Shared by the generators beside it (``generate_sample_floor.py``, ``generate_large_floor.py``):
each describes each storey of its building as a :class:`FloorPlan` (rooms, doors, windows,
curtain walls, furniture, unfilled openings, wall-less room boundaries, lifts) and
:func:`build_model` writes them with ``ifcopenshell.api``, the ground floor's plan naming the
project and the building, and the storeys above at their ``elevation`` (x, y as on it).

Walls (0.2 m thick, 3.0 m high from the storey's floor, centred on the room-edge lines) are
derived from the union of a storey's room rectangle edges, merged into maximal collinear runs of
one material, one IfcWall per run (all of ``wall_material`` when the plan names one):

* exterior outline                      -> "Concrete" (IsExternal)
* interior, bounding a corridor         -> "Concrete block"
* other interior partitions             -> "Gypsum board"
* a span listed in ``curtain_walls``    -> no IfcWall; one IfcCurtainWall ("Glass") per span,
  inset 0.1 m at each end, 0.1 m thick
* a span listed in ``open_boundaries``  -> no wall at all: the rooms either side share an open
  boundary (open-plan areas, corridor junctions)

Wall ends are tidied so walls never overlap: at an L corner the run along x is extended by
half a thickness and the run along y is shortened by half a thickness; a run ending against
the side of another run (T junction) is shortened by half a thickness.

Doors and windows each void their host wall with an IfcOpeningElement (IfcRelVoidsElement)
and fill it (IfcRelFillsElement), so geometry kernels produce walls with real gaps. An entry of
``openings`` is an IfcOpeningElement filled by nothing: a door-less passage. Door convention:
the door's ObjectPlacement has local X along the wall, Z up, and local +Y pointing INTO the room
the door swings into. Every door has an IfcDoorType carrying the OperationType; the occurrence
repeats it only on odd-numbered doors (1st, 3rd, ...), so readers must fall back to the type.

Spaces carry ``Pset_BIRS`` (LastScanDate / HazardLevel / ConstructionActivity) and those in
``rooms_with_qto`` carry ``Qto_SpaceBaseQuantities`` (NetFloorArea = (width - 0.2) * (depth - 0.2)).
A lift is an IfcTransportElement (ELEVATOR) of the storey listing it: its car over its whole travel.

Byte reproducibility: GlobalIds are derived with ``uuid5`` from stable keys, the STEP header
carries a fixed time stamp and author, and the unordered SET attributes of relationships are
written in a canonical order. Storeys are written ground floor first, an upper one's keys and
wall names carry its ``key_prefix`` (its name): adding one leaves those below as they were.
"""
from dataclasses import dataclass, field, replace
import os
import uuid
from typing import Dict, List, Optional, Set, Tuple

import numpy as np

import ifcopenshell
import ifcopenshell.api.aggregate
import ifcopenshell.api.context
import ifcopenshell.api.feature
import ifcopenshell.api.geometry
import ifcopenshell.api.material
import ifcopenshell.api.project
import ifcopenshell.api.pset
import ifcopenshell.api.root
import ifcopenshell.api.spatial
import ifcopenshell.api.type
import ifcopenshell.api.unit
import ifcopenshell.guid
from ifcopenshell.util.shape_builder import ShapeBuilder

# Fixed STEP header values (byte reproducibility).
HEADER_TIME_STAMP = "2026-12-01T00:00:00"
HEADER_AUTHOR = "BIRS"
HEADER_ORGANIZATION = "BIRS"
# Namespace for the deterministic uuid5 GlobalIds.
GUID_NAMESPACE = uuid.UUID("6f1c1d1e-3b7a-5c2e-9a51-b125a3f10c00")

STOREY_HEIGHT = 3.0  # floor-to-ceiling height of spaces and walls [m]
WALL_THICKNESS = 0.2  # [m]
CURTAIN_WALL_INSET = 0.1  # a glass box stops this short of each end of its span [m]
CURTAIN_WALL_THICKNESS = 0.1

DOOR_HEIGHT = 2.1
WINDOW_WIDTH = 1.5
WINDOW_HEIGHT = 1.2
WINDOW_SILL = 0.9
WINDOW_DEPTH = 0.1  # frame depth, centred in the wall
FURNITURE_SIZE = (1.6, 0.8, 0.75)  # along x, along y, height [m]

# name -> IFC material category
MATERIALS = {"Concrete": "concrete", "Concrete block": "block", "Gypsum board": "gypsum", "Glass": "glass",
             "Wood": "wood"}


@dataclass
class FloorPlan:
    """One storey of rectangular rooms (x east, y north, metres)."""
    project: str
    building: str
    storey: str
    outline: Tuple[float, float, float, float]  #: xmin, xmax, ymin, ymax of the floor
    rooms: List[tuple]  #: (code, LongName, (xmin, xmax), (ymin, ymax))
    corridors: Set[str]  #: codes of the rooms whose walls are "Concrete block"
    #: code -> (LastScanDate or None = never scanned, HazardLevel, ConstructionActivity or "")
    site_status: Dict[str, tuple]
    rooms_with_qto: Set[str] = field(default_factory=set)
    #: (name, centre on the wall line (x, y), room it swings into, operation type, width)
    doors: List[tuple] = field(default_factory=list)
    door_types: Dict[str, str] = field(default_factory=dict)  #: operation type -> name (ground floor: all storeys')
    windows: List[tuple] = field(default_factory=list)  #: (name, centre on the facade line)
    furniture: List[tuple] = field(default_factory=list)  #: (name, room, centre (x, y))
    #: (name, key, axis, coord, start, end, is_external): axis "y" = the line y = coord
    curtain_walls: List[tuple] = field(default_factory=list)
    #: (axis, coord, start, end): room edges without a wall
    open_boundaries: List[tuple] = field(default_factory=list)
    openings: List[tuple] = field(default_factory=list)  #: (name, centre, width): unfilled
    site_name: str = "BIRS Site"
    elevation: float = 0.0  #: of the storey's floor [m]
    wall_material: Optional[str] = None  #: every wall of this material instead of by position
    lifts: List[tuple] = field(default_factory=list)  #: (name, centre, car size (x, y), z bottom, z top)
    key_prefix: str = ""  #: of the stable keys and wall names; "" on the ground floor

    def room_rect(self, code):
        for room_code, _long_name, xr, yr in self.rooms:
            if room_code == code:
                return xr, yr
        raise KeyError(code)


# --------------------------------------------------------------------------
# Small helpers
# --------------------------------------------------------------------------

_GUID_KEYS = {}  # entity id -> stable key used for its GlobalId
CONTEXT = {}  # filled in build_model(): "body" -> the Body IfcGeometricRepresentationSubContext


def register_key(entity, key):
    """Remember the stable key from which the GlobalId of ``entity`` is derived."""
    _GUID_KEYS[entity.id()] = key
    return entity


def storey_key(plan, key):
    return f"{plan.key_prefix}/{key}" if plan.key_prefix else key


def stable_guid(key):
    return ifcopenshell.guid.compress(uuid.uuid5(GUID_NAMESPACE, key).hex)


def placement_matrix(origin, x_axis=(1.0, 0.0, 0.0)):
    """4x4 placement with the given origin, horizontal X axis and Z up."""
    x = np.array(x_axis, dtype=float)
    x /= np.linalg.norm(x)
    z = np.array((0.0, 0.0, 1.0))
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2] = x, y, z
    m[:3, 3] = [float(v) for v in origin] + [0.0] * (3 - len(origin))
    return m


def extruded_box(builder, xmin, xmax, ymin, ymax, zmin, height):
    """IfcExtrudedAreaSolid of an axis-aligned rectangle (in the product's local frame)."""
    points = [(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)]
    profile = builder.polyline([(float(x), float(y)) for x, y in points], closed=True)
    return builder.extrude(profile, magnitude=float(height), position=(0.0, 0.0, float(zmin)))


def in_rect(point, rect, tol=1e-9):
    (xmin, xmax), (ymin, ymax) = rect
    return xmin - tol <= point[0] <= xmax + tol and ymin - tol <= point[1] <= ymax + tol


# --------------------------------------------------------------------------
# Wall layout (pure geometry, no IFC)
# --------------------------------------------------------------------------


def _within(spans, axis, coord, a, b):
    return any(s_axis == axis and s_coord == coord and s0 <= a and b <= s1 for s_axis, s_coord, s0, s1 in spans)


def on_outline(plan, axis, coord):
    xmin, xmax, ymin, ymax = plan.outline
    return (axis == "x" and coord in (xmin, xmax)) or (axis == "y" and coord in (ymin, ymax))


def classify_piece(plan, axis, coord, a, b, rooms):
    """Material of a wall piece, "Curtain wall" where a glass wall goes, None where no wall does."""
    if _within([c[2:6] for c in plan.curtain_walls], axis, coord, a, b):
        return "Curtain wall"
    if _within(plan.open_boundaries, axis, coord, a, b):
        return None
    if plan.wall_material:
        return plan.wall_material
    if on_outline(plan, axis, coord):
        return "Concrete"
    if any(code in plan.corridors for code in rooms):
        return "Concrete block"
    return "Gypsum board"


def derive_wall_runs(plan):
    """Union of all room edges, merged into maximal collinear runs of one material.

    A run is a dict: axis ("y" = horizontal line y=coord, "x" = vertical line
    x=coord), coord, start, end (along the line), material.
    """
    # line -> list of (start, end, room code)
    lines = {}
    for code, _long_name, (x0, x1), (y0, y1) in plan.rooms:
        lines.setdefault(("y", y0), []).append((x0, x1, code))
        lines.setdefault(("y", y1), []).append((x0, x1, code))
        lines.setdefault(("x", x0), []).append((y0, y1, code))
        lines.setdefault(("x", x1), []).append((y0, y1, code))

    runs = []
    for (axis, coord), edges in sorted(lines.items()):
        breaks = sorted({v for s, e, _ in edges for v in (s, e)})
        pieces = []  # elementary pieces between consecutive break points
        for a, b in zip(breaks, breaks[1:]):
            rooms = sorted(code for s, e, code in edges if s <= a and b <= e)
            if rooms:
                material = classify_piece(plan, axis, coord, a, b, rooms)
                if material is not None:
                    pieces.append((a, b, material))
        for a, b, material in pieces:
            last = runs[-1] if runs else None
            if (
                last
                and (last["axis"], last["coord"], last["material"]) == (axis, coord, material)
                and last["end"] == a
            ):
                last["end"] = b
            else:
                runs.append(dict(axis=axis, coord=float(coord), start=float(a), end=float(b), material=material))
    return runs


def run_point(run, t):
    return (t, run["coord"]) if run["axis"] == "y" else (run["coord"], t)


def adjust_wall_ends(walls):
    """Extend/trim wall ends by half a thickness so that walls butt without overlapping.

    Returns a list of (x0, y0, x1, y1) centre-line segments, one per wall run.
    """
    half = WALL_THICKNESS / 2
    # perpendicular runs by the line they lie on: a junction needs the other run's line to
    # pass through this run's end
    by_line = {}
    for other in walls:
        by_line.setdefault((other["axis"], other["coord"]), []).append(other)
    segments = []
    for run in walls:
        ends = []
        for t, sense in ((run["start"], -1.0), (run["end"], +1.0)):
            px, py = run_point(run, t)
            other_axis = "x" if run["axis"] == "y" else "y"
            delta = 0.0
            for other in by_line.get((other_axis, px if other_axis == "x" else py), ()):
                along = px if other["axis"] == "y" else py
                if not other["start"] <= along <= other["end"]:
                    continue
                if other["start"] < along < other["end"]:
                    delta = -half  # T junction: stop at the face of the through wall
                elif run["axis"] == "y":
                    delta = +half  # L corner: the run along x covers the corner square
                else:
                    delta = -half  # L corner: the run along y stops at the other's face
            ends.append(t + sense * delta)
        x0, y0 = run_point(run, ends[0])
        x1, y1 = run_point(run, ends[1])
        segments.append((x0, y0, x1, y1))
    return segments


# --------------------------------------------------------------------------
# IFC building blocks
# --------------------------------------------------------------------------


def create_project(f, plan):
    project = ifcopenshell.api.root.create_entity(f, ifc_class="IfcProject", name=plan.project)
    register_key(project, "project")
    length = ifcopenshell.api.unit.add_si_unit(f, unit_type="LENGTHUNIT")
    area = ifcopenshell.api.unit.add_si_unit(f, unit_type="AREAUNIT")
    volume = ifcopenshell.api.unit.add_si_unit(f, unit_type="VOLUMEUNIT")
    ifcopenshell.api.unit.assign_unit(f, units=[length, area, volume])

    model = ifcopenshell.api.context.add_context(f, context_type="Model")
    body = ifcopenshell.api.context.add_context(
        f, context_type="Model", context_identifier="Body", target_view="MODEL_VIEW", parent=model
    )

    site = register_key(ifcopenshell.api.root.create_entity(f, ifc_class="IfcSite", name=plan.site_name), "site")
    building = register_key(
        ifcopenshell.api.root.create_entity(f, ifc_class="IfcBuilding", name=plan.building), "building"
    )
    storey = create_storey(f, plan)
    for element in (site, building):
        element.CompositionType = "ELEMENT"
    ifcopenshell.api.aggregate.assign_object(f, products=[site], relating_object=project)
    ifcopenshell.api.aggregate.assign_object(f, products=[building], relating_object=site)
    ifcopenshell.api.aggregate.assign_object(f, products=[storey], relating_object=building)
    for element in (site, building):  # identity placements: the building's frame == world
        ifcopenshell.api.geometry.edit_object_placement(f, product=element)
    ifcopenshell.api.geometry.edit_object_placement(f, product=storey, matrix=placement_matrix((0, 0, plan.elevation)))
    return body, building, storey


def create_storey(f, plan):
    storey = ifcopenshell.api.root.create_entity(f, ifc_class="IfcBuildingStorey", name=plan.storey)
    register_key(storey, storey_key(plan, "storey"))
    storey.Elevation = float(plan.elevation)
    storey.CompositionType = "ELEMENT"
    return storey


def create_materials(f):
    return {
        name: ifcopenshell.api.material.add_material(f, name=name, category=category)
        for name, category in MATERIALS.items()
    }


def create_product(f, ifc_class, name, key, storey, body_items, matrix, material=None, predefined_type=None):
    """Create a product contained in the storey with a Body representation and placement."""
    product = ifcopenshell.api.root.create_entity(f, ifc_class=ifc_class, name=name, predefined_type=predefined_type)
    register_key(product, key)
    ifcopenshell.api.spatial.assign_container(f, products=[product], relating_structure=storey)
    representation = body_items
    if not (isinstance(body_items, ifcopenshell.entity_instance) and body_items.is_a("IfcShapeRepresentation")):
        representation = ShapeBuilder(f).get_representation(CONTEXT["body"], body_items)
    ifcopenshell.api.geometry.assign_representation(f, product=product, representation=representation)
    ifcopenshell.api.geometry.edit_object_placement(f, product=product, matrix=matrix)
    if material is not None:
        ifcopenshell.api.material.assign_material(f, products=[product], type="IfcMaterial", material=material)
    return product


def create_spaces(f, plan, storey):
    builder = ShapeBuilder(f)
    spaces = {}
    for code, long_name, (x0, x1), (y0, y1) in plan.rooms:
        space = ifcopenshell.api.root.create_entity(f, ifc_class="IfcSpace", name=code, predefined_type="SPACE")
        register_key(space, storey_key(plan, f"space/{code}"))
        space.LongName = long_name
        space.CompositionType = "ELEMENT"
        ifcopenshell.api.aggregate.assign_object(f, products=[space], relating_object=storey)
        solid = extruded_box(builder, 0, x1 - x0, 0, y1 - y0, 0, STOREY_HEIGHT)
        representation = builder.get_representation(CONTEXT["body"], [solid])
        ifcopenshell.api.geometry.assign_representation(f, product=space, representation=representation)
        matrix = placement_matrix((x0, y0, plan.elevation))
        ifcopenshell.api.geometry.edit_object_placement(f, product=space, matrix=matrix)
        add_space_properties(f, plan, space, code, (x1 - x0), (y1 - y0))
        spaces[code] = space
    return spaces


def add_space_properties(f, plan, space, code, width, depth):
    last_scan, hazard, activity = plan.site_status[code]
    properties = {}
    if last_scan is not None:
        properties["LastScanDate"] = f.createIfcDate(last_scan)
    properties["HazardLevel"] = f.createIfcLabel(hazard)
    if activity:
        properties["ConstructionActivity"] = f.createIfcText(activity)
    pset = ifcopenshell.api.pset.add_pset(f, product=space, name="Pset_BIRS")
    ifcopenshell.api.pset.edit_pset(f, pset=pset, properties=properties)

    if code in plan.rooms_with_qto:
        net_area = round((width - WALL_THICKNESS) * (depth - WALL_THICKNESS), 6)
        qto = ifcopenshell.api.pset.add_qto(f, product=space, name="Qto_SpaceBaseQuantities")
        ifcopenshell.api.pset.edit_qto(f, qto=qto, properties={"NetFloorArea": net_area})


def create_walls(f, plan, storey, materials):
    """One IfcWall per merged wall run; returns [(wall, (x0, y0, x1, y1))]."""
    runs = [r for r in derive_wall_runs(plan) if r["material"] != "Curtain wall"]
    walls = []
    for run, (x0, y0, x1, y1) in zip(runs, adjust_wall_ends(runs)):
        length = float(np.hypot(x1 - x0, y1 - y0))
        if run["axis"] == "y":
            name = f"Wall y={run['coord']:g} x={run['start']:g}..{run['end']:g}"
        else:
            name = f"Wall x={run['coord']:g} y={run['start']:g}..{run['end']:g}"
        name = f"{name} {plan.key_prefix}" if plan.key_prefix else name  # storeys share wall lines
        representation = ifcopenshell.api.geometry.add_wall_representation(
            f, context=CONTEXT["body"], length=length, height=STOREY_HEIGHT, thickness=WALL_THICKNESS,
            offset=-WALL_THICKNESS / 2)  # centred on the line
        matrix = placement_matrix((x0, y0, plan.elevation), (x1 - x0, y1 - y0, 0.0))
        material = run["material"]
        predefined = "PARTITIONING" if material == "Gypsum board" else "STANDARD"
        wall = create_product(f, "IfcWall", name, storey_key(plan, f"wall/{name}"), storey, representation, matrix,
                              materials[material], predefined)
        pset = ifcopenshell.api.pset.add_pset(f, product=wall, name="Pset_WallCommon")
        is_external = on_outline(plan, run["axis"], run["coord"])
        ifcopenshell.api.pset.edit_pset(f, pset=pset, properties={"IsExternal": is_external})
        walls.append((wall, (x0, y0, x1, y1)))
    return walls


def create_curtain_walls(f, plan, storey, materials):
    builder = ShapeBuilder(f)
    half = CURTAIN_WALL_THICKNESS / 2
    curtains = []
    for name, key, axis, coord, start, end, is_external in plan.curtain_walls:
        a, b = start + CURTAIN_WALL_INSET, end - CURTAIN_WALL_INSET
        solid = extruded_box(builder, 0, b - a, -half, half, 0, STOREY_HEIGHT)
        z = plan.elevation
        matrix = placement_matrix((a, coord, z)) if axis == "y" else placement_matrix((coord, a, z), (0.0, 1.0, 0.0))
        key = storey_key(plan, key)
        curtain = create_product(f, "IfcCurtainWall", name, key, storey, [solid], matrix, materials["Glass"])
        pset = ifcopenshell.api.pset.add_pset(f, product=curtain, name="Pset_CurtainWallCommon")
        ifcopenshell.api.pset.edit_pset(f, pset=pset, properties={"IsExternal": bool(is_external)})
        curtains.append(curtain)
    return curtains


def find_host_wall(walls, centre, width):
    """The wall whose centre line contains ``centre`` with room for an opening of ``width``."""
    cx, cy = centre
    for wall, (x0, y0, x1, y1) in walls:
        if y0 == y1 == cy and min(x0, x1) + width / 2 <= cx <= max(x0, x1) - width / 2:
            return wall, np.array((1.0, 0.0))
        if x0 == x1 == cx and min(y0, y1) + width / 2 <= cy <= max(y0, y1) - width / 2:
            return wall, np.array((0.0, 1.0))
    raise ValueError(f"no wall can host an opening of {width} m at {centre}")


def create_opening(f, plan, host, name, frame, width, zmin, height):
    """IfcOpeningElement voiding ``host``; ``frame`` is the 4x4 matrix at the opening centre."""
    builder = ShapeBuilder(f)
    depth = WALL_THICKNESS + 0.1  # overshoot both wall faces for a clean boolean
    solid = extruded_box(builder, -width / 2, width / 2, -depth / 2, depth / 2, zmin, height)
    opening = ifcopenshell.api.root.create_entity(f, ifc_class="IfcOpeningElement", name=f"Opening {name}")
    register_key(opening, storey_key(plan, f"opening/{name}"))
    opening.PredefinedType = "OPENING"
    representation = builder.get_representation(CONTEXT["body"], [solid])
    ifcopenshell.api.geometry.assign_representation(f, product=opening, representation=representation)
    ifcopenshell.api.geometry.edit_object_placement(f, product=opening, matrix=frame)
    ifcopenshell.api.feature.add_feature(f, feature=opening, element=host)  # re-placed relative to host
    return opening


def create_door_types(f, plan):
    door_types = {}
    for operation_type, type_name in plan.door_types.items():
        door_type = ifcopenshell.api.root.create_entity(
            f, ifc_class="IfcDoorType", name=type_name, predefined_type="DOOR"
        )
        register_key(door_type, f"doortype/{operation_type}")
        door_type.OperationType = operation_type
        door_types[operation_type] = door_type
    return door_types


def create_doors(f, plan, storey, walls, materials, door_types):
    if not door_types:  # operation type -> IfcDoorType: the building's, from its ground floor's plan
        door_types.update(create_door_types(f, plan))
    doors = []
    for number, (name, centre, swing_room, operation_type, width) in enumerate(plan.doors, start=1):
        host, along = find_host_wall(walls, centre, width)
        # +Y = wall normal pointing into the room the door swings into.
        normal = np.array((-along[1], along[0]))
        (rx0, rx1), (ry0, ry1) = plan.room_rect(swing_room)
        to_room = np.array(((rx0 + rx1) / 2 - centre[0], (ry0 + ry1) / 2 - centre[1]))
        y_axis = normal if np.dot(normal, to_room) > 0 else -normal
        x_axis = np.array((y_axis[1], -y_axis[0]))  # X = Y x Z keeps the frame right-handed
        frame = placement_matrix((*centre, plan.elevation), (x_axis[0], x_axis[1], 0.0))
        opening = create_opening(f, plan, host, name, frame, width, 0.0, DOOR_HEIGHT)

        # The door body spans local x in [0, width], y in [0, wall thickness]:
        # shift its origin so the body is centred on the opening.
        origin = np.array(centre, dtype=float) - x_axis * width / 2 - y_axis * WALL_THICKNESS / 2
        origin = (*origin, plan.elevation)
        representation = ifcopenshell.api.geometry.add_door_representation(
            f, context=CONTEXT["body"], overall_height=DOOR_HEIGHT, overall_width=width, operation_type=operation_type,
            lining_properties={"LiningDepth": WALL_THICKNESS, "CasingThickness": 0.0, "ThresholdDepth": WALL_THICKNESS})
        door = ifcopenshell.api.root.create_entity(f, ifc_class="IfcDoor", name=name, predefined_type="DOOR")
        register_key(door, storey_key(plan, f"door/{name}"))
        ifcopenshell.api.spatial.assign_container(f, products=[door], relating_structure=storey)
        ifcopenshell.api.geometry.assign_representation(f, product=door, representation=representation)
        ifcopenshell.api.feature.add_filling(f, opening=opening, element=door)
        ifcopenshell.api.geometry.edit_object_placement(
            f, product=door, matrix=placement_matrix(origin, (x_axis[0], x_axis[1], 0.0))
        )
        ifcopenshell.api.material.assign_material(f, products=[door], type="IfcMaterial", material=materials["Wood"])
        ifcopenshell.api.type.assign_type(f, related_objects=[door], relating_type=door_types[operation_type])
        door.OverallWidth = width
        door.OverallHeight = DOOR_HEIGHT
        if number % 2 == 1:  # odd-numbered doors repeat the type's OperationType
            door.OperationType = operation_type
        doors.append(door)
    return doors


def create_windows(f, plan, storey, walls, materials):
    xmin, xmax, ymin, ymax = plan.outline
    building_centre = np.array(((xmin + xmax) / 2, (ymin + ymax) / 2))
    windows = []
    for name, centre in plan.windows:
        host, along = find_host_wall(walls, centre, WINDOW_WIDTH)
        normal = np.array((-along[1], along[0]))
        y_axis = normal if np.dot(normal, building_centre - np.array(centre)) > 0 else -normal  # +Y inwards
        x_axis = np.array((y_axis[1], -y_axis[0]))
        frame = placement_matrix((*centre, plan.elevation), (x_axis[0], x_axis[1], 0.0))
        opening = create_opening(f, plan, host, name, frame, WINDOW_WIDTH, WINDOW_SILL, WINDOW_HEIGHT)

        origin = np.array(centre, dtype=float) - x_axis * WINDOW_WIDTH / 2 - y_axis * WINDOW_DEPTH / 2
        matrix = placement_matrix((origin[0], origin[1], plan.elevation + WINDOW_SILL), (x_axis[0], x_axis[1], 0.0))
        representation = ifcopenshell.api.geometry.add_window_representation(
            f,
            context=CONTEXT["body"],
            overall_height=WINDOW_HEIGHT,
            overall_width=WINDOW_WIDTH,
            partition_type="SINGLE_PANEL",
            lining_properties={"LiningDepth": WINDOW_DEPTH, "LiningOffset": 0.0},
        )
        window = ifcopenshell.api.root.create_entity(f, ifc_class="IfcWindow", name=name, predefined_type="WINDOW")
        register_key(window, storey_key(plan, f"window/{name}"))
        ifcopenshell.api.spatial.assign_container(f, products=[window], relating_structure=storey)
        ifcopenshell.api.geometry.assign_representation(f, product=window, representation=representation)
        ifcopenshell.api.feature.add_filling(f, opening=opening, element=window)
        ifcopenshell.api.geometry.edit_object_placement(f, product=window, matrix=matrix)
        ifcopenshell.api.material.assign_material(f, products=[window], type="IfcMaterial", material=materials["Glass"])
        window.OverallWidth = WINDOW_WIDTH
        window.OverallHeight = WINDOW_HEIGHT
        window.PartitioningType = "SINGLE_PANEL"
        windows.append(window)
    return windows


def create_furniture(f, plan, storey, materials):
    builder = ShapeBuilder(f)
    sx, sy, sz = FURNITURE_SIZE
    items = []
    for name, room, centre in plan.furniture:
        assert in_rect(centre, plan.room_rect(room)), (name, room)
        solid = extruded_box(builder, -sx / 2, sx / 2, -sy / 2, sy / 2, 0, sz)
        matrix = placement_matrix((*centre, plan.elevation))
        furniture = create_product(
            f, "IfcFurniture", name, storey_key(plan, f"furniture/{name}"), storey, [solid], matrix, materials["Wood"]
        )
        furniture.Description = f"Table in {room}"
        items.append(furniture)
    return items


def create_unfilled_openings(f, plan, walls):
    """Door-less passages: openings through a wall, filled by nothing."""
    openings = []
    for name, centre, width in plan.openings:
        host, along = find_host_wall(walls, centre, width)
        frame = placement_matrix((*centre, plan.elevation), (along[0], along[1], 0.0))
        openings.append(create_opening(f, plan, host, name, frame, width, 0.0, DOOR_HEIGHT))
    return openings


def create_lifts(f, plan, storey):
    """One IfcTransportElement (ELEVATOR) per lift: its car as a box over its whole travel."""
    builder = ShapeBuilder(f)
    lifts = []
    for name, (cx, cy), (sx, sy), z_bottom, z_top in plan.lifts:
        if not any(in_rect((cx, cy), (xr, yr)) for _code, _long_name, xr, yr in plan.rooms):
            raise ValueError(f"{plan.storey}: lift {name} at ({cx:g}, {cy:g}) stands in none of its rooms")
        solid = extruded_box(builder, -sx / 2, sx / 2, -sy / 2, sy / 2, 0, z_top - z_bottom)
        lifts.append(create_product(f, "IfcTransportElement", name, storey_key(plan, f"lift/{name}"), storey,
                                    [solid], placement_matrix((cx, cy, z_bottom)), predefined_type="ELEVATOR"))
    return lifts


# --------------------------------------------------------------------------
# Determinism
# --------------------------------------------------------------------------

# SET-valued relationship attributes; the API fills them from Python sets
# (whose order depends on memory addresses), so sort them by STEP id.
UNORDERED_AGGREGATES = [
    ("IfcRelAggregates", "RelatedObjects"),
    ("IfcRelContainedInSpatialStructure", "RelatedElements"),
    ("IfcRelDefinesByType", "RelatedObjects"),
    ("IfcRelDefinesByProperties", "RelatedObjects"),
    ("IfcRelAssociatesMaterial", "RelatedObjects"),
    ("IfcUnitAssignment", "Units"),
]


def make_deterministic(f):
    for ifc_class, attribute in UNORDERED_AGGREGATES:
        for entity in f.by_type(ifc_class):
            values = getattr(entity, attribute)
            setattr(entity, attribute, sorted(values, key=lambda e: e.id()))

    counters = {}
    for entity in sorted(f.by_type("IfcRoot"), key=lambda e: e.id()):
        key = _GUID_KEYS.get(entity.id())
        if key is None:  # relationships, property sets, ...: numbered per class
            counters[entity.is_a()] = counters.get(entity.is_a(), 0) + 1
            key = f"{entity.is_a()}/{counters[entity.is_a()]}"
        entity.GlobalId = stable_guid(key)


def set_header(f, output_path):
    header = f.header.file_name
    header.name = os.path.basename(output_path)
    header.time_stamp = HEADER_TIME_STAMP
    header.author = (HEADER_AUTHOR,)
    header.organization = (HEADER_ORGANIZATION,)
    header.authorization = "BIRS"


def build_model(plan, output_path, progress=None, upper_storeys=()):
    """The IFC4 file (ifcopenshell.file) of the ground floor ``plan`` and the ``upper_storeys`` on
    it (FloorPlans); ``progress(text)`` hears of each stage."""
    say = progress or (lambda _text: None)
    upper_storeys = [replace(p, key_prefix=p.key_prefix or p.storey) for p in upper_storeys]
    if len({p.key_prefix for p in [plan] + upper_storeys}) < len(upper_storeys) + 1:
        raise ValueError("two storeys of one key prefix (an upper storey's default: its name)")
    _GUID_KEYS.clear()
    f = ifcopenshell.api.project.create_file(version="IFC4")
    body, building, storey = create_project(f, plan)
    CONTEXT["body"] = body
    materials = create_materials(f)
    door_types = {}
    write_storey(f, plan, storey, materials, door_types, say)
    for upper in upper_storeys:
        storey = create_storey(f, upper)
        ifcopenshell.api.aggregate.assign_object(f, products=[storey], relating_object=building)
        # its frame at its elevation; products are placed in world coordinates (made relative to it)
        frame = placement_matrix((0, 0, upper.elevation))
        ifcopenshell.api.geometry.edit_object_placement(f, product=storey, matrix=frame)
        write_storey(f, upper, storey, materials, door_types, lambda text, name=upper.storey: say(f"{name}: {text}"))
    make_deterministic(f)
    set_header(f, output_path)
    return f


def write_storey(f, plan, storey, materials, door_types, say):
    say(f"{len(plan.rooms)} spaces")
    create_spaces(f, plan, storey)
    walls = create_walls(f, plan, storey, materials)
    say(f"{len(walls)} walls, {len(plan.curtain_walls)} curtain walls")
    create_curtain_walls(f, plan, storey, materials)
    say(f"{len(plan.doors)} doors, {len(plan.windows)} windows, {len(plan.furniture)} furniture, "
        f"{len(plan.openings)} unfilled openings" + (f", {len(plan.lifts)} lifts" if plan.lifts else ""))
    create_doors(f, plan, storey, walls, materials, door_types)
    create_windows(f, plan, storey, walls, materials)
    create_furniture(f, plan, storey, materials)
    create_unfilled_openings(f, plan, walls)
    create_lifts(f, plan, storey)
