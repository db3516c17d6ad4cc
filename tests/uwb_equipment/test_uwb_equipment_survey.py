"""Survey geometry: position selection with the 10 cm rule, and the winding survey path."""
import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from birs_planner.grid.gridmap import GridMap
from uwb_equipment.survey import select_positions, survey_path
from uwb_equipment.trilateration import principal_spreads

RES = 0.05


# -- select_positions ------------------------------------------------------------------------------
def drive(n=1000, step=0.03):
    """Samples every ``step`` m along a winding path, with a pause (repeated positions) midway."""
    s = np.arange(n) * step
    xy = np.column_stack([s / 2.0, np.sin(s)])
    xy[400:450] = xy[400]  # the robot stands still for 50 samples
    return np.column_stack([xy, np.linspace(1.0, 5.0, n)])


def min_pairwise_distance(xy):
    return cKDTree(xy).query(xy, k=2)[0][:, 1].min()


def test_selected_positions_are_at_least_min_spacing_apart_and_spread_over_the_stream():
    samples = drive()
    chosen = select_positions(samples, min_spacing=0.10, count=70)
    assert chosen.shape == (70, 3)
    assert min_pairwise_distance(chosen[:, :2]) >= 0.10 - 1e-12
    # Taken along the whole drive (first and last kept samples), not its first 7 metres.
    assert chosen[0, 2] == samples[0, 2] and chosen[-1, 2] > samples[-30, 2]
    assert np.all(np.diff(chosen[:, 2]) > 0)  # stream order; rows are kept whole


def test_spacing_is_checked_against_every_kept_position_not_only_the_last():
    out_and_back = [(0.0, 0.0, 1.0), (0.12, 0.0, 1.0), (0.24, 0.0, 1.0), (0.13, 0.01, 1.0), (0.01, 0.02, 1.0)]
    chosen = select_positions(out_and_back, min_spacing=0.10, count=None)
    assert chosen[:, 0].tolist() == [0.0, 0.12, 0.24]


def test_a_robot_standing_still_gives_one_position_and_bad_rows_are_skipped():
    still = [(1.0, 2.0, 3.0)] * 50 + [(1.0, 2.0, float("nan")), (math.inf, 0.0, 1.0), (1.5, 2.0, 3.1)]
    chosen = select_positions(still, count=None)
    assert chosen.tolist() == [[1.0, 2.0, 3.0], [1.5, 2.0, 3.1]]


def test_four_column_rows_and_fewer_samples_than_count():
    rows = [(x, 0.5 * x, 0.78, 2.0) for x in np.arange(0.0, 1.0, 0.2)]
    chosen = select_positions(rows, count=70)
    assert chosen.shape == (5, 4)


@pytest.mark.parametrize("samples, kwargs, message", [
    ([(0.0, 0.0)], {}, "samples must be rows (x, y, range) or (x, y, z, range), got 2 values"),
    ([(0.0, 0.0, 1.0), (0.0, 0.0, 1.0, 1.0)], {}, "samples mix rows of 3 and 4 values"),
    ([(0.0, 0.0, 1.0)], {"min_spacing": 0.0}, "min_spacing must be a positive number"),
    ([(0.0, 0.0, 1.0)], {"count": 0}, "count must be at least 1"),
])
def test_select_positions_rejects_bad_input(samples, kwargs, message):
    with pytest.raises(ValueError) as info:
        select_positions(samples, **kwargs)
    assert message in str(info.value)


# -- survey_path ------------------------------------------------------------------------------------
def room_grid(width=12.0, height=8.0, desks=((4.0, 3.0, 7.0, 5.0),)):
    """A walled room [0, width] x [0, height] with desk boxes (x0, y0, x1, y1), 5 cm cells."""
    occ = np.zeros((int(round(height / RES)), int(round(width / RES))), dtype=np.int8)
    occ[[0, -1], :] = 100
    occ[:, [0, -1]] = 100
    for x0, y0, x1, y1 in desks:
        occ[int(y0 / RES):int(y1 / RES), int(x0 / RES):int(x1 / RES)] = 100
    return GridMap(occ, RES), [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)]


def densify(path, step=RES / 2):
    points = []
    for a, b in zip(path, path[1:]):
        n = max(1, int(math.ceil(math.dist(a, b) / step)))
        points += [(a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t) for t in np.linspace(0, 1, n + 1)]
    return np.asarray(points)


