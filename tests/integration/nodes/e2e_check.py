#!/usr/bin/env python3
"""rostest: the paper's scenario end to end, asserting on outcomes (see e2e_scenario.test)."""
import math
import os
import sys
import time
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "tools"))
from scenario import GOAL_ROOM, START_ROOM, StackClient, check_database, scenario_truth  # noqa: E402

from birs_msgs.msg import LocalizationStatus  # noqa: E402
from birs_msgs.srv import Export, GetBuilding  # noqa: E402
from birs_planner import bim
from birs_planner.ros import convert as rc  # noqa: E402


def amcl_update_summary(statuses):
    """Where AMCL's time went: percentiles of its updates' duration, wait and lag, cloud sizes."""
    import numpy as np
    ran = [s for s in statuses if s.updated]
    if not ran:
        return {"updates": 0}

    def pct(values):
        return [round(float(v), 3) for v in np.percentile(values, [50, 90, 99, 100])]
    return {"updates": len(ran), "duration_s_p50_p90_p99_max": pct([s.update_duration for s in ran]),
            "waited_s": pct([s.waited for s in ran]), "lag_s": pct([s.lag for s in ran]),
            "particles": pct([s.particles for s in ran]), "beams_min": min(s.beams for s in ran),
            "late_updates": ran[-1].late_updates, "position_std_max": round(max(s.position_std for s in ran), 3)}


