#!/usr/bin/env python3
"""Generate ``sample_floor.ifc``, the single-storey sample building used by birs_planner.

The model is written with the ifcopenshell 0.8 ``ifcopenshell.api`` and is
byte-reproducible: GlobalIds are derived with ``uuid5`` from stable keys, the
STEP header carries a fixed time stamp and author, and the unordered SET
attributes of relationships are written in a canonical order.  Running the
script twice yields identical files.

Spatial structure (IFC4, SI units: metre, square metre)::

    IfcProject "BIRS Sample Project"
      IfcSite "BIRS Site"
        IfcBuilding "BIRS Sample Building"
          IfcBuildingStorey "Niveau 0" (elevation 0.0; its frame == world frame)
            15 IfcSpace (aggregated), walls, curtain wall, doors, windows,
            furniture (contained)

Plan view (x east, y north, metres; floor outline [0, 64] x [0, 30])::

    y=30 +----+=========== curtain wall (glass) ============+--------+
         |    |  N  CORRIDOR NORD                           |        |
    y=26 |    +--------+--------------------+---------------+        |
         |    |  M102  |                    |               |        |
         |    | BUREAU |       M103         |     M106      |        |
    y=16 | W  +--------+    OPEN SPACE      | SALLE POLYVAL.|   E    |
         |    |  M101  |                    +-------+-------+        |
         |    | REUNION|                    | M104  | M105  |        |
    y=7  |    +--------+-----------+--------+-------+-------+        |
         |    |  S1 CORRIDOR SUD 1 |  S2 CORRIDOR SUD 2     |        |
    y=4  |    +-------+--------+---+-------+---------+------+        |
         |    | R001  |  R002  (to x=32)   |  R003   | R004 |        |
    y=0  +----+-------+--------------------+---------+------+--------+
         x=0  4      16       30  32      44        56      64
    (S1/S2 split at x=30, R002/R003 at x=32, M103/M104 and M103/M106 at x=34,
     M104/M105 at x=46)

Walls (0.2 m thick, 3.0 m high, centred on the room-edge lines) are derived
from the union of all room rectangle edges, merged into maximal collinear runs
of one material, one IfcWall per run:

* exterior outline                      -> "Concrete"
* interior, bounding a corridor         -> "Concrete block"
* other interior partitions             -> "Gypsum board"
* north facade y=30, x in [4, 56]       -> one IfcCurtainWall (x 4.1..55.9,
  0.1 m thick), "Glass"; the pieces x in [0, 4] and [56, 64] stay concrete.

Wall ends are tidied so walls never overlap: at an L corner the run along x
is extended by half a thickness and the run along y is shortened by half a
thickness; a run ending against the side of another run (T junction) is
shortened by half a thickness.

Doors (18) and windows (6) each void their host wall with an
IfcOpeningElement (IfcRelVoidsElement) and fill it (IfcRelFillsElement), so
geometry kernels produce walls with real gaps.  Door convention: the door's
ObjectPlacement has local X along the wall, Z up, and local +Y pointing INTO
the room the door swings into (DOORS table below).  Every door has an
IfcDoorType carrying the OperationType; the occurrence repeats it only on
odd-numbered doors, so readers must fall back to the type.

Spaces carry ``Pset_BIRS`` (LastScanDate / HazardLevel / ConstructionActivity,
reference date 2026-12-01) and some carry ``Qto_SpaceBaseQuantities``
(NetFloorArea = (width - 0.2) * (depth - 0.2)).

Usage::

    python3 generate_sample_floor.py [-o path/to/sample_floor.ifc]
"""

import argparse
import os
import uuid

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

# --------------------------------------------------------------------------
# Data tables
# --------------------------------------------------------------------------

DEFAULT_OUTPUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "sample_floor.ifc")

# Fixed STEP header values (byte reproducibility).
HEADER_TIME_STAMP = "2026-12-01T00:00:00"
HEADER_AUTHOR = "BIRS"
HEADER_ORGANIZATION = "BIRS"
# Namespace for the deterministic uuid5 GlobalIds.
GUID_NAMESPACE = uuid.UUID("6f1c1d1e-3b7a-5c2e-9a51-b125a3f10c00")

