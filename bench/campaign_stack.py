#!/usr/bin/env python3
"""A scan campaign driven by the full simulated stack on a real building (default: Office_A
Level 1, from corridor 121, as tests/integration/office_a.test starts), too slow for make test:
the campaign server, the follower, semantic AMCL and the merger measuring each room's coverage.

The campaign's rooms: the first ``--rooms`` rooms (default 12) of the offline plan over every
room of the storey (planning.campaign_plan, the order the campaign server would take), so the
robot scans a connected stretch of the storey instead of crossing it back and forth. Prints each
room's outcome, measured coverage before and after, viewpoints driven and metres, and the
coverage per metre driven against the merger's coverage of the same rooms after driving only to
their centres (a navigate_to_room goal per room, today's behaviour) on a fresh stack.

    python3 bench/campaign_stack.py [--rooms 12] [--building IFC --storey S --x X --y Y --yaw A]
"""
import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(ROOT, "tools")] + [os.path.join(ROOT, "src", p, "src")
                                                 for p in sorted(os.listdir(os.path.join(ROOT, "src")))]
from scenario import NOW, bench_stack  # noqa: E402

OFFICE_A = os.path.join(os.path.dirname(ROOT), "shared", "data", "ifc", "Office_A_20110811.ifc")


def campaign_rooms(path, storey, start, count):
    """The first ``count`` room ids of the offline plan over every room of ``storey``."""
    from birs_planner import bim
    from birs_planner.grid.rasterize import rasterize
    from birs_planner.planning.campaign_plan import plan_campaign
    b = bim.read(path, cache_dir=bim.default_cache_dir())
    name = b.storey_name(storey)
    plan = plan_campaign(b, rasterize(b, storey=name), {"": start}, NOW, name)
    return [r.room_id for r in plan.rooms[:count]], {r.id: r.label for r in b.rooms}


def coverage(rooms):
    import rospy
    from birs_msgs.srv import GetRoomCoverage
    r = rospy.ServiceProxy("/merger/get_coverage", GetRoomCoverage)(since=rospy.Time(0))
    seen = {c.room_id: c.total for c in r.rooms}
    return {room: seen.get(room, 0.0) for room in rooms}


def run_campaign(args, launch, rooms, labels):
    from actionlib_msgs.msg import GoalStatus
    from birs_msgs.msg import ScanCampaignGoal
    with bench_stack("bench_campaign", launch, args.log_dir) as (stack, _database):
        t0 = time.monotonic()
        state, result = stack.campaign(ScanCampaignGoal(rooms=rooms, storey=args.storey, older_than_days=0),
                                       args.timeout)
        wall = time.monotonic() - t0
    if result is None:
        raise SystemExit("campaign: no result")
    print(f"campaign ({'succeeded' if state == GoalStatus.SUCCEEDED else f'state {state}'}): "
          f"{result.message}; {wall:.0f} s wall")
    print("| room | outcome | coverage before -> after | viewpoints | m | why |")
    print("|---|---|---|---|---|---|")
    for r in result.campaign.rooms:
        print(f"| {r.room} | {r.outcome} | {max(r.coverage_before, 0):.0%} -> {max(r.coverage_after, 0):.0%} | "
              f"{r.viewpoints_driven}/{len(r.viewpoints)} | {r.distance_m:.1f} | {r.reason} |")
    return result


def run_centres(args, launch, rooms, labels):
    """The same rooms driven to their centres (navigate_to_room), the merger's coverage after."""
    with bench_stack("bench_campaign_centres", launch, args.log_dir) as (stack, _database):
        driven = 0.0
        for room in rooms:
            _state, result, _ = stack.drive(room, args.timeout / len(rooms))
            driven += result.distance_m if result is not None else 0.0
        return coverage(rooms), driven


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--building", default=OFFICE_A)
    ap.add_argument("--storey", default="Level 1")
    ap.add_argument("--x", type=float, default=24.37)
    ap.add_argument("--y", type=float, default=-13.46)
    ap.add_argument("--yaw", type=float, default=-1.5708)
    ap.add_argument("--rooms", type=int, default=12)
    ap.add_argument("--timeout", type=float, default=2400.0, help="wall seconds for the campaign")
    ap.add_argument("--real-time-factor", type=float, default=2.0)
    ap.add_argument("--no-centres", action="store_true", help="skip the drive-to-centres comparison")
    ap.add_argument("--log-dir", default=os.path.join(ROOT, "build", "bench_campaign_stack"))
    ap.add_argument("--centres-only", nargs="+", metavar="ROOM_ID",
                    help=argparse.SUPPRESS)  # the comparison's own process: rospy runs one node per process
    args = ap.parse_args()
    launch = [f"building:={args.building}", f"storey:={args.storey}", f"x:={args.x}", f"y:={args.y}",
              f"yaw:={args.yaw}", "anchors:=", f"real_time_factor:={args.real_time_factor}"]
    if args.centres_only:
        seen, driven = run_centres(args, launch, args.centres_only, {})
        print(json.dumps({"coverage": seen, "driven_m": driven}))
        return 0
    if not os.path.exists(args.building):
        print(f"campaign_stack: skipped, no {args.building}")
        return 0
    os.makedirs(args.log_dir, exist_ok=True)
    rooms, labels = campaign_rooms(args.building, args.storey, (args.x, args.y), args.rooms)
    print(f"{os.path.basename(args.building)} {args.storey}: {len(rooms)} rooms: "
          + ", ".join(labels[r] for r in rooms))
    result = run_campaign(args, launch, rooms, labels)
    after = {r.room_id: max(r.coverage_after, 0.0) for r in result.campaign.rooms}
    mean_campaign = sum(after.values()) / len(after)
    print(f"campaign: mean coverage {mean_campaign:.0%}, {result.distance_m:.0f} m driven, "
          f"{mean_campaign * len(after) / max(result.distance_m, 1.0):.4f} rooms' coverage per metre")
    if not args.no_centres:
        argv = [sys.executable, os.path.abspath(__file__), "--building", args.building, "--storey", args.storey,
                "--x", str(args.x), "--y", str(args.y), "--yaw", str(args.yaw), "--timeout", str(args.timeout),
                "--real-time-factor", str(args.real_time_factor), "--log-dir", args.log_dir + "_centres",
                "--centres-only", *rooms]
        os.makedirs(args.log_dir + "_centres", exist_ok=True)
        out = subprocess.run(argv, capture_output=True, text=True, check=True).stdout.strip().splitlines()[-1]
        measured = json.loads(out)
        seen, driven = measured["coverage"], measured["driven_m"]
        mean_centres = sum(seen.values()) / len(seen)
        print(f"centres:  mean coverage {mean_centres:.0%}, {driven:.0f} m driven, "
              f"{mean_centres * len(seen) / max(driven, 1.0):.4f} rooms' coverage per metre")
        print("| room | centres | campaign |")
        print("|---|---|---|")
        for room in rooms:
            print(f"| {labels[room]} | {seen[room]:.0%} | {after.get(room, 0):.0%} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
