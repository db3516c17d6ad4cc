#!/usr/bin/env python3
"""Generate a large one-storey office floor as byte-reproducible IFC4 (issue 19's test building).

The default floor is 200 m x 150 m with 469 rooms: a grid of ``--blocks-x`` x ``--blocks-y``
office blocks between 3 m corridors, every corridor of the grid a room of its own, the corridor
junctions open (no wall: "open boundary" passages). Each block has a row of offices along its
south and its north corridor, each with a door to it, and two open-plan areas in its middle,
reached from the corridors west and east of the block and joined to each other by an unfilled
opening (even blocks) or by a boundary without any wall (odd blocks). The centre block is a
glass atrium: curtain walls north and south, doors west and east. The south facade of the
perimeter corridor is a glass curtain wall over its middle; entrances are on the west and east
facades. Doors of every kind: single swing left and right, double swing, double-acting, sliding
left and right, double sliding, folding, revolving. Tables stand in the open-plan areas.

Site knowledge (``Pset_BIRS``: last scan date, hazard level and activity) is drawn from a
seeded generator, so every run writes the same bytes. The default floor is 3.5 MB of IFC and
takes about 15 s to write: tests make it at test time rather than commit it.

    python3 generate_large_floor.py -o large_floor.ifc [--blocks-x 5 --blocks-y 5]
                                    [--width 200 --depth 150] [--offices 8]
"""
import argparse
import datetime
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ifc_floor  # noqa: E402  (beside this file)

CORRIDOR = 3.0  # corridor width [m]
OFFICE_DEPTH = 6.0  # [m]
OFFICE_DOOR = 1.0  # [m]
REFERENCE_DATE = datetime.date(2026, 12, 1)

DOOR_TYPES = {
    "SINGLE_SWING_LEFT": "Door single swing left 1000",
    "SINGLE_SWING_RIGHT": "Door single swing right 1000",
    "DOUBLE_DOOR_SINGLE_SWING": "Door double 1800",
    "DOUBLE_DOOR_DOUBLE_SWING": "Door double-acting 1800",
    "SLIDING_TO_LEFT": "Door sliding left 2000",
    "SLIDING_TO_RIGHT": "Door sliding right 2000",
    "DOUBLE_DOOR_SLIDING": "Door double sliding 2400",
    "FOLDING_TO_LEFT": "Door folding 1600",
    "REVOLVING": "Door revolving 2000",
}
DOOR_WIDTHS = {op: float(name.rsplit(" ", 1)[1]) / 1000 for op, name in DOOR_TYPES.items()}
HAZARDS = (("none", ""), ("low", "Drywall installation"), ("low", "Ceiling grid installation"),
           ("high", "Concrete slab pouring"), ("high", "Overhead welding"))


def _r(v):
    """Coordinates on a 1 mm grid: equal edges of neighbouring rooms compare equal."""
    return round(float(v), 3)


