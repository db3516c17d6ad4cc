#!/usr/bin/env python3
"""rostest: kill -9 a node of the running stack and see it come back without losing the robot.

* amcl, mid-drive: the respawned node starts from the map -> odom it saved and the odometry; it
  must publish a pose within 0.3 m of the truth within 5 s of the kill, and the goal still arrives
  (the follower stops while the pose is stale, then drives on);
* the waypoint follower, mid-goal: the robot stops, the respawned follower aborts the orphan goal
  with a reason, and the same goal sent again arrives;
* the UWB locator, mid-survey: the survey call fails, and the respawned locator reports that
  survey as aborted on ~survey_status.
"""
import collections
import math
import os
import signal
import sys
import threading
import time
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from std_msgs.msg import String

from birs_msgs.msg import NavigateToRoomAction, NavigateToRoomGoal
from birs_msgs.srv import StartSurvey
from birs_planner.ros import convert as rc

from node_control import node_pid, wait_for_new_pid

TRACKING_WITHIN_S = 5.0
TRACKING_ERROR_M = 0.3


class Respawn(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("respawn_check")
        cls.truth = collections.deque(maxlen=2000)
        cls.poses = []
        cls.lock = threading.Lock()
        rospy.Subscriber("/ground_truth/pose", PoseStamped, cls.on_truth, queue_size=50)
        rospy.Subscriber("/amcl_pose", PoseWithCovarianceStamped, cls.on_pose, queue_size=50)
        cls.nav = actionlib.SimpleActionClient("navigate_to_room", NavigateToRoomAction)
        assert cls.nav.wait_for_server(rospy.Duration(120)), "navigate_to_room never came up"
        rospy.wait_for_message("/amcl_pose", PoseWithCovarianceStamped, timeout=120)
        # the truth of the first drive's start: our own subscription may not have had a message yet
        deadline = time.monotonic() + 60
        while not cls.truth and time.monotonic() < deadline:
            time.sleep(0.1)
        assert cls.truth, "no /ground_truth/pose within 60 s"

    @classmethod
    def on_truth(cls, msg):
        with cls.lock:
            cls.truth.append((msg.header.stamp.to_sec(), rc.pose_to_xyyaw(msg.pose)))

    @classmethod
    def on_pose(cls, msg):
        """(arrival, error against the truth at the pose's stamp), measured now: the truth kept is recent."""
        stamp = msg.header.stamp.to_sec()
        x, y, _ = rc.pose_to_xyyaw(msg.pose.pose)
        tx, ty, _ = cls.truth_at(stamp)
        with cls.lock:
            cls.poses.append((time.monotonic(), math.hypot(x - tx, y - ty)))

    @classmethod
    def truth_at(cls, stamp):
        with cls.lock:
            return min(cls.truth, key=lambda s: abs(s[0] - stamp))[1]

    def drive(self, room, seconds):
        """Send a goal and wait until it has been driving for ``seconds``."""
        self.nav.send_goal(NavigateToRoomGoal(room=room))
        start = self.truth_at(rospy.get_time())
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and self.nav.get_state() in (GoalStatus.PENDING, GoalStatus.ACTIVE):
            x, y, _ = self.truth_at(rospy.get_time())
            if math.hypot(x - start[0], y - start[1]) > 1.0:
                break
            time.sleep(0.2)
        self.assertEqual(self.nav.get_state(), GoalStatus.ACTIVE, f"the goal to {room} is not driving")
        time.sleep(seconds)

    def test_1_kill_amcl_mid_drive(self):
        # corridor N: 40 m from W through door D04 and along the glass wall, 37 m of them after the kill
        self.drive("N", 3.0)
        old = node_pid("/amcl")
        os.kill(old, signal.SIGKILL)
        killed = time.monotonic()
        wait_for_new_pid("/amcl", old)
        tracked_at, error = None, None
        while time.monotonic() < killed + 30 and tracked_at is None:
            with self.lock:
                fresh = [p for p in self.poses if p[0] > killed]
            for arrived, error in fresh:
                if error < TRACKING_ERROR_M:
                    tracked_at = arrived
                    break
            time.sleep(0.1)
        self.assertIsNotNone(tracked_at, f"the respawned amcl never came within {TRACKING_ERROR_M} m (last {error})")
        print(f"amcl respawned and tracking {tracked_at - killed:.1f} s after kill -9 (error {error:.3f} m)", flush=True)
        self.assertLess(tracked_at - killed, TRACKING_WITHIN_S)
        self.assertTrue(self.nav.wait_for_result(rospy.Duration(240)), "the goal never finished")
        self.assertEqual(self.nav.get_state(), GoalStatus.SUCCEEDED, self.nav.get_goal_status_text())
        with self.lock:
            worst = max(error for arrived, error in self.poses if arrived > tracked_at)
        self.assertLess(worst, 0.5, f"after the restart amcl strayed {worst:.2f} m from the truth")

    def test_2_kill_follower_mid_goal(self):
        self.drive("W", 2.0)
        old = node_pid("/waypoint_follower")
        os.kill(old, signal.SIGKILL)
        killed = time.monotonic()
        time.sleep(1.5)  # the simulator's cmd_vel timeout is 0.5 s
        stopped = self.truth_at(rospy.get_time())
        time.sleep(1.0)
        x, y, _ = self.truth_at(rospy.get_time())
        self.assertLess(math.hypot(x - stopped[0], y - stopped[1]), 0.05, "the robot kept driving without its follower")
        wait_for_new_pid("/waypoint_follower", old)
        self.assertTrue(self.nav.wait_for_result(rospy.Duration(30)), "the orphan goal was never ended")
        self.assertEqual(self.nav.get_state(), GoalStatus.ABORTED)
        self.assertIn("restarted during this goal", self.nav.get_goal_status_text())
        print(f"the follower's orphan goal was aborted {time.monotonic() - killed:.1f} s after kill -9", flush=True)
        self.nav.send_goal(NavigateToRoomGoal(room="W"))
        self.assertTrue(self.nav.wait_for_result(rospy.Duration(240)), "the re-sent goal never finished")
        self.assertEqual(self.nav.get_state(), GoalStatus.SUCCEEDED, self.nav.get_goal_status_text())

    def test_3_kill_locator_mid_survey(self):
        rospy.wait_for_service("/locator/start_survey", timeout=60)
        survey = rospy.ServiceProxy("/locator/start_survey", StartSurvey)
        outcome = {}

        def call():
            try:
                outcome["response"] = survey(room="W", positions=70)
            except rospy.ServiceException as exc:
                outcome["error"] = exc
        caller = threading.Thread(target=call, daemon=True)
        caller.start()
        deadline = time.monotonic() + 30
        while not rospy.has_param("/locator/survey_in_progress") and time.monotonic() < deadline:
            time.sleep(0.2)
        self.assertTrue(rospy.has_param("/locator/survey_in_progress"), "the survey never started")
        time.sleep(2.0)
        old = node_pid("/locator")
        os.kill(old, signal.SIGKILL)
        caller.join(30)
        self.assertIn("error", outcome, f"the survey call did not fail with its locator: {outcome}")
        wait_for_new_pid("/locator", old)
        status = rospy.wait_for_message("/locator/survey_status", String, timeout=30)
        self.assertTrue(status.data.startswith("aborted: survey of W"), status.data)
        self.assertEqual(rospy.get_param("/locator/last_survey")["outcome"], "aborted")
        self.assertFalse(rospy.has_param("/locator/survey_in_progress"))


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "respawn_check", Respawn, sys.argv)
