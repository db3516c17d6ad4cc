"""Fleet coordination core (birs_planner.planning.fleet) and the w_busy term of the planner."""
import copy
import math

import numpy as np
import pytest

from birs_planner.planning import fleet
from birs_planner.navigation.follower import mark_robots, robot_on_path
from birs_planner.planning.planner import Planner
from bim_map_merge.fleet_mask import beams_clear_of_robots

from conftest import SAMPLE_NOW


@pytest.fixture
def building(sample_building):
    return copy.deepcopy(sample_building)


def door(building, name):
    return next(d for d in building.doors if d.name == name)


def test_doors_narrower_than_two_robot_widths_are_narrow(building):
    narrow = fleet.narrow_links(building, robot_width=0.68)
    names = {d.name for d in building.doors if d.id in narrow}
    assert door(building, "D02").opening_width == pytest.approx(2.0)  # wide enough for two Jackals
    assert "D02" not in names and {"D01", "D04", "D10"} <= names
    assert not fleet.narrow_links(building, robot_width=0.5)  # two 0.5 m robots pass a 1.2 m door


def test_w_busy_makes_the_robot_wait_when_the_detour_weighs_more(building):
    """Both routes from W go through D04; the only way round (through the high-hazard S1) weighs
    far more than w_busy, so the second robot keeps D04 and waits there."""
    planner, f = Planner(building), fleet.Fleet(building)
    first = planner.plan("W", "M102", now=SAMPLE_NOW)
    f.set_route("jackal1", first, now=0.0)
    busy = f.busy_for("jackal2", now=1.0)
    d04 = door(building, "D04").id
    assert d04 in busy
    alone = planner.plan("W", "M103", now=SAMPLE_NOW)
    second = planner.plan("W", "M103", now=SAMPLE_NOW, busy=busy)
    assert second.door_ids == alone.door_ids and d04 in second.door_ids
    assert second.busy_links == [d04] and not second.avoided_busy
    assert second.total_weight == pytest.approx(alone.total_weight + building.weights.w_busy)
    assert "waits for D04" in second.message
    assert f.busy_for("jackal1", now=1.0) == set()  # a robot's own route is never busy for it


def test_w_busy_reroutes_when_the_detour_weighs_less(building):
    """W -> R001 -> R002 -> S2 and W -> N -> ... : with D06 busy and w_busy large, a route that
    exists around it is taken and reported."""
    planner, f = Planner(building), fleet.Fleet(building)
    d06 = door(building, "D06").id
    building.weights = building.weights.with_values(w_busy=1000.0)
    alone = planner.plan("W", "M104", now=SAMPLE_NOW)
    assert d06 in alone.door_ids
    route = planner.plan("W", "M104", now=SAMPLE_NOW, busy={d06})
    assert d06 not in route.door_ids and route.avoided_busy == [d06] and not route.busy_links
    assert "goes around D06" in route.message
    building.weights = building.weights.with_values(w_busy=0.0)
    assert planner.plan("W", "M104", now=SAMPLE_NOW, busy={d06}).door_ids == alone.door_ids


def test_one_robot_at_a_time_through_a_narrow_passage(building):
    f = fleet.Fleet(building)
    f.update(fleet.RobotState("jackal1", x=2, y=20), now=0.0)
    f.update(fleet.RobotState("jackal2", x=2, y=16), now=0.0)
    assert f.reserve("jackal1", "D04", now=1.0) == (True, "jackal1", True)
    assert f.reserve("jackal2", "D04", now=1.0) == (False, "jackal1", True)
    assert f.reserve("jackal1", "D04", now=1.5)[0]  # asking again keeps it
    assert f.reserve("jackal2", "D02", now=1.0) == (True, "", False)  # wide: never reserved
    assert door(building, "D04").id in f.busy_for("jackal2", now=1.0)
    assert f.release("jackal1", "D04") == [door(building, "D04").id]
    assert f.reserve("jackal2", "D04", now=2.0) == (True, "jackal2", True)
    with pytest.raises(KeyError, match="no door or passage 'D99'"):
        f.reserve("jackal1", "D99", now=2.0)
    with pytest.raises(ValueError, match="not a robot name"):
        f.reserve("robot 1", "D04", now=2.0)


def test_a_silent_robot_loses_its_reservations_route_and_room(building):
    f = fleet.Fleet(building, stale_s=10.0)
    f.update(fleet.RobotState("jackal1", x=2, y=20), now=0.0)
    f.set_route("jackal1", Planner(building).plan("W", "M102", now=SAMPLE_NOW), now=0.0)
    assert f.reserve("jackal1", "D04", now=1.0)[0]
    assert f.room_claimed_by("jackal2", f.robots["jackal1"].goal_room, now=5.0) == "jackal1"
    assert f.reserve("jackal2", "D04", now=5.0)[0] is False
    # jackal1 falls silent: 10 s later nobody is kept waiting for it
    assert f.reserve("jackal2", "D04", now=10.5) == (True, "jackal2", True)
    assert "jackal1" not in f.live(now=10.5) and f.busy_for("jackal2", now=10.5) == set()


