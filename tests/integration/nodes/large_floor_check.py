#!/usr/bin/env python3
"""rostest (large_floor.test): the stack on a 12 M cell floor drives a long way and stays small."""
import os
import sys
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "tools"))
from scenario import StackClient, node_rss_mib  # noqa: E402

from birs_msgs.srv import GetBuilding  # noqa: E402
from birs_planner.ros import convert as rc  # noqa: E402

GOAL = "V22"  #: the N-S corridor west of the atrium, 70 m away
MAX_TOTAL_MIB = 2048  #: issue 19: every node together
MAX_NODE_MIB = 1024  #: issue 19: any one node


class LargeFloor(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("large_floor_check")
        cls.stack = StackClient()
        cls.stack.wait_ready(240)
        response = rospy.ServiceProxy("/birs/get_building", GetBuilding)()
        cls.building, cls.storey = rc.building_from_get_building(response)

    def test_1_the_floor_is_large(self):
        rooms = [r for r in self.building.rooms if r.storey == self.storey]
        self.assertGreaterEqual(len(rooms), 400)

    def test_2_drives_down_the_corridors_within_memory(self):
        start = rospy.wait_for_message("/ground_truth/pose", PoseStamped, timeout=10).pose.position
        state, result, samples = self.stack.drive(GOAL, 200)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message if result else "no result")
        truth = rospy.wait_for_message("/ground_truth/pose", PoseStamped, timeout=10).pose.position
        room = self.building.room_at(truth.x, truth.y, self.storey)
        self.assertEqual(room.name if room else None, GOAL, f"robot at ({truth.x:.1f}, {truth.y:.1f})")
        self.assertGreaterEqual(truth.x - start.x, 50.0, "the drive was meant to cover 50 m or more")
        stats = self.stack.localization_stats(samples)
        rospy.loginfo("large_floor: %s; rooms crossed %d", stats, len(result.rooms_crossed))
        self.assertLess(stats["mean_error_m"], 0.3, f"AMCL lost the robot: {stats}")
        rss = node_rss_mib(rospy.get_name())
        rospy.loginfo("large_floor: RSS (MiB) %s", {k: round(v) for k, v in rss.items()})
        self.assertTrue({"/amcl", "/map_server", "/merger", "/waypoint_follower"} <= set(rss), rss)
        self.assertLess(sum(rss.values()), MAX_TOTAL_MIB, rss)
        self.assertLess(max(rss.values()), MAX_NODE_MIB, rss)


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "large_floor", LargeFloor, sys.argv)
