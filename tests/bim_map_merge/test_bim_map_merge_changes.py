"""Change detection on synthetic worlds: scans ray-cast against a "true" grid (the BIM grid plus
or minus something) from a full drive, then merged into the BIM grid; stable ids, persistence in
the BIRS database, clearing, markers."""
import datetime as dt
import math

import numpy as np
import pytest

from birs_planner import bim

from bim_map_merge import change_detection as cd
from bim_map_merge import change_tracker as ct
from bim_map_merge import synthetic
from bim_map_merge.merged_map import MergedMap

ANGLES = np.linspace(-math.pi, math.pi, 360, endpoint=False)
RANGE_MAX = 10.0
NOISE = 0.02  # m, range noise of the simulated laser (the jackal_sim2d lidar has 0.01)
BOX_CENTER, BOX_SIZE = (3.0, 5.5), (0.6, 0.4)
T0 = dt.datetime(2026, 12, 2, 10, 0, tzinfo=dt.timezone.utc)


def drive(merged, truth, seed=0, step=0.75):
    rng = np.random.default_rng(seed)
    for pose in synthetic.drive(truth, step=step):
        merged.integrate_scan(pose, ANGLES, synthetic.scan(truth, pose, ANGLES, RANGE_MAX, NOISE, rng), RANGE_MAX)
    return merged


@pytest.fixture(scope="module")
def world():
    return synthetic.floor(width=12.0, height=8.0)


@pytest.fixture(scope="module")
def box_world(world):
    return synthetic.with_box(world, BOX_CENTER, BOX_SIZE)


@pytest.fixture(scope="module")
def merged_with_box(world, box_world):
    return drive(MergedMap(world), box_world)


def test_a_box_not_in_the_bim_is_exactly_one_change_at_its_place(merged_with_box):
    regions = cd.detect(merged_with_box)
    assert len(regions) == 1, regions
    r = regions[0]
    assert r.kind == "new_obstacle"
    assert math.hypot(r.center[0] - BOX_CENTER[0], r.center[1] - BOX_CENTER[1]) < 0.2
    # plausible size: the box, give or take the cell in front of each face that noisy returns reach
    for got, true in zip(r.size, BOX_SIZE):
        assert true - 0.1 <= got <= true + 0.25, r.size
    assert 0.5 * BOX_SIZE[0] * BOX_SIZE[1] <= r.cells * 0.05 ** 2 <= 2.0 * BOX_SIZE[0] * BOX_SIZE[1]


def test_no_change_in_a_world_that_is_the_bim_after_a_full_drive(world):
    merged = drive(MergedMap(world), world, seed=1)
    assert merged.scans > 100 and merged.observed().sum() > 0.8 * (world.occupancy == 0).sum()
    assert cd.detect(merged) == []
    # the walls are still walls and the glass (seen through, never updated) still glass
    occ = merged.occupancy()
    assert (occ[world.occupancy == 100] == 100).mean() > 0.99
    glass = world.classes == synthetic.GLASS
    assert glass.any() and (occ[glass] == 100).all()


def test_a_removed_wall_is_one_missing_element(world):
    truth = synthetic.without_cells(world, 5.9, 4.5, 6.1, 6.0)  # 1.5 m of the partition at x = 6
    regions = cd.detect(drive(MergedMap(world), truth, seed=2))
    assert [r.kind for r in regions] == ["missing_element"]
    r = regions[0]
    assert r.center == pytest.approx((6.0, 5.25), abs=0.15)
    assert r.size[1] == pytest.approx(1.5, abs=0.2)


def test_a_wall_drawn_too_thick_is_not_a_missing_element(world):
    # the BIM has the partition 0.1 m thicker (east face at x = 6.15) than it is built (6.05)
    bim_grid = synthetic.with_box(world, (6.1, 5.0), (0.1, 6.0), cls=synthetic.DRYWALL)
    merged = drive(MergedMap(bim_grid), world, seed=3)
    col, r0 = bim_grid.world_to_cell(6.125, 3.0)
    _, r1 = bim_grid.world_to_cell(6.125, 7.0)
    occ = merged.occupancy()
    assert (occ[r0:r1, col] == 0).mean() > 0.8  # the outer strip is seen free...
    assert (occ[r0:r1, col - 3] == 100).all()  # ...the wall behind it is there
    assert cd.detect(merged) == []  # so the wall is not missing: only a whole cross-section is


