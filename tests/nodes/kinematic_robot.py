#!/usr/bin/env python3
"""Test helper: a perfect kinematic robot. Integrates /cmd_vel and publishes tf
map -> base_link (no odometry, no noise). Params ~x, ~y, ~yaw (start), ~rate (Hz)."""
import math

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped, Twist

from birs_planner import ros_convert as rc


def main():
    rospy.init_node("kinematic_robot")
    state = {"x": rospy.get_param("~x", 0.0), "y": rospy.get_param("~y", 0.0), "yaw": rospy.get_param("~yaw", 0.0),
             "v": 0.0, "w": 0.0}
    broadcaster = tf2_ros.TransformBroadcaster()

    def on_cmd(msg):
        state["v"], state["w"] = msg.linear.x, msg.angular.z
    rospy.Subscriber("cmd_vel", Twist, on_cmd, queue_size=1)
    rate = rospy.Rate(rospy.get_param("~rate", 50.0))
    last = rospy.Time.now()
    while not rospy.is_shutdown():
        now = rospy.Time.now()
        dt = (now - last).to_sec()
        last = now
        state["x"] += state["v"] * math.cos(state["yaw"]) * dt
        state["y"] += state["v"] * math.sin(state["yaw"]) * dt
        state["yaw"] += state["w"] * dt
        t = TransformStamped()
        t.header.stamp = now
        t.header.frame_id = "map"
        t.child_frame_id = "base_link"
        t.transform.translation.x, t.transform.translation.y = state["x"], state["y"]
        t.transform.rotation = rc.yaw_to_quaternion(state["yaw"])
        broadcaster.sendTransform(t)
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break


if __name__ == "__main__":
    main()
