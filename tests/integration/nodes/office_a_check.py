#!/usr/bin/env python3
"""rostest (office_a.test): semantic navigation on a real IFC building, on Level 1, then to Level 2
through its lift (issue 37) and carried back."""
import os
import sys
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "tools"))
from scenario import StackClient, node_rss_mib  # noqa: E402
from navigate_cli import navigate_in_new_process  # noqa: E402

from birs_msgs.srv import GetBuilding  # noqa: E402
from birs_planner import bim
from birs_planner.ros import convert as rc  # noqa: E402

#: Behind door M_Single-Flush ...184835 from corridor 121.
ROOM_BEHIND_A_DOOR = "115"
#: Issue 19: RSS of the nodes on Office_A when the issue was filed (MB = 10^6 bytes; the master
#: and roslaunch, 109 MB then, are not nodes and are left out here); the stack must hold half.
ISSUE_19_NODE_RSS_MB = {"map_server": 257, "simulator": 258, "planner_server": 240, "amcl": 140,
                        "waypoint_follower": 133, "merger": 117, "locator": 98}
#: Nodes added since (MiB): what each may hold on Office_A. The campaign server (issue 36) is a
#: rospy node with tf and actionlib, 52 MiB before any BIRS code; it holds no map.
NEW_NODE_RSS_MIB = {"campaign_server": 64}


