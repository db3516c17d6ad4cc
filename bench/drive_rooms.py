#!/usr/bin/env python3
"""Drive the simulated Jackal through a list of rooms of any building, with the full stack.

For trying the stack on a real IFC as a user would: the robot starts at the centre of START on
the active storey, is sent to each GOAL in turn (NavigateToRoom) with semantic AMCL, and the
run prints per leg the planned rooms, the outcome and AMCL's error against the simulator's
ground truth (mean, max, when and where); then the map changes the merger found (none is
expected: the simulator's world is the BIM itself) and the rooms the database marks scanned,
with their storeys. Exits 1 when a leg fails.

    bash tools/with_ros.sh python3 bench/drive_rooms.py ../shared/data/ifc/duplex.ifc A101 A103 A102 A104
"""
import argparse
import os
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("building", help="IFC file or BIRS database")
    p.add_argument("start", help="room (name, label or id) the robot starts in")
    p.add_argument("goals", nargs="+", help="rooms to drive to, in order")
    p.add_argument("--timeout", type=float, default=300.0, help="seconds per leg (sim time)")
    p.add_argument("--out", default=os.path.join(ROOT, "out", "drive_rooms"), help="directory for roslaunch.log")
    args = p.parse_args()
    from actionlib_msgs.msg import GoalStatus
    from birs_planner import bim
    from scenario import bench_stack
    try:
        building = bim.read(args.building)
    except (bim.BuildingError, OSError) as exc:
        print(f"drive_rooms: {exc}", file=sys.stderr)
        return 2
    storey = building.storey_name()
    start = next((r for r in building.rooms if r.storey == storey
                  and args.start in (r.id, r.name, r.label, r.long_name)), None)
    if start is None:
        print(f"drive_rooms: no room {args.start!r} on the active storey {storey}", file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    x, y = start.center
    print(f"{os.path.basename(args.building)}: storey {storey}, starting in {start.name} at ({x:.2f}, {y:.2f})")
    failed, here = 0, args.start
    with bench_stack("drive_rooms", [f"building:={os.path.abspath(args.building)}", f"x:={x}", f"y:={y}",
                                     "anchors:="], args.out) as (stack, database):
        for goal in args.goals:
            plan = stack.plan(here, goal)
            rooms = [s.name for s in plan.semantic_path if s.kind == s.ROOM]
            print(f"{here} -> {goal}: plan {'ok' if plan.success else 'FAILED'}: {plan.message} {rooms}")
            state, result, samples = stack.drive(goal, args.timeout)
            ok = result is not None and state == GoalStatus.SUCCEEDED
            failed += not ok
            print(f"   drive {'ok' if ok else 'FAILED'}: {result.message if result else 'no result'}; "
                  f"AMCL {stack.localization_stats(samples)}")
            here = goal
        changes = stack.changes(commit=False)
        print(f"map changes: {len(changes)}" + "".join(
            f"\n   {'new obstacle' if c.kind == c.NEW_OBSTACLE else 'missing element'} at ({c.center.x:.2f}, {c.center.y:.2f}) {c.size.x:.2f} x {c.size.y:.2f} m" for c in changes))
        scanned = sorted((r.storey, r.name) for r in bim.read(database).rooms if r.last_scan)
        print("rooms marked scanned: " + ", ".join(f"{name} ({s})" for s, name in scanned))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
