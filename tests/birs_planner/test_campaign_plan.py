"""A whole scan campaign planned at once (birs_planner.planning.campaign_plan) on the sample
building: which rooms at the stack's clock, hazards, viewpoints, the campaign it becomes; and the
fleet split (split_rooms) against the brute-force optimum."""
import copy
import itertools
import json
import math

import numpy as np
import pytest

from birs_planner import bim
from birs_planner.grid.rasterize import rasterize
from birs_planner.model.campaign import FINISHED, PENDING, SKIPPED_HAZARD
from birs_planner.model.elements import parse_time
from birs_planner.planning.campaign import CampaignError
from birs_planner.planning.campaign_plan import DEFAULT_DWELL_S, DEFAULT_SPEED, plan_campaign, split_rooms
from birs_planner.planning.planner import Planner
from birs_planner.planning.viewpoints import ViewpointParams, predicted_coverage
from conftest import SAMPLE_NOW

START = (2.0, 15.0)  # in CORRIDOR OUEST
#: 90 rays (4 degrees) instead of 360: the same plans' logic, five times faster
PARAMS = ViewpointParams(rays=90)
OLDER_THAN = 30.0


@pytest.fixture(scope="module")
def world(sample_building):
    b = sample_building
    return b, rasterize(b, storey=b.storey_name()), Planner(b)


@pytest.fixture(scope="module")
def plans(world):
    """{(now, confirm_hazard): plan} for the lone robot at START."""
    b, grid, planner = world
    return {(now, confirm): plan_campaign(b, grid, {"": START}, now, older_than_days=OLDER_THAN,
                                          confirm_hazard=confirm, viewpoint_params=PARAMS, planner=planner)
            for now, confirm in ((SAMPLE_NOW, False), (SAMPLE_NOW, True), ("2026-11-01", False))}


def older(building, now, days=OLDER_THAN):
    """The rooms whose last scan is more than ``days`` before ``now`` (or never), from last_scan."""
    t = parse_time(now)
    return {r.id for r in building.rooms_on(building.storey_name())
            if r.last_scan is None or (t - r.last_scan).total_seconds() > days * 86400}


def test_the_rooms_planned_are_those_scanned_too_long_ago_and_a_high_hazard_one_is_skipped(world, plans):
    b = world[0]
    plan = plans[(SAMPLE_NOW, False)]
    expected = older(b, SAMPLE_NOW)
    hazardous = {i for i in expected if b.room_by_id(i).hazard_level == "high"}
    assert hazardous and expected - hazardous  # the sample has both kinds: the test means something
    assert {r.room_id for r in plan.rooms} == expected - hazardous
    assert [(i, o) for i, o, _ in plan.skipped] == [(i, SKIPPED_HAZARD) for i in sorted(hazardous)]
    assert "confirm_hazard" in plan.skipped[0][2]
    assert {i for i, _ in plan.not_selected} == {r.id for r in b.rooms_on(plan.storey)} - expected
    assert len(plan.rooms) == len({r.room_id for r in plan.rooms})  # each room once
    for r in plan.rooms:
        scan = b.room_by_id(r.room_id).last_scan
        assert r.why == "never scanned" if scan is None else r.why.startswith("last scanned")


def test_confirm_hazard_plans_the_high_hazard_room(world, plans):
    b = world[0]
    plan = plans[(SAMPLE_NOW, True)]
    assert {r.room_id for r in plan.rooms} == older(b, SAMPLE_NOW) and plan.skipped == []


def test_the_selection_follows_the_given_clock(world, plans):
    b = world[0]
    earlier = plans[("2026-11-01", False)]
    expected = older(b, "2026-11-01")
    assert expected < older(b, SAMPLE_NOW)  # a month earlier fewer rooms are that old
    selected = {r.room_id for r in earlier.rooms} | {i for i, *_ in earlier.skipped}
    assert selected == expected
    later = plans[(SAMPLE_NOW, False)]
    assert selected < {r.room_id for r in later.rooms} | {i for i, *_ in later.skipped}


