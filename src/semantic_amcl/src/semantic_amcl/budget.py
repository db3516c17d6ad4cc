"""A time budget per filter update, so a localizer starved of CPU stays current instead of late.

The node keeps only the newest scan (queue_size 1), but on a busy computer one update can still
take longer than the robot gives it: the cloud near an unmapped obstacle grows toward
``max_particles`` under KLD sampling, ray casting costs particles x beams, and the next scan
waits. :class:`UpdateBudget` watches each update's duration and how late its scan already was
when the update started, and scales the two costs down together while late (fewer beams per scan,
a lower cap on the resampled cloud), then back up, a step at a time, once updates are on time:

    late    (duration > budget, or the scan waited > budget):   scale *= budget_shrink  (floor: budget_min_scale)
    on time (duration and wait < budget / 2):                  scale *= budget_grow    (cap: 1)
    beams = max(min_beams, round(scale * laser_max_beams)), cap = max(min_particles, round(scale * max_particles))

What is dropped under load is precision, not timeliness: 20 beams and 1 000 particles still
track a robot in a corridor (ROS amcl's defaults are 30 beams, 100-5 000 particles).
"""
from dataclasses import dataclass
import math


@dataclass(frozen=True)
class BudgetParams:
    #: s (wall) one update may take; 0 turns the budget off.
    update_time_budget: float = 0.1
    #: Fewest beams per scan when late.
    min_beams: int = 20
    #: Lowest share of max_particles the cloud is capped to when late (never below min_particles).
    budget_min_scale: float = 0.2
    budget_shrink: float = 0.7  #: scale factor per late update
    budget_grow: float = 1.1  #: scale factor per update on time

    def __post_init__(self):
        if not (math.isfinite(self.update_time_budget) and self.update_time_budget >= 0):
            raise ValueError(f"update_time_budget must be >= 0 s, got {self.update_time_budget}")
        if self.min_beams < 1:
            raise ValueError(f"min_beams must be >= 1, got {self.min_beams}")
        if not 0 < self.budget_min_scale <= 1:
            raise ValueError(f"budget_min_scale must be in (0, 1], got {self.budget_min_scale}")
        if not (0 < self.budget_shrink < 1 and self.budget_grow > 1):
            raise ValueError(f"need 0 < budget_shrink < 1 < budget_grow, got {self.budget_shrink}, {self.budget_grow}")


class UpdateBudget:
    """The beams and particle cap for the next update, from how the last ones went."""

    def __init__(self, params, max_beams, max_particles, min_particles):
        self.params = params
        self.max_beams, self.max_particles, self.min_particles = int(max_beams), int(max_particles), int(min_particles)
        self.scale = 1.0
        self.late_updates = 0  #: updates over budget since start

    @property
    def enabled(self):
        return self.params.update_time_budget > 0

    def limits(self):
        """(beams, particle cap) for the next update."""
        if not self.enabled:
            return self.max_beams, self.max_particles
        beams = max(min(self.params.min_beams, self.max_beams), int(round(self.scale * self.max_beams)))
        cap = max(self.min_particles, int(round(self.scale * self.max_particles)))
        return beams, cap

    def observe(self, duration, waited):
        """One update took ``duration`` s and its scan had waited ``waited`` s before it started.
        Returns True when it was late."""
        if not self.enabled:
            return False
        budget = self.params.update_time_budget
        late = duration > budget or waited > budget
        if late:
            self.late_updates += 1
            self.scale = max(self.params.budget_min_scale, self.scale * self.params.budget_shrink)
        elif duration < budget / 2 and waited < budget / 2:
            self.scale = min(1.0, self.scale * self.params.budget_grow)
        return late