STOREY_HEIGHT = 3.0  # floor-to-ceiling height of spaces and walls [m]
WALL_THICKNESS = 0.2  # [m]
OUTLINE = (0.0, 64.0, 0.0, 30.0)  # xmin, xmax, ymin, ymax of the floor [m]

# Curtain wall on the north facade: the part of y=30 spanned by corridor N.
CURTAIN_WALL_Y = 30.0
CURTAIN_WALL_X = (4.0, 56.0)  # replaced by the curtain wall (no IfcWall there)
CURTAIN_WALL_INSET = 0.1  # the glass box runs from x=4.1 to x=55.9
CURTAIN_WALL_THICKNESS = 0.1

CORRIDORS = {"W", "E", "N", "S1", "S2"}

# code, LongName, (xmin, xmax), (ymin, ymax)
ROOMS = [
    ("W", "CORRIDOR OUEST", (0, 4), (0, 30)),
    ("E", "CORRIDOR EST", (56, 64), (0, 30)),
    ("N", "CORRIDOR NORD", (4, 56), (26, 30)),
    ("S1", "CORRIDOR SUD 1", (4, 30), (4, 7)),
    ("S2", "CORRIDOR SUD 2", (30, 56), (4, 7)),
    ("R001", "ENTREPOT 1", (4, 16), (0, 4)),
    ("R002", "ENTREPOT 2", (16, 32), (0, 4)),
    ("R003", "ENTREPOT 3", (32, 44), (0, 4)),
    ("R004", "ENTREPOT 4", (44, 56), (0, 4)),
    ("M101", "SALLE DE REUNION", (4, 14), (7, 16)),
    ("M102", "BUREAU", (4, 14), (16, 26)),
    ("M103", "OPEN SPACE", (14, 34), (7, 26)),
    ("M104", "LABORATOIRE", (34, 46), (7, 16)),
    ("M105", "ATELIER", (46, 56), (7, 16)),
    ("M106", "SALLE POLYVALENTE", (34, 56), (16, 26)),
]

# Site knowledge (Pset_BIRS), reference date 2026-12-01.
# code: (LastScanDate or None = never scanned, HazardLevel, ConstructionActivity or "")
SITE_STATUS = {
    "W": ("2026-11-28", "none", ""),
    "E": ("2026-11-21", "none", ""),
    "N": ("2026-11-21", "none", ""),
    "S1": ("2026-10-15", "high", "Concrete slab pouring"),
    "S2": (None, "none", ""),
    "R001": ("2026-11-10", "none", ""),
    "R002": (None, "none", ""),
    "R003": ("2026-11-29", "none", ""),
    "R004": ("2026-11-23", "none", ""),
    "M101": ("2026-11-24", "none", ""),
    "M102": ("2026-11-17", "none", ""),
    "M103": ("2026-11-01", "low", "Drywall installation"),
    "M104": ("2026-11-30", "none", ""),
    "M105": (None, "none", ""),
    "M106": ("2026-11-16", "none", ""),
}

# Spaces that carry Qto_SpaceBaseQuantities.NetFloorArea.
ROOMS_WITH_QTO = {"W", "N", "S1", "R002", "M102", "M103", "M106"}

DOOR_HEIGHT = 2.1
DOOR_WIDTH = 1.2

