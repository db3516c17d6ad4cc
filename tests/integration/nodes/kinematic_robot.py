#!/usr/bin/env python3
"""Test helper: a perfect kinematic robot. Integrates /cmd_vel and publishes tf
map -> base_link (no odometry, no noise). Params ~x, ~y, ~yaw (start), ~rate (Hz).

With ~real_time_factor > 0 it is also the clock (/clock, for nodes on use_sim_time): simulated
time advances 1/~rate s a step, paced at that factor of the wall clock, as jackal_sim2d does.
Otherwise it runs on ROS time as it finds it."""
import math
import time

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped, Twist
from rosgraph_msgs.msg import Clock

from birs_planner.ros import convert as rc


def main():
    rospy.init_node("kinematic_robot")
    state = {"x": rospy.get_param("~x", 0.0), "y": rospy.get_param("~y", 0.0), "yaw": rospy.get_param("~yaw", 0.0),
             "v": 0.0, "w": 0.0}
    hz = float(rospy.get_param("~rate", 50.0))
    factor = float(rospy.get_param("~real_time_factor", 0.0))
    broadcaster = tf2_ros.TransformBroadcaster()

    def on_cmd(msg):
        state["v"], state["w"] = msg.linear.x, msg.angular.z
    rospy.Subscriber("cmd_vel", Twist, on_cmd, queue_size=1)

    def publish(stamp):
        t = TransformStamped()
        t.header.stamp = stamp
        t.header.frame_id = "map"
        t.child_frame_id = "base_link"
        t.transform.translation.x, t.transform.translation.y = state["x"], state["y"]
        t.transform.rotation = rc.yaw_to_quaternion(state["yaw"])
        broadcaster.sendTransform(t)

    def step(dt):
        state["x"] += state["v"] * math.cos(state["yaw"]) * dt
        state["y"] += state["v"] * math.sin(state["yaw"]) * dt
        state["yaw"] += state["w"] * dt

    if factor > 0:
        clock = rospy.Publisher("/clock", Clock, queue_size=10)
        sim, started = 0.0, time.monotonic()
        while not rospy.is_shutdown():
            sim += 1.0 / hz
            step(1.0 / hz)
            stamp = rospy.Time.from_sec(sim)
            clock.publish(Clock(clock=stamp))
            publish(stamp)
            ahead = sim / factor - (time.monotonic() - started)
            if ahead > 0:
                time.sleep(ahead)
            elif ahead < -1.0:  # far behind (machine busy): do not catch up in a burst
                started = time.monotonic() - sim / factor
        return

    rate = rospy.Rate(hz)
    last = rospy.Time.now()
    while not rospy.is_shutdown():
        now = rospy.Time.now()
        step((now - last).to_sec())
        last = now
        publish(now)
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break


if __name__ == "__main__":
    main()
