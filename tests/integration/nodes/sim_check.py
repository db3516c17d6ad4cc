#!/usr/bin/env python3
"""rostest: the jackal_sim2d simulator spawned at (2, 15, 0) in corridor W of the sample building.

Known geometry from there: the laser sits at (2.12, 15, 0.3); the wall x = 4 has its west face
at x = 3.9 (1.78 m ahead), the closed west entrance D18 its inner face at x = 0.1 (2.02 m behind).
"""
import math
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseStamped, Twist, Vector3
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan

from birs_msgs.msg import UwbRange
from birs_planner.ros.convert import pose_to_xyyaw, quaternion_to_yaw
from jackal_sim2d import config

SPAWN = (2.0, 15.0, 0.0)
LIDAR_SIGMA = 0.01
UWB_SIGMA = 0.1
TAG_HEIGHT = 0.78


def beam(scan, angle):
    return scan.ranges[int(round((angle - scan.angle_min) / scan.angle_increment)) % len(scan.ranges)]


class Simulator(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("sim_check")
        cls.tf = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf)
        cls.anchors = {a.id: a for a in config.load_anchors(rospy.get_param("~anchors"))}
        cls.cmd = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
        # One subscriber for the whole run: a cycle's messages arrive together, so subscribing
        # anew for each message (wait_for_message) would only ever catch the first anchor.
        cls.uwb = []
        cls.uwb_sub = rospy.Subscriber("/uwb/ranges", UwbRange, cls.uwb.append, queue_size=100)

    def lookup(self, parent, child):
        t = self.tf.lookup_transform(parent, child, rospy.Time(0), rospy.Duration(10.0)).transform
        return t.translation.x, t.translation.y, t.translation.z, quaternion_to_yaw(t.rotation)

    def test_01_clock_advances(self):
        first = rospy.wait_for_message("/clock", Clock, timeout=60).clock
        second = rospy.wait_for_message("/clock", Clock, timeout=10).clock
        self.assertGreater(second, first)
        self.assertGreater(rospy.Time.now().to_sec(), 0.0)

    def test_02_static_and_odom_transforms(self):
        self.assertEqual(self.lookup("base_link", "laser"), (0.12, 0.0, 0.3, 0.0))
        self.assertEqual(self.lookup("base_link", "uwb_tag"), (0.0, 0.0, TAG_HEIGHT, 0.0))
        x, y, _, yaw = self.lookup("odom", "base_link")
        self.assertLess(math.hypot(x, y), 0.05)  # the odom frame starts at the spawn pose
        mx, my, _, myaw = self.lookup("map", "base_link")  # publish_map_to_odom: the true pose
        self.assertAlmostEqual(mx, SPAWN[0], delta=0.01)
        self.assertAlmostEqual(my, SPAWN[1], delta=0.01)

    def test_03_scan(self):
        scan = rospy.wait_for_message("/scan", LaserScan, timeout=10)
        self.assertEqual(scan.header.frame_id, "laser")
        self.assertEqual(len(scan.ranges), 720)
        self.assertAlmostEqual(scan.angle_min, -math.pi, places=5)
        self.assertAlmostEqual(scan.angle_max, math.pi - math.radians(0.5), places=5)
        self.assertAlmostEqual(beam(scan, 0.0), 3.9 - 2.12, delta=4 * LIDAR_SIGMA)
        self.assertAlmostEqual(beam(scan, math.pi), 2.12 - 0.1, delta=4 * LIDAR_SIGMA)  # closed door D18
        self.assertAlmostEqual(beam(scan, math.pi / 2), 29.9 - 15.0, delta=4 * LIDAR_SIGMA)

    def test_04_ground_truth(self):
        truth = rospy.wait_for_message("/ground_truth/pose", PoseStamped, timeout=10)
        self.assertEqual(truth.header.frame_id, "map")
        np.testing.assert_allclose(pose_to_xyyaw(truth.pose), SPAWN, atol=1e-6)

    def test_05_uwb_ranges(self):
        wall_deadline = time.monotonic() + 30.0
        while time.monotonic() < wall_deadline and len(self.uwb) < 20 * len(self.anchors):
            time.sleep(0.05)
        got = {}
        for msg in list(self.uwb):
            self.assertEqual(msg.header.frame_id, "uwb_tag")
            self.assertEqual(msg.range_stddev, UWB_SIGMA)
            got.setdefault(msg.anchor_id, []).append(msg.range)
        self.assertEqual(set(got), set(self.anchors))
        tag = (SPAWN[0], SPAWN[1], TAG_HEIGHT)
        # A1 shares corridor W with the robot (line of sight); A2 is behind the wall x = 4.
        los_errors = np.array(got["A1"]) - math.dist(tag, self.anchors["A1"].position)
        self.assertTrue(np.all(np.abs(los_errors) < 4 * UWB_SIGMA), los_errors)
        nlos_errors = np.array(got["A2"]) - math.dist(tag, self.anchors["A2"].position)
        self.assertTrue(np.all(nlos_errors > -4 * UWB_SIGMA), nlos_errors)
        self.assertLess(np.median(nlos_errors), 4 * UWB_SIGMA + 3 * 0.3)

    def drive(self, v, seconds):
        rate = rospy.Rate(20)  # sim time
        end = rospy.Time.now() + rospy.Duration(seconds)
        while rospy.Time.now() < end:
            self.cmd.publish(Twist(linear=Vector3(v, 0.0, 0.0)))
            rate.sleep()
        self.cmd.publish(Twist())

    def test_06_odometry_follows_the_command(self):
        before = rospy.wait_for_message("/odom", Odometry, timeout=10)
        self.drive(0.5, 2.0)  # 1 m east
        rospy.sleep(0.5)
        after = rospy.wait_for_message("/odom", Odometry, timeout=10)
        self.assertEqual((after.header.frame_id, after.child_frame_id), ("odom", "base_link"))
        x0, y0, _ = pose_to_xyyaw(before.pose.pose)
        x1, y1, _ = pose_to_xyyaw(after.pose.pose)
        self.assertAlmostEqual(x1 - x0, 1.0, delta=0.15)
        self.assertLess(abs(y1 - y0), 0.1)
        self.assertAlmostEqual(after.twist.twist.linear.x, 0.0, delta=1e-6)  # stopped again
        truth = rospy.wait_for_message("/ground_truth/pose", PoseStamped, timeout=10)
        self.assertAlmostEqual(truth.pose.position.x, SPAWN[0] + 1.0, delta=0.1)

    def test_07_the_wall_stops_the_robot(self):
        self.drive(1.0, 3.0)  # would reach x = 6; the wall's face is at x = 3.9
        truth = rospy.wait_for_message("/ground_truth/pose", PoseStamped, timeout=10)
        front = truth.pose.position.x + 0.51 / 2
        self.assertLess(front, 3.9)
        self.assertGreater(front, 3.85)


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "sim_check", Simulator)
