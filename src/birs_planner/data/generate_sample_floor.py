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

Walls, doors, openings, curtain wall and the determinism rules are those of ``ifc_floor.py``
(beside this file), which writes the plan below: 18 doors, 6 windows, 4 tables, one curtain
wall (the north facade y=30, x in [4, 56], "Glass"; the pieces x in [0, 4] and [56, 64] stay
concrete). Every door has an IfcDoorType carrying the OperationType; the occurrence repeats it
only on odd-numbered doors, so readers must fall back to the type. Spaces carry ``Pset_BIRS``
(reference date 2026-12-01) and some carry ``Qto_SpaceBaseQuantities``.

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
)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "-o", "--output", default=DEFAULT_OUTPUT, help="output IFC path (default: %(default)s)"
    )
    args = parser.parse_args(argv)
    f = ifc_floor.build_model(PLAN, args.output)
    f.write(args.output)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