# Name, centre of the opening on the wall line (x, y), room it swings into,
# operation type, opening width.  The door's local +Y points into that room.
DOORS = [
    ("D01", (4, 5.5), "S1", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D02", (30, 5.5), "S2", "SLIDING_TO_LEFT", 2.0),
    ("D03", (56, 5.5), "E", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D04", (4, 28), "N", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D05", (56, 28), "E", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D06", (4, 2), "W", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D07", (16, 2), "R001", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D08", (31, 4), "R002", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D09", (9, 7), "M101", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D10", (9, 26), "M102", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D11", (24, 7), "S1", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D12", (24, 26), "M103", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D13", (40, 7), "M104", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D14", (51, 7), "S2", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D15", (45, 26), "M106", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D16", (38, 4), "R003", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D17", (50, 4), "S2", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D18", (0, 15), "W", "DOUBLE_DOOR_SINGLE_SWING", DOOR_WIDTH),  # west entrance
]

# One IfcDoorType per operation type: type name and width of its doors.
DOOR_TYPES = {
    "SINGLE_SWING_LEFT": "Door single swing 1200",
    "SLIDING_TO_LEFT": "Door sliding 2000",
    "DOUBLE_DOOR_SINGLE_SWING": "Door double 1200",
}

WINDOW_WIDTH = 1.5
WINDOW_HEIGHT = 1.2
WINDOW_SILL = 0.9
WINDOW_DEPTH = 0.1  # frame depth, centred in the wall

# Name, centre on the facade line (x, y)
WINDOWS = [
    ("WIN01", (10, 0)),
    ("WIN02", (24, 0)),
    ("WIN03", (38, 0)),
    ("WIN04", (50, 0)),
    ("WIN05", (60, 0)),
    ("WIN06", (60, 30)),
]

FURNITURE_SIZE = (1.6, 0.8, 0.75)  # along x, along y, height [m]

# Name, room, centre (x, y)
FURNITURE = [
    ("TABLE01", "M103", (20, 15)),
    ("TABLE02", "M103", (28, 20)),
    ("TABLE03", "M101", (9, 12)),
    ("TABLE04", "M106", (45, 21)),
]

# name -> IFC material category
MATERIALS = {
    "Concrete": "concrete",
    "Concrete block": "block",
    "Gypsum board": "gypsum",
    "Glass": "glass",
    "Wood": "wood",
}

# --------------------------------------------------------------------------
# Small helpers
# --------------------------------------------------------------------------

_GUID_KEYS = {}  # entity id -> stable key used for its GlobalId
CONTEXT = {}  # filled in build_model(): "body" -> the Body IfcGeometricRepresentationSubContext


def register_key(entity, key):
    """Remember the stable key from which the GlobalId of ``entity`` is derived."""
    _GUID_KEYS[entity.id()] = key
    return entity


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


def room_rect(code):
    for room_code, _long_name, xr, yr in ROOMS:
        if room_code == code:
            return xr, yr
    raise KeyError(code)


def in_rect(point, rect, tol=1e-9):
    (xmin, xmax), (ymin, ymax) = rect
    return xmin - tol <= point[0] <= xmax + tol and ymin - tol <= point[1] <= ymax + tol


# --------------------------------------------------------------------------
# Wall layout (pure geometry, no IFC)
# --------------------------------------------------------------------------


def is_exterior(axis, coord, a, b):
    """True if the piece [a, b] of line ``axis = coord`` lies on the floor outline."""
    xmin, xmax, ymin, ymax = OUTLINE
    return (axis == "x" and coord in (xmin, xmax)) or (axis == "y" and coord in (ymin, ymax))


def classify_piece(axis, coord, a, b, rooms):
    """Material of a wall piece, or "Curtain wall" where the glass facade goes."""
    if is_exterior(axis, coord, a, b):
        if axis == "y" and coord == CURTAIN_WALL_Y and CURTAIN_WALL_X[0] <= a and b <= CURTAIN_WALL_X[1]:
            return "Curtain wall"
        return "Concrete"
    if any(code in CORRIDORS for code in rooms):
        return "Concrete block"
    return "Gypsum board"


def derive_wall_runs():
    """Union of all room edges, merged into maximal collinear runs of one material.

    A run is a dict: axis ("y" = horizontal line y=coord, "x" = vertical line
    x=coord), coord, start, end (along the line), material.
    """
    # line -> list of (start, end, room code)
    lines = {}
    for code, _long_name, (x0, x1), (y0, y1) in ROOMS:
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
                pieces.append((a, b, classify_piece(axis, coord, a, b, rooms)))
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
    segments = []
    for run in walls:
        ends = []
        for t, sense in ((run["start"], -1.0), (run["end"], +1.0)):
            px, py = run_point(run, t)
            delta = 0.0
            for other in walls:
                if other["axis"] == run["axis"]:
                    continue  # only perpendicular walls form junctions
                along = px if other["axis"] == "y" else py
                across = py if other["axis"] == "y" else px
                if across != other["coord"] or not other["start"] <= along <= other["end"]:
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


def create_project(f):
    project = ifcopenshell.api.root.create_entity(f, ifc_class="IfcProject", name="BIRS Sample Project")
    register_key(project, "project")
    length = ifcopenshell.api.unit.add_si_unit(f, unit_type="LENGTHUNIT")
    area = ifcopenshell.api.unit.add_si_unit(f, unit_type="AREAUNIT")
    volume = ifcopenshell.api.unit.add_si_unit(f, unit_type="VOLUMEUNIT")
    ifcopenshell.api.unit.assign_unit(f, units=[length, area, volume])

    model = ifcopenshell.api.context.add_context(f, context_type="Model")
    body = ifcopenshell.api.context.add_context(
        f, context_type="Model", context_identifier="Body", target_view="MODEL_VIEW", parent=model
    )

    site = register_key(ifcopenshell.api.root.create_entity(f, ifc_class="IfcSite", name="BIRS Site"), "site")
    building = register_key(
        ifcopenshell.api.root.create_entity(f, ifc_class="IfcBuilding", name="BIRS Sample Building"), "building"
    )
    storey = register_key(
        ifcopenshell.api.root.create_entity(f, ifc_class="IfcBuildingStorey", name="Niveau 0"), "storey"
    )
    storey.Elevation = 0.0
    for element in (site, building, storey):
        element.CompositionType = "ELEMENT"
    ifcopenshell.api.aggregate.assign_object(f, products=[site], relating_object=project)
    ifcopenshell.api.aggregate.assign_object(f, products=[building], relating_object=site)
    ifcopenshell.api.aggregate.assign_object(f, products=[storey], relating_object=building)
    for element in (site, building, storey):  # identity placements: storey frame == world
        ifcopenshell.api.geometry.edit_object_placement(f, product=element)
    return body, storey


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


def create_spaces(f, storey):
    builder = ShapeBuilder(f)
    spaces = {}
    for code, long_name, (x0, x1), (y0, y1) in ROOMS:
        space = ifcopenshell.api.root.create_entity(f, ifc_class="IfcSpace", name=code, predefined_type="SPACE")
        register_key(space, f"space/{code}")
        space.LongName = long_name
        space.CompositionType = "ELEMENT"
        ifcopenshell.api.aggregate.assign_object(f, products=[space], relating_object=storey)
        solid = extruded_box(builder, 0, x1 - x0, 0, y1 - y0, 0, STOREY_HEIGHT)
        representation = builder.get_representation(CONTEXT["body"], [solid])
        ifcopenshell.api.geometry.assign_representation(f, product=space, representation=representation)
        ifcopenshell.api.geometry.edit_object_placement(f, product=space, matrix=placement_matrix((x0, y0)))
        add_space_properties(f, space, code, (x1 - x0), (y1 - y0))
        spaces[code] = space
    return spaces


def add_space_properties(f, space, code, width, depth):
    last_scan, hazard, activity = SITE_STATUS[code]
    properties = {}
    if last_scan is not None:
        properties["LastScanDate"] = f.createIfcDate(last_scan)
    properties["HazardLevel"] = f.createIfcLabel(hazard)
    if activity:
        properties["ConstructionActivity"] = f.createIfcText(activity)
    pset = ifcopenshell.api.pset.add_pset(f, product=space, name="Pset_BIRS")
    ifcopenshell.api.pset.edit_pset(f, pset=pset, properties=properties)

    if code in ROOMS_WITH_QTO:
        net_area = round((width - WALL_THICKNESS) * (depth - WALL_THICKNESS), 6)
        qto = ifcopenshell.api.pset.add_qto(f, product=space, name="Qto_SpaceBaseQuantities")
        ifcopenshell.api.pset.edit_qto(f, qto=qto, properties={"NetFloorArea": net_area})


def create_walls(f, storey, materials):
    """One IfcWall per merged wall run; returns [(wall, (x0, y0, x1, y1))]."""
    runs = [r for r in derive_wall_runs() if r["material"] != "Curtain wall"]
    walls = []
    for run, (x0, y0, x1, y1) in zip(runs, adjust_wall_ends(runs)):
        length = float(np.hypot(x1 - x0, y1 - y0))
        if run["axis"] == "y":
            name = f"Wall y={run['coord']:g} x={run['start']:g}..{run['end']:g}"
        else:
            name = f"Wall x={run['coord']:g} y={run['start']:g}..{run['end']:g}"
        representation = ifcopenshell.api.geometry.add_wall_representation(
            f,
            context=CONTEXT["body"],
            length=length,
            height=STOREY_HEIGHT,
            thickness=WALL_THICKNESS,
            offset=-WALL_THICKNESS / 2,  # centred on the line
        )
        matrix = placement_matrix((x0, y0), (x1 - x0, y1 - y0, 0.0))
        material = run["material"]
        predefined = "PARTITIONING" if material == "Gypsum board" else "STANDARD"
        wall = create_product(
            f, "IfcWall", name, f"wall/{name}", storey, representation, matrix, materials[material], predefined
        )
        pset = ifcopenshell.api.pset.add_pset(f, product=wall, name="Pset_WallCommon")
        ifcopenshell.api.pset.edit_pset(f, pset=pset, properties={"IsExternal": material == "Concrete"})
        walls.append((wall, (x0, y0, x1, y1)))
    return walls


def create_curtain_wall(f, storey, materials):
    builder = ShapeBuilder(f)
    x0 = CURTAIN_WALL_X[0] + CURTAIN_WALL_INSET
    x1 = CURTAIN_WALL_X[1] - CURTAIN_WALL_INSET
    half = CURTAIN_WALL_THICKNESS / 2
    solid = extruded_box(builder, 0, x1 - x0, -half, half, 0, STOREY_HEIGHT)
    matrix = placement_matrix((x0, CURTAIN_WALL_Y))
    curtain = create_product(
        f, "IfcCurtainWall", "Curtain wall north", "curtainwall/north", storey, [solid], matrix, materials["Glass"]
    )
    pset = ifcopenshell.api.pset.add_pset(f, product=curtain, name="Pset_CurtainWallCommon")
    ifcopenshell.api.pset.edit_pset(f, pset=pset, properties={"IsExternal": True})
    return curtain


def find_host_wall(walls, centre, width):
    """The wall whose centre line contains ``centre`` with room for an opening of ``width``."""
    cx, cy = centre
    for wall, (x0, y0, x1, y1) in walls:
        if y0 == y1 == cy and min(x0, x1) + width / 2 <= cx <= max(x0, x1) - width / 2:
            return wall, np.array((1.0, 0.0))
        if x0 == x1 == cx and min(y0, y1) + width / 2 <= cy <= max(y0, y1) - width / 2:
            return wall, np.array((0.0, 1.0))
    raise ValueError(f"no wall can host an opening of {width} m at {centre}")


def create_opening(f, host, name, frame, width, zmin, height):
    """IfcOpeningElement voiding ``host``; ``frame`` is the 4x4 matrix at the opening centre."""
    builder = ShapeBuilder(f)
    depth = WALL_THICKNESS + 0.1  # overshoot both wall faces for a clean boolean
    solid = extruded_box(builder, -width / 2, width / 2, -depth / 2, depth / 2, zmin, height)
    opening = ifcopenshell.api.root.create_entity(f, ifc_class="IfcOpeningElement", name=f"Opening {name}")
    register_key(opening, f"opening/{name}")
    opening.PredefinedType = "OPENING"
    representation = builder.get_representation(CONTEXT["body"], [solid])
    ifcopenshell.api.geometry.assign_representation(f, product=opening, representation=representation)
    ifcopenshell.api.geometry.edit_object_placement(f, product=opening, matrix=frame)
    ifcopenshell.api.feature.add_feature(f, feature=opening, element=host)  # re-placed relative to host
    return opening


def create_door_types(f):
    door_types = {}
    for operation_type, type_name in DOOR_TYPES.items():
        door_type = ifcopenshell.api.root.create_entity(
            f, ifc_class="IfcDoorType", name=type_name, predefined_type="DOOR"
        )
        register_key(door_type, f"doortype/{operation_type}")
        door_type.OperationType = operation_type
        door_types[operation_type] = door_type
    return door_types


def create_doors(f, storey, walls, materials):
    door_types = create_door_types(f)
    doors = []
    for name, centre, swing_room, operation_type, width in DOORS:
        host, along = find_host_wall(walls, centre, width)
        # +Y = wall normal pointing into the room the door swings into.
        normal = np.array((-along[1], along[0]))
        (rx0, rx1), (ry0, ry1) = room_rect(swing_room)
        to_room = np.array(((rx0 + rx1) / 2 - centre[0], (ry0 + ry1) / 2 - centre[1]))
        y_axis = normal if np.dot(normal, to_room) > 0 else -normal
        x_axis = np.array((y_axis[1], -y_axis[0]))  # X = Y x Z keeps the frame right-handed
        frame = placement_matrix(centre, (x_axis[0], x_axis[1], 0.0))
        opening = create_opening(f, host, name, frame, width, 0.0, DOOR_HEIGHT)

        # The door body spans local x in [0, width], y in [0, wall thickness]:
        # shift its origin so the body is centred on the opening.
        origin = np.array(centre, dtype=float) - x_axis * width / 2 - y_axis * WALL_THICKNESS / 2
        representation = ifcopenshell.api.geometry.add_door_representation(
            f,
            context=CONTEXT["body"],
            overall_height=DOOR_HEIGHT,
            overall_width=width,
            operation_type=operation_type,
            lining_properties={
                "LiningDepth": WALL_THICKNESS,
                "CasingThickness": 0.0,
                "ThresholdDepth": WALL_THICKNESS,
            },
        )
        door = ifcopenshell.api.root.create_entity(f, ifc_class="IfcDoor", name=name, predefined_type="DOOR")
        register_key(door, f"door/{name}")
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
        if int(name[1:]) % 2 == 1:  # odd-numbered doors repeat the type's OperationType
            door.OperationType = operation_type
        doors.append(door)
    return doors


def create_windows(f, storey, walls, materials):
    xmin, xmax, ymin, ymax = OUTLINE
    building_centre = np.array(((xmin + xmax) / 2, (ymin + ymax) / 2))
    windows = []
    for name, centre in WINDOWS:
        host, along = find_host_wall(walls, centre, WINDOW_WIDTH)
        normal = np.array((-along[1], along[0]))
        y_axis = normal if np.dot(normal, building_centre - np.array(centre)) > 0 else -normal  # +Y inwards
        x_axis = np.array((y_axis[1], -y_axis[0]))
        frame = placement_matrix(centre, (x_axis[0], x_axis[1], 0.0))
        opening = create_opening(f, host, name, frame, WINDOW_WIDTH, WINDOW_SILL, WINDOW_HEIGHT)

        origin = np.array(centre, dtype=float) - x_axis * WINDOW_WIDTH / 2 - y_axis * WINDOW_DEPTH / 2
        matrix = placement_matrix((origin[0], origin[1], WINDOW_SILL), (x_axis[0], x_axis[1], 0.0))
        representation = ifcopenshell.api.geometry.add_window_representation(
            f,
            context=CONTEXT["body"],
            overall_height=WINDOW_HEIGHT,
            overall_width=WINDOW_WIDTH,
            partition_type="SINGLE_PANEL",
            lining_properties={"LiningDepth": WINDOW_DEPTH, "LiningOffset": 0.0},
        )
        window = ifcopenshell.api.root.create_entity(f, ifc_class="IfcWindow", name=name, predefined_type="WINDOW")
        register_key(window, f"window/{name}")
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


def create_furniture(f, storey, materials):
    builder = ShapeBuilder(f)
    sx, sy, sz = FURNITURE_SIZE
    items = []
    for name, room, centre in FURNITURE:
        assert in_rect(centre, room_rect(room)), (name, room)
        solid = extruded_box(builder, -sx / 2, sx / 2, -sy / 2, sy / 2, 0, sz)
        furniture = create_product(
            f, "IfcFurniture", name, f"furniture/{name}", storey, [solid], placement_matrix(centre), materials["Wood"]
        )
        furniture.Description = f"Table in {room}"
        items.append(furniture)
    return items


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


# --------------------------------------------------------------------------
# Main
# --------------------------------------------------------------------------


def build_model(output_path):
    _GUID_KEYS.clear()
    f = ifcopenshell.api.project.create_file(version="IFC4")
    body, storey = create_project(f)
    CONTEXT["body"] = body
    materials = create_materials(f)
    create_spaces(f, storey)
    walls = create_walls(f, storey, materials)
    create_curtain_wall(f, storey, materials)
    create_doors(f, storey, walls, materials)
    create_windows(f, storey, walls, materials)
    create_furniture(f, storey, materials)
    make_deterministic(f)
    set_header(f, output_path)
    return f


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "-o", "--output", default=DEFAULT_OUTPUT, help="output IFC path (default: %(default)s)"
    )
    args = parser.parse_args(argv)
    f = build_model(args.output)
    f.write(args.output)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
