#!/usr/bin/env python3
"""rostest: semantic AMCL recovers from a kidnapping (teleport) within 30 s of simulated time."""
import math
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import Pose2D, PoseStamped, Twist, Vector3
from truth_driving import drive_through, estimate, pose_errors, wait_for

from birs_msgs.srv import Teleport
from birs_planner.ros.convert import pose_to_xyyaw

#: into the open space M103 (x 14..34, y 7..26), facing north; then out through its north door
#: D12 (24, 26) and east along corridor N. M103 is 180-degree symmetric (doors D11 south and D12
#: north), so standing in it no filter can tell the truth from its mirror; leaving it can.
KIDNAP_TO = (24.0, 14.0, math.pi / 2)
ROUTE_AFTER = [(24.0, 22.0), (24.0, 26.0), (24.0, 28.0), (30.0, 28.0), (36.0, 28.0)]
RECOVERY_S = 30.0  # sim time allowed
HOLD_S = 3.0  # the recovered estimate must then stay on the truth this long
#: "found": back on the right spot; the fine error then keeps shrinking (0.3 m -> 0.05 m within
#: ~20 s when the random particle that found it was 0.4 m off along the corridor)
TOLERANCE = (0.5, 0.15)  # m, rad


class KidnappedRobot(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("amcl_kidnap_check")
        cls.tf = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.tf)
        cls.cmd = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
        cls.truth = None
        rospy.Subscriber("/ground_truth/pose", PoseStamped, lambda m: setattr(cls, "truth", pose_to_xyyaw(m.pose)))
        rospy.wait_for_service("/simulator/teleport", timeout=120)
        rospy.wait_for_service("/global_localization", timeout=120)
        cls.teleport = rospy.ServiceProxy("/simulator/teleport", Teleport)

    def errors_now(self):
        return pose_errors(estimate(self.tf), self.truth)

    def circle(self, seconds, log, start=None):
        """Drive a 0.5 m-radius circle until ``seconds`` of sim time after ``start``, logging (t, errors)."""
        rate = rospy.Rate(10)
        start = start or rospy.Time.now()
        while (rospy.Time.now() - start).to_sec() < seconds and not rospy.is_shutdown():
            self.cmd.publish(Twist(linear=Vector3(0.3, 0, 0), angular=Vector3(0, 0, 0.6)))
            log.append(((rospy.Time.now() - start).to_sec(), *self.errors_now()))
            rate.sleep()
        self.cmd.publish(Twist())

    def test_kidnapped_robot_is_found_within_30_s(self):
        self.assertTrue(wait_for(lambda: self.truth is not None, 60))
        self.assertTrue(wait_for(lambda: self.tf.can_transform("map", "base_link", rospy.Time(0)), 60))
        before = []
        self.circle(4.0, before)
        self.assertLess(before[-1][1], 0.3, "not localized before the kidnapping")

        bad = self.teleport(Pose2D(x=4.0, y=20.0, theta=0.0))  # in the wall between W and M102
        self.assertFalse(bad.success)
        self.assertIn("touching", bad.message)
        reply = self.teleport(Pose2D(x=KIDNAP_TO[0], y=KIDNAP_TO[1], theta=KIDNAP_TO[2]))
        self.assertTrue(reply.success, reply.message)
        self.assertTrue(wait_for(lambda: math.hypot(self.truth[0] - KIDNAP_TO[0],
                                                    self.truth[1] - KIDNAP_TO[1]) < 0.5, 5))
        log = []
        start = rospy.Time.now()
        self.assertTrue(drive_through(self.cmd, lambda: self.truth, ROUTE_AFTER, lambda: log.append(
            ((rospy.Time.now() - start).to_sec(), *self.errors_now()))), "route after the kidnapping not driven")
        self.circle(RECOVERY_S + HOLD_S, log, start)
        t, d, a = (np.array(c) for c in zip(*log))
        self.assertGreater(d[0], 10.0, "AMCL did not still believe the old place right after the kidnapping")
        good = (d < TOLERANCE[0]) & (a < TOLERANCE[1])
        rospy.loginfo("amcl_kidnap_check: errors every 1 s: %s", " ".join("%.1f:%.2f/%.2f" % s for s in log[::10]))
        # the first moment from which the estimate stays on the truth for HOLD_S
        found = next((t[k] for k in range(len(t)) if good[k] and good[(t >= t[k]) & (t <= t[k] + HOLD_S)].all()
                      and t[-1] >= t[k] + HOLD_S), None)
        rospy.loginfo("amcl_kidnap_check: recovered after %s s of sim time (final error %.3f m, %.3f rad)",
                      "%.1f" % found if found is not None else "never", d[-1], a[-1])
        self.assertIsNotNone(found, f"not recovered within {RECOVERY_S} s: final error {d[-1]:.2f} m")
        self.assertLessEqual(found, RECOVERY_S)


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "amcl_kidnap_check", KidnappedRobot)
