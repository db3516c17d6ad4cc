#!/usr/bin/env python3
"""rostest (sim_fleet.test): two simulated Jackals facing each other 4 m apart in corridor W."""
import math
import time
import unittest

import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseStamped, Twist, Vector3
from sensor_msgs.msg import LaserScan

from geometry_msgs.msg import Pose2D

from birs_msgs.srv import Teleport
from jackal_sim2d import config

ROBOT = config.SimConfig().robot
LIDAR = config.SimConfig().lidar


def ahead(scan):
    """The range of the beam straight ahead (laser frame angle 0)."""
    return scan.ranges[int(round(-scan.angle_min / scan.angle_increment))]


class Fleet(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("sim_fleet_check")
        cls.robots = dict(config.load_robots(rospy.get_param("~robots")))
        cls.tf = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf)

    def truth(self, name):
        msg = rospy.wait_for_message(f"/{name}/ground_truth/pose", PoseStamped, timeout=20)
        return msg.pose.position.x, msg.pose.position.y

    def test_1_each_robot_has_its_topics_and_frames_and_sees_the_other(self):
        (x1, y1, _), (x2, y2, _) = self.robots["jackal1"], self.robots["jackal2"]
        gap = math.hypot(x2 - x1, y2 - y1) - ROBOT.length / 2 - LIDAR.offset_x
        for name in ("jackal1", "jackal2"):
            scan = rospy.wait_for_message(f"/{name}/scan", LaserScan, timeout=20)
            self.assertEqual(scan.header.frame_id, f"{name}/laser")
            self.assertAlmostEqual(ahead(scan), gap, delta=0.1, msg=f"{name} does not see the other robot ahead")
            t = self.tf.lookup_transform("map", f"{name}/base_link", rospy.Time(0), rospy.Duration(10))
            x, y, _ = self.robots[name]
            self.assertAlmostEqual(t.transform.translation.x, x, delta=0.05)
            self.assertAlmostEqual(t.transform.translation.y, y, delta=0.05)

    def test_2_a_robot_driven_into_the_other_stops_at_it_and_the_other_stays(self):
        before = self.truth("jackal2")
        cmd = rospy.Publisher("/jackal1/cmd_vel", Twist, queue_size=1)
        start = rospy.get_time()
        deadline = time.time() + 30
        while time.time() < deadline and rospy.get_time() < start + 10.0:
            cmd.publish(Twist(linear=Vector3(0.5, 0, 0)))  # 5 m north in 10 s; the other is 3.49 m ahead
            rospy.sleep(0.1)
        cmd.publish(Twist())
        x1, y1 = self.truth("jackal1")
        x2, y2 = self.truth("jackal2")
        self.assertEqual((round(x2, 3), round(y2, 3)), (round(before[0], 3), round(before[1], 3)),
                         "jackal2 moved without a command")
        gap = (y2 - ROBOT.length / 2) - (y1 + ROBOT.length / 2)
        self.assertGreaterEqual(gap, -1e-3, "the robots overlap")
        self.assertLess(gap, 0.05, f"jackal1 stopped {gap:.2f} m short of jackal2, not at it")

    def test_3_teleport_per_robot_refuses_a_pose_on_the_other(self):
        x2, y2 = self.truth("jackal2")
        rospy.wait_for_service("/simulator/jackal1/teleport", timeout=10)
        teleport = rospy.ServiceProxy("/simulator/jackal1/teleport", Teleport)
        r = teleport(pose=Pose2D(x2, y2 - 0.1, 0.0))
        self.assertFalse(r.success)
        self.assertIn("another robot", r.message)
        r = teleport(pose=Pose2D(2.0, 5.0, 0.0))
        self.assertTrue(r.success, r.message)


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "sim_fleet_check", Fleet)