def test_an_idle_status_ends_the_route_and_a_hold_not_reported_is_given_up(building):
    f = fleet.Fleet(building)
    f.set_route("jackal1", Planner(building).plan("W", "M102", now=SAMPLE_NOW), now=0.0)
    f.reserve("jackal1", "D04", now=0.0)
    f.update(fleet.RobotState("jackal1", x=2, y=20, state="driving", holding=door(building, "D04").id), now=1.0)
    assert f.reservations() == [(door(building, "D04").id, "jackal1")]
    f.update(fleet.RobotState("jackal1", x=2, y=20, state="idle"), now=2.0)
    assert f.reservations() == [] and f.busy_for("jackal2", now=2.0) == set()
    # a status sent before the grant (it crossed the reservation on the way) keeps the hold
    assert f.reserve("jackal1", "D04", now=3.0)[0]
    f.update(fleet.RobotState("jackal1", state="driving", stamp=2.9), now=3.1)
    assert f.reserve("jackal2", "D04", now=3.2) == (False, "jackal1", True)
    f.update(fleet.RobotState("jackal1", state="driving", stamp=3.5), now=3.6)  # sent after: given up
    assert f.reserve("jackal2", "D04", now=3.7)[0]
    with pytest.raises(ValueError, match="state 'flying'"):
        f.update(fleet.RobotState("jackal1", state="flying"), now=3.0)


def test_a_mission_room_is_one_robots_until_it_is_released(building):
    f = fleet.Fleet(building)
    route = Planner(building).plan("W", "M102", now=SAMPLE_NOW)
    f.set_route("jackal1", route, now=0.0)
    f.update(fleet.RobotState("jackal1", state="idle"), now=1.0)  # a survey runs on move_base goals
    assert f.room_claimed_by("jackal2", route.goal, now=1.0) == "jackal1"
    assert f.room_claimed_by("jackal1", route.goal, now=1.0) is None
    f.release("jackal1")
    assert f.room_claimed_by("jackal2", route.goal, now=1.0) is None


def test_the_nearest_free_robot_is_sent(building):
    states = [fleet.RobotState("jackal1", x=2, y=20), fleet.RobotState("jackal2", x=60, y=15),
              fleet.RobotState("jackal3", x=3, y=21, state="driving"), fleet.RobotState("jackal4")]
    goal_xy = (9.0, 21.0)
    name, metres = fleet.nearest_free_robot(states, lambda s: fleet.route_length((s.x, s.y), [None, goal_xy]))
    assert name == "jackal1" and metres == pytest.approx(math.hypot(7, 1))
    assert fleet.nearest_free_robot(states[2:], lambda s: 1.0) == (None, None)


@pytest.mark.parametrize("text, message", [
    ("robots:\n  - {name: jackal1, x: 2, y: 10}\n  - {name: jackal1, x: 2, y: 14}\n", "duplicate robot name"),
    ("- {name: 'robot 1', x: 2, y: 10}\n", "must be a ROS name"),
    ("- {name: jackal1, x: 2}\n", "missing y"),
    ("- {name: jackal1, x: 2, y: nowhere}\n", "y must be a number"),
    ("- {name: jackal1, x: 2, y: 1, z: 0}\n", "unknown key"),
    ("[]\n", "no robot listed"),
    ("- {name: jackal1, x: 2, y: 1, yaw: .nan}\n", "yaw must be a number"),
    ("{fleet: []}\n", "single key .robots."),
    ("- jackal1\n", "expected a mapping"),
    ("- {name: jackal1, x: 2, y: [1]}\n", "y must be a number"),
])
def test_a_bad_fleet_file_is_refused_with_the_file_and_the_robot(tmp_path, text, message):
    path = tmp_path / "fleet.yaml"
    path.write_text(text)
    with pytest.raises(fleet.FleetFileError, match=message) as err:
        fleet.load_fleet(str(path))
    assert str(path) in str(err.value)
    with pytest.raises(fleet.FleetFileError, match="cannot read"):
        fleet.load_fleet(str(tmp_path / "missing.yaml"))


def test_fleet_spawn_and_names(tmp_path):
    path = tmp_path / "fleet.yaml"
    path.write_text("robots:\n  - {name: jackal1, x: 2, y: 22, yaw: 1.57}\n  - {name: jackal2, x: 2, y: 17}\n")
    assert fleet.fleet_spawn(str(path), "jackal2") == (2.0, 17.0, 0.0)
    with pytest.raises(fleet.FleetFileError, match="no robot 'jackal3'.*jackal1, jackal2"):
        fleet.fleet_spawn(str(path), "jackal3")
    assert fleet.robot_names("jackal1, jackal2") == ["jackal1", "jackal2"] and fleet.robot_names("") == []
    with pytest.raises(ValueError, match="jackal1 listed twice"):
        fleet.robot_names(["jackal1", "jackal1"])
    assert fleet.robot_of_namespace("/jackal2/") == "jackal2" and fleet.robot_of_namespace("/") == ""
    assert fleet.prefixed_frame("jackal2", "odom") == "jackal2/odom" and fleet.prefixed_frame("", "odom") == "odom"


