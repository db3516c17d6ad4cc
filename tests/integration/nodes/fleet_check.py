#!/usr/bin/env python3
"""rostest: two robots, one shared narrow door, one database (see fleet.test)."""
import json
import math
import threading
import time
import unittest
import urllib.error
import urllib.request

import actionlib
import rospy
import rostest
import yaml
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from std_srvs.srv import Trigger

from birs_msgs.msg import Fleet, NavigateToRoomAction, NavigateToRoomGoal
from birs_msgs.srv import GetBuilding, GetMapChanges, PlanSemanticPath
from birs_planner import bim

GOALS = {"jackal1": "M106", "jackal2": "M103"}  # W -> D04 -> N -> ... for both
SHARED_DOOR = "D04"
#: two Jackal footprints (0.51 x 0.43 m) touch below ~0.43 m between centres side by side
MIN_SEPARATION_M = 0.5


class FleetCheck(unittest.TestCase):
    def test_two_robots_share_a_door(self):
        rospy.init_node("fleet_check")
        database = rospy.get_param("~database")
        with open(rospy.get_param("~obstacles"), encoding="utf-8") as f:
            pallet = yaml.safe_load(f)["obstacles"][0]
        truth = {}
        separation = {"min": math.inf}
        fleet_seen = {"waiting": set(), "holders": set()}

        def on_truth(msg, name):
            truth[name] = (msg.pose.position.x, msg.pose.position.y)
            if len(truth) == 2:
                (ax, ay), (bx, by) = truth.values()
                separation["min"] = min(separation["min"], math.hypot(ax - bx, ay - by))

        def on_fleet(msg):
            for r in msg.robots:
                if r.state == "waiting":
                    fleet_seen["waiting"].add(r.robot)
            for entry in msg.reservations:
                fleet_seen["holders"].add(tuple(entry.split()))
        for name in GOALS:
            rospy.Subscriber(f"/{name}/ground_truth/pose", PoseStamped, on_truth, name, queue_size=5)
        rospy.Subscriber("/birs/fleet", Fleet, on_fleet, queue_size=5)

        clients = {name: actionlib.SimpleActionClient(f"/{name}/navigate_to_room", NavigateToRoomAction)
                   for name in GOALS}
        for name, client in clients.items():
            self.assertTrue(client.wait_for_server(rospy.Duration(180)), f"{name}: no navigate_to_room server")
        for name in GOALS:  # each AMCL localized at its spawn
            pose = rospy.wait_for_message(f"/{name}/amcl_pose", PoseWithCovarianceStamped, timeout=120)
            rospy.loginfo("fleet: %s localized at (%.2f, %.2f)", name, pose.pose.pose.position.x,
                          pose.pose.pose.position.y)
        rospy.wait_for_service("/birs/get_building", timeout=60)
        time.sleep(3.0)  # followers' costmaps and the first statuses

        # both goals at once
        for name, room in GOALS.items():
            clients[name].send_goal(NavigateToRoomGoal(room=room))
        time.sleep(2.0)
        # a third robot is not sent into a room another robot's mission goes to (unless asked)
        plan = rospy.ServiceProxy("/birs/plan_semantic_path", PlanSemanticPath)
        refused = plan(start="W", goal=GOALS["jackal1"], robot="jackal3", start_mission=True)
        self.assertFalse(refused.success, "a second robot was sent into jackal1's mission room")
        self.assertIn("jackal1's mission", refused.message)
        self.assertTrue(plan(start="W", goal=GOALS["jackal1"]).success, "a plan to look at is never refused")
        results = {}

        def wait(name):
            clients[name].wait_for_result(rospy.Duration(360))
            results[name] = (clients[name].get_state(), clients[name].get_result())
        threads = [threading.Thread(target=wait, args=(n,)) for n in GOALS]
        for t in threads:
            t.start()
        for t in threads:
            t.join()

        building = bim.read(database)
        for name, room in GOALS.items():
            state, result = results[name]
            self.assertEqual(state, GoalStatus.SUCCEEDED, f"{name}: {result.message if result else 'no result'}")
            rospy.loginfo("fleet: %s: %s (waited %.1f s, avoided %s)", name, result.message, result.waited_s,
                          list(result.avoided_busy))
            x, y = truth[name]
            self.assertTrue(building.room(room).contains(x, y), f"{name} at ({x:.2f}, {y:.2f}) is not in {room}")
        waited = [n for n in GOALS if results[n][1].waited_s > 0.5]
        avoided = [n for n in GOALS if results[n][1].avoided_busy]
        self.assertTrue(waited or avoided, "neither robot waited for or went around the other")
        # the route via the hazard-free detour weighs far more than w_busy: the second one waits at D04
        self.assertEqual(len(waited), 1, f"exactly one robot should wait for {SHARED_DOOR}: {waited}")
        self.assertIn(waited[0], fleet_seen["waiting"], "/birs/fleet never showed the waiting robot")
        self.assertTrue(any(link == SHARED_DOOR for link, _ in fleet_seen["holders"]),
                        f"/birs/fleet never showed {SHARED_DOOR} reserved: {fleet_seen['holders']}")
        contacts = rospy.get_param("/simulator/contact_steps", {})
        self.assertEqual(contacts, {}, f"the simulator reports robot contacts: {contacts}")
        rospy.loginfo("fleet: closest approach of the two robots %.2f m", separation["min"])
        self.assertGreater(separation["min"], MIN_SEPARATION_M)

        # the pallet both robots saw: one change in the merged map and in the database
        changes = rospy.ServiceProxy("/merger/get_changes", GetMapChanges)().changes
        rospy.ServiceProxy("/merger/commit_changes", Trigger)()
        near = [c for c in changes if math.hypot(c.center.x - pallet["x"], c.center.y - pallet["y"]) < 1.5]
        rospy.loginfo("fleet: changes %s", [(c.kind, round(c.center.x, 2), round(c.center.y, 2)) for c in changes])
        self.assertEqual(len(near), 1, f"the pallet is not exactly one change: {[(c.center.x, c.center.y) for c in near]}")
        stored = rospy.ServiceProxy("/birs/get_building", GetBuilding)().changes
        stored = [c for c in stored if math.hypot(c.center.x - pallet["x"], c.center.y - pallet["y"]) < 1.5]
        self.assertEqual(len(stored), 1, "the database does not hold the pallet once")
        self.assertEqual(sorted(stored[0].seen_by), sorted(GOALS), "the pallet's change does not say both saw it")
        for name in GOALS:  # the robots are no change
            x, y = truth[name]
            self.assertFalse([c for c in changes if math.hypot(c.center.x - x, c.center.y - y) < 0.6],
                             f"{name} itself was registered as a change")

        # each robot's visits and missions, tagged with its name, in the database
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            building = bim.read(database)
            missions = {m.robot: m for m in building.missions}
            if set(missions) >= set(GOALS):
                break
            time.sleep(2.0)
        self.assertEqual(sorted(m.robot for m in building.missions), sorted(GOALS),
                         f"missions: {[(m.robot, m.goal, m.outcome) for m in building.missions]}")
        for name, room in GOALS.items():
            mission = missions[name]
            self.assertEqual((mission.goal, mission.outcome), (room, "succeeded"))
            goal = building.room(room)
            self.assertIn(goal.id, [v.room_id for v in mission.visits])
            self.assertEqual(goal.last_scan_by, name, f"{room}'s last scan is not tagged {name}")

        # the operator page: both robots listed; without a robot it sends the nearest free one
        url = rospy.get_param("/operator_gui/url")
        deadline = time.monotonic() + 15  # the last idle status reaches the page through /birs/fleet (1 Hz)
        while time.monotonic() < deadline:
            status = self.api(url, "GET", "/api/status")
            if all(r["state"] == "idle" for r in status["robots"]):
                break
            time.sleep(0.5)
        self.assertEqual(sorted(r["name"] for r in status["robots"]), sorted(GOALS))
        self.assertTrue(all(r["state"] == "idle" for r in status["robots"]), status["robots"])
        sent = self.api(url, "POST", "/api/navigate", {"room": "N"})
        # from M103 through D12 to N's centre is shorter than from M106 through D15
        self.assertEqual(sent["robot"], "jackal2", sent)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            robots = {r["name"]: r for r in self.api(url, "GET", "/api/status")["robots"]}
            if robots["jackal2"]["state"] == "driving":
                break
            time.sleep(0.5)
        self.assertEqual(robots["jackal2"]["state"], "driving", robots["jackal2"])
        self.assertEqual(robots["jackal1"]["state"], "idle")
        self.api(url, "POST", "/api/cancel", {"robot": "jackal2"})
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and robots["jackal2"]["state"] != "idle":
            time.sleep(0.5)
            robots = {r["name"]: r for r in self.api(url, "GET", "/api/status")["robots"]}
        self.assertEqual(robots["jackal2"]["state"], "idle", "the page's cancel did not stop jackal2")

        if rospy.get_param("~swap", False):  # head-on: each to the other's room, both via N's centre
            for name in GOALS:
                other = next(n for n in GOALS if n != name)
                clients[name].send_goal(NavigateToRoomGoal(room=GOALS[other]))
            for name in GOALS:
                clients[name].wait_for_result(rospy.Duration(300))
                result = clients[name].get_result()
                rospy.loginfo("fleet: swap %s: %s", name, result.message if result else "no result")
                self.assertEqual(clients[name].get_state(), GoalStatus.SUCCEEDED, f"swap {name}")
            self.assertEqual(rospy.get_param("/simulator/contact_steps", {}), {}, "contacts in the swap")
            rospy.loginfo("fleet: closest approach with the swap %.2f m", separation["min"])
            self.assertGreater(separation["min"], MIN_SEPARATION_M, "the robots came too close passing each other")


    def api(self, url, method, path, body=None):
        req = urllib.request.Request(url.rstrip("/") + path, method=method,
                                     data=json.dumps(body).encode() if body is not None else None,
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=10) as resp:
                return json.loads(resp.read())
        except urllib.error.HTTPError as err:
            self.fail(f"{method} {path}: {err.code} {err.read().decode(errors='replace')}")


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "fleet_check", FleetCheck)
