#!/usr/bin/env python3
"""rostest (storeys.test): NavigateToRoom from storey 0 to storey 1 through the simulated lift on
the sample building, then the robot carried back; asserting on the route, the localization error
after each switch, what the database and the merger hold per storey, and the operator page."""
import json
import math
import os
import sys
import threading
import time
import unittest
import urllib.request

import numpy as np
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from nav_msgs.msg import OccupancyGrid

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "tools"))
from scenario import StackClient  # noqa: E402

from birs_msgs.msg import LiftRequest, StoreyChange  # noqa: E402
from birs_msgs.srv import GetRoomCoverage, SetStorey  # noqa: E402
from birs_planner import bim  # noqa: E402
from birs_planner.ros import convert as rc  # noqa: E402

NOW = bim.parse_time("2026-12-01")
LOWER, UPPER = "Niveau 0", "Niveau 1"
LIFT_XY = (61.5, 15.0)
TRACKING_S = 5.0  # the issue: error < 0.3 m within 5 s after the switch
MAX_ERROR_M = 0.3


class Storeys(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("storeys_check")
        cls.database = rospy.get_param("~database")
        cls.stack = StackClient()
        cls.stack.wait_ready(180)
        cls.lock = threading.Lock()
        cls.changes, cls.requests, cls.merged = [], [], None
        cls.merged_at_ride = None  # storey 0's merged map when the robot called the lift
        rospy.Subscriber("/birs/storey", StoreyChange, lambda m: cls.changes.append(m), queue_size=10)
        rospy.Subscriber("/birs/lift_requests", LiftRequest, cls.on_request, queue_size=10)
        rospy.Subscriber("/merged_map", OccupancyGrid, cls.on_merged, queue_size=1, buff_size=2 ** 24)
        deadline = time.monotonic() + 120
        while not cls.changes:  # latched: the storey the stack started on
            if time.monotonic() > deadline:
                raise RuntimeError("no /birs/storey from the map server")
            time.sleep(0.1)
        while not rospy.has_param("/operator_gui/url"):
            if time.monotonic() > deadline:
                raise RuntimeError("operator_gui never set /operator_gui/url")
            time.sleep(0.5)
        cls.url = rospy.get_param("/operator_gui/url")

    @classmethod
    def on_merged(cls, msg):
        with cls.lock:
            cls.merged = msg

    @classmethod
    def on_request(cls, msg):
        with cls.lock:
            cls.requests.append(msg)
            if msg.active and cls.merged_at_ride is None:
                cls.merged_at_ride = cls.merged

    @classmethod
    def gui_status(cls):
        with urllib.request.urlopen(cls.url.rstrip("/") + "/api/status", timeout=10) as resp:
            return json.loads(resp.read())

    def wait_for(self, condition, timeout, what):
        deadline = time.monotonic() + timeout
        while not condition():
            self.assertLess(time.monotonic(), deadline, what)
            time.sleep(0.1)

    def tracking_after(self, samples, switched, label):
        """Samples after the switch: within TRACKING_S s the error is < MAX_ERROR_M and stays so."""
        after = [s for s in samples if s[0] >= switched]
        settled = [s for s in after if s[0] >= switched + TRACKING_S]
        self.assertTrue(settled, f"{label}: no localization sample later than {TRACKING_S} s after the switch")
        stats = StackClient.localization_stats(settled)
        print(f"{label}: after the switch {StackClient.localization_stats(after)}; from {TRACKING_S} s on {stats}")
        self.assertLess(stats["max_error_m"], MAX_ERROR_M, f"{label}: not tracking {TRACKING_S} s after the switch")

    def test_1_bad_switches_change_nothing(self):
        set_storey = rospy.ServiceProxy("/birs/set_storey", SetStorey)
        before = len(self.changes)
        r = set_storey(storey="Niveau 9")
        self.assertFalse(r.success)
        self.assertIn("Niveau 9", r.message)
        self.assertIn(LOWER, r.message)  # the known storeys
        pose = rc.pose_with_covariance_stamped("map", rospy.Time.now(), (200.0, 15.0, 0.0), [0.0] * 36)
        r = set_storey(storey=UPPER, has_pose=True, pose=pose)
        self.assertFalse(r.success)
        self.assertIn("off the map", r.message)
        time.sleep(1.0)
        self.assertEqual(len(self.changes), before, "a refused switch must not announce a storey")
        self.assertEqual(self.changes[-1].storey, LOWER)

    def test_2_drive_to_a_room_on_storey_1_through_the_lift(self):
        before = bim.read(self.database)
        upper_goal = before.room("PLATEAU NORD")
        state, result, samples = self.stack.drive("PLATEAU NORD", 300)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        print("drive:", result.message)
        landing = before.room("PALIER EST")
        self.assertEqual(result.rooms_crossed[-2:], [landing.id, upper_goal.id])
        rides = [m for m in self.changes if m.transition]
        self.assertEqual([(m.previous, m.storey) for m in rides], [(LOWER, UPPER)])
        self.assertTrue(rides[0].has_pose)
        with self.lock:
            requests = list(self.requests)
        self.assertTrue(requests and requests[0].active and requests[-1].active is False, requests)
        self.assertIn("riding lift ASCENSEUR A1", requests[0].message)
        # the truth after the ride is on the new storey at the lift: the filter tracks it
        self.tracking_after(samples, rides[0].header.stamp.to_sec(), "after the lift ride")

        after = bim.read(self.database)
        touched = {r.id for r in after.rooms if r.last_scan != before.room(r.id).last_scan}
        on = {r.id: r.storey for r in after.rooms}
        self.assertIn(upper_goal.id, touched)
        self.assertIn(landing.id, touched)
        self.assertEqual({r for r in touched if on[r] == LOWER}, {before.room("CORRIDOR EST").id},
                         "on storey 0 only the room it started in and drove through is visited")
        self.assertNotIn(before.room("PLATEAU SUD").id, touched)
        # the merger measures storey 1 now: its coverage is of storey 1's rooms only
        coverage = rospy.ServiceProxy("/merger/get_coverage", GetRoomCoverage)(since=rospy.Time(0))
        measured = {c.room_id: c.total for c in coverage.rooms}
        self.assertTrue(measured and all(on[r] == UPPER for r in measured), measured)
        self.assertGreater(measured[upper_goal.id], 0.2)
        # the operator page follows the robot to storey 1
        self.wait_for(lambda: self.gui_status().get("active_storey") == UPPER, 10, "the page is not on storey 1")
        type(self).upper_coverage = measured

    def test_3_carried_back_to_storey_0_its_map_was_kept_apart(self):
        with self.lock:
            kept = self.merged_at_ride
        self.assertIsNotNone(kept, "no /merged_map of storey 0 when the robot called the lift")
        first = len(self.changes)
        self.stack.recording = True
        pose = rc.pose_with_covariance_stamped("map", rospy.Time.now(), (LIFT_XY[0], LIFT_XY[1] - 1.0, -1.5708),
                                               [0.0] * 36)
        r = rospy.ServiceProxy("/birs/set_storey", SetStorey)(storey=LOWER, has_pose=True, pose=pose)
        self.assertTrue(r.success, r.message)
        self.wait_for(lambda: len(self.changes) > first, 10, "no /birs/storey after set_storey")
        switched = self.changes[-1].header.stamp.to_sec()
        # the first merged map of storey 0 after the switch: storey 1's scans are not in it
        with self.lock:
            type(self).merged = None
        self.wait_for(lambda: type(self).merged is not None, 20, "no /merged_map after switching back")
        with self.lock:
            back = type(self).merged
        a = np.asarray(kept.data, dtype=np.int16).reshape(kept.info.height, kept.info.width)
        b = np.asarray(back.data, dtype=np.int16).reshape(back.info.height, back.info.width)
        self.assertEqual(a.shape, b.shape, "storey 0's merged map changed size")
        # storey 1's open plateau lies over storey 0's M106 / CORRIDOR NORD wall (y = 26, x 34..56):
        # had storey 1's scans been merged into storey 0's map, that wall would have turned free
        res, (ox, oy) = kept.info.resolution, (kept.info.origin.position.x, kept.info.origin.position.y)
        row = int((26.0 - oy) / res)
        cols = slice(int((36.0 - ox) / res), int((54.0 - ox) / res))
        wall_before = (a[row - 2:row + 3, cols] >= 50).any(axis=0)
        wall_after = (b[row - 2:row + 3, cols] >= 50).any(axis=0)
        self.assertTrue(wall_before.mean() > 0.8, "the wall at y = 26 is not in storey 0's merged map")
        self.assertGreaterEqual(wall_after.mean(), wall_before.mean() - 0.05, "storey 1's scans reached storey 0's map")
        changed = float(np.mean((a >= 50) != (b >= 50)))
        print(f"storey 0's merged map: {changed:.4%} of cells changed occupancy over the stay on storey 1")
        self.assertLess(changed, 0.01)
        # carried: the filter is on the given pose within 5 s
        time.sleep(TRACKING_S + 3.0)
        self.stack.recording = False
        samples = [s for s in self.stack.samples if s[0] >= switched]
        self.tracking_after(samples, switched, "after being carried")
        self.wait_for(lambda: self.gui_status().get("active_storey") == LOWER, 10, "the page is not back on storey 0")


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "storeys", Storeys)
