#!/usr/bin/env python3
"""rostest: move_base goals, a NavigateToRoom goal and a cancel, with a kinematic robot."""
import json
import math
import subprocess
import sys
import threading
import time
import unittest

import actionlib
import rospy
import rostest
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal

from birs_msgs.msg import NavigateToRoomAction, NavigateToRoomActionGoal, NavigateToRoomActionResult, NavigateToRoomGoal
from birs_planner import bim
from birs_planner.ros import convert as rc

from navigate_cli import navigate_in_new_process


class WaypointFollowing(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_waypoint_follower")
        cls.tf = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.tf)
        cls.move_base = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        cls.nav = actionlib.SimpleActionClient("navigate_to_room", NavigateToRoomAction)
        assert cls.move_base.wait_for_server(rospy.Duration(60))
        assert cls.nav.wait_for_server(rospy.Duration(60))
        cls.cmd = None
        rospy.Subscriber("cmd_vel", Twist, lambda m: setattr(cls, "cmd", m))

    def pose(self):
        t = self.tf.lookup_transform("map", "base_link", rospy.Time(0), rospy.Duration(2.0))
        return t.transform.translation.x, t.transform.translation.y, rc.quaternion_to_yaw(t.transform.rotation)

    def move(self, x, y, yaw=None, timeout=60.0):
        goal = MoveBaseGoal()
        goal.target_pose.header.frame_id = "map"
        goal.target_pose.pose = rc.pose_xyyaw(x, y, yaw or 0.0)
        if yaw is None:
            goal.target_pose.pose.orientation.w = 0.0
        self.move_base.send_goal(goal)
        self.assertTrue(self.move_base.wait_for_result(rospy.Duration(timeout)), "move_base timed out")
        return self.move_base.get_state(), self.move_base.get_goal_status_text()

    def test_0_map_server_topics_and_static_map(self):
        from nav_msgs.msg import OccupancyGrid
        from nav_msgs.srv import GetMap
        from birs_msgs.msg import SemanticMap
        occupancy = rospy.wait_for_message("map", OccupancyGrid, timeout=30)
        semantic = rospy.wait_for_message("semantic_map", SemanticMap, timeout=30)
        self.assertEqual((occupancy.info.width, occupancy.info.height), (semantic.info.width, semantic.info.height))
        self.assertAlmostEqual(occupancy.info.resolution, 0.05, places=6)
        grid = rc.semantic_map_to_gridmap(semantic)
        c, r = grid.world_to_cell(30.0, 30.0)  # the curtain wall
        self.assertEqual(grid.class_names[grid.classes[r, c]], "glass")
        self.assertEqual(occupancy.data[r * occupancy.info.width + c], 100)
        rospy.wait_for_service("static_map", timeout=10)
        served = rospy.ServiceProxy("static_map", GetMap)().map
        self.assertEqual(list(served.data), list(occupancy.data))

    def test_1_move_base_goal_reached_within_tolerance(self):
        state, text = self.move(2.0, 24.0, math.pi / 2)
        self.assertEqual(state, GoalStatus.SUCCEEDED, text)
        x, y, yaw = self.pose()
        self.assertLess(math.hypot(x - 2.0, y - 24.0), 0.2)
        self.assertLess(abs(rc.quaternion_to_yaw(rc.yaw_to_quaternion(yaw - math.pi / 2))), 0.3)

    def test_2_goal_in_a_wall_is_rejected_clearly(self):
        state, text = self.move(4.0, 10.0)  # on the concrete wall x=4
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertIn("occupied", text)

    def test_3_navigate_to_room_through_doors(self):
        self.nav.send_goal(NavigateToRoomGoal(room="ENTREPOT 1"))
        self.assertTrue(self.nav.wait_for_result(rospy.Duration(120)), "navigate_to_room timed out")
        result = self.nav.get_result()
        self.assertEqual(self.nav.get_state(), GoalStatus.SUCCEEDED, result.message)
        x, y, _ = self.pose()
        building = bim.read(rospy.get_param("~database"))
        r001 = building.room("R001")
        self.assertTrue(r001.contains(x, y), f"robot at ({x:.2f}, {y:.2f}) is not in R001")
        self.assertLess(math.hypot(x - r001.center[0], y - r001.center[1]), 0.5)
        names = [building.room_by_id(r).name for r in result.rooms_crossed]
        self.assertEqual(names, ["W", "R001"])
        self.assertGreater(result.distance_m, 25.0)  # from (2, 24) down the west corridor, through D06
        self.assertEqual(result.total_weight, 26 + 6 + 6)  # W, D06 pulled, R001
        # rooms crossed were marked visited (last scan = the server's "now", 2026-12-01)
        self.assertEqual(bim.format_time(r001.last_scan)[:10], "2026-12-01")
        self.assertEqual(bim.format_time(building.room("M101").last_scan)[:10], "2026-11-24")  # not visited

    def test_4_cancel_stops_the_robot(self):
        self.nav.send_goal(NavigateToRoomGoal(room="CORRIDOR EST", confirm_hazard=True))
        rospy.sleep(4.0)
        x0, y0, _ = self.pose()
        self.nav.cancel_goal()
        self.assertTrue(self.nav.wait_for_result(rospy.Duration(10)))
        self.assertEqual(self.nav.get_state(), GoalStatus.PREEMPTED)
        rospy.sleep(0.5)
        self.assertEqual((self.cmd.linear.x, self.cmd.angular.z), (0.0, 0.0))
        x1, y1, _ = self.pose()
        rospy.sleep(1.5)
        x2, y2, _ = self.pose()
        self.assertLess(math.hypot(x2 - x1, y2 - y1), 0.01, "robot still moving after cancel")
        self.assertGreater(math.hypot(x0 - 10.0, y0 - 2.0), 1.0, "robot had not moved before the cancel")

    def test_5_hazard_route_needs_confirmation(self):
        # a route ending in the high-hazard room itself cannot avoid it
        self.nav.send_goal(NavigateToRoomGoal(room="S1"))
        self.assertTrue(self.nav.wait_for_result(rospy.Duration(20)))
        self.assertEqual(self.nav.get_state(), GoalStatus.ABORTED)
        self.assertIn("confirm_hazard", self.nav.get_result().message)

    def assert_in_room(self, name):
        x, y, _ = self.pose()
        room = bim.read(rospy.get_param("~database")).room(name)
        self.assertTrue(room.contains(x, y), f"robot at ({x:.2f}, {y:.2f}) is not in {name}")

    def test_6_goals_from_new_client_processes_all_arrive(self):
        """Ten goals in a row, each from a new process (`birs_navigate`, as a shell loop runs it),
        between S2 and R003 (7 m through a door)."""
        for k, room in enumerate(["S2", "R003"] * 5):
            outcome, code = navigate_in_new_process(room)
            self.assertEqual((outcome["state"], code), ("SUCCEEDED", 0), f"goal {k + 1} to {room}: {outcome}")
            self.assert_in_room(room)

    def test_7_goals_on_the_goal_topic_without_id_or_with_a_reused_id_arrive(self):
        """Goals published on the goal topic: by `rostopic pub` (no id, no stamp), twice; then twice
        with the id a fresh script with a fixed node name makes before its first /clock
        (``/send_goal-1-0.0``): actionlib would ignore the second as a duplicate of the finished first."""
        results = []
        arrived = threading.Condition()

        def on_result(msg):
            with arrived:
                results.append(msg)
                arrived.notify_all()
        sub = rospy.Subscriber("navigate_to_room/result", NavigateToRoomActionResult, on_result)
        pub = rospy.Publisher("navigate_to_room/goal", NavigateToRoomActionGoal, queue_size=2)
        try:
            goals = [("rostopic", "S2"), ("rostopic", "R003"), ("/send_goal-1-0.0", "S2"), ("/send_goal-1-0.0", "R003")]
            for how, room in goals:
                before = len(results)
                if how == "rostopic":
                    proc = subprocess.run(["rostopic", "pub", "-1", "/navigate_to_room/goal",
                                           "birs_msgs/NavigateToRoomActionGoal",
                                           json.dumps({"goal": {"room": room, "confirm_hazard": True}})],
                                          capture_output=True, text=True, timeout=60)
                    self.assertEqual(proc.returncode, 0, proc.stderr[-2000:])
                else:
                    deadline = time.monotonic() + 10
                    while pub.get_num_connections() == 0 and time.monotonic() < deadline:
                        time.sleep(0.05)
                    msg = NavigateToRoomActionGoal(goal=NavigateToRoomGoal(room=room, confirm_hazard=True))
                    msg.goal_id.id = how  # stamp 0, as sent before the client's first /clock
                    pub.publish(msg)
                with arrived:
                    arrived.wait_for(lambda: len(results) > before, timeout=120)
                self.assertGreater(len(results), before, f"no result for the goal to {room} ({how})")
                result = results[-1]
                self.assertEqual(result.status.status, GoalStatus.SUCCEEDED, f"{room} ({how}): {result.status.text}")
                self.assert_in_room(room)
        finally:
            sub.unregister()
            pub.unregister()

if __name__ == "__main__":
    rostest.rosrun("birs_tests", "test_waypoint_follower", WaypointFollowing, sys.argv)