class PaperScenario(unittest.TestCase):
    def test_scenario(self):
        rospy.init_node("e2e_check")
        database = rospy.get_param("~database")
        stack = StackClient()
        self.statuses = []
        rospy.Subscriber("/amcl_status", LocalizationStatus, self.statuses.append, queue_size=50)
        stack.wait_ready(180)
        if rospy.get_param("~cpu_hog", False):
            self.assert_cpu_hog_is_spinning()
        obstacles, anchors = scenario_truth()
        building = bim.read(database)
        hazard = building.room("S1")

        out = stack.plan(START_ROOM, GOAL_ROOM)
        self.assertTrue(out.success, out.message)
        out_ids = [s.id for s in out.semantic_path if s.kind == s.ROOM]
        self.assertNotIn(hazard.id, out_ids, "the outbound route crosses the high-hazard room")
        self.assertIn(hazard.label, out.avoided_hazards)
        self.assertFalse(out.warning)

        state, result, samples = stack.drive(GOAL_ROOM, 600)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message if result else "no result")
        crossed = [list(result.rooms_crossed)]
        truth = rospy.wait_for_message("/ground_truth/pose", PoseStamped, timeout=10)
        x, y, _ = rc.pose_to_xyyaw(truth.pose)
        self.assertTrue(building.room("E").contains(x, y), f"robot at ({x:.2f}, {y:.2f}) is not in {GOAL_ROOM}")
        stats = stack.localization_stats(samples)
        rospy.loginfo("e2e: outbound localization %s", stats)
        self.assertGreater(stats["samples"], 100)
        self.assertLess(stats["mean_error_m"], 0.15, f"AMCL mean error {stats}")

        changes = stack.changes(commit=True)
        rospy.loginfo("e2e: %d map changes: %s", len(changes), ", ".join(
            f"{c.kind} ({c.center.x:.2f}, {c.center.y:.2f}) {c.size.x:.2f}x{c.size.y:.2f}" for c in changes))
        pallet = obstacles[0]
        near = [c for c in changes if c.kind == c.NEW_OBSTACLE
                and math.hypot(c.center.x - pallet["x"], c.center.y - pallet["y"]) < 0.3]
        self.assertEqual(len(near), 1, f"pallet not found within 0.3 m: {[(c.center.x, c.center.y) for c in changes]}")
        around = [c for c in changes if math.hypot(c.center.x - pallet["x"], c.center.y - pallet["y"]) < 1.5]
        self.assertEqual(len(around), 1, "the pallet is not exactly one obstacle: "
                         f"{[(c.kind, round(c.center.x, 2), round(c.center.y, 2)) for c in around]}")

        survey = stack.survey(GOAL_ROOM)
        self.assertTrue(survey.success, survey.message)
        found = {e.id: e for e in survey.equipment}
        self.assertEqual(set(found), set(anchors))
        for aid, a in anchors.items():
            e = found[aid]
            self.assertLess(math.hypot(e.position.x - a["x"], e.position.y - a["y"]), 0.3, f"{aid} too far")
            self.assertEqual(e.room_id, building.room_at(a["x"], a["y"], building.storey_name()).id, f"{aid} in the wrong room")

        back = stack.plan(GOAL_ROOM, START_ROOM)
        self.assertTrue(back.success, back.message)
        back_ids = [s.id for s in back.semantic_path if s.kind == s.ROOM]
        self.assertNotEqual(back_ids[1:-1], out_ids[1:-1][::-1], "the return trip repeats the outbound rooms")
        state, result, back_samples = stack.drive(START_ROOM, 600)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message if result else "no result")
        crossed.append(list(result.rooms_crossed))
        whole = stack.localization_stats(stack.samples)
        rospy.loginfo("e2e: localization over the whole scenario %s", whole)
        rospy.loginfo("e2e: amcl updates %s", amcl_update_summary(self.statuses))
        self.assertLess(whole["max_error_m"], 0.5, f"AMCL strayed: {whole}")

        # nothing written to the database is lost: reload it and compare with the server's view
        served = rospy.ServiceProxy("/birs/get_building", GetBuilding)()
        stored = bim.read(database)
        self.assertEqual({q.id: q.room_id for q in stored.equipment}, {q.id: q.room_id for q in served.equipment})
        self.assertEqual(sorted(c.id for c in stored.changes), sorted(c.id for c in served.changes))
        self.assertTrue(any(math.hypot(c.center[0] - pallet["x"], c.center[1] - pallet["y"]) < 0.3
                            for c in stored.changes))
        served_scans = {r.id: r.last_scan for r in served.rooms}
        for r in stored.rooms:
            self.assertEqual(bim.format_time(r.last_scan), served_scans[r.id], r.name)
        for rid in out_ids + back_ids:
            self.assertIsNotNone(stored.room_by_id(rid).last_scan, "a crossed room was not marked visited")

        # the database's content, not only its ids: positions, rooms, dates, other storeys untouched
        items, problems = check_database(database, building, anchors, stack.span(),
                                         {aid: (e.position.x, e.position.y) for aid, e in found.items()},
                                         served.active_storey)
        for e in items:
            rospy.loginfo("e2e: database %s", e)
        self.assertEqual(problems, [], "the final database is wrong")
        self.wait_for_missions(database, 3)
        directory = self.assert_findings_exported(pallet, anchors, building)
        self.assert_report(directory, crossed, building)

    def wait_for_missions(self, database, count, timeout=30.0):
        """The merger records a mission just after its end: wait until the database has ``count``."""
        deadline = time.time() + timeout
        while len(bim.read(database).missions) < count and time.time() < deadline:
            time.sleep(0.5)

    def assert_report(self, directory, crossed, building):
        """The mission report lists two drives and the survey; each drive lists every room it
        crossed, with coverage > 0 during it (issue 20)."""
        import json
        with open(os.path.join(directory, "report.json"), encoding="utf-8") as f:
            report = json.load(f)
        missions = report["missions"]
        rospy.loginfo("e2e: report missions %s", [(m["kind"], m["goal"], m["outcome"], m["distance_m"],
                                                   [(v["room"], v["coverage_mission"]) for v in m["visits"]])
                                                  for m in missions])
        self.assertEqual([(m["kind"], m["outcome"]) for m in missions],
                         [("navigate", "succeeded"), ("survey", "succeeded"), ("navigate", "succeeded")])
        for m, rooms in zip([missions[0], missions[2]], crossed):
            seen = {v["room_id"]: v["coverage_mission"] for v in m["visits"]}
            for rid in rooms:
                self.assertIn(rid, seen, f"{building.room_by_id(rid).label} crossed but not in the report")
                self.assertGreater(seen[rid] or 0.0, 0.0, f"{building.room_by_id(rid).label}: no coverage")
            self.assertGreater(m["distance_m"], 10.0)
            self.assertLess(m["localization"]["error_mean_m"], 0.15)
        self.assertTrue(os.path.getsize(os.path.join(directory, "report.html")) > 10000)

    def assert_findings_exported(self, pallet, anchors, building):
        """The export service's BCF has a topic on the pallet and one per UWB item; its as-found
        IFC holds both items in the goal room (issue 20). Returns the export's directory."""
        from bcf.bcfxml import load
        r = rospy.ServiceProxy("/birs/export", Export)(name="e2e", bcf_version="")
        self.assertTrue(r.success, r.message)
        rospy.loginfo("e2e: export %s", r.message.replace("\n", "; "))
        with load(os.path.join(r.directory, "findings.bcfzip")) as bcf:
            views = []
            for handler in bcf.topics.values():
                (viewpoint,) = handler.viewpoints.values()
                at = viewpoint.visualization_info.orthogonal_camera.camera_view_point
                views.append((handler.topic.topic_type, "equipment" in handler.topic.labels, at.x, at.y))
        on_pallet = [v for v in views if not v[1] and math.hypot(v[2] - pallet["x"], v[3] - pallet["y"]) < 0.3]
        self.assertEqual(len(on_pallet), 1, f"no single BCF topic on the pallet: {views}")
        for aid, a in anchors.items():
            near = [v for v in views if v[1] and math.hypot(v[2] - a["x"], v[3] - a["y"]) < 0.3]
            self.assertEqual(len(near), 1, f"no single BCF topic on {aid}: {views}")
        self.assertEqual(sum(1 for v in views if v[1]), len(anchors))
        as_found = bim.read(os.path.join(r.directory, "as_found.ifc"))
        goal = building.room(GOAL_ROOM)
        self.assertEqual({q.id: q.room_id for q in as_found.equipment}, {aid: goal.id for aid in anchors})
        return r.directory

    def assert_cpu_hog_is_spinning(self):
        """The busy machine is there: the hog's process is alive, runnable and its CPU time grows.
        How much CPU the scheduler gives it depends on the machine, not on the product: not asserted."""
        pid = rospy.get_param("/cpu_hog/pid")

        def state_and_cpu_ticks():
            try:
                with open(f"/proc/{pid}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except FileNotFoundError:
                self.fail(f"the CPU hog (pid {pid}) is not running")
            return fields[0], int(fields[11]) + int(fields[12])
        state, before = state_and_cpu_ticks()
        self.assertEqual(state, "R", f"the CPU hog (pid {pid}) is not spinning: state {state}")
        deadline = time.monotonic() + 10.0
        while state_and_cpu_ticks()[1] == before and time.monotonic() < deadline:
            time.sleep(0.1)
        self.assertGreater(state_and_cpu_ticks()[1], before, f"the CPU hog (pid {pid}) got no CPU time in 10 s")

if __name__ == "__main__":
    rostest.rosrun("birs_tests", "e2e_check", PaperScenario, sys.argv)
