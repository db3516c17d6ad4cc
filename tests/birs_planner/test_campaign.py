"""Scan campaigns (birs_planner.planning.campaign): which rooms, in which order."""
import datetime as dt

import numpy as np
import pytest

from birs_planner.planning import campaign
from birs_planner.planning.campaign import CampaignError, brute_force_tour, order_tour, select_rooms, tour_weight
from birs_planner.planning.planner import Planner, PlanningError
from conftest import SAMPLE_NOW


def building_like_weights(rng, n):
    """(n + 1) x (n + 1) directed weights shaped like a storey's: metres between rooms in a plane,
    plus the weight of the room entered (so a -> b and b -> a differ), plus a door's weight."""
    xy = rng.uniform(0.0, 40.0, (n + 1, 2))
    entered = rng.uniform(0.0, 5.0, n + 1)
    door = rng.uniform(0.0, 2.0, (n + 1, n + 1))
    w = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)) + entered[None, :] + door
    np.fill_diagonal(w, 0.0)
    return w


@pytest.mark.parametrize("back", [False, True])
@pytest.mark.parametrize("n", [1, 2, 3, 5, 7])
def test_the_order_is_optimal_on_small_instances(n, back):
    rng = np.random.default_rng(100 + n)
    for _ in range(4):
        w = rng.uniform(1.0, 20.0, (n + 1, n + 1))  # any directed weights, not only plane-like ones
        order, total = order_tour(w, return_to_start=back)
        best, optimum = brute_force_tour(w, return_to_start=back)
        assert sorted(order) == list(range(1, n + 1))
        assert total == pytest.approx(optimum) and total == pytest.approx(tour_weight(w, order, back))


@pytest.mark.parametrize("n", [8, 10, 12])
def test_the_heuristic_is_within_5_percent_of_the_optimum_and_beats_the_scan_age_order(n):
    rng = np.random.default_rng(n)
    ratios = []
    for _ in range(10):
        w = building_like_weights(rng, n)
        optimum = tour_weight(w, campaign._held_karp(w, False))
        order = campaign.heuristic_tour(w)
        assert sorted(order) == list(range(1, n + 1))
        ratios.append(tour_weight(w, order) / optimum)
        ages = rng.uniform(0.0, 90.0, n)  # days since each room's scan: unrelated to where rooms are
        by_age = list(1 + np.argsort(-ages, kind="stable"))  # the oldest scan first
        assert tour_weight(w, order) < tour_weight(w, by_age)
    assert max(ratios) <= 1.05, ratios


def test_held_karp_is_exact_where_brute_force_can_check_it_and_the_large_case_uses_the_heuristic():
    rng = np.random.default_rng(3)
    w = building_like_weights(rng, 8)
    assert tour_weight(w, campaign._held_karp(w, True), True) == pytest.approx(brute_force_tour(w, True)[1])
    big = building_like_weights(rng, 40)
    order, total = order_tour(big)
    assert sorted(order) == list(range(1, 41))
    assert total == pytest.approx(tour_weight(big, campaign.heuristic_tour(big)))
    assert order_tour(big) == (order, total)  # deterministic


def test_a_room_the_start_cannot_reach_is_an_error_naming_it():
    w = np.array([[0.0, 1.0, np.inf], [1.0, 0.0, 2.0], [np.inf, 2.0, 0.0]])
    with pytest.raises(CampaignError, match=r"no route from the start to room\(s\) \[2\]"):
        order_tour(w)
    assert order_tour(np.zeros((1, 1))) == ([], 0.0)


def test_selection_by_age_uses_the_clock(sample_building):
    b = sample_building
    at = select_rooms(b, "", SAMPLE_NOW, older_than_days=30)
    assert at.storey == "Niveau 0"
    names = {b.room_by_id(r).name for r in at.rooms}
    # S1 scanned 2026-10-15 (47 days), never scanned S2, R002, M105; M103 2026-11-01 is exactly 30 days
    assert {"S1", "S2", "R002", "M105"} <= names and "M103" not in names and "W" not in names
    assert at.reasons[b.room("S2").id] == "never scanned"
    assert at.reasons[b.room("S1").id] == "last scanned 47.0 days ago"
    assert dict(at.skipped)[b.room("W").id].startswith("scanned 3.0 days ago")
    later = select_rooms(b, "", dt.datetime(2026, 12, 10, tzinfo=dt.timezone.utc), older_than_days=30)
    assert "M103" in {b.room_by_id(r).name for r in later.rooms}  # 39 days by then
    assert len(select_rooms(b, "", SAMPLE_NOW).rooms) == len(b.rooms_on("Niveau 0"))  # 0 days = any age


def test_a_recent_scan_that_saw_little_of_the_room_is_selected(sample_building):
    b = sample_building
    b.room("W").coverage = 0.3
    chosen = select_rooms(b, "", SAMPLE_NOW, older_than_days=30, coverage_target=0.8)
    assert chosen.reasons[b.room("W").id] == "coverage 30% < 80%"
    b.room("W").coverage = 0.9
    assert b.room("W").id not in select_rooms(b, "", SAMPLE_NOW, older_than_days=30).rooms


def test_unknown_rooms_storeys_and_bad_limits_are_clear_errors(sample_building):
    b = sample_building
    with pytest.raises(CampaignError, match="Roof"):
        select_rooms(b, "Roof", SAMPLE_NOW)
    with pytest.raises(CampaignError, match="NOPE"):
        select_rooms(b, "", SAMPLE_NOW, rooms=["S1", "NOPE"])
    with pytest.raises(CampaignError, match="older_than_days"):
        select_rooms(b, "", SAMPLE_NOW, older_than_days=-1)
    with pytest.raises(CampaignError, match="coverage_target"):
        select_rooms(b, "", SAMPLE_NOW, coverage_target=1.5)
    only = select_rooms(b, "", SAMPLE_NOW, rooms=["S2", "S1", "S2"])
    assert [b.room_by_id(r).name for r in only.rooms] == ["S1", "S2"]  # the building's order, once each


def test_room_weights_are_the_planners_route_weights_without_the_start_room(sample_building):
    planner = Planner(sample_building)
    names = ["S1", "S2", "R003", "M103"]
    w = planner.room_weights(names, now=SAMPLE_NOW)
    assert w.shape == (4, 4) and np.all(np.diag(w) == 0.0)
    for i, a in enumerate(names):
        for j, b in enumerate(names):
            if i != j:
                route = planner.plan(a, b, now=SAMPLE_NOW)
                assert w[i, j] == pytest.approx(route.total_weight - route.steps[0].weight), (a, b)
    with pytest.raises(PlanningError):
        planner.room_weights(["S1", "NOPE"], now=SAMPLE_NOW)
