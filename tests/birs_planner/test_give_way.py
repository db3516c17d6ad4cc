"""Giving way in a corridor too narrow to pass (birs_planner.navigation.give_way): who yields, where to."""
import math

import numpy as np

from birs_planner.navigation.give_way import (blocks_path, distance_to_path, find_refuge, gives_way, paths_conflict,
                                   remaining_path)

RES = 0.05


def corridor_with_room():
    """Free cells of a 12 x 1.2 m corridor (x 0..12, y 0..1.2) with a 3 x 3 m room north of it
    (x 6..9, y 1.4..4.4) behind a 0.9 m door (x 7..7.9), as the robot's centre may use them: the
    walls already grown by the robot radius, so the door leaves a 0.3 m wide lane."""
    free = np.zeros((int(5 / RES), int(12 / RES)), dtype=bool)

    def box(x0, y0, x1, y1):
        free[int(round(y0 / RES)):int(round(y1 / RES)), int(round(x0 / RES)):int(round(x1 / RES))] = True
    box(0.35, 0.35, 11.65, 0.85)  # corridor: 1.2 m minus 2 x 0.35
    box(7.3, 0.35, 7.6, 1.75)  # the door: 0.9 m minus 2 x 0.3
    box(6.35, 1.75, 8.65, 4.05)  # the room
    return free


def test_the_later_name_gives_way_and_only_one_of_two_does():
    assert gives_way("jackal2", "jackal1") and not gives_way("jackal1", "jackal2")
    assert gives_way("b", "a") != gives_way("a", "b")


def test_remaining_path_and_distances():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    assert remaining_path(path, (1.9, 0.3)).tolist() == [[2.0, 0.0], [3.0, 0.0]]
    assert math.isclose(distance_to_path(path, (1.0, 0.5)), 0.5)
    assert blocks_path(path, (1.0, 0.5), 0.6) and not blocks_path(path, (1.0, 0.7), 0.6)
    assert distance_to_path(np.zeros((0, 2)), (0, 0)) == math.inf


def test_paths_conflict_along_their_segments_not_only_at_their_points():
    a = np.array([[0.0, 0.0], [10.0, 0.0]])  # two points 10 m apart: a sparse plan
    crossing = np.array([[5.0, -3.0], [5.0, 3.0]])
    parallel = np.array([[0.0, 1.0], [10.0, 1.0]])
    assert paths_conflict(a, crossing, 0.3)
    assert not paths_conflict(a, parallel, 0.6) and paths_conflict(a, parallel, 1.1)
    assert not paths_conflict(a, np.zeros((0, 2)), 1.0)


def test_refuge_is_in_the_side_room_when_the_corridor_is_too_narrow():
    free = corridor_with_room()
    me, other = (5.0, 0.6), (9.5, 0.6)
    other_path = np.array([[9.5, 0.6], [0.5, 0.6]])  # the other robot drives west along the corridor
    spot = find_refuge(free, (0.0, 0.0), RES, me, other_path, clearance=0.8, avoid=[other], avoid_radius=0.7)
    assert spot is not None
    x, y = spot
    assert 6.35 <= x <= 8.65 and y >= 0.6 + 0.8  # in the room, clear of the corridor's path
    assert y <= 0.6 + 0.8 + 0.3 + 2 * RES  # no deeper than needed (depth 0.3 m past the clear edge)
    col, row = int(x / RES), int(y / RES)
    assert free[row, col]


def test_no_refuge_when_the_only_one_is_behind_the_other_robot():
    free = corridor_with_room()
    me, other = (10.5, 0.6), (8.0, 0.6)  # the room's door is past the other robot
    other_path = np.array([[8.0, 0.6], [11.5, 0.6]])  # it drives east, towards me, to the end
    assert find_refuge(free, (0.0, 0.0), RES, me, other_path, clearance=0.8, avoid=[other],
                       avoid_radius=0.7) is None
    # without the other robot in the way, the room (through the door at x 7.3-7.6) is the refuge
    spot = find_refuge(free, (0.0, 0.0), RES, me, other_path, clearance=0.8)
    assert spot is not None and spot[0] < 8.0 and spot[1] > 0.85  # off the corridor, past the path's end
    assert distance_to_path(other_path, spot) >= 0.8


def test_a_wide_spot_of_the_corridor_is_enough():
    free = np.zeros((int(3 / RES), int(12 / RES)), dtype=bool)
    free[int(0.35 / RES):int(0.85 / RES), int(0.35 / RES):int(11.65 / RES)] = True  # narrow corridor
    free[int(0.35 / RES):int(2.2 / RES), int(2.0 / RES):int(3.5 / RES)] = True  # a recess at x 2..3.5
    other_path = np.array([[11.0, 0.6], [0.5, 0.6]])
    spot = find_refuge(free, (0.0, 0.0), RES, (5.0, 0.6), other_path, clearance=0.8, avoid=[(7.0, 0.6)],
                       avoid_radius=0.7)
    assert spot is not None and 2.0 <= spot[0] <= 3.5 and spot[1] >= 1.4
    # too far for max_distance: none
    assert find_refuge(free, (0.0, 0.0), RES, (5.0, 0.6), other_path, clearance=0.8, max_distance=1.5) is None


def test_a_robot_already_too_close_to_the_other_can_still_back_away():
    free = corridor_with_room()
    me, other = (8.0, 0.6), (8.5, 0.6)  # 0.5 m apart, inside the 0.7 m the search keeps from it
    other_path = np.array([[8.5, 0.6], [0.5, 0.6]])  # it drives west, through me and past the door
    spot = find_refuge(free, (0.0, 0.0), RES, me, other_path, clearance=0.8, avoid=[other], avoid_radius=0.7)
    assert spot is not None and 6.35 <= spot[0] <= 8.65 and spot[1] > 1.4  # the room, past the other's nose