def large_floor_plan(blocks_x=5, blocks_y=5, width=200.0, depth=150.0, offices=8, seed=0):
    """The FloorPlan of the floor described in the module docstring."""
    if blocks_x < 1 or blocks_y < 1 or offices < 2:
        raise ValueError("need at least 1 x 1 blocks and 2 offices per row")
    block_w = (width - (blocks_x + 1) * CORRIDOR) / blocks_x
    block_h = (depth - (blocks_y + 1) * CORRIDOR) / blocks_y
    if block_w / offices < 2.5 or block_h < 2 * OFFICE_DEPTH + 4.0:
        raise ValueError(f"blocks of {block_w:.1f} x {block_h:.1f} m are too small for {offices} offices a row")
    xs = [_r(k * (block_w + CORRIDOR)) for k in range(blocks_x + 1)]  # west edge of each N-S corridor
    ys = [_r(j * (block_h + CORRIDOR)) for j in range(blocks_y + 1)]  # south edge of each E-W corridor
    atrium = (blocks_x // 2, blocks_y // 2)
    rooms, corridors, doors, openings, open_boundaries, furniture = [], set(), [], [], [], []

    def door(centre, room, op):
        doors.append((f"D{len(doors) + 1:04d}", (_r(centre[0]), _r(centre[1])), room, op, DOOR_WIDTHS[op]))

    for j, y in enumerate(ys):  # E-W corridors, the whole width
        code = f"H{j}"
        rooms.append((code, f"CORRIDOR H{j}", (0.0, _r(width)), (y, _r(y + CORRIDOR))))
        corridors.add(code)
    for k, x in enumerate(xs):  # N-S corridors, between the E-W ones; their ends are open
        for j in range(blocks_y):
            code = f"V{k}{j}"
            y0, y1 = _r(ys[j] + CORRIDOR), ys[j + 1]
            rooms.append((code, f"CORRIDOR V{k}{j}", (x, _r(x + CORRIDOR)), (y0, y1)))
            corridors.add(code)
            open_boundaries += [("y", y0, x, _r(x + CORRIDOR)), ("y", y1, x, _r(x + CORRIDOR))]
    curtain_walls = [("Curtain wall south", "curtainwall/south", "y", 0.0, _r(width * 0.2), _r(width * 0.8), True)]
    for k in range(blocks_x):
        for j in range(blocks_y):
            bx0, bx1 = _r(xs[k] + CORRIDOR), xs[k + 1]
            by0, by1 = _r(ys[j] + CORRIDOR), ys[j + 1]
            mid_y = _r((by0 + by1) / 2)
            if (k, j) == atrium:
                rooms.append(("ATRIUM", "ATRIUM", (bx0, bx1), (by0, by1)))
                curtain_walls += [("Curtain wall atrium south", "curtainwall/atrium-south", "y", by0, bx0, bx1, False),
                                  ("Curtain wall atrium north", "curtainwall/atrium-north", "y", by1, bx0, bx1, False)]
                door((bx0, mid_y), "ATRIUM", "DOUBLE_DOOR_DOUBLE_SWING")
                door((bx1, mid_y), "ATRIUM", "REVOLVING")
                for i, (fx, fy) in enumerate(((0.3, 0.3), (0.7, 0.3), (0.3, 0.7), (0.7, 0.7))):
                    furniture.append((f"T-ATRIUM-{i + 1}", "ATRIUM", (_r(bx0 + fx * (bx1 - bx0)), _r(by0 + fy * (by1 - by0)))))
                continue
            block = f"B{k}{j}"
            office_w = (bx1 - bx0) / offices
            for row, (oy0, oy1, door_y) in enumerate(((by0, _r(by0 + OFFICE_DEPTH), by0),
                                                      (_r(by1 - OFFICE_DEPTH), by1, by1))):
                for i in range(offices):
                    code = f"{block}-{'SN'[row]}{i + 1}"
                    ox0, ox1 = _r(bx0 + i * office_w), _r(bx0 + (i + 1) * office_w)
                    rooms.append((code, "OFFICE", (ox0, ox1), (oy0, oy1)))
                    op = ("SINGLE_SWING_LEFT", "SINGLE_SWING_RIGHT", "FOLDING_TO_LEFT")[(i + row) % 3] \
                        if (i + row) % 7 else "SLIDING_TO_RIGHT"
                    door(((ox0 + ox1) / 2, door_y), code, op)
            cy0, cy1 = _r(by0 + OFFICE_DEPTH), _r(by1 - OFFICE_DEPTH)
            cx = _r((bx0 + bx1) / 2)
            west, east = f"{block}-W", f"{block}-E"
            rooms += [(west, "OPEN PLAN WEST", (bx0, cx), (cy0, cy1)), (east, "OPEN PLAN EAST", (cx, bx1), (cy0, cy1))]
            door((bx0, mid_y), west, "DOUBLE_DOOR_SINGLE_SWING")
            door((bx1, mid_y), east, "SLIDING_TO_LEFT")
            if (k + j) % 2 == 0:
                openings.append((f"P-{block}", (cx, mid_y), 2.0))
            else:
                open_boundaries.append(("x", cx, cy0, cy1))
            for side, (x0, x1) in ((west, (bx0, cx)), (east, (cx, bx1))):
                furniture += [(f"T-{side}-{i + 1}", side, (_r(x0 + fx * (x1 - x0)), mid_y)) for i, fx in enumerate((0.3, 0.7))]
    # entrances from outside into the E-W corridors
    door((0.0, _r(ys[blocks_y // 2] + CORRIDOR / 2)), f"H{blocks_y // 2}", "DOUBLE_DOOR_SLIDING")
    door((_r(width), _r(ys[(blocks_y + 1) // 2] + CORRIDOR / 2)), f"H{(blocks_y + 1) // 2}", "SINGLE_SWING_RIGHT")
    windows = [(f"WIN{i + 1:02d}", (_r(x), _r(depth))) for i, x in enumerate(np.arange(10.0, width - 5.0, 20.0))]

    rng = np.random.default_rng(seed)
    site_status = {}
    for code, *_ in rooms:
        scanned = rng.random() < 0.8
        days = int(rng.integers(1, 90))
        hazard, activity = HAZARDS[int(rng.choice(len(HAZARDS), p=(0.8, 0.06, 0.06, 0.04, 0.04)))]
        site_status[code] = ((REFERENCE_DATE - datetime.timedelta(days=days)).isoformat() if scanned else None,
                             hazard, activity)
    return ifc_floor.FloorPlan(
        project="BIRS Large Floor Project", building="BIRS Large Floor", storey="Level 0",
        outline=(0.0, _r(width), 0.0, _r(depth)), rooms=rooms, corridors=corridors, site_status=site_status,
        rooms_with_qto={code for code, long_name, *_ in rooms if long_name.startswith("OPEN PLAN")},
        doors=doors, door_types=DOOR_TYPES, windows=windows, furniture=furniture, curtain_walls=curtain_walls,
        open_boundaries=open_boundaries, openings=openings)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-o", "--output", required=True, help="output IFC path")
    parser.add_argument("--blocks-x", type=int, default=5, help="office blocks west to east (default 5)")
    parser.add_argument("--blocks-y", type=int, default=5, help="office blocks south to north (default 5)")
    parser.add_argument("--width", type=float, default=200.0, help="floor size west to east, m (default 200)")
    parser.add_argument("--depth", type=float, default=150.0, help="floor size south to north, m (default 150)")
    parser.add_argument("--offices", type=int, default=8, help="offices per row of a block (default 8)")
    args = parser.parse_args(argv)
    try:
        plan = large_floor_plan(args.blocks_x, args.blocks_y, args.width, args.depth, args.offices)
    except ValueError as exc:
        print(f"generate_large_floor: {exc}", file=sys.stderr)
        return 2
    t0 = time.monotonic()
    f = ifc_floor.build_model(plan, args.output,
                              progress=lambda text: print(f"  {time.monotonic() - t0:5.1f} s  {text}", flush=True))
    f.write(args.output)
    print(f"wrote {args.output}: {len(plan.rooms)} rooms, {len(plan.doors)} doors, {len(plan.openings)} unfilled "
          f"openings, {len(plan.open_boundaries)} wall-less boundaries ({time.monotonic() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
