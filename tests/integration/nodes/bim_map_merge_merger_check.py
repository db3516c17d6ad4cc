#!/usr/bin/env python3
"""rostest node of tests/integration/bim_map_merge.test (not named test_*.py, so pytest does not collect it).

The merger on jackal_sim2d: the robot drives east along corridor S2 past a pallet the BIM does
not have; the merger must report it (and nothing else) as one new obstacle in S2, show
it as markers, persist it in the BIRS database and save the merged map; bad scans are skipped.
Missions: a survey whose end is heard after the next goal keeps its own outcome."""
import math
import os
import shutil
import signal
import tempfile
import unittest

import rospy
import rostest
import yaml
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import Twist, Vector3
from std_msgs.msg import String
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import LaserScan
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker, MarkerArray

from birs_msgs.msg import NavigateToRoomActionGoal, NavigateToRoomActionResult
from birs_msgs.srv import GetBuilding, GetMapChanges, SaveMap
from birs_planner import bim
from birs_planner.grid import gridmap
from birs_planner.planning.mission import mission_id

from node_control import node_pid, wait_for_new_pid


def proxy(name, srv, node="/merger/"):
    rospy.wait_for_service(node + name, timeout=90)
    return rospy.ServiceProxy(node + name, srv)


class MergerWithSim(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("bim_map_merge_merger_check")
        cls.database = rospy.get_param("/merger/database")  # a new path each run ($(anon db))
        assert not os.path.exists(cls.database), cls.database
        cls.building = bim.read(rospy.get_param("~building"))
        with open(rospy.get_param("~obstacles")) as f:
            cls.pallet = yaml.safe_load(f)["obstacles"][0]
        cls.get_changes = proxy("get_changes", GetMapChanges)
        cls.commit = proxy("commit_changes", Trigger)
        cls.save = proxy("save_map", SaveMap)
        cls.cmd = rospy.Publisher("/cmd_vel", Twist, queue_size=1)

    def drive(self, v, seconds):
        end = rospy.Time.now() + rospy.Duration(seconds)
        rate = rospy.Rate(10)
        while rospy.Time.now() < end and not rospy.is_shutdown():
            self.cmd.publish(Twist(linear=Vector3(v, 0.0, 0.0)))
            rate.sleep()
        self.cmd.publish(Twist())

    def test_01_merged_map_is_published(self):
        grid = rospy.wait_for_message("/merged_map", OccupancyGrid, timeout=90)
        self.assertEqual(grid.header.frame_id, "map")
        self.assertAlmostEqual(grid.info.resolution, 0.05, places=6)
        self.assertEqual(len(grid.data), grid.info.width * grid.info.height)
        self.assertGreater(grid.info.width * grid.info.height, 500_000)  # the whole 66 x 32 m floor

    def test_02_the_pallet_is_one_new_obstacle_in_s2(self):
        self.drive(0.5, 12.0)  # sim seconds: from x = 39 to about x = 45, past the pallet at x = 43
        rospy.sleep(2.5)  # two detection rounds
        r = self.get_changes()
        self.assertTrue(r.success, r.message)
        self.assertEqual(len(r.changes), 1, [(c.id, c.kind, c.center.x, c.center.y) for c in r.changes])
        c = r.changes[0]
        self.assertEqual(c.kind, c.NEW_OBSTACLE)
        # seen from the south and both ends (not from behind): the centre within 0.35 m
        self.assertLess(math.hypot(c.center.x - self.pallet["x"], c.center.y - self.pallet["y"]), 0.35)
        self.assertGreater(c.size.x, 0.8 * self.pallet["size_x"])
        self.assertLess(c.size.x, self.pallet["size_x"] + 0.4)
        self.assertEqual(c.room_id, self.building.room("S2").id)
        markers = rospy.wait_for_message("/map_changes", MarkerArray, timeout=10)
        cubes = [m for m in markers.markers if m.type == Marker.CUBE]
        self.assertEqual(len(cubes), 1)
        self.assertAlmostEqual(cubes[0].pose.position.x, c.center.x, delta=1e-6)
        type(self).change = c

    def test_02b_a_killed_merger_keeps_its_map_and_its_change(self):
        """kill -9 before the commit: the respawned merger continues from its snapshot, so the
        pallet is still the one change of the same id (a fresh start would report nothing until
        the robot drives past again, then give it a new first_seen)."""
        rospy.sleep(1.5)  # one snapshot period after the last scans
        old = node_pid("/merger")
        os.kill(old, signal.SIGKILL)
        wait_for_new_pid("/merger", old)
        get_changes = proxy("get_changes", GetMapChanges)
        deadline = rospy.Time.now() + rospy.Duration(30)
        while rospy.Time.now() < deadline:
            try:
                r = get_changes()  # answered only once the prior is in: it runs a detection
                if r.changes or not r.success:
                    break
            except rospy.ServiceException:  # the new node's service may not be up yet
                pass
            rospy.sleep(0.3)
        self.assertTrue(r.success, r.message)
        self.assertEqual([(c.id, c.first_seen) for c in r.changes], [(self.change.id, self.change.first_seen)])
        grid = rospy.wait_for_message("/merged_map", OccupancyGrid, timeout=30)
        col = int((self.pallet["x"] - grid.info.origin.position.x) / grid.info.resolution)
        row = int((self.pallet["y"] - self.pallet["size_y"] / 2 - 0.01 - grid.info.origin.position.y)
                  / grid.info.resolution)
        near = [grid.data[(row + dr) * grid.info.width + col] for dr in (-1, 0, 1)]
        self.assertEqual(max(near), 100, "the respawned merger lost the pallet's face")

    def test_03_commit_writes_the_database(self):
        r = self.commit()
        self.assertTrue(r.success, r.message)
        changes = bim.read(self.database).changes  # created from the building by the first commit
        self.assertEqual([c.id for c in changes], [self.change.id])
        self.assertEqual(changes[0].room_id, self.building.room("S2").id)
        self.assertEqual(changes[0].kind, "new_obstacle")

    def test_04_save_map(self):
        directory = tempfile.mkdtemp(prefix="merged_map_")
        r = self.save(directory=directory)
        self.assertTrue(r.success, r.message)
        grid = gridmap.load_map_yaml(r.yaml_path)
        col, row = grid.world_to_cell(self.pallet["x"], self.pallet["y"] - self.pallet["size_y"] / 2 - 0.01)
        # the pallet's south face is occupied in the merged map (free in the BIM)
        self.assertEqual(grid.occupancy[row - 1:row + 2, col].max(), 100)
        self.assertTrue(os.path.exists(os.path.join(directory, "classes.png")))
        shutil.rmtree(directory)
        bad = self.save(directory="/proc/no_such_dir")
        self.assertFalse(bad.success)

    def test_05_bad_scans_are_skipped_not_fatal(self):
        pub = rospy.Publisher("/scan", LaserScan, queue_size=5)
        rospy.sleep(1.0)
        empty = LaserScan()
        empty.header.frame_id = "laser"
        nan = LaserScan(angle_min=-1.0, angle_increment=0.01, range_max=30.0, ranges=[float("nan")] * 200)
        nan.header.frame_id = "laser"
        unknown_frame = LaserScan(angle_min=-1.0, angle_increment=0.01, range_max=30.0, ranges=[1.0] * 200)
        unknown_frame.header.frame_id = "no_such_frame"
        for msg in (empty, nan, unknown_frame):
            msg.header.stamp = rospy.Time.now()
            pub.publish(msg)
            rospy.sleep(0.2)
        r = self.get_changes()  # the node is alive and its map unharmed: still the one pallet
        self.assertTrue(r.success)
        self.assertEqual([c.id for c in r.changes], [self.change.id])
        os.unlink(self.database)

    def test_06_commit_through_the_planner_server(self):
        commit = proxy("commit_changes", Trigger, "/merger_via_planner/")
        r = commit()
        self.assertTrue(r.success, r.message)
        building = proxy("get_building", GetBuilding, "/birs/")()
        kinds = [(c.kind, round(c.center.x, 1), round(c.center.y, 1)) for c in building.changes]
        self.assertEqual(len(building.changes), 1, kinds)
        c = building.changes[0]
        self.assertEqual(c.kind, c.NEW_OBSTACLE)
        self.assertLess(math.hypot(c.center.x - self.pallet["x"], c.center.y - self.pallet["y"]), 0.35)
        self.assertEqual(c.room_id, self.building.room("S2").id)
        self.assertTrue(commit().success)  # committing again keeps the one change (same id)
        self.assertEqual([x.id for x in proxy("get_building", GetBuilding, "/birs/")().changes], [c.id])

    def test_07_a_survey_whose_end_is_heard_after_the_next_goal_keeps_its_outcome(self):
        """The locator's "succeeded" and the next NavigateToRoom goal come on two topics: here the
        goal first. The survey is recorded as succeeded, the goal as its own result says."""
        database = rospy.get_param("/planner_server/database")
        before = len(bim.read(database).missions)
        status = rospy.Publisher("/locator/survey_status", String, queue_size=5)
        goals = rospy.Publisher("/navigate_to_room/accepted_goal", NavigateToRoomActionGoal, queue_size=5)
        results = rospy.Publisher("/navigate_to_room/result", NavigateToRoomActionResult, queue_size=5)
        deadline = rospy.Time.now() + rospy.Duration(20)
        while min(p.get_num_connections() for p in (status, goals, results)) < 2 and rospy.Time.now() < deadline:
            rospy.sleep(0.1)  # both mergers record missions
        status.publish(String("running: S2"))
        rospy.sleep(1.0)
        goal = NavigateToRoomActionGoal()
        goal.goal_id.id = "goal-after-the-survey"
        goal.goal.room = "W"
        goals.publish(goal)
        rospy.sleep(0.3)
        status.publish(String("succeeded: S2: 1 anchor located"))
        rospy.sleep(0.3)
        result = NavigateToRoomActionResult()
        result.status.goal_id.id = goal.goal_id.id
        result.status.status = GoalStatus.SUCCEEDED
        result.result.message = "reached W"
        results.publish(result)
        deadline = rospy.Time.now() + rospy.Duration(30)
        while len(bim.read(database).missions) < before + 2 and rospy.Time.now() < deadline:
            rospy.sleep(0.5)
        # in the order they started, whichever end the merger heard first (two topics)
        missions = [(m.kind, m.goal, m.outcome, m.message) for m in bim.read(database).missions[before:]]
        self.assertEqual(missions, [("survey", "S2", "succeeded", "S2: 1 anchor located"),
                                    ("navigate", "W", "succeeded", "reached W")])


    def test_08_a_result_heard_before_its_goal_is_that_goal_s_outcome(self):
        """A goal refused at once, or a busy merger: the result's callback runs first."""
        database = rospy.get_param("/planner_server/database")
        before = {m.id for m in bim.read(database).missions}
        goals = rospy.Publisher("/navigate_to_room/accepted_goal", NavigateToRoomActionGoal, queue_size=5)
        results = rospy.Publisher("/navigate_to_room/result", NavigateToRoomActionResult, queue_size=5)
        deadline = rospy.Time.now() + rospy.Duration(20)
        while min(p.get_num_connections() for p in (goals, results)) < 2 and rospy.Time.now() < deadline:
            rospy.sleep(0.1)
        result = NavigateToRoomActionResult()
        result.status.goal_id.id = "goal-whose-result-came-first"
        result.status.status = GoalStatus.REJECTED
        result.result.message = "no room named Nowhere"
        results.publish(result)
        rospy.sleep(0.5)
        goal = NavigateToRoomActionGoal()
        goal.goal_id.id = result.status.goal_id.id
        goal.goal.room = "Nowhere"
        goals.publish(goal)
        deadline = rospy.Time.now() + rospy.Duration(30)
        while rospy.Time.now() < deadline:
            new = [m for m in bim.read(database).missions if m.id not in before]
            if new:
                break
            rospy.sleep(0.5)
        self.assertEqual([(m.id, m.kind, m.goal, m.outcome, m.message) for m in new],
                         [(mission_id(goal.goal_id.id), "navigate", "Nowhere", "failed", "no room named Nowhere")])

if __name__ == "__main__":
    rostest.rosrun("birs_tests", "merger_with_sim", MergerWithSim)