def test_thresholds_are_parameters(merged_with_box):
    assert cd.detect(merged_with_box, cd.ChangeDetectionParams(min_area_m2=1.0)) == []  # the box is 0.24 m^2
    assert cd.detect(merged_with_box, cd.ChangeDetectionParams(min_hits=10_000)) == []
    with pytest.raises(ValueError, match="occupied_probability"):
        cd.ChangeDetectionParams(occupied_probability=1.5)


def test_ids_are_stable_and_changes_persist_and_clear(tmp_path, world, box_world):
    db = tmp_path / "site.birs.xml"
    building = bim.Building(name="synthetic", rooms=[bim.Room(id="R1", name="R1", footprint=[(0, 0), (6, 0), (6, 8), (0, 8)],
                                                                 area_m2=48.0)])
    other = bim.MapChange(id="manual-7", kind="new_obstacle", center=(40.0, 40.0), size=(1.0, 1.0), cells=400,
                          first_seen=T0, last_seen=T0)
    building.changes = [other]  # recorded by someone else: must survive our commits
    bim.save(building, db)

    # session 1: the box is detected, gets an id and a room, and is committed
    merged = drive(MergedMap(world), box_world, step=1.0)
    tracker = ct.ChangeTracker(bim.read(str(db)).changes)
    result = tracker.update(merged, cd.detect(merged), building, now=T0)
    assert [c.id for c in result.added] == ["chg1"]
    first = result.added[0]
    assert first.room_id == "R1" and first.first_seen == T0
    again = tracker.update(merged, cd.detect(merged), building, now=T0 + dt.timedelta(minutes=1))
    assert not again.added and [c.id for c in again.updated] == ["chg1"]
    assert ct.commit(tracker, db) == 2
    saved = {c.id: c for c in bim.read(str(db)).changes}
    assert set(saved) == {"manual-7", "chg1"}
    assert saved["chg1"].first_seen == T0 and saved["chg1"].last_seen == T0 + dt.timedelta(minutes=1)
    assert saved["chg1"].center == pytest.approx(BOX_CENTER, abs=0.2)

    # session 2, from the database: nothing scanned yet -> nothing cleared (no evidence either way)
    tracker2 = ct.ChangeTracker(bim.read(str(db)).changes)
    fresh = MergedMap(world)
    assert not tracker2.update(fresh, [], building, now=T0 + dt.timedelta(days=1)).changed
    # the box is still there: same id, first_seen kept
    merged2 = drive(fresh, box_world, seed=5, step=1.0)
    r2 = tracker2.update(merged2, cd.detect(merged2), building, now=T0 + dt.timedelta(days=1))
    assert not r2.added and [c.id for c in r2.updated] == ["chg1"]
    assert r2.updated[0].first_seen == T0
    # the box is taken away: scanning the area free again clears the change
    drive(merged2, world, seed=6, step=1.0)
    r3 = tracker2.update(merged2, cd.detect(merged2), building, now=T0 + dt.timedelta(days=1, hours=1))
    assert [c.id for c in r3.cleared] == ["chg1"]
    assert [c.id for c in tracker2.changes] == ["manual-7"]  # far away, never observed: kept
    ct.commit(tracker2, db)
    assert [c.id for c in bim.read(str(db)).changes] == ["manual-7"]
    # a later change gets a new id, never a cleared one
    r4 = tracker2.update(merged_box := drive(MergedMap(world), box_world, seed=7, step=1.0), cd.detect(merged_box), building)
    assert [c.id for c in r4.added] == ["chg2"]


