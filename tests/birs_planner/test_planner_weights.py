"""The paper's weight table, case by case at each threshold, and door push/pull by direction."""
import datetime as dt
import math

import pytest

from birs_planner import bim
from birs_planner.planning.hypergraph import door_weight, node_weights, room_weight_breakdown, scan_age_days
from birs_planner.model.weights import Weights

W = Weights()
NOW = bim.parse_time("2026-12-01")


def weight(area=30.0, curtain=False, age=math.nan, hazard=0, weights=W):
    return float(node_weights(area, curtain, age, hazard, weights))


def test_paper_defaults():
    assert (W.material_curtain_wall, W.material_other) == (12, 4)
    assert (W.area_small, W.area_medium, W.area_large) == (2, 8, 12)
    assert (W.scan_recent, W.scan_medium, W.scan_old) == (10, 6, 0)
    assert (W.hazard_high, W.door_push, W.door_pull) == (500, 2, 6)


@pytest.mark.parametrize("curtain,expected", [(True, 12), (False, 4)])
def test_material(curtain, expected):
    assert weight(curtain=curtain) - weight(curtain=False) + 4 == expected


@pytest.mark.parametrize("area,w_a", [(10, 2), (49.999, 2), (50.0, 8), (75, 8), (100.0, 8), (100.001, 12), (500, 12)])
def test_area_classes_at_boundaries(area, w_a):
    assert weight(area=area) == 4 + w_a  # w_m 4, never scanned (0), no hazard


@pytest.mark.parametrize("age,w_s", [(0.0, 10), (6.999, 10), (7.0, 6), (10, 6), (14.0, 6), (14.001, 0), (300, 0),
                                     (math.nan, 0)])
def test_scan_age_classes_at_boundaries(age, w_s):
    assert weight(area=30, age=age) == 4 + 2 + w_s


@pytest.mark.parametrize("hazard,w_h", [(0, 0), (1, 0), (2, 500)])
def test_hazard(hazard, w_h):
    assert weight(hazard=hazard) == 6 + w_h


def test_every_value_is_a_parameter():
    custom = W.with_values(area_small_below_m2=20, area_large_above_m2=40, scan_recent_below_days=1,
                           scan_old_above_days=2, hazard_low=50, material_other=1)
    assert weight(area=30, weights=custom) == 1 + 8
    assert weight(area=30, age=1.5, hazard=1, weights=custom) == 1 + 8 + 6 + 50


def test_scan_age_days():
    assert scan_age_days(None, NOW) != scan_age_days(None, NOW)  # NaN
    assert scan_age_days(bim.parse_time("2026-11-24"), NOW) == 7.0
    assert scan_age_days(NOW + dt.timedelta(days=3), NOW) == 0.0  # a future date = just scanned


@pytest.mark.parametrize("bad", [{"door_push": -1}, {"hazard_high": math.nan}, {"area_small": math.inf},
                                 {"area_small_below_m2": 200}, {"scan_recent_below_days": 30},
                                 {"door_pull": "six"}, {"nonsense": 1}])
def test_invalid_weights_are_rejected_with_the_name(bad):
    with pytest.raises(ValueError) as err:
        Weights.from_dict(bad)
    assert list(bad)[0] in str(err.value) or "must not exceed" in str(err.value)


def test_breakdown_of_sample_rooms(sample_building):
    b = sample_building
    n = room_weight_breakdown(b, b.room("N"), W, NOW)  # glass, 196.8 m2, scanned 10 days ago
    assert (n.material, n.area, n.scan, n.hazard, n.total) == (12, 12, 6, 0, 30)
    s1 = room_weight_breakdown(b, b.room("S1"), W, NOW)  # 72 m2, 47 days, high hazard
    assert (s1.material, s1.area, s1.scan, s1.hazard) == (4, 8, 0, 500)
    w = room_weight_breakdown(b, b.room("W"), W, NOW)  # scanned 3 days ago
    assert w.scan == 10


@pytest.mark.parametrize("door,entering,pushed", [
    ("D01", "S1", True),    # swings into S1: pushed when entering S1
    ("D01", "W", False),    # ... pulled when going back into W
    ("D06", "W", True),
    ("D06", "R001", False),
    ("D02", "S1", True),    # sliding: pushed both ways
    ("D02", "S2", True),
])
def test_push_pull_by_direction_of_travel(sample_building, door, entering, pushed):
    d = next(x for x in sample_building.doors if x.name == door)
    room = sample_building.room(entering)
    assert d.is_pushed_entering(room.id) is pushed
    assert door_weight(d, room.id, W) == (2 if pushed else 6)


@pytest.mark.parametrize("op,has_swing", [("SINGLE_SWING_LEFT", True), ("DOUBLE_DOOR_SINGLE_SWING", True),
                                          ("NOTDEFINED", True), ("SLIDING_TO_LEFT", False),
                                          ("DOUBLE_SWING_RIGHT", False), ("REVOLVING", False), ("FOLDING_TO_LEFT", False)])
def test_which_doors_swing(op, has_swing):
    assert bim.Door(id="d", name="d", operation_type=op).has_swing is has_swing
