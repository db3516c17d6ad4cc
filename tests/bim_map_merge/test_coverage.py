"""Laser coverage per room (bim_map_merge.coverage) on synthetic scans of known coverage."""
import math

import numpy as np
import pytest

from birs_planner import bim
from birs_planner.grid.gridmap import GridMap
from bim_map_merge import coverage, snapshot
from bim_map_merge.change_tracker import ChangeTracker
from bim_map_merge.inverse_sensor_model import SensorModelParams
from bim_map_merge.merged_map import MergedMap

RES = 0.05
ANGLES = np.linspace(-math.pi, math.pi, 1440, endpoint=False)


def two_rooms():
    """Rooms A = [0, 12] x [0, 12] and B = [12.2, 20] x [0, 12], free inside, walls all round
    and between them (no door), grid margin 1 m."""
    W, H = int(round(23 / RES)), int(round(14 / RES))
    occ = np.full((H, W), 100, dtype=np.int8)

    def free(x0, y0, x1, y1):
        occ[int(round((y0 + 1) / RES)):int(round((y1 + 1) / RES)), int(round((x0 + 1) / RES)):int(round((x1 + 1) / RES))] = 0
    free(0, 0, 12, 12)
    free(12.2, 0, 20, 12)
    grid = GridMap(occ, RES, (-1.0, -1.0))
    rooms = [bim.Room("A", "A", footprint=[(0, 0), (12, 0), (12, 12), (0, 12)]),
             bim.Room("B", "B", footprint=[(12.2, 0), (20, 0), (20, 12), (12.2, 12)])]
    return grid, rooms


def clearing_scan(merged, x, y, radius, stamp):
    """A scan that sees nothing within ``radius``: every beam clears a disk of that radius."""
    merged.sensor = SensorModelParams(max_clear_range=radius)
    merged.integrate_scan((x, y, 0.0), ANGLES, np.full(ANGLES.size, np.inf), 30.0, stamp=stamp)


def coverage_of(merged, areas, since=None):
    return {room: (mission, total) for room, mission, total in coverage.room_coverage(merged, areas, since)}


def test_room_areas_are_the_free_cells_inside_each_footprint():
    grid, rooms = two_rooms()
    areas = {a.room_id: a for a in coverage.room_areas(grid, rooms)}
    assert areas["A"].cells == pytest.approx(12 * 12 / RES ** 2, rel=0.01)
    assert areas["B"].cells == pytest.approx(7.8 * 12 / RES ** 2, rel=0.01)
    off_map = bim.Room("C", "C", footprint=[(50, 50), (51, 50), (51, 51)])
    assert [a.room_id for a in coverage.room_areas(grid, rooms + [off_map])] == ["A", "B"]


def test_a_disk_of_clearing_beams_covers_its_share_of_the_room():
    grid, rooms = two_rooms()
    merged = MergedMap(grid)
    areas = coverage.room_areas(grid, rooms)
    clearing_scan(merged, 6.0, 6.0, 3.0, stamp=100.0)
    known = math.pi * 3.0 ** 2 / (12 * 12)
    mission, total = coverage_of(merged, areas)["A"]
    assert total == pytest.approx(known, rel=0.02)
    assert mission == total
    assert coverage_of(merged, areas)["B"] == (0.0, 0.0)


def test_returns_cover_the_room_up_to_its_walls_and_not_beyond():
    grid, rooms = two_rooms()
    merged = MergedMap(grid)
    areas = coverage.room_areas(grid, rooms)
    from bim_map_merge import raycasting
    for x, y in ((3.0, 3.0), (9.0, 9.0), (3.0, 9.0), (9.0, 3.0)):
        ranges = raycasting.cast_ranges(grid.occupancy >= 50, RES, grid.origin, (x, y, 0.0), ANGLES, 30.0)
        merged.integrate_scan((x, y, 0.0), ANGLES, ranges, 30.0, stamp=1.0)
    result = coverage_of(merged, areas)
    assert result["A"][1] == pytest.approx(1.0, abs=0.02)
    assert result["B"][1] == 0.0


def test_mission_coverage_counts_only_the_scans_since_its_start():
    grid, rooms = two_rooms()
    merged = MergedMap(grid)
    areas = coverage.room_areas(grid, rooms)
    disk = math.pi * 3.0 ** 2 / (12 * 12)
    clearing_scan(merged, 3.2, 3.2, 3.0, stamp=1000.0)   # an earlier mission
    clearing_scan(merged, 8.8, 8.8, 3.0, stamp=1060.0)   # this one, started at 1050
    mission, total = coverage_of(merged, areas, since=1050.0)["A"]
    assert mission == pytest.approx(disk, rel=0.02)
    assert total == pytest.approx(2 * disk, rel=0.02)
    # a cell seen again during the mission counts for it
    clearing_scan(merged, 3.2, 3.2, 3.0, stamp=1070.0)
    assert coverage_of(merged, areas, since=1050.0)["A"][0] == pytest.approx(2 * disk, rel=0.02)
    # a mission that started before the first scan counts them all
    assert coverage_of(merged, areas, since=10.0)["A"][0] == pytest.approx(2 * disk, rel=0.02)


def test_observation_times_survive_a_snapshot_and_a_reset_forgets_them(tmp_path):
    grid, rooms = two_rooms()
    areas = coverage.room_areas(grid, rooms)
    merged = MergedMap(grid)
    clearing_scan(merged, 3.0, 3.0, 2.0, stamp=500.0)
    clearing_scan(merged, 9.0, 9.0, 2.0, stamp=600.0)
    tracker = ChangeTracker(())
    path = str(tmp_path / "merger.snapshot.npz")
    snapshot.write(snapshot.take(merged, tracker, grid.digest(), "s"), path)
    again = MergedMap(grid)
    assert snapshot.restore(path, again, ChangeTracker(()), grid.digest(), "s") is None
    assert coverage_of(again, areas, since=550.0) == coverage_of(merged, areas, since=550.0)
    again.reset()
    assert coverage_of(again, areas)["A"] == (0.0, 0.0)


def test_a_snapshot_without_observation_times_counts_its_observed_cells_as_seen_before_any_mission():
    grid, rooms = two_rooms()
    areas = coverage.room_areas(grid, rooms)
    merged = MergedMap(grid)
    clearing_scan(merged, 6.0, 6.0, 3.0, stamp=500.0)
    old = {k: v for k, v in merged.state().items() if k not in ("observed_at", "time_base", "observed_latest")}
    again = MergedMap(grid)
    again.restore(old)
    mission, total = coverage_of(again, areas, since=400.0)["A"]
    assert total == pytest.approx(coverage_of(merged, areas)["A"][1])
    assert mission == total  # no time base: everything counts