@pytest.mark.parametrize("key", [(SAMPLE_NOW, False), (SAMPLE_NOW, True), ("2026-11-01", False)])
def test_each_room_has_viewpoints_in_it_that_see_the_target_or_a_note_why_not(world, plans, key):
    b, grid, _ = world
    plan = plans[key]
    assert plan.rooms
    for r in plan.rooms:
        room = b.room_by_id(r.room_id)
        assert r.viewpoints and all(room.contains(x, y) for x, y in r.viewpoints), r.label
        assert r.predicted >= plan.coverage_target - 1e-9 or r.plan_note, r.label
        assert r.predicted == pytest.approx(predicted_coverage(grid, room, r.viewpoints, PARAMS))
        assert r.robot == "" and r.label == room.label


def test_estimates_add_up(plans):
    plan = plans[(SAMPLE_NOW, True)]
    for r in plan.rooms:
        assert r.time_s == pytest.approx(r.distance_m / DEFAULT_SPEED + DEFAULT_DWELL_S * len(r.viewpoints))
    first = plan.rooms[0]
    assert first.distance_m >= math.dist(START, first.viewpoints[0]) - 1e-9  # from where the robot is
    assert plan.time_s() == pytest.approx(sum(r.time_s for r in plan.rooms)) == plan.time_s("")
    assert plan.distance_m == pytest.approx(sum(r.distance_m for r in plan.rooms))


def test_to_campaign_has_every_planned_room_pending_and_the_skipped_ones_ended(world, plans):
    b = world[0]
    plan = plans[(SAMPLE_NOW, False)]
    c = plan.to_campaign("c-20261201", older_than_days=OLDER_THAN, return_to_start=True)
    assert (c.id, c.storey, c.state, c.coverage_target, c.older_than_days, c.return_to_start) == (
        "c-20261201", plan.storey, "running", 0.8, OLDER_THAN, True)
    planned = c.rooms[:len(plan.rooms)]
    assert [r.room_id for r in planned] == [r.room_id for r in plan.rooms]
    for turn, p in zip(planned, plan.rooms):
        assert (turn.outcome, turn.viewpoints, turn.predicted, turn.reason) == (PENDING, p.viewpoints, p.predicted,
                                                                                p.why)
    skipped = c.rooms[len(plan.rooms):]
    assert [(r.room_id, r.outcome) for r in skipped] == [(i, o) for i, o, _ in plan.skipped]
    assert all(r.outcome in FINISHED for r in skipped)
    assert c.remaining() == planned
    stored = copy.deepcopy(b)  # the database's schema takes it
    stored.campaigns = [c]
    assert b'outcome="skipped: hazard"' in bim.xml.to_bytes(stored)


def test_to_json_is_plain_data_of_the_plan(world, plans):
    b = world[0]
    plan = plans[(SAMPLE_NOW, False)]
    data = json.loads(json.dumps(plan.to_json(b)))
    assert [r["room_id"] for r in data["rooms"]] == [r.room_id for r in plan.rooms]
    assert data["time_s"] == pytest.approx(plan.time_s(), abs=0.05)
    assert [s["outcome"] for s in data["skipped"]] == [SKIPPED_HAZARD]
    assert {s["room_id"] for s in data["not_selected"]} == {i for i, _ in plan.not_selected}
    assert data["robots"][0]["robot"] == "" and len(data["rooms"][0]["viewpoints"][0]) == 2


def test_two_robots_share_the_rooms(world):
    b, grid, planner = world
    starts = {"jackal2": (60.0, 15.0), "jackal1": START}  # CORRIDOR EST, CORRIDOR OUEST
    plan = plan_campaign(b, grid, starts, SAMPLE_NOW, older_than_days=OLDER_THAN, viewpoint_params=PARAMS,
                         planner=planner)
    expected = {i for i in older(b, SAMPLE_NOW) if b.room_by_id(i).hazard_level != "high"}
    assert {r.room_id for r in plan.rooms} == expected and len(plan.rooms) == len(expected)
    assert plan.robots == ["jackal1", "jackal2"]
    assert plan.time_s() == pytest.approx(max(plan.time_s("jackal1"), plan.time_s("jackal2")))
    # the east robot takes the east rooms
    east = [r for r in plan.rooms if b.room_by_id(r.room_id).center[0] > 40]
    assert east and all(r.robot == "jackal2" for r in east)
    c = plan.to_campaign("c2", robots=sorted(starts))
    assert {r.robot for r in c.remaining()} == {"jackal1", "jackal2"}