class OfficeALevel1(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("office_a_check")
        cls.database = rospy.get_param("~database")
        cls.stack = StackClient()
        cls.stack.wait_ready(240)
        response = rospy.ServiceProxy("/birs/get_building", GetBuilding)()
        cls.building, cls.storey = rc.building_from_get_building(response)

    def truth_room(self, storey=None):
        truth = rospy.wait_for_message("/ground_truth/pose", PoseStamped, timeout=10)
        x, y, _ = rc.pose_to_xyyaw(truth.pose)
        room = self.building.room_at(x, y, storey or self.storey)
        return (room.name if room is not None else None), (x, y)

    def drive(self, goal, storey=None):
        state, result, samples = self.stack.drive(goal, 300)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message if result else "no result")
        name, (x, y) = self.truth_room(storey)
        self.assertEqual(name, goal, f"robot at ({x:.2f}, {y:.2f}) is in {name}, not {goal}")
        stats = self.stack.localization_stats(samples)
        rospy.loginfo("office_a: to %s: %s; rooms crossed %s", goal, stats, result.rooms_crossed)
        self.assertLess(stats["mean_error_m"], 0.3, f"AMCL lost the robot: {stats}")
        self.samples = samples
        return result

    def test_1_active_storey_is_level_1_and_the_robot_is_in_corridor_121(self):
        self.assertEqual(self.storey, "Level 1")
        self.assertEqual(self.truth_room()[0], "121")
        self.assertTrue(self.building.passages, "GetBuilding carries the door-less passages")

    def test_2_plan_to_entry_needs_open_passages_and_stays_indoors(self):
        route = self.stack.plan("121", "101")
        self.assertTrue(route.success, route.message)
        self.assertEqual(route.storey, "Level 1")
        kinds = [s.kind for s in route.semantic_path]
        self.assertIn(route.semantic_path[0].PASSAGE, kinds)
        self.assertNotIn(bim.OUTSIDE, [s.id for s in route.semantic_path])

    def test_3_a_plan_to_level_2_rides_the_revit_lift(self):
        route = self.stack.plan("121", "203")
        self.assertTrue(route.success, route.message)
        self.assertEqual(list(route.storeys), ["Level 1", "Level 2"])
        self.assertIn("from Level 1 to Level 2", route.message)
        lift = next(s for s in route.semantic_path if s.kind == s.LIFT)
        self.assertIn("M_Elevator-Hydraulic", lift.name)

    def test_4_drive_into_entry_then_back_behind_a_door(self):
        there = self.drive("101")
        crossed = {self.building.room_by_id(r).name for r in there.rooms_crossed}
        self.assertTrue({"121", "142", "141", "101"} <= crossed, crossed)
        back = self.drive(ROOM_BEHIND_A_DOOR)
        self.assertIn(self.building.room(ROOM_BEHIND_A_DOOR).id, back.rooms_crossed)
        stored = bim.read(self.database)
        scanned_above = [r.name for r in stored.rooms if r.storey != "Level 1" and r.last_scan is not None]
        self.assertEqual(scanned_above, [], "a drive on Level 1 marked rooms of another storey scanned")
        self.assertIsNotNone(stored.room("101").last_scan)
        self.assert_missions_have_coverage([there, back])

    def assert_missions_have_coverage(self, results, timeout=30.0):
        """Issue 20 on a real building: each drive is a mission in the database whose visits include
        every room it crossed (open passages too), each seen by the lidar during it."""
        import time
        deadline = time.time() + timeout
        stored = bim.read(self.database)
        while len(stored.missions) < len(results) and time.time() < deadline:
            time.sleep(0.5)
            stored = bim.read(self.database)
        self.assertEqual([(m.kind, m.outcome) for m in stored.missions], [("navigate", "succeeded")] * len(results))
        for mission, result in zip(stored.missions, results):
            coverage = {c.room_id: c.mission for c in mission.coverage}
            visited = {v.room_id for v in mission.visits}
            for rid in result.rooms_crossed:
                name = self.building.room_by_id(rid).name
                self.assertIn(rid, visited, f"room {name} crossed but not among the mission's visits")
                self.assertGreater(coverage.get(rid, 0.0), 0.0, f"room {name}: no coverage during the mission")
            rospy.loginfo("office_a: mission %s: %.1f m, coverage %s", mission.id, mission.distance_m,
                          {self.building.room_by_id(r).name: round(c, 2) for r, c in coverage.items()})

    def test_5_after_the_drives_the_nodes_hold_half_the_memory_they_did(self):
        rss = node_rss_mib(rospy.get_name())
        rospy.loginfo("office_a: RSS (MiB) %s, total %.0f", {k: round(v) for k, v in rss.items()}, sum(rss.values()))
        self.assertTrue({"/" + name for name in ISSUE_19_NODE_RSS_MB} <= set(rss), rss)
        # the nodes issue 19 measured (rosout, 11 MiB, included) against half of what they held
        new = {"/" + name for name in NEW_NODE_RSS_MIB}
        total_mb = sum(v for k, v in rss.items() if k not in new) * 2 ** 20 / 1e6
        self.assertLessEqual(total_mb, sum(ISSUE_19_NODE_RSS_MB.values()) / 2, rss)
        for name, budget in NEW_NODE_RSS_MIB.items():
            self.assertIn("/" + name, rss)
            self.assertLessEqual(rss["/" + name], budget, f"{name}: {rss['/' + name]:.0f} MiB")
        type(self).one_storey_rss = rss

    def test_6_goals_from_new_client_processes_all_arrive_and_are_recorded(self):
        """Ten goals in a row between corridor 121 and the room behind its door, each from a new
        client process (a shell loop): each is reached and recorded as its own succeeded mission."""
        import time
        before = len(bim.read(self.database).missions)
        rooms = ["121", ROOM_BEHIND_A_DOOR] * 5
        for k, room in enumerate(rooms):
            outcome, code = navigate_in_new_process(room)
            self.assertEqual((outcome["state"], code), ("SUCCEEDED", 0), f"goal {k + 1} to {room}: {outcome}")
            self.assertEqual(self.truth_room()[0], room, f"goal {k + 1}")
        deadline = time.time() + 30
        stored = bim.read(self.database)
        while len(stored.missions) < before + len(rooms) and time.time() < deadline:
            time.sleep(0.5)
            stored = bim.read(self.database)
        recorded = [(m.kind, m.goal, m.outcome) for m in stored.missions[before:]]
        self.assertEqual(recorded, [("navigate", room, "succeeded") for room in rooms])

    def test_7_to_level_2_through_the_lift_then_carried_back(self):
        """Issue 37: a drive from Level 1 to 203 OPEN OFFICE on Level 2 in the simulated lift, then
        /birs/set_storey with a pose (a person carried the robot back to corridor 121): the
        localization tracks within 5 s of each switch; the database marks rooms on their storeys."""
        import time
        from birs_msgs.msg import StoreyChange
        from birs_msgs.srv import SetStorey
        changes = []
        rospy.Subscriber("/birs/storey", StoreyChange, changes.append, queue_size=5)
        result = self.drive("203", storey="Level 2")
        ride = next(m for m in changes if m.transition)
        self.assert_tracking(self.samples, ride.header.stamp.to_sec(), "Level 1 -> Level 2 by lift")
        stored = bim.read(self.database)
        on = {r.id: r.storey for r in stored.rooms}
        self.assertEqual({on[r] for r in result.rooms_crossed}, {"Level 1", "Level 2"})
        self.assertIsNotNone(stored.room("203").last_scan)
        # carried back to corridor 121 (the spot the stack started at)
        self.stack.recording = True
        first = len(changes)
        pose = rc.pose_with_covariance_stamped("map", rospy.Time.now(), (24.37, -13.46, -1.5708), [0.0] * 36)
        r = rospy.ServiceProxy("/birs/set_storey", SetStorey)(storey="Level 1", has_pose=True, pose=pose)
        self.assertTrue(r.success, r.message)
        deadline = time.monotonic() + 10
        while len(changes) == first and time.monotonic() < deadline:
            time.sleep(0.1)
        switched = changes[-1].header.stamp.to_sec()
        start = len(self.stack.samples)
        time.sleep(8.0)
        self.stack.recording = False
        self.assert_tracking(self.stack.samples[start:], switched, "carried back to Level 1")
        self.assertEqual(self.truth_room("Level 1")[0], "121")

    def assert_tracking(self, samples, switched, label):
        after = [s for s in samples if s[0] >= switched + 5.0]
        self.assertTrue(after, f"{label}: no sample 5 s after the switch")
        stats = self.stack.localization_stats(after)
        rospy.loginfo("office_a: %s: from 5 s after the switch %s", label, stats)
        self.assertLess(stats["max_error_m"], 0.3, f"{label}: {stats}")

    def test_8_with_every_storey_visited_the_stack_holds_at_most_1_2_times_its_one_storey_memory(self):
        rss = node_rss_mib(rospy.get_name())
        before = type(self).one_storey_rss
        rospy.loginfo("office_a: RSS (MiB) after both storeys %s, total %.0f (one storey: %.0f)",
                      {k: round(v) for k, v in rss.items()}, sum(rss.values()), sum(before.values()))
        self.assertLessEqual(sum(rss.values()), 1.2 * sum(before.values()), {"now": rss, "one storey": before})


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "office_a_level_1", OfficeALevel1, sys.argv)
