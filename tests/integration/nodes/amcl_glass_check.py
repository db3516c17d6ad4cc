#!/usr/bin/env python3
"""rostest: semantic AMCL follows the simulated Jackal along the glass corridor N of the sample building."""
import math
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseArray, PoseStamped, PoseWithCovarianceStamped, Twist
from std_srvs.srv import Empty

from birs_planner.ros.convert import pose_to_xyyaw, pose_xyyaw
from truth_driving import drive_through, estimate, pose_errors, wait_for

#: from the spawn (2, 28) in corridor W: through door D04 (x = 4, y = 28), east along N (y 26..30)
WAYPOINTS = [(5.0, 28.0), (9.0, 28.3), (14.0, 28.6), (18.0, 28.0)]


class AmclAlongTheGlass(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("amcl_glass_check")
        cls.tf = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.tf)
        cls.cmd = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
        cls.initial = rospy.Publisher("/initialpose", PoseWithCovarianceStamped, queue_size=1, latch=True)
        cls.truth = None
        rospy.Subscriber("/ground_truth/pose", PoseStamped, lambda m: setattr(cls, "truth", pose_to_xyyaw(m.pose)))
        cls.amcl_pose = None
        cls.amcl_poses = []  # every message, in order (amcl_pose is the latest)
        rospy.Subscriber("/amcl_pose", PoseWithCovarianceStamped, cls.on_amcl_pose)
        cls.cloud = None
        cls.clouds = []  # every message, in order (cloud is the latest)
        rospy.Subscriber("/particlecloud", PoseArray, cls.on_cloud)
        rospy.wait_for_service("/global_localization", timeout=120)

    def errors_now(self):
        return pose_errors(estimate(self.tf), self.truth)

    def test_1_localized_at_start(self):
        self.assertTrue(wait_for(lambda: self.truth is not None and self.amcl_pose is not None, 60))
        self.assertEqual(self.amcl_pose.header.frame_id, "map")
        self.assertTrue(wait_for(lambda: self.cloud is not None, 30))
        self.assertGreaterEqual(len(self.cloud.poses), 100)
        d, a = self.errors_now()
        self.assertLess(d, 0.3)

    def test_2_follows_the_robot_along_the_glass(self):
        samples = []
        reached = drive_through(self.cmd, lambda: self.truth, WAYPOINTS, lambda: samples.append(self.errors_now()))
        self.assertTrue(reached, "waypoint not reached")
        rospy.sleep(1.0)
        errors = np.array(samples)
        rospy.loginfo("amcl_glass_check: %d samples, position error mean %.3f max %.3f m, heading mean %.3f rad",
                      len(errors), errors[:, 0].mean(), errors[:, 0].max(), errors[:, 1].mean())
        self.assertGreater(len(errors), 50)
        # measured on a quiet machine: mean 0.05-0.07, max 0.11-0.18 m (a ~5 cm northward bias:
        # the rasterised walls vs the simulator's meshes); a loaded machine makes updates late
        self.assertLess(errors[:, 0].mean(), 0.15)
        self.assertLess(np.percentile(errors[:, 0], 95), 0.4)
        self.assertLess(errors[:, 1].mean(), 0.1)
        d, _ = self.errors_now()
        self.assertLess(d, 0.25)

    def test_3_bad_initial_pose_is_refused(self):
        before = estimate(self.tf)
        bad = PoseWithCovarianceStamped()
        bad.header.frame_id = "map"
        bad.pose.pose = pose_xyyaw(float("nan"), 3.0, 0.0)
        self.initial.publish(bad)
        rospy.sleep(1.0)
        wrong_frame = PoseWithCovarianceStamped()
        wrong_frame.header.frame_id = "odom"
        wrong_frame.pose.pose = pose_xyyaw(40.0, 10.0, 0.0)
        self.initial.publish(wrong_frame)
        rospy.sleep(1.0)
        after = estimate(self.tf)
        self.assertLess(math.hypot(after[0] - before[0], after[1] - before[1]), 0.3)  # still where it was

    @classmethod
    def on_cloud(cls, msg):
        cls.clouds.append(msg)
        cls.cloud = msg

    @classmethod
    def on_amcl_pose(cls, msg):
        cls.amcl_poses.append(msg)
        cls.amcl_pose = msg

    def test_4_initial_pose_and_services(self):
        # a good initial pose moves the estimate there (the robot really is at the truth)
        tx, ty, ta = self.truth
        good = PoseWithCovarianceStamped()
        good.header.frame_id = "map"
        good.header.stamp = rospy.Time.now()
        good.pose.pose = pose_xyyaw(tx, ty - 0.35, ta)  # 0.35 m off, across the corridor
        cov = [0.0] * 36
        cov[0] = cov[7] = 0.1
        cov[35] = 0.02
        good.pose.covariance = cov
        seen = len(self.amcl_poses)
        self.initial.publish(good)
        self.assertTrue(wait_for(lambda: len(self.amcl_poses) > seen, 10))
        # the first estimate after it (the node publishes one at once; the next scan's update may
        # already have pulled the estimate back towards the truth)
        p = pose_to_xyyaw(self.amcl_poses[seen].pose.pose)
        self.assertLess(math.hypot(p[0] - tx, p[1] - ty + 0.35), 0.25)
        rospy.sleep(0.3)
        # tf follows the estimate at once: within 0.1 s of an estimate, tf shows it (the next
        # scan's update moves both, up to 0.35 m: compare when none came in between)
        for _ in range(30):
            shown = self.amcl_pose
            rospy.sleep(0.1)
            est = estimate(self.tf)
            if self.amcl_pose is shown:
                break
        latest = pose_to_xyyaw(shown.pose.pose)
        self.assertLess(math.hypot(est[0] - latest[0], est[1] - latest[1]), 0.1)
        # no-motion updates pull it back onto the truth without moving the robot
        nomotion = rospy.ServiceProxy("/request_nomotion_update", Empty)
        for _ in range(12):
            nomotion()
            rospy.sleep(0.5)
        after = estimate(self.tf)
        self.assertLess(abs(after[1] - ty), 0.15, f"estimate {after}, truth {(tx, ty, ta)}")  # from 0.35
        # along the corridor (x) the view barely changes, so there the estimate stays within the
        # given spread (sigma 0.32 m): the product model's repeated no-motion resamplings settle on
        # any x that fits (measured: up to 0.45 m off)
        self.assertLess(abs(after[0] - tx), 0.65, f"estimate {after}, truth {(tx, ty, ta)}")
        # global localization spreads the particles over the building, and the node shows it at once
        # (the next scan's update may follow within 0.1 s with a cloud KLD has already cut down)
        seen = len(self.clouds)
        rospy.ServiceProxy("/global_localization", Empty)()
        self.assertTrue(wait_for(lambda: len(self.clouds) > seen, 20))
        spread = self.clouds[seen]
        self.assertGreater(len(spread.poses), 1000)
        xs = [p.position.x for p in spread.poses]
        self.assertGreater(max(xs) - min(xs), 30.0)


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "amcl_glass_check", AmclAlongTheGlass)