def test_commit_refuses_what_is_not_a_database(tmp_path):
    tracker = ct.ChangeTracker()
    with pytest.raises(bim.BuildingError, match="no such file"):
        ct.commit(tracker, tmp_path / "missing.birs.xml")
    ifc = tmp_path / "floor.ifc"
    ifc.write_text("ISO-10303-21;\nHEADER;\nENDSEC;\n")
    with pytest.raises(bim.BuildingError, match="not a BIRS XML database"):
        ct.commit(tracker, ifc)
    assert ifc.read_text().startswith("ISO-10303-21")
    with pytest.raises(bim.BuildingError, match="no database path"):
        ct.commit(tracker, "")
    # a missing database is created from the building when one is given
    tracker = ct.ChangeTracker([bim.MapChange(id="chg3", kind="missing_element", center=(1.0, 1.0), size=(0.1, 1.0))])
    new_db = tmp_path / "new.birs.xml"
    room = bim.Room(id="R1", name="R1", footprint=[(0, 0), (2, 0), (2, 2), (0, 2)], area_m2=4.0)
    assert ct.commit(tracker, new_db, bim.Building(name="b", rooms=[room])) == 1
    assert [c.id for c in bim.read(str(new_db)).changes] == ["chg3"]


def test_sample_building_change_gets_its_room(sample_building):
    from birs_planner.grid import rasterize as grid
    bim_grid = grid.rasterize(sample_building, resolution=0.05)
    room = sample_building.room("M101")
    cx, cy = room.center[0] + 2.0, room.center[1] - 1.0
    truth = synthetic.with_box(bim_grid, (cx, cy), (0.8, 0.5))
    merged = MergedMap(bim_grid)
    rng = np.random.default_rng(4)
    angles = np.linspace(-math.pi, math.pi, 720, endpoint=False)
    for a in np.linspace(0, 2 * math.pi, 12, endpoint=False):  # a walk around it, 2 m away
        pose = (cx + 2.0 * math.cos(a), cy + 2.0 * math.sin(a), a)
        merged.integrate_scan(pose, angles, synthetic.scan(truth, pose, angles, 15.0, 0.01, rng), 15.0)
    tracker = ct.ChangeTracker()
    result = tracker.update(merged, cd.detect(merged), sample_building)
    assert len(result.added) == 1, result.added
    change = result.added[0]
    assert change.kind == "new_obstacle" and change.room_id == room.id
    assert math.hypot(change.center[0] - cx, change.center[1] - cy) < 0.2


def test_change_markers():
    from visualization_msgs.msg import Marker
    from bim_map_merge.markers import change_markers
    changes = [bim.MapChange(id="chg1", kind="new_obstacle", center=(1.0, 2.0), size=(0.6, 0.4)),
               bim.MapChange(id="chg2", kind="missing_element", center=(5.0, 2.0), size=(0.1, 1.5))]
    msg = change_markers(changes, "map")
    assert msg.markers[0].action == Marker.DELETEALL  # cleared changes disappear from rviz
    cubes = [m for m in msg.markers if m.type == Marker.CUBE]
    texts = [m for m in msg.markers if m.type == Marker.TEXT_VIEW_FACING]
    assert [(m.pose.position.x, m.scale.x, m.scale.y) for m in cubes] == [(1.0, 0.6, 0.4), (5.0, 0.1, 1.5)]
    assert cubes[0].color.r > cubes[0].color.b and cubes[1].color.b > cubes[1].color.r
    assert texts[0].text.startswith("chg1: new obstacle") and "missing element" in texts[1].text
    assert len(change_markers([], "map").markers) == 1


def test_a_change_gets_the_room_of_the_maps_storey_not_the_one_above(world, box_world):
    """Two rooms stacked over the box: the change belongs to the storey the robot scanned."""
    footprint = [(0, 0), (6, 0), (6, 8), (0, 8)]
    building = bim.Building(name="stacked", storeys=[bim.Storey("L0", "L0", 0.0), bim.Storey("L1", "L1", 3.0)],
                            rooms=[bim.Room(id="UP", name="UP", storey="L1", footprint=footprint, area_m2=30.0),
                                   bim.Room(id="DOWN", name="DOWN", storey="L0", footprint=footprint, area_m2=48.0)])
    merged = drive(MergedMap(world), box_world, step=1.0)
    down = ct.ChangeTracker(()).update(merged, cd.detect(merged), building, now=T0, storey="L0")
    assert [c.room_id for c in down.added] == ["DOWN"]
    up = ct.ChangeTracker(()).update(merged, cd.detect(merged), building, now=T0, storey="L1")
    assert [c.room_id for c in up.added] == ["UP"]


