"""Test helpers for localization rostests against jackal_sim2d: steer the simulated Jackal through
waypoints on its ground-truth pose (so the drive does not depend on the localizer under test),
read the localizer's estimate from tf and compare it with the truth."""
import math

import rospy
from geometry_msgs.msg import Twist, Vector3

from birs_planner.ros.convert import quaternion_to_yaw


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def estimate(tf_buffer, frame="map", base="base_link"):
    """The localizer's (x, y, yaw) of the robot: tf frame -> base now."""
    t = tf_buffer.lookup_transform(frame, base, rospy.Time(0), rospy.Duration(5.0)).transform
    return t.translation.x, t.translation.y, quaternion_to_yaw(t.rotation)


def pose_errors(estimated, truth):
    """(position error m, absolute heading error rad) between two (x, y, yaw)."""
    return math.hypot(estimated[0] - truth[0], estimated[1] - truth[1]), abs(wrap(estimated[2] - truth[2]))


def wait_for(cond, seconds):
    """Poll ``cond()`` every 0.1 s (ROS time) for up to ``seconds``; returns its last value."""
    deadline = rospy.Time.now() + rospy.Duration(seconds)
    while not cond() and rospy.Time.now() < deadline and not rospy.is_shutdown():
        rospy.sleep(0.1)
    return cond()


def drive_through(cmd_pub, truth, waypoints, each_tick=None, speed=0.8, timeout_per_waypoint=40.0,
                  tolerance=0.3):
    """``truth()`` returns the true (x, y, yaw). Returns True when every waypoint was reached."""
    rate = rospy.Rate(10)  # sim time
    for wx, wy in waypoints:
        deadline = rospy.Time.now() + rospy.Duration(timeout_per_waypoint)
        while rospy.Time.now() < deadline and not rospy.is_shutdown():
            x, y, yaw = truth()
            dist = math.hypot(wx - x, wy - y)
            if dist < tolerance:
                break
            turn = wrap(math.atan2(wy - y, wx - x) - yaw)
            v = 0.0 if abs(turn) > 0.6 else min(speed, dist)
            cmd_pub.publish(Twist(linear=Vector3(v, 0, 0), angular=Vector3(0, 0, max(-1.0, min(1.0, 2.0 * turn)))))
            if each_tick is not None:
                each_tick()
            rate.sleep()
        x, y, _ = truth()
        if math.hypot(wx - x, wy - y) >= tolerance:
            cmd_pub.publish(Twist())
            return False
    cmd_pub.publish(Twist())
    return True
