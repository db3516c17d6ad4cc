#!/usr/bin/env python3
"""Two robots on a real building: Office A's Level 1, whose doors are all 0.9 m (one robot at a
time), with semantic AMCL (launch/fleet.launch, launch/fleet/fleet_office_a.yaml).

1. same door, opposite directions: jackal1 (corridor 121) is sent into room 115 while jackal2
   (in 115) is sent out to 121, at once, through the one door of 115;
2. a swap along corridor 121: jackal2 first drives to room 136 (west along the corridor), then
   jackal1 (in 115) and jackal2 (in 136) swap rooms at once, passing each other in the corridor.

Per drive: the outcome, the time, the wait for a passage, whether it went around; over each
scenario the closest approach of the two robots (ground truth), the simulator's contacts, and
each robot's AMCL error; at the end the missions the database holds, per robot. Exits 1 when a
robot does not arrive, the robots touch, or a mission is missing or not tagged with its robot.

    tools/with_ros.sh python3 bench/fleet_office_a.py [--real-time-factor 1.0] [--log-dir DIR]
"""
import argparse
import math
import os
import sys
import tempfile
import threading
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from scenario import launch_stack, stop_stack, wait_for_launch  # noqa: E402

OFFICE_A = os.path.join(ROOT, "..", "shared", "data", "ifc", "Office_A_20110811.ifc")
FLEET = os.path.join(ROOT, "launch", "fleet", "fleet_office_a.yaml")
ROBOTS = ("jackal1", "jackal2")
MIN_SEPARATION_M = 0.5  # two Jackal footprints (0.51 x 0.43 m) touch below ~0.43 m


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--real-time-factor", type=float, default=1.0)
    parser.add_argument("--log-dir", default="", help="where roslaunch's log goes (default: a temp dir)")
    args = parser.parse_args()
    if not os.path.isfile(OFFICE_A):
        print(f"fleet_office_a: SKIPPED, shared data not available: {OFFICE_A}")
        return 0
    work = tempfile.mkdtemp(prefix="fleet_office_a_")
    os.environ["ROS_HOME"] = work
    database = os.path.join(work, "site.birs.xml")
    log_path = os.path.join(args.log_dir or work, "roslaunch.log")
    with open(log_path, "w") as log:
        launch = launch_stack([f"building:={OFFICE_A}", f"fleet:={FLEET}", "robots:=2", f"database:={database}",
                               "reset_database:=true", "now:=2026-12-01", "anchors:=", "locator:=false",
                               f"real_time_factor:={args.real_time_factor}"], log, launch_file="fleet.launch")
        try:
            wait_for_launch(launch, "fleet_office_a", log_path, timeout=180)
            return run(database)
        finally:
            stop_stack(launch)
            print(f"(roslaunch log: {log_path})")


