#!/usr/bin/env python3
"""rostest (issue 8): the locator surveys a room with jackal_sim2d and finds both UWB anchors.

uwb_survey.test spawns the simulated Jackal in corridor S2 next to M104, with two anchors
(tests/data/uwb_survey_anchors.yaml): one in M104, one behind its east wall in M105. This node
calls /locator/start_survey for M104 once, then checks that

* the response holds both anchors, each within 0.3 m (horizontally) of its true position and at
  its configured height, with the room the planner registered it in;
* /birs/get_building lists each item in the room whose footprint contains the TRUE anchor, and
  that room's equipment_ids hold it (no other room's do);
* the database file the planner saved says the same.
"""
import math
import unittest

import rospy
import rostest

from birs_msgs.srv import GetBuilding, StartSurvey
from birs_planner import bim
from jackal_sim2d import config

TOLERANCE = 0.3  # m, issue 8


class UwbSurvey(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("uwb_survey_check")
        cls.anchors = {a.id: a for a in config.load_anchors(rospy.get_param("~anchors"))}
        cls.room = rospy.get_param("~room", "M104")
        cls.database = rospy.get_param("~database")
        rospy.wait_for_service("/locator/start_survey", timeout=120)
        rospy.wait_for_service("/birs/get_building", timeout=120)
        building = rospy.ServiceProxy("/birs/get_building", GetBuilding)()
        assert building.success, building.message
        cls.rooms = {r.id: r for r in building.rooms}
        # Ground truth: the room of the building model whose footprint contains each true anchor.
        model = bim.read(rospy.get_param("~building"))
        cls.true_room = {}
        for a in cls.anchors.values():
            room = model.room_at(a.x, a.y, model.storey_name())
            assert room is not None, f"anchor {a.id} at ({a.x}, {a.y}) is in no room of the building"
            cls.true_room[a.id] = room.id
        cls.response = rospy.ServiceProxy("/locator/start_survey", StartSurvey)(room=cls.room, positions=70)
        rospy.loginfo(f"survey: {cls.response.message}")
        cls.found = {e.id: e for e in cls.response.equipment}
        for e in cls.response.equipment:
            truth = cls.anchors.get(e.id)
            if truth is not None:
                rospy.loginfo(f"{e.id}: located at ({e.position.x:.3f}, {e.position.y:.3f}), true ({truth.x}, "
                              f"{truth.y}), error {math.hypot(e.position.x - truth.x, e.position.y - truth.y):.3f} m, "
                              f"{e.n_ranges} ranges, room {e.room_id}")

    def test_0_fixture_puts_the_anchors_in_different_rooms(self):
        # Otherwise a locator that registered everything to the surveyed room would pass.
        self.assertEqual(len(self.anchors), 2)
        self.assertEqual(len(set(self.true_room.values())), 2, self.true_room)
        self.assertEqual(self.rooms[self.true_room["L1"]].name, self.room)

    def test_1_survey_finds_both_anchors_within_tolerance(self):
        self.assertTrue(self.response.success, self.response.message)
        self.assertEqual(sorted(self.found), sorted(self.anchors), self.response.message)
        for anchor_id, truth in self.anchors.items():
            item = self.found[anchor_id]
            error = math.hypot(item.position.x - truth.x, item.position.y - truth.y)
            self.assertLess(error, TOLERANCE, f"{anchor_id} located at ({item.position.x:.3f}, "
                                              f"{item.position.y:.3f}), truly at ({truth.x}, {truth.y})")
            self.assertAlmostEqual(item.position.z, truth.z, places=6)
            self.assertEqual(item.name, truth.name)
            self.assertEqual(item.source, "uwb")
            self.assertEqual(item.n_ranges, 70)
            self.assertEqual(item.room_id, self.true_room[anchor_id], f"{anchor_id} registered in the wrong room")

    def test_2_building_service_lists_each_anchor_in_its_room(self):
        building = rospy.ServiceProxy("/birs/get_building", GetBuilding)()
        self.assertTrue(building.success, building.message)
        equipment = {e.id: e for e in building.equipment}
        rooms = {r.id: r for r in building.rooms}
        for anchor_id, truth in self.anchors.items():
            self.assertIn(anchor_id, equipment)
            item = equipment[anchor_id]
            self.assertEqual(item.room_id, self.true_room[anchor_id])
            self.assertEqual(item.source, "uwb")
            self.assertLess(math.hypot(item.position.x - truth.x, item.position.y - truth.y), TOLERANCE)
            holders = [r.name for r in rooms.values() if anchor_id in r.equipment_ids]
            self.assertEqual(holders, [rooms[self.true_room[anchor_id]].name])

    def test_3_database_file_holds_the_registrations(self):
        saved = bim.read(self.database)
        equipment = {e.id: e for e in saved.equipment}
        for anchor_id, truth in self.anchors.items():
            self.assertIn(anchor_id, equipment)
            self.assertEqual(equipment[anchor_id].room_id, self.true_room[anchor_id])
            self.assertIn(anchor_id, saved.room_by_id(self.true_room[anchor_id]).equipment_ids)
            x, y, _ = equipment[anchor_id].position
            self.assertLess(math.hypot(x - truth.x, y - truth.y), TOLERANCE)


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "uwb_survey_check", UwbSurvey)
