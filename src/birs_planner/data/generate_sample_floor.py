#!/usr/bin/env python3
"""Generate ``sample_floor.ifc``, the two-storey sample building used by birs_planner.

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
            furniture, the lift "ASCENSEUR A1" (contained)
          IfcBuildingStorey "Niveau 1" (elevation 3.5; x, y as on Niveau 0)
            3 IfcSpace (aggregated), walls, doors (contained)

Niveau 0 is the storey with the most rooms: the stack's default storey. Niveau 1 covers the
east half of it; the lift joins corridor E (Niveau 0) and landing E1 (Niveau 1) at (61.5, 15).

Niveau 0, plan view (x east, y north, metres; floor outline [0, 64] x [0, 30])::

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
     M104/M105 at x=46; the lift's car, 1.6 m x 1.6 m, stands in E at (61.5, 15))

Niveau 1, plan view (outline [32, 64] x [0, 30], above the part x >= 32 of Niveau 0;
every wall concrete)::

    y=30 +-----------------------+--------+
         |                       |        |
         |   P101 PLATEAU NORD   D101     |
         |                       | (y=23) |
    y=16 +----------D103---------+   E1   |
         |          (x=44)       | PALIER |
         |   P102 PLATEAU SUD    D102 EST |
         |                       | (y=8)  |
    y=0  +-----------------------+--------+
         x=32                    56       64
    (D101 swings into P101, D102 and D103 into P102; the lift in E1 at (61.5, 15))

Walls, doors, openings, curtain wall, lift and the determinism rules are those of
``ifc_floor.py`` (beside this file), which writes the tables below. Niveau 0: 18 doors,
6 windows, 4 tables, one curtain wall (the north facade y=30, x in [4, 56], "Glass"; the pieces
x in [0, 4] and [56, 64] stay concrete). Niveau 1: 3 doors, of Niveau 0's door types. The lift is
one IfcTransportElement (ELEVATOR) contained in Niveau 0, its car from the floor of Niveau 0
(z = 0) to the ceiling of Niveau 1 (z = 6.5). Every door has an IfcDoorType carrying the
OperationType; the occurrence repeats it only on odd-numbered doors of its storey, so readers
must fall back to the type. Spaces carry ``Pset_BIRS`` (reference date 2026-12-01) and some of
Niveau 0's carry ``Qto_SpaceBaseQuantities``. Niveau 0 is written first and Niveau 1's keys are
prefixed with its name, so Niveau 0's GlobalIds and geometry are those of the one-storey sample
that came before.

Usage::

    python3 generate_sample_floor.py [-o path/to/sample_floor.ifc]
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ifc_floor  # noqa: E402  (beside this file)

# --------------------------------------------------------------------------
# Data tables
# --------------------------------------------------------------------------

DEFAULT_OUTPUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "sample_floor.ifc")

OUTLINE = (0.0, 64.0, 0.0, 30.0)  # xmin, xmax, ymin, ymax of the floor [m]

# Curtain wall on the north facade: the part of y=30 spanned by corridor N.
CURTAIN_WALL_Y = 30.0
CURTAIN_WALL_X = (4.0, 56.0)  # replaced by the curtain wall (no IfcWall there)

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

# Name, centre on the facade line (x, y)
WINDOWS = [
    ("WIN01", (10, 0)),
    ("WIN02", (24, 0)),
    ("WIN03", (38, 0)),
    ("WIN04", (50, 0)),
    ("WIN05", (60, 0)),
    ("WIN06", (60, 30)),
]

# Name, room, centre (x, y)
FURNITURE = [
    ("TABLE01", "M103", (20, 15)),
    ("TABLE02", "M103", (28, 20)),
    ("TABLE03", "M101", (9, 12)),
    ("TABLE04", "M106", (45, 21)),
]

# The lift: name, centre (x, y), car size (along x, along y), z bottom, z top. Its car spans
# both storeys (Niveau 1's ceiling = its elevation + the storey height) at a spot of corridor E
# and of landing E1 with nothing else standing there.
ELEVATION_1 = 3.5  # Niveau 1's floor [m]; Niveau 0's walls are ifc_floor.STOREY_HEIGHT = 3.0 m high
LIFT = ("ASCENSEUR A1", (61.5, 15.0), (1.6, 1.6), 0.0, ELEVATION_1 + ifc_floor.STOREY_HEIGHT)

PLAN = ifc_floor.FloorPlan(
    project="BIRS Sample Project",
    building="BIRS Sample Building",
    storey="Niveau 0",
    outline=OUTLINE,
    rooms=ROOMS,
    corridors=CORRIDORS,
    site_status=SITE_STATUS,
    rooms_with_qto=ROOMS_WITH_QTO,
    doors=DOORS,
    door_types=DOOR_TYPES,
    windows=WINDOWS,
    furniture=FURNITURE,
    curtain_walls=[("Curtain wall north", "curtainwall/north", "y", CURTAIN_WALL_Y, *CURTAIN_WALL_X, True)],
    lifts=[LIFT],
)

# --------------------------------------------------------------------------
# Niveau 1
# --------------------------------------------------------------------------

OUTLINE_1 = (32.0, 64.0, 0.0, 30.0)

ROOMS_1 = [
    ("E1", "PALIER EST", (56, 64), (0, 30)),
    ("P101", "PLATEAU NORD", (32, 56), (16, 30)),
    ("P102", "PLATEAU SUD", (32, 56), (0, 16)),
]

SITE_STATUS_1 = {
    "E1": ("2026-11-20", "none", ""),
    "P101": ("2026-11-05", "none", ""),
    "P102": (None, "low", "Faux-plafond"),
}

DOORS_1 = [
    ("D101", (56, 23), "P101", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D102", (56, 8), "P102", "SINGLE_SWING_LEFT", DOOR_WIDTH),
    ("D103", (44, 16), "P102", "SINGLE_SWING_LEFT", DOOR_WIDTH),
]

PLAN_1 = ifc_floor.FloorPlan(
    project=PLAN.project,
    building=PLAN.building,
    storey="Niveau 1",
    elevation=ELEVATION_1,
    outline=OUTLINE_1,
    rooms=ROOMS_1,
    corridors={"E1"},
    site_status=SITE_STATUS_1,
    doors=DOORS_1,  # of Niveau 0's door types, the building's
    wall_material="Concrete",
)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "-o", "--output", default=DEFAULT_OUTPUT, help="output IFC path (default: %(default)s)"
    )
    args = parser.parse_args(argv)
    f = ifc_floor.build_model(PLAN, args.output, upper_storeys=[PLAN_1])
    f.write(args.output)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
