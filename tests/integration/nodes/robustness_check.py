#!/usr/bin/env python3
"""rostest: unknown room, goal in a wall, NaN /initialpose, empty scan -> specific logged errors,
and every node of the stack is still running and answering afterwards. Then a fuzz of the
services and the operator GUI's JSON API (fuzz_requests.py, fixed seed): every request is
answered, no node dies, the database still loads."""
import math
import os
import sys
import threading
import unittest

import itertools

import actionlib
import rosnode
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseWithCovarianceStamped
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import LaserScan

from birs_msgs.msg import NavigateToRoomAction, NavigateToRoomGoal
from birs_msgs.srv import PlanSemanticPath
from birs_planner import bim
from birs_planner.ros import convert as rc

import fuzz_requests

NODES = ("/map_server", "/planner_server", "/waypoint_follower", "/amcl", "/merger", "/locator", "/simulator",
         "/operator_gui")
#: requests of each fuzz, the same ones every run (fixed seeds): about 8 s each on an idle 2-core machine
FUZZ_SERVICE_REQUESTS = 1500
FUZZ_GUI_REQUESTS = 6000


class RuntimeBadInput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("robustness_check")
        cls.logs = []
        cls.lock = threading.Lock()
        rospy.Subscriber("/rosout_agg", Log, cls.on_log, queue_size=200)
        rospy.Subscriber("/rosout", Log, cls.on_log, queue_size=200)
        rospy.wait_for_service("/birs/plan_semantic_path", timeout=120)
        cls.nav = actionlib.SimpleActionClient("navigate_to_room", NavigateToRoomAction)
        cls.move_base = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        assert cls.nav.wait_for_server(rospy.Duration(120)) and cls.move_base.wait_for_server(rospy.Duration(120))
        rospy.wait_for_message("/amcl_pose", PoseWithCovarianceStamped, timeout=120)

    @classmethod
    def on_log(cls, msg):
        with cls.lock:
            cls.logs.append((msg.name, msg.level, msg.msg))

    def logged(self, node, text, timeout=10.0):
        deadline = rospy.Time.now() + rospy.Duration(timeout)
        while rospy.Time.now() < deadline:
            with self.lock:
                if any(n == node and text in m and level >= Log.WARN for n, level, m in self.logs):
                    return True
            rospy.sleep(0.2)
        return False

    def assert_stack_alive(self):
        alive = set(rosnode.get_node_names())
        for node in NODES:
            self.assertIn(node, alive, f"{node} died")
        pinged = [n for n in NODES if rosnode.rosnode_ping(n, max_count=1)]
        self.assertEqual(sorted(pinged), sorted(NODES))
        r = rospy.ServiceProxy("/birs/plan_semantic_path", PlanSemanticPath)(start="W", goal="E", now="")
        self.assertTrue(r.success, r.message)

    def test_1_unknown_room(self):
        r = rospy.ServiceProxy("/birs/plan_semantic_path", PlanSemanticPath)(start="W", goal="Narnia", now="")
        self.assertFalse(r.success)
        self.assertIn("unknown room 'Narnia'", r.message)
        self.nav.send_goal(NavigateToRoomGoal(room="Narnia"))
        self.assertTrue(self.nav.wait_for_result(rospy.Duration(30)))
        self.assertEqual(self.nav.get_state(), GoalStatus.ABORTED)
        self.assertIn("unknown room 'Narnia'", self.nav.get_result().message)
        self.assertTrue(self.logged("/waypoint_follower", "unknown room 'Narnia'"))
        self.assert_stack_alive()

    def test_2_goal_in_a_wall(self):
        goal = MoveBaseGoal()
        goal.target_pose.header.frame_id = "map"
        goal.target_pose.pose = rc.pose_xyyaw(4.0, 10.0, 0.0)  # the concrete wall x = 4
        self.move_base.send_goal(goal)
        self.assertTrue(self.move_base.wait_for_result(rospy.Duration(60)))
        self.assertEqual(self.move_base.get_state(), GoalStatus.ABORTED)
        self.assertIn("occupied", self.move_base.get_goal_status_text())
        self.assertTrue(self.logged("/waypoint_follower", "is occupied"))
        self.assert_stack_alive()

    def test_3_nan_initial_pose(self):
        pub = rospy.Publisher("/initialpose", PoseWithCovarianceStamped, queue_size=1, latch=True)
        msg = PoseWithCovarianceStamped()
        msg.header.frame_id = "map"
        msg.header.stamp = rospy.Time.now()
        msg.pose.pose = rc.pose_xyyaw(math.nan, 15.0, 0.0)
        msg.pose.covariance = [0.25 if i in (0, 7) else 0.0 for i in range(36)]
        msg.pose.covariance[35] = 0.07
        rospy.sleep(1.0)
        pub.publish(msg)
        self.assertTrue(self.logged("/amcl", "initial pose with NaN"), "amcl logged no error for a NaN initial pose")
        pose = rospy.wait_for_message("/amcl_pose", PoseWithCovarianceStamped, timeout=30)
        self.assertTrue(math.isfinite(pose.pose.pose.position.x))
        self.assert_stack_alive()

    def test_4_empty_scan(self):
        pub = rospy.Publisher("/scan", LaserScan, queue_size=1)
        rospy.sleep(1.0)
        scan = LaserScan()
        scan.header.frame_id = "laser"
        scan.header.stamp = rospy.Time.now()
        scan.angle_min, scan.angle_max, scan.angle_increment = -1.0, 1.0, 0.1
        scan.range_min, scan.range_max = 0.1, 30.0
        for _ in range(5):
            pub.publish(scan)
            rospy.sleep(0.2)
        self.assertTrue(self.logged("/merger", "empty scan"),
                        "the merger logged nothing about the empty scan")
        self.assertTrue(self.logged("/amcl", "unusable scan"),
                        "amcl logged nothing about the empty scan")
        self.assert_stack_alive()

    def test_5_fuzzed_service_requests(self):
        proxies, answered, refused, failures = {}, 0, 0, []
        count = int(rospy.get_param("~fuzz_service_requests", FUZZ_SERVICE_REQUESTS))
        for name, srv, request in itertools.islice(fuzz_requests.service_cases(fuzz_requests.rng_for(5)), count):
            proxy = proxies.get(name) or proxies.setdefault(name, rospy.ServiceProxy(name, srv, persistent=False))
            try:
                response = proxy(**request)
                answered += 1
                refused += not response.success
                self.assertTrue(response.success or response.message, f"{name}: refused without saying why")
            except rospy.ServiceException as exc:  # the handler raised: a traceback in the node
                failures.append(f"{name}({str(request)[:200]}): {exc}")
        print(f"service fuzz: {answered} requests answered ({refused} refused with a message), "
              f"{len(failures)} handler failures", flush=True)
        self.assertEqual(failures, [])
        self.assertEqual(answered, count)
        bim.read(os.path.join(os.environ["ROS_HOME"], "rostest_robustness.birs.xml"))  # still loads, finite
        self.assert_stack_alive()

    def test_6_fuzzed_gui_api(self):
        url = rospy.get_param("/operator_gui/url")
        port = int(url.rstrip("/").rsplit(":", 1)[1])
        statuses, failures = {}, []
        count = int(rospy.get_param("~fuzz_gui_requests", FUZZ_GUI_REQUESTS))
        for method, path, body, headers in itertools.islice(fuzz_requests.gui_cases(fuzz_requests.rng_for(6), port),
                                                            count):
            status = fuzz_requests.send_http(port, method, path, body, headers)
            statuses[status] = statuses.get(status, 0) + 1
            if not isinstance(status, int) or status >= 500 and status != 503:
                failures.append(f"{method} {path[:80]} {(body or b'')[:80]!r}: {status}")
        print(f"GUI fuzz: {sum(statuses.values())} requests, statuses {sorted(statuses.items(), key=str)}",
              flush=True)
        self.assertEqual(failures[:10], [])
        self.assertEqual(sum(statuses.values()), count)
        self.assertEqual(fuzz_requests.send_http(port, "GET", "/api/status", None, {"Host": f"127.0.0.1:{port}"}), 200)
        self.assert_stack_alive()


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "robustness_check", RuntimeBadInput, sys.argv)