def test_a_robot_outside_every_room_or_an_unknown_storey_or_room_is_refused(world):
    b, grid, planner = world
    with pytest.raises(CampaignError, match=r"robot jackal1 at \(-50.00, -50.00\) is in no room"):
        plan_campaign(b, grid, {"jackal1": (-50.0, -50.0)}, SAMPLE_NOW, planner=planner)
    with pytest.raises(CampaignError, match=r"the robot at \(-50.00, 3.00\)"):
        plan_campaign(b, grid, {"": (-50.0, 3.0)}, SAMPLE_NOW, planner=planner)
    with pytest.raises(CampaignError, match="Niveau 9"):
        plan_campaign(b, grid, {"": START}, SAMPLE_NOW, storey="Niveau 9", planner=planner)
    with pytest.raises(CampaignError, match="NO SUCH ROOM"):
        plan_campaign(b, grid, {"": START}, SAMPLE_NOW, rooms=["NO SUCH ROOM"], planner=planner)
    with pytest.raises(CampaignError, match="no robot"):
        plan_campaign(b, grid, {}, SAMPLE_NOW, planner=planner)


def test_only_the_rooms_asked_for_are_planned(world):
    b, grid, planner = world
    plan = plan_campaign(b, grid, {"": START}, SAMPLE_NOW, rooms=["ATELIER", "LABORATOIRE"], older_than_days=0,
                         viewpoint_params=PARAMS, planner=planner)
    assert sorted(r.label for r in plan.rooms) == ["ATELIER", "LABORATOIRE"]


# -- split_rooms ---------------------------------------------------------------------------------------
def nn_time(d, robot, members):
    """split_rooms' estimate of a tour: nearest neighbour from the robot's start (ties: lower index)."""
    here, left, total = robot, list(members), 0.0
    while left:
        nxt = min(left, key=lambda j: (d[here, j], j))
        total += d[here, nxt]
        here, left = nxt, [j for j in left if j != nxt]
    return total


def makespan(d, tours):
    return max(nn_time(d, r, t) for r, t in enumerate(tours))


def instance(rng, robots, rooms):
    xy = rng.uniform(0.0, 40.0, (robots + rooms, 2))
    d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)) / DEFAULT_SPEED
    w = d * 1.3 + rng.uniform(0.0, 3.0, d.shape)  # route weights: finite, directed, not the times
    np.fill_diagonal(w, 0.0)
    return [tuple(p) for p in xy], d, w


def test_the_split_is_near_the_optimum_and_never_worse_than_one_robot_doing_everything():
    rng = np.random.default_rng(36)
    ratios = []
    for _ in range(40):
        k, m = int(rng.integers(2, 4)), int(rng.integers(4, 8))
        centres, d, w = instance(rng, k, m)
        tours = split_rooms(w, centres, k)
        rooms = list(range(k, k + m))
        assert sorted(j for t in tours for j in t) == rooms and len(tours) == k
        optimum = min(makespan(d, [[j for j, a in zip(rooms, assign) if a == r] for r in range(k)])
                      for assign in itertools.product(range(k), repeat=m))
        alone = min(nn_time(d, r, rooms) for r in range(k))
        assert makespan(d, tours) <= alone + 1e-9
        ratios.append(makespan(d, tours) / optimum)
        assert split_rooms(w, centres, k) == tours  # deterministic
    assert np.mean(ratios) <= 1.25, ratios


def test_a_room_one_robot_cannot_reach_goes_to_another():
    rng = np.random.default_rng(5)
    centres, d, w = instance(rng, 2, 5)
    centres[2] = centres[0]  # right where robot 0 stands ...
    w[0, 2] = np.inf  # ... but it cannot get there
    tours = split_rooms(w, centres, 2)
    assert 2 in tours[1] and 2 not in tours[0]
    w[1, 2] = np.inf  # nobody can: no one gets it
    assert 2 not in [j for t in split_rooms(w, centres, 2) for j in t]


def test_a_lone_start_and_spread_rooms_give_each_robot_its_own_side():
    centres = [(0.0, 0.0), (100.0, 0.0), (1.0, 0.0), (2.0, 0.0), (99.0, 0.0), (98.0, 0.0)]
    w = np.ones((6, 6))
    assert split_rooms(w, centres, 2) == [[2, 3], [4, 5]]
