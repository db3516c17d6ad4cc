#!/usr/bin/env python3
"""rostest: move_base goals, a NavigateToRoom goal and a cancel, with a kinematic robot."""
import math
import sys
import unittest

import actionlib
import rospy
import rostest
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal

from birs_msgs.msg import NavigateToRoomAction, NavigateToRoomGoal
from birs_planner import bim, ros_convert as rc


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


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "test_waypoint_follower", WaypointFollowing, sys.argv)
