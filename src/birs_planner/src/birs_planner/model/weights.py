"""Weights and thresholds of the semantic planner (the paper's section 4 defaults).

Room weight  W_V = w_m + w_a + w_s + w_h
Door weight  W_E = door_push | door_pull, by direction of travel; a door-less passage
(unfilled opening, virtual boundary, open boundary) weighs w_opening either way.
Fleet: a narrow door or passage (birs_planner.planning.fleet) that another robot's active route crosses
weighs w_busy more, the cost of waiting for it; a detour that weighs less is taken instead.
Storeys: a lift ride (or a passable ramp) between two storeys weighs w_lift (issue 37).

Field names match ``birs_msgs/Weights`` one to one, so conversion is by name.
"""
from dataclasses import asdict, dataclass, fields, replace
import math


@dataclass(frozen=True)
class Weights:
    """Every value is a non-negative finite number; thresholds must be ordered."""

    material_curtain_wall: float = 12.0  #: w_m, room bounded by a curtain wall (lidar sees through it)
    material_other: float = 4.0  #: w_m, walls the lidar detects
    area_small: float = 2.0  #: w_a, area < area_small_below_m2
    area_medium: float = 8.0  #: w_a, area_small_below_m2 <= area <= area_large_above_m2
    area_large: float = 12.0  #: w_a, area > area_large_above_m2
    area_small_below_m2: float = 50.0
    area_large_above_m2: float = 100.0
    scan_recent: float = 10.0  #: w_s, scanned less than scan_recent_below_days ago
    scan_medium: float = 6.0  #: w_s, between the two thresholds (inclusive)
    scan_old: float = 0.0  #: w_s, older than scan_old_above_days, or never scanned
    scan_recent_below_days: float = 7.0
    scan_old_above_days: float = 14.0
    hazard_high: float = 500.0  #: w_h, hazard level "high"
    hazard_low: float = 0.0  #: w_h, hazard level "low" ("none" is always 0)
    door_push: float = 2.0  #: W_E, pushed door (swings into the room entered) or no swing
    door_pull: float = 6.0  #: W_E, pulled door
    w_opening: float = 2.0  #: W_E, door-less passage (opening, virtual or open boundary), like a pushed door
    w_busy: float = 8.0  #: added to W_E of a narrow door or passage another robot's route crosses (fleet)
    #: W_E of a lift ride (or a passable ramp) between two storeys: the call, the wait and the ride,
    #: dearer than a few doors so a route changes storey only when it must
    w_lift: float = 20.0

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"weight {f.name} must be a number, got {value!r}")
            if not math.isfinite(value) or value < 0:
                raise ValueError(f"weight {f.name} must be a finite number >= 0, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        if self.area_small_below_m2 > self.area_large_above_m2:
            raise ValueError(
                f"area_small_below_m2 ({self.area_small_below_m2}) must not exceed "
                f"area_large_above_m2 ({self.area_large_above_m2})")
        if self.scan_recent_below_days > self.scan_old_above_days:
            raise ValueError(
                f"scan_recent_below_days ({self.scan_recent_below_days}) must not exceed "
                f"scan_old_above_days ({self.scan_old_above_days})")

    @classmethod
    def names(cls):
        return [f.name for f in fields(cls)]

    @classmethod
    def from_dict(cls, values):
        """Build from a mapping; unknown keys are an error, missing keys keep the default."""
        unknown = sorted(set(values) - set(cls.names()))
        if unknown:
            raise ValueError(f"unknown weight(s): {', '.join(unknown)} (known: {', '.join(cls.names())})")
        return cls(**dict(values))

    def to_dict(self):
        return asdict(self)

    def with_values(self, **changes):
        return replace(self, **changes)