def test_beams_that_end_on_another_robot_are_not_merged():
    angles = np.radians([0.0, 90.0, 180.0, -90.0])
    ranges = np.array([3.0, 2.0, np.inf, np.nan])
    keep = beams_clear_of_robots((1.0, 1.0, 0.0), angles, ranges, [(4.2, 1.0)], radius=0.45)
    assert keep.tolist() == [False, True, True, True]  # the beam ahead hit the robot at 3.2 m
    assert beams_clear_of_robots((1.0, 1.0, 0.0), angles, ranges, [], 0.45).all()


def test_a_robot_on_the_path_ahead_stops_the_follower_one_beside_or_behind_does_not():
    path = np.column_stack([np.linspace(0.0, 1.5, 31), np.zeros(31)])  # straight ahead along +x
    assert robot_on_path((0.0, 0.0, 0.0), path, {"jackal2": (1.0, 0.3)}, clearance=0.6) == "jackal2"
    assert robot_on_path((0.0, 0.0, 0.0), path, {"jackal2": (1.0, 0.9)}, clearance=0.6) is None  # passing beside
    assert robot_on_path((0.0, 0.0, 0.0), path, {"jackal3": (-0.5, 0.0)}, clearance=0.6) is None  # behind
    assert robot_on_path((0.0, 0.0, 0.0), path, {"a": (1.2, 0.1), "b": (0.5, -0.2)}, clearance=0.6) == "b"
    assert robot_on_path((0.0, 0.0, 0.0), path[:1], {"jackal2": (0.4, 0.2)}, clearance=0.6) == "jackal2"


def test_other_robots_become_discs_of_obstacle_for_a_path_around_them(sample_building):
    from birs_planner.grid import rasterize as bim_grid
    from birs_planner.navigation.astar import AStar, CostParams, Costmap
    g = bim_grid.rasterize(sample_building)
    planner = AStar(Costmap(g, CostParams()))
    straight = planner.plan((30.0, 13.0), (30.0, 19.0))  # across the open space M103
    marked = mark_robots(g, [(30.0, 16.0)], radius=0.35)
    col, row = (int(v) for v in g.world_to_cell(30.0, 16.0))
    assert marked.occupancy[row, col] == 100 and g.occupancy[row, col] != 100  # the input is left as it was
    around = AStar(planner.costmap.updated(marked)).plan((30.0, 13.0), (30.0, 19.0))
    around, straight = np.asarray(around.points), np.asarray(straight.points)
    gap = np.min(np.hypot(around[:, 0] - 30.0, around[:, 1] - 16.0))
    assert np.min(np.hypot(straight[:, 0] - 30.0, straight[:, 1] - 16.0)) < 0.1
    assert gap > 0.6  # the check's clearance: the robot drives on around it


def test_robot_tags_cross_the_messages_and_bad_names_are_refused():
    pytest.importorskip("genpy", reason="the messages need genpy (run pytest through tools/with_ros.sh)")
    import datetime as dt
    from birs_planner import bim
    from birs_planner.ros import convert as ros_convert
    when = dt.datetime(2026, 12, 2, 10, tzinfo=dt.timezone.utc)
    change = bim.MapChange(id="chg1", kind="new_obstacle", center=(14.0, 29.2), size=(1.0, 0.8), cells=300,
                           first_seen=when, last_seen=when, seen_by=["jackal1", "jackal2"])
    assert ros_convert.change_from_msg(ros_convert.change_to_msg(change)) == change
    item = bim.Equipment(id="id34", position=(1.0, 2.0, 1.5), covariance_xy=(0.01, 0.0, 0.0, 0.01), n_ranges=70,
                         source="uwb", stamp=when, robots=["jackal2"])
    assert ros_convert.equipment_from_msg(ros_convert.equipment_to_msg(item)).robots == ["jackal2"]
    bad = ros_convert.change_to_msg(change)
    bad.seen_by = ["jackal 1"]
    with pytest.raises(ValueError, match="seen_by"):
        ros_convert.change_from_msg(bad)


def test_each_robots_surveys_are_reported_beside_the_locators_status():
    from birs_planner.planning.mission import robot_survey_status_topic
    assert robot_survey_status_topic("/locator/survey_status", "jackal1") == "/locator/jackal1/survey_status"
    assert robot_survey_status_topic("/locator/survey_status", "") == "/locator/survey_status"