def run(database):
    import actionlib
    import rospy
    from actionlib_msgs.msg import GoalStatus
    from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
    from birs_msgs.msg import NavigateToRoomAction, NavigateToRoomGoal
    from birs_msgs.srv import GetBuilding
    from birs_planner import bim
    from birs_planner.ros import convert as rc
    rospy.init_node("fleet_office_a", disable_signals=True)
    truth, estimate, errors = {}, {}, {name: [] for name in ROBOTS}
    watch = {"min": math.inf}
    lock = threading.Lock()

    def on_truth(msg, name):
        with lock:
            truth[name] = rc.pose_to_xyyaw(msg.pose)[:2]
            if len(truth) == 2:
                (ax, ay), (bx, by) = truth.values()
                watch["min"] = min(watch["min"], math.hypot(ax - bx, ay - by))

    def on_estimate(msg, name):
        with lock:
            if name in truth:
                x, y, _ = rc.pose_to_xyyaw(msg.pose.pose)
                errors[name].append(math.hypot(x - truth[name][0], y - truth[name][1]))
    for name in ROBOTS:
        rospy.Subscriber(f"/{name}/ground_truth/pose", PoseStamped, on_truth, name, queue_size=5)
        rospy.Subscriber(f"/{name}/amcl_pose", PoseWithCovarianceStamped, on_estimate, name, queue_size=5)
    clients = {name: actionlib.SimpleActionClient(f"/{name}/navigate_to_room", NavigateToRoomAction) for name in ROBOTS}
    started = time.monotonic()
    for name, client in clients.items():
        if not client.wait_for_server(rospy.Duration(300)):
            print(f"fleet_office_a: {name}: no navigate_to_room server")
            return 1
        rospy.wait_for_message(f"/{name}/amcl_pose", PoseWithCovarianceStamped, timeout=300)
    rospy.wait_for_service("/birs/get_building", timeout=120)
    building, storey = rc.building_from_get_building(rospy.ServiceProxy("/birs/get_building", GetBuilding)())
    print(f"fleet_office_a: stack ready in {time.monotonic() - started:.0f} s (storey {storey})")
    time.sleep(3.0)  # the followers' costmaps and first statuses
    failures = []

    def room_of(name):
        with lock:
            x, y = truth[name]
        room = building.room_at(x, y, storey)
        return room.name if room is not None else None

    def drive_at_once(label, goals):
        with lock:
            watch["min"] = math.inf
            for name in ROBOTS:
                errors[name].clear()
        t0 = rospy.get_time()
        results = {}

        def wait(name):
            clients[name].wait_for_result(rospy.Duration(600))
            results[name] = (clients[name].get_state(), clients[name].get_result(), rospy.get_time() - t0)
        for name, room in goals.items():
            clients[name].send_goal(NavigateToRoomGoal(room=room))
        threads = [threading.Thread(target=wait, args=(n,)) for n in goals]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        print(f"\n== {label}")
        for name, room in goals.items():
            state, result, took = results[name]
            where = room_of(name)
            ok = state == GoalStatus.SUCCEEDED and where == room
            with lock:
                errs = list(errors[name])
            error = f"AMCL error mean {sum(errs) / len(errs):.3f} m, max {max(errs):.3f} m" if errs else "no AMCL pose"
            print(f"  {name} -> {room}: {'arrived' if ok else 'FAILED'} in {took:.0f} s sim"
                  f" (state {state}, now in {where}); waited {result.waited_s if result else 0:.0f} s for passages,"
                  f" went around {list(result.avoided_busy) if result else []}; {error}; "
                  f"{result.message if result else 'no result'}")
            if not ok:
                failures.append(f"{label}: {name} did not arrive in {room}")
        contacts = rospy.get_param("/simulator/contact_steps", {})
        print(f"  closest approach {watch['min']:.2f} m; simulator contacts {contacts or 'none'}")
        if contacts or watch["min"] <= MIN_SEPARATION_M:
            failures.append(f"{label}: the robots touched (closest {watch['min']:.2f} m, contacts {contacts})")
        return results

    drive_at_once("1. the door of 115, both ways at once", {"jackal1": "115", "jackal2": "121"})
    drive_at_once("2a. jackal2 to 136 (setting up the swap)", {"jackal2": "136"})
    drive_at_once("2b. swap of rooms along corridor 121", {"jackal1": "136", "jackal2": "115"})
    deadline = time.monotonic() + 30
    expected = 5
    stored = bim.read(database)
    while len(stored.missions) < expected and time.monotonic() < deadline:
        time.sleep(0.5)
        stored = bim.read(database)
    print("\n== missions in the database")
    for m in stored.missions:
        print(f"  {m.robot or '(none)'}: {m.kind} to {m.goal}: {m.outcome}, {m.distance_m:.1f} m")
    by_robot = {name: [(m.goal, m.outcome) for m in stored.missions if m.robot == name] for name in ROBOTS}
    want = {"jackal1": [("115", "succeeded"), ("136", "succeeded")],
            "jackal2": [("121", "succeeded"), ("136", "succeeded"), ("115", "succeeded")]}
    if by_robot != want:
        failures.append(f"missions per robot {by_robot}, expected {want}")
    print("\n" + ("fleet_office_a: OK" if not failures else "fleet_office_a: FAILED\n  " + "\n  ".join(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
