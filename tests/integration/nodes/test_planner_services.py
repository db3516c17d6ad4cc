#!/usr/bin/env python3
"""rostest: every planner_server service, with good and bad requests."""
import math
import sys
import unittest

import rospy
import rostest

from birs_msgs.msg import Equipment, MapChange, Mission, RoomCoverage, RoomVisit
from birs_msgs.msg import Fleet, RobotStatus
from birs_msgs.srv import (Export, GetBuilding, GetWeights, MarkVisited, PlanSemanticPath, RecordMission,
                           RegisterEquipment, ReservePassage, SetMapChanges, SetRoomAttributes, SetWeights)
from birs_planner import bim


def proxy(name, srv):
    rospy.wait_for_service("/birs/" + name, timeout=60)
    return rospy.ServiceProxy("/birs/" + name, srv)


class PlannerServices(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_planner_services")
        cls.plan = proxy("plan_semantic_path", PlanSemanticPath)
        cls.get_building = proxy("get_building", GetBuilding)
        cls.get_weights = proxy("get_weights", GetWeights)
        cls.set_weights = proxy("set_weights", SetWeights)
        cls.set_room = proxy("set_room_attributes", SetRoomAttributes)
        cls.mark_visited = proxy("mark_visited", MarkVisited)
        cls.register = proxy("register_equipment", RegisterEquipment)
        cls.set_changes = proxy("set_map_changes", SetMapChanges)
        cls.export = proxy("export", Export)
        cls.record_mission = proxy("record_mission", RecordMission)
        cls.database = rospy.get_param("~database")

    def names(self, response):
        return [s.name for s in response.semantic_path if s.kind == s.ROOM]

    def test_01_get_building(self):
        r = self.get_building()
        self.assertTrue(r.success)
        self.assertEqual(len(r.rooms), 18)  # of both storeys: 15 on Niveau 0, 3 on Niveau 1
        self.assertEqual(len(r.doors), 21)
        self.assertEqual((list(r.storeys), r.active_storey), (["Niveau 0", "Niveau 1"], "Niveau 0"))
        n = next(room for room in r.rooms if room.name == "N")
        self.assertTrue(n.has_curtain_wall)
        self.assertIn("Glass", n.wall_materials)
        s1 = next(room for room in r.rooms if room.name == "S1")
        self.assertEqual(s1.hazard_level, "high")

    def test_02_plan_detour_around_hazard(self):
        r = self.plan(start="CORRIDOR OUEST", goal="E", now="")
        self.assertTrue(r.success, r.message)
        self.assertEqual(self.names(r), ["CORRIDOR OUEST", "CORRIDOR NORD", "CORRIDOR EST"])
        self.assertFalse(r.warning)
        self.assertEqual(list(r.avoided_hazards), ["CORRIDOR SUD 1"])
        self.assertIn("detour", r.message)
        self.assertEqual(len(r.waypoints.poses), 5)
        self.assertEqual(r.waypoints.header.frame_id, "map")
        self.assertAlmostEqual(r.total_weight, sum(s.weight for s in r.semantic_path))

    def test_03_plan_bad_requests(self):
        r = self.plan(start="W", goal="Nowhere", now="")
        self.assertFalse(r.success)
        self.assertIn("unknown room 'Nowhere'", r.message)
        r = self.plan(start="W", goal="E", now="yesterday")
        self.assertFalse(r.success)
        self.assertIn("ISO 8601", r.message)

    def test_04_weights_round_trip_and_validation(self):
        w = self.get_weights().weights
        self.assertEqual((w.material_curtain_wall, w.door_pull, w.hazard_high), (12, 6, 500))
        w.material_curtain_wall = 40.0
        r = self.set_weights(weights=w)
        self.assertTrue(r.success, r.message)
        self.assertEqual(self.get_weights().weights.material_curtain_wall, 40.0)
        self.assertEqual(bim.read(self.database).weights.material_curtain_wall, 40.0)  # persisted
        for field, value in (("door_push", -1.0), ("area_small", math.nan), ("scan_old_above_days", 3.0)):
            bad = self.get_weights().weights
            setattr(bad, field, value)
            r = self.set_weights(weights=bad)
            self.assertFalse(r.success)
            self.assertIn(field if field != "scan_old_above_days" else "scan_recent_below_days", r.message)
        self.assertEqual(self.get_weights().weights.door_push, 2.0)
        w.material_curtain_wall = 12.0
        self.assertTrue(self.set_weights(weights=w).success)

    def test_05_room_attributes(self):
        r = self.set_room(room="S2", last_scan="2026-11-30", hazard_level="low", construction_activity="Painting",
                          clear_construction_activity=False)
        self.assertTrue(r.success, r.message)
        self.assertEqual((r.room.hazard_level, r.room.construction_activity), ("low", "Painting"))
        self.assertTrue(r.room.last_scan.startswith("2026-11-30"))
        stored = bim.read(self.database).room("S2")
        self.assertEqual(stored.hazard_level, "low")
        for kwargs, expected in (({"room": "Atlantis"}, "unknown room"),
                                 ({"room": "S2", "hazard_level": "extreme"}, "hazard_level"),
                                 ({"room": "S2", "last_scan": "31/12/2026"}, "ISO 8601")):
            r = self.set_room(**{"last_scan": "", "hazard_level": "", "construction_activity": "",
                                 "clear_construction_activity": False, **kwargs})
            self.assertFalse(r.success)
            self.assertIn(expected, r.message)
        r = self.set_room(room="S2", last_scan="never", hazard_level="none", construction_activity="",
                          clear_construction_activity=True)
        self.assertTrue(r.success)
        self.assertEqual((r.room.last_scan, r.room.hazard_level, r.room.construction_activity), ("", "none", ""))

    def test_06_mark_visited_changes_the_return_trip(self):
        out = self.plan(start="W", goal="E", now="")
        visited = [s.id for s in out.semantic_path if s.kind == s.ROOM]
        r = self.mark_visited(rooms=visited, time="2026-12-01")
        self.assertTrue(r.success, r.message)
        back = self.plan(start="E", goal="W", now="")
        self.assertTrue(back.success)
        self.assertNotEqual(self.names(back)[1:-1], self.names(out)[1:-1][::-1])
        self.assertNotIn("CORRIDOR NORD", self.names(back))
        self.assertFalse(self.mark_visited(rooms=["W", "Nowhere"], time="").success)

    def test_07_register_equipment_finds_room_and_persists(self):
        e = Equipment(id="id34", name="Generator", source="uwb", n_ranges=70, covariance_xy=[0.01, 0, 0, 0.01])
        e.position.x, e.position.y, e.position.z = 24.0, 16.0, 1.66
        r = self.register(equipment=e)
        self.assertTrue(r.success, r.message)
        building = bim.read(self.database)
        self.assertEqual(building.room_by_id(r.room_id).name, "M103")
        self.assertIn("id34", building.room_by_id(r.room_id).equipment_ids)
        e.position.x = math.nan
        r = self.register(equipment=e)
        self.assertFalse(r.success)
        self.assertIn("finite", r.message)

    def test_08_map_changes(self):
        c = MapChange(id="c1", kind=MapChange.NEW_OBSTACLE, cells=300)
        c.center.x, c.center.y, c.size.x, c.size.y = 43.0, 6.3, 1.2, 0.6
        self.assertTrue(self.set_changes(changes=[c]).success)
        self.assertEqual([x.id for x in self.get_building().changes], ["c1"])
        c.kind = 9
        self.assertFalse(self.set_changes(changes=[c]).success)
        self.assertEqual(len(bim.read(self.database).changes), 1)


    def test_085_record_mission_keeps_it_and_raises_the_coverage(self):
        b = self.get_building()
        ids = {r.name: r.id for r in b.rooms}
        m = Mission(id="m1", kind="navigate", goal="N", outcome="succeeded", message="reached N",
                    started="2026-12-01T10:00:00Z", ended="2026-12-01T10:01:00Z", distance_m=25.0,
                    visits=[RoomVisit(ids["W"], "2026-12-01T10:00:00Z", "2026-12-01T10:00:30Z"),
                            RoomVisit(ids["N"], "2026-12-01T10:00:30Z", "2026-12-01T10:01:00Z")],
                    coverage=[RoomCoverage(ids["W"], 0.4, 0.5), RoomCoverage(ids["N"], 0.3, 0.3)],
                    position_std_mean=0.05, position_std_max=0.1, error_mean=-1, error_max=-1)
        r = self.record_mission(mission=m)
        self.assertTrue(r.success, r.message)
        self.assertIn("coverage raised in 2 room(s)", r.message)
        coverage = {room.name: room.coverage for room in self.get_building().rooms}
        self.assertEqual((coverage["W"], coverage["N"], coverage["E"]), (0.5, 0.3, -1.0))
        stored = bim.read(self.database)
        self.assertEqual([(x.id, x.error_mean, x.position_std_max) for x in stored.missions], [("m1", None, 0.1)])
        for field, value, why in (("kind", "patrol", "kind"), ("outcome", "done", "outcome"), ("id", "a b", "id")):
            bad = Mission(**{**{k: getattr(m, k) for k in m.__slots__}, field: value})
            r = self.record_mission(mission=bad)
            self.assertFalse(r.success)
            self.assertIn(why, r.message)
        self.assertEqual(len(bim.read(self.database).missions), 1, "a refused mission is not stored")

    def test_09_export_writes_the_findings_inside_the_export_directory(self):
        """After test_07 and test_08: one item and one change, so two BCF topics and an as-found IFC;
        the report has the mission of test_085."""
        import json
        import os
        from bcf.bcfxml import load
        r = self.export(name="mission-1", bcf_version="3.0")
        self.assertTrue(r.success, r.message)
        self.assertEqual(sorted(os.path.basename(f) for f in r.files),
                         ["as_found.ifc", "findings.bcfzip", "report.html", "report.json"])
        with open(os.path.join(r.directory, "report.json"), encoding="utf-8") as f:
            report = json.load(f)
        self.assertEqual([(m["id"], [v["room"] for v in m["visits"]]) for m in report["missions"]],
                         [("m1", ["CORRIDOR OUEST", "CORRIDOR NORD"])])
        self.assertEqual(os.path.basename(r.directory), "mission-1")
        with load(os.path.join(r.directory, "findings.bcfzip")) as bcf:
            self.assertEqual(bcf.version.version_id, "3.0")
            self.assertEqual(len(bcf.topics), 2)
        again = bim.read(os.path.join(r.directory, "as_found.ifc"))
        self.assertEqual([(q.id, again.room_by_id(q.room_id).name) for q in again.equipment], [("id34", "M103")])
        self.assertEqual([c.id for c in again.changes], ["c1"])
        # a name that leaves the export directory, or a bad version: refused, nothing written
        for name, version in (("../escape", ""), ("/tmp/x", ""), (".hidden", ""), ("ok", "4.0")):
            bad = self.export(name=name, bcf_version=version)
            self.assertFalse(bad.success, name)
            self.assertTrue(bad.message.startswith("export: "), bad.message)
        parent = os.path.dirname(r.directory)
        self.assertFalse(os.path.exists(os.path.join(parent, "ok")), "a refused export made its directory")
        self.assertFalse(os.path.exists(os.path.join(os.path.dirname(parent), "escape")))


    def test_10_fleet_reservations_busy_links_and_tagged_visits(self):
        reserve = proxy("reserve_passage", ReservePassage)
        status = rospy.Publisher("/birs/robot_status", RobotStatus, queue_size=5)
        for name, y in (("jackal1", 24.5), ("jackal2", 23.0)):
            msg = RobotStatus(robot=name, state="idle")
            msg.pose.x, msg.pose.y = 2.0, y
            rospy.sleep(0.5)
            status.publish(msg)
        held = reserve(robot="jackal1", link="D04", release=False)
        self.assertTrue(held.granted and held.narrow, held.message)
        refused = reserve(robot="jackal2", link="D04", release=False)
        self.assertEqual((refused.granted, refused.holder), (False, "jackal1"), refused.message)
        wide = reserve(robot="jackal2", link="D02", release=False)
        self.assertTrue(wide.granted and not wide.narrow, wide.message)
        for bad, expected in ((dict(robot="jackal 2", link="D04"), "not a robot name"),
                              (dict(robot="jackal2", link="D99"), "no door or passage")):
            r = reserve(release=False, **bad)
            self.assertFalse(r.granted)
            self.assertIn(expected, r.message)
        fleet = rospy.wait_for_message("/birs/fleet", Fleet, timeout=5)
        self.assertIn("D04 jackal1", list(fleet.reservations))
        # jackal2 plans through the door jackal1 holds: w_busy on it, the route waits there
        busy = self.plan(start="W", goal="M103", now="", robot="jackal2")
        alone = self.plan(start="W", goal="M103", now="")
        self.assertEqual(list(busy.busy_links), ["D04"], busy.message)
        weights = self.get_weights().weights
        self.assertAlmostEqual(busy.total_weight, alone.total_weight + weights.w_busy)
        self.assertTrue(reserve(robot="jackal1", link="", release=True).granted)
        self.assertTrue(reserve(robot="jackal2", link="D04", release=False).granted)
        reserve(robot="jackal2", link="", release=True)
        # a mission plan claims its goal room: another robot is refused it unless share_room
        mine = self.plan(start="W", goal="M102", now="", robot="jackal1", start_mission=True)
        self.assertTrue(mine.success, mine.message)
        other = self.plan(start="W", goal="M102", now="", robot="jackal2", start_mission=True)
        self.assertFalse(other.success)
        self.assertIn("jackal1's mission", other.message)
        shared = self.plan(start="W", goal="M102", now="", robot="jackal2", start_mission=True, share_room=True)
        self.assertTrue(shared.success, shared.message)
        self.assertFalse(self.plan(start="W", goal="M102", now="", start_mission=True).success)  # needs a robot
        for name in ("jackal1", "jackal2"):
            reserve(robot=name, link="", release=True)
        # visits are tagged with the robot that made them, in the database
        r = self.mark_visited(rooms=["M102"], time="2026-12-02", robot="jackal2")
        self.assertTrue(r.success and "by jackal2" in r.message, r.message)
        self.assertEqual(bim.read(self.database).room("M102").last_scan_by, "jackal2")
        self.assertFalse(self.mark_visited(rooms=["M102"], time="", robot="jackal 2").success)


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "test_planner_services", PlannerServices, sys.argv)
