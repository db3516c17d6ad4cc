#!/usr/bin/env python3
"""rostest: semantic AMCL stays localized among people around the robot, then the robot drives on."""
import math
import unittest

import actionlib
import numpy as np
import rospy
import rostest
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped, Twist, Vector3
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from truth_driving import estimate, pose_errors, wait_for

from birs_msgs.msg import LocalizationStatus
from birs_planner.ros import convert as rc

TURNS = 2  #: full turns in place among the people
TURN_RATE = 0.8  #: rad/s
GOAL = (52.0, 5.5)  #: east of the crowd, through its gap, along corridor S2
MAX_ERROR = 0.3  #: m, at every sample


class Crowd(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("amcl_crowd_check")
        cls.tf = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.tf)
        cls.cmd = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
        cls.truth = None
        rospy.Subscriber("/ground_truth/pose", PoseStamped, lambda m: setattr(cls, "truth", rc.pose_to_xyyaw(m.pose)))
        cls.clutter = []  # beams AMCL left out as unmapped obstacles, per update (/amcl_status)
        rospy.Subscriber("/amcl_status", LocalizationStatus,
                         lambda m: m.updated and cls.clutter.append(m.clutter_beams), queue_size=50)
        cls.move_base = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        assert cls.move_base.wait_for_server(rospy.Duration(120)), "no move_base action server"

    def error_now(self):
        return pose_errors(estimate(self.tf), self.truth)[0]

    def test_localized_among_people_then_reaches_goal(self):
        self.assertTrue(wait_for(lambda: self.truth is not None, 60))
        self.assertTrue(wait_for(lambda: self.tf.can_transform("map", "base_link", rospy.Time(0)), 60))
        rospy.sleep(2.0)
        errors, self.clutter[:] = [self.error_now()], []
        yaw0, turned, last = self.truth[2], 0.0, self.truth[2]
        rate = rospy.Rate(10)
        deadline = rospy.Time.now() + rospy.Duration(TURNS * 2 * math.pi / TURN_RATE * 2 + 10)
        while turned < TURNS * 2 * math.pi and rospy.Time.now() < deadline and not rospy.is_shutdown():
            self.cmd.publish(Twist(angular=Vector3(0, 0, TURN_RATE)))
            rate.sleep()
            yaw = self.truth[2]
            turned += abs(math.atan2(math.sin(yaw - last), math.cos(yaw - last)))
            last = yaw
            errors.append(self.error_now())
        self.cmd.publish(Twist())
        self.assertGreaterEqual(turned, TURNS * 2 * math.pi - 0.2, f"turned only {turned:.1f} rad")
        rospy.loginfo("amcl_crowd_check: after %.1f turns among the people (start yaw %.2f): error max %.3f m, "
                      "last %.3f m", turned / (2 * math.pi), yaw0, max(errors), errors[-1])
        self.assertLess(max(errors), MAX_ERROR, "lost among the people while turning")
        beams = rospy.get_param("/amcl/laser_max_beams")
        rospy.loginfo("amcl_crowd_check: beams left out as clutter per update while turning: %s", self.clutter)
        self.assertGreater(len(self.clutter), 10, "AMCL hardly updated while the robot turned")
        self.assertGreater(sorted(self.clutter)[len(self.clutter) // 2], 0.3 * beams,
                           "AMCL did not leave most of the people's beams out")

        goal = MoveBaseGoal()
        goal.target_pose.header.frame_id = "map"
        goal.target_pose.pose = rc.pose_xyyaw(GOAL[0], GOAL[1], 0.0)
        self.move_base.send_goal(goal)
        driving = []
        while not self.move_base.wait_for_result(rospy.Duration(0.2)) and not rospy.is_shutdown():
            driving.append(self.error_now())
            if len(driving) > 5 * 90:
                self.fail("the goal was not reached within 90 s")
        driving.append(self.error_now())
        self.assertEqual(self.move_base.get_state(), GoalStatus.SUCCEEDED, self.move_base.get_goal_status_text())
        rospy.loginfo("amcl_crowd_check: goal reached at truth (%.2f, %.2f); error while driving max %.3f m",
                      self.truth[0], self.truth[1], max(driving))
        self.assertLess(math.hypot(self.truth[0] - GOAL[0], self.truth[1] - GOAL[1]), 0.5)
        self.assertLess(max(driving), MAX_ERROR, "lost while driving out of the crowd")
        self.assertTrue(np.isfinite(errors).all())


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "amcl_crowd_check", Crowd)