def clearance_along(path, grid, polygon):
    """Smallest distance from the driven path to an occupied/unknown cell (its nearest edge, to
    within a cell) or to the room outline."""
    points = densify(path)
    rows, cols = np.nonzero(~grid.free_mask())
    cx, cy = grid.cell_to_world(cols, rows)
    to_cells = cKDTree(np.column_stack([cx, cy])).query(points)[0] - RES / 2
    xs, ys = [p[0] for p in polygon], [p[1] for p in polygon]
    to_outline = np.minimum.reduce([points[:, 0] - min(xs), max(xs) - points[:, 0],
                                    points[:, 1] - min(ys), max(ys) - points[:, 1]])
    return min(to_cells.min(), to_outline.min())


def test_survey_path_keeps_the_clearance_from_walls_and_furniture_along_every_leg():
    grid, room = room_grid()
    for clearance in (0.3, 0.5, 0.8):
        path = survey_path(grid, room, clearance=clearance, lane_spacing=1.0)
        assert clearance_along(path, grid, room) >= clearance - RES, clearance


def test_survey_path_is_winding_and_covers_the_free_space():
    grid, room = room_grid()
    path = survey_path(grid, room, clearance=0.5, lane_spacing=1.0)
    along, across = principal_spreads(np.asarray(path))
    assert across > 1.5  # a lawn-mower pattern, far from a line
    # Every free cell the robot may reach is within a lane spacing of the driven path.
    rows, cols = np.nonzero(grid.free_mask())
    cx, cy = grid.cell_to_world(cols, rows)
    reachable = (cx > 0.6) & (cx < 11.4) & (cy > 0.6) & (cy < 7.4) & ~((cx > 3.4) & (cx < 7.6) & (cy > 2.4) & (cy < 5.6))
    gaps = cKDTree(densify(path)).query(np.column_stack([cx[reachable], cy[reachable]]))[0]
    assert gaps.max() <= 1.0


def test_survey_path_starts_at_the_lane_end_nearest_the_robot():
    grid, room = room_grid(desks=())
    for start in [(11.0, 7.0), (1.0, 7.0), (11.0, 1.0), (1.0, 1.0)]:
        first = survey_path(grid, room, clearance=0.5, start=start)[0]
        assert math.dist(first, start) < 1.0, (start, first)


def test_survey_path_stays_inside_the_room_polygon_when_free_space_goes_on():
    grid, _ = room_grid(desks=())
    left_half = [(0.0, 0.0), (6.0, 0.0), (6.0, 8.0), (0.0, 8.0)]
    path = np.asarray(survey_path(grid, left_half, clearance=0.5, lane_spacing=1.0))
    assert path[:, 0].max() <= 5.5 + 1e-9 and path[:, 0].min() >= 0.5


def test_survey_path_on_the_sample_building_open_space(sample_building):
    from birs_planner.grid import rasterize as raster
    grid = raster.rasterize(sample_building, 0.05)
    room = next(r for r in sample_building.rooms if r.name == "M103")
    path = survey_path(grid, room.footprint, clearance=0.5)
    assert clearance_along(path, grid, room.footprint) >= 0.5 - RES
    assert principal_spreads(np.asarray(path))[1] > 3.0


@pytest.mark.parametrize("grid_and_room, kwargs, message", [
    (room_grid(desks=((0.0, 0.0, 12.0, 8.0),)), {}, "no free cell of the room is at least 0.5 m from obstacles"),
    (room_grid(width=12.0, height=1.3, desks=()), {}, "too narrow for a non-colinear survey path"),
    (room_grid(), {"room_polygon": [(0, 0), (1, 1)]}, "room_polygon must be at least 3 (x, y) vertices"),
    (room_grid(), {"clearance": -1.0}, "clearance must be a non-negative number"),
    (room_grid(), {"lane_spacing": 0.0}, "lane_spacing must be a positive number"),
])
def test_survey_path_rejects_rooms_it_cannot_survey(grid_and_room, kwargs, message):
    grid, room = grid_and_room
    kwargs = {"room_polygon": room, **kwargs}
    with pytest.raises(ValueError) as info:
        survey_path(grid, **kwargs)
    assert message in str(info.value)


def test_a_corridor_wide_enough_gets_two_lanes():
    grid, room = room_grid(width=12.0, height=2.0, desks=())
    path = np.asarray(survey_path(grid, room, clearance=0.5))
    assert np.ptp(path[:, 1]) >= 0.4 and np.ptp(path[:, 0]) > 10.0