def _ends_only(world, truth, seed):
    """Scans of a box from due west and due east only: its two end faces, never its sides or inside."""
    merged, rng = MergedMap(world), np.random.default_rng(seed)
    for x in (1.0, 1.3, 4.7, 5.0):
        for y in (2.45, 2.5, 2.55):
            for _ in range(2):
                pose = (x, y, 0.0)
                merged.integrate_scan(pose, ANGLES, synthetic.scan(truth, pose, ANGLES, RANGE_MAX, NOISE, rng),
                                      RANGE_MAX)
    return merged


def test_a_box_seen_only_at_its_two_ends_is_one_change_not_two(world):
    truth = synthetic.with_box(world, (3.0, 2.5), (1.4, 1.0))  # a pallet, passed end-on
    merged = _ends_only(world, truth, seed=5)
    apart = cd.detect(merged, cd.ChangeDetectionParams(bridge_unseen=0.0))
    assert len(apart) == 2 and all(r.size[0] < 0.4 for r in apart), apart  # the two faces alone
    regions = cd.detect(merged)
    assert len(regions) == 1, regions
    assert regions[0].center == pytest.approx((3.0, 2.5), abs=0.1)
    assert regions[0].size[0] == pytest.approx(1.4, abs=0.15)


def test_two_boxes_with_free_space_seen_between_them_stay_two_changes(world):
    truth = synthetic.with_box(synthetic.with_box(world, (2.5, 2.5), (0.3, 1.0)), (3.5, 2.5), (0.3, 1.0))
    regions = cd.detect(drive(MergedMap(world), truth, seed=6))  # the 0.7 m between them is crossed
    assert sorted(round(r.center[0], 1) for r in regions) == [2.5, 3.5], regions


def test_a_change_says_which_robots_of_a_fleet_saw_it(world):
    """One merged map for two robots: the box both scanned is one change seen by both; a box only
    jackal2 scanned is seen by jackal2 alone; an earlier robot's sighting is kept."""
    truth = synthetic.with_box(synthetic.with_box(world, (3.0, 2.5), (0.6, 0.4)), (9.0, 5.5), (0.6, 0.4))
    merged, rng = MergedMap(world, robots=["jackal1", "jackal2"]), np.random.default_rng(7)
    for robot, xs in (("jackal1", (1.5, 2.0, 4.0, 4.5)), ("jackal2", (3.5, 7.5, 8.0, 10.5))):
        for x in xs:
            for y in (1.5, 3.5, 4.5, 6.5):
                pose = (x, y, 0.0)
                ranges = synthetic.scan(truth, pose, ANGLES, 3.0, NOISE, rng)  # short: each robot sees what is near
                merged.integrate_scan(pose, ANGLES, ranges, 3.0, robot=robot)
    tracker = ct.ChangeTracker((), ct.TrackerParams())
    changes = tracker.update(merged, cd.detect(merged), now=T0).added
    by_place = {round(c.center[0]): c.seen_by for c in changes}
    assert by_place == {3: ["jackal1", "jackal2"], 9: ["jackal2"]}, changes
    # a respawned merger's new map has not seen it yet: the change keeps who saw it
    again = tracker.update(MergedMap(world, robots=["jackal1", "jackal2"]), cd.detect(merged), now=T0).updated
    assert {round(c.center[0]): c.seen_by for c in again} == by_place
    with pytest.raises(ValueError, match="at most 8 robots"):
        MergedMap(world, robots=[f"r{k}" for k in range(9)])
    assert MergedMap(world).observed_by is None and MergedMap(world).robots_observing((0, 5, 0, 5)) == []
