"""Parameter dataclasses read from a parameter source (what nodes do with the ROS server)."""
import pytest

from birs_planner.navigation.astar import CostParams
from birs_planner.common.params import dataclass_from_params
from bim_map_merge.inverse_sensor_model import SensorModelParams


def source(values):
    return lambda name, default: values.get(name, default)


def test_defaults_and_overrides():
    p = dataclass_from_params(CostParams, source({"robot_radius": 0.5, "allow_unknown": True}))
    assert (p.robot_radius, p.allow_unknown, p.glass_cost) == (0.5, True, CostParams().glass_cost)


def test_numbers_take_the_default_type():
    p = dataclass_from_params(CostParams, source({"occupied_threshold": 60.0, "wall_cost": 3}))
    assert isinstance(p.occupied_threshold, int) and isinstance(p.wall_cost, float)


def test_tuples_and_none_if_zero():
    p = dataclass_from_params(SensorModelParams, source({"transparent_classes": "glass other", "max_range": 0}),
                              none_if_zero=("max_range", "max_clear_range"))
    assert p.transparent_classes == ("glass", "other") and p.max_range is None


def test_bad_values_fail_in_the_dataclass_checks():
    with pytest.raises(ValueError, match="robot_radius"):
        dataclass_from_params(CostParams, source({"robot_radius": -1.0}))
