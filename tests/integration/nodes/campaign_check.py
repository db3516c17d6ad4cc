#!/usr/bin/env python3
"""rostest: scan campaigns on the sample building (see campaign.test), asserting on what the
result, the report and the database say, and on the robot's measured coverage."""
import json
import os
import subprocess
import sys
import time
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "tools"))
from scenario import StackClient  # noqa: E402

from birs_msgs.msg import ScanCampaignAction, ScanCampaignGoal  # noqa: E402
from birs_msgs.srv import GetRoomCoverage  # noqa: E402
from birs_planner import bim  # noqa: E402
from birs_planner.model.campaign import DONE, SKIPPED_CLOSED, SKIPPED_HAZARD  # noqa: E402

NOW = bim.parse_time("2026-12-01")
TARGET = 0.8


def measured_coverage():
    r = rospy.ServiceProxy("/merger/get_coverage", GetRoomCoverage)(since=rospy.Time(0))
    return {c.room_id: c.total for c in r.rooms}


class ScanCampaign(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("campaign_check")
        cls.database = rospy.get_param("~database")
        cls.stack = StackClient()
        cls.stack.wait_ready(180)
        cls.client = actionlib.SimpleActionClient("/birs/scan_campaign", ScanCampaignAction)
        if not cls.client.wait_for_server(rospy.Duration(60)):
            raise RuntimeError("no /birs/scan_campaign action server")

    def run_campaign(self, goal, timeout, on_feedback=None):
        feedback = []

        def keep(f):
            feedback.append(f)
            if on_feedback is not None:
                on_feedback(f)
        self.client.send_goal(goal, feedback_cb=keep)
        deadline = time.monotonic() + timeout
        while not self.client.wait_for_result(rospy.Duration(0.5)):
            self.assertLess(time.monotonic(), deadline, "the campaign did not end in time")
        return self.client.get_state(), self.client.get_result(), feedback

    def test_1_every_room_older_than_30_days(self):
        before = bim.read(self.database)
        state, result, feedback = self.run_campaign(ScanCampaignGoal(older_than_days=30), 600)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        # older than 30 days at the stack's clock when the campaign began (2026-12-01 + sim time)
        began = bim.parse_time(result.campaign.started)
        self.assertGreaterEqual(began, NOW)
        old = {r.id for r in before.rooms_on(before.storey_name())
               if r.last_scan is None or (began - r.last_scan).total_seconds() > 30 * 86400}
        rooms = {r.room_id: r for r in result.campaign.rooms}
        print("campaign:", result.message)
        for r in result.campaign.rooms:
            print(f"  {r.room:20s} {r.outcome:22s} {r.coverage_before:6.2f} -> {r.coverage_after:6.2f} "
                  f"{r.viewpoints_driven}/{len(r.viewpoints)} viewpoints, {r.distance_m:.1f} m: {r.reason}")
        self.assertEqual(set(rooms), old, "the campaign is over exactly the rooms older than 30 days")
        hazard = before.room("CORRIDOR SUD 1")
        self.assertEqual(rooms[hazard.id].outcome, SKIPPED_HAZARD)
        self.assertIn("confirm_hazard", rooms[hazard.id].reason)
        closed = before.room("ATELIER")
        self.assertEqual(rooms[closed.id].outcome, SKIPPED_CLOSED, rooms[closed.id].reason)
        self.assertTrue(rooms[closed.id].reason)
        reachable = [r for r in result.campaign.rooms if r.room_id not in (hazard.id, closed.id)]
        self.assertTrue(reachable)
        measured = measured_coverage()
        for r in reachable:
            self.assertEqual(r.outcome, DONE, f"{r.room}: {r.reason}")
            self.assertGreaterEqual(r.coverage_after, TARGET, r.room)
            self.assertGreaterEqual(measured[r.room_id], TARGET, f"{r.room}: the merger's coverage now")
        # the feedback followed the rooms, and the result's totals agree with its rooms
        self.assertTrue(feedback)
        # room i of N counts the rooms it drives to, not those the plan skipped (never started)
        visited = [r for r in result.campaign.rooms if r.started]
        self.assertEqual({f.room_count for f in feedback}, {len(visited)})
        self.assertEqual(sorted({f.room_index for f in feedback}), list(range(1, len(visited) + 1)))
        self.assertEqual(result.rooms_done, len(reachable))
        self.assertEqual(result.rooms_skipped, 2)
        self.assertAlmostEqual(result.distance_m, sum(r.distance_m for r in result.campaign.rooms), places=3)
        # the report says the same
        with open(os.path.join(result.report, "report.json")) as f:
            report = json.load(f)
        entry = next(c for c in report["campaigns"] if c["id"] == result.campaign.id)
        self.assertEqual({x["room_id"]: x["outcome"] for x in entry["rooms"]}, {k: v.outcome for k, v in rooms.items()})
        for x in entry["rooms"]:
            if x["coverage_after"] is not None:
                self.assertAlmostEqual(x["coverage_after"], rooms[x["room_id"]].coverage_after, places=6)
        # the database: the campaign, each scanned room's new scan date and coverage
        after = bim.read(self.database)
        stored = next(c for c in after.campaigns if c.id == result.campaign.id)
        self.assertEqual(stored.state, "succeeded")
        self.assertEqual(stored.report, result.report)
        for r in reachable:
            room = after.room(r.room_id)
            self.assertIsNotNone(room.last_scan, room.label)
            self.assertGreaterEqual(room.last_scan, NOW, f"{room.label}: scan date not renewed")
            self.assertGreaterEqual(room.coverage, TARGET, room.label)

    def test_2_a_restarted_campaign_server_resumes(self):
        rooms = ["CORRIDOR NORD", "BUREAU"]  # next to where the first campaign ends (OPEN SPACE)
        killed = {}

        def kill_after_first_room(f):
            if f.room_index == 2 and not killed:
                killed["at"] = f.room
                subprocess.run(["rosnode", "kill", "/campaign_server"], check=False, capture_output=True)
        goal = ScanCampaignGoal(rooms=rooms, older_than_days=0)
        self.client.send_goal(goal, feedback_cb=kill_after_first_room)
        deadline = time.monotonic() + 300
        while not killed and time.monotonic() < deadline:
            time.sleep(0.5)
        self.assertTrue(killed, "the campaign never reached its second room")
        # the respawned server resumes from the database: wait for the campaign to end there
        b = bim.read(self.database)
        campaign_id = b.campaigns[-1].id
        while time.monotonic() < deadline:
            b = bim.read(self.database)
            c = next(x for x in b.campaigns if x.id == campaign_id)
            if c.state != "running":
                break
            time.sleep(2.0)
        self.assertEqual(c.state, "succeeded", c.message)
        first = c.rooms[0]
        self.assertEqual([r.outcome for r in c.rooms], [DONE, DONE], [r.reason for r in c.rooms])
        self.assertTrue(c.report)
        for r in c.rooms:
            self.assertGreaterEqual(r.coverage_after, TARGET)
        self.assertGreaterEqual(first.ended, first.started)


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "campaign_check", ScanCampaign)
