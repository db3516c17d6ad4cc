"""A scan campaign as the building database keeps it: the request, each room's turn and how it
ended (birs_planner.planning.campaign plans it, birs_planner.planning.campaign_run drives it).

The campaign is written back after every room, so a restarted campaign server resumes with the
rooms still ``pending`` instead of starting over.
"""
from dataclasses import dataclass, field
import datetime as _dt
from typing import List, Optional, Tuple

#: A campaign is "running" until it ends "succeeded" (every room had its turn), "cancelled" or
#: "aborted" (max_duration reached, or no robot could go on).
CAMPAIGN_STATES = ("running", "succeeded", "cancelled", "aborted")
PENDING, ACTIVE, DONE, NOT_REACHED = "pending", "active", "done", "target not reached"
SKIPPED_HAZARD, SKIPPED_UNREACHABLE, SKIPPED_CLOSED = "skipped: hazard", "skipped: unreachable", "skipped: closed off"
TIMED_OUT, CANCELLED = "timed out", "cancelled"
#: How a room's turn ended; pending and active are the turns still to come or under way.
ROOM_OUTCOMES = (PENDING, ACTIVE, DONE, NOT_REACHED, SKIPPED_HAZARD, SKIPPED_UNREACHABLE, SKIPPED_CLOSED,
                 TIMED_OUT, CANCELLED)
SKIPPED = (SKIPPED_HAZARD, SKIPPED_UNREACHABLE, SKIPPED_CLOSED)
FINISHED = (DONE, NOT_REACHED) + SKIPPED + (TIMED_OUT, CANCELLED)


@dataclass
class CampaignRoom:
    """One room's turn: where to stand, what the laser had seen before and after, how it ended."""

    room_id: str
    robot: str = ""  #: the robot whose tour has it ("" = the only robot)
    outcome: str = PENDING  #: one of ROOM_OUTCOMES
    reason: str = ""  #: why it was selected, then why it ended as it did
    viewpoints: List[Tuple[float, float]] = field(default_factory=list)  #: (x, y) in visiting order
    predicted: Optional[float] = None  #: share of the floor the plan expects to see (0-1)
    viewpoints_driven: int = 0
    coverage_before: Optional[float] = None  #: the merger's measured coverage when the turn began
    coverage_after: Optional[float] = None  #: ... and when it ended; None = not measured
    distance_m: float = 0.0  #: driven during the turn (to the room and between its viewpoints)
    started: Optional[_dt.datetime] = None
    ended: Optional[_dt.datetime] = None


@dataclass
class Campaign:
    id: str
    storey: str
    state: str = "running"  #: one of CAMPAIGN_STATES
    message: str = ""
    older_than_days: float = 0.0
    coverage_target: float = 0.8
    confirm_hazard: bool = False
    return_to_start: bool = False
    max_duration: float = 0.0  #: s; 0 = no limit
    robots: List[str] = field(default_factory=list)  #: the fleet's robots it was split among ([] = the only robot)
    started: Optional[_dt.datetime] = None
    ended: Optional[_dt.datetime] = None
    report: str = ""  #: where its report was written
    rooms: List[CampaignRoom] = field(default_factory=list)  #: in visiting order (per robot)

    def room(self, room_id):
        return next(r for r in self.rooms if r.room_id == room_id)

    def remaining(self, robot=None):
        """The turns still to come (pending or interrupted while active), of ``robot`` or all."""
        return [r for r in self.rooms if r.outcome in (PENDING, ACTIVE) and (robot is None or r.robot == robot)]

    @property
    def distance_m(self):
        return sum(r.distance_m for r in self.rooms)

    def counts(self):
        """{outcome: number of rooms} over the rooms."""
        out = {}
        for r in self.rooms:
            out[r.outcome] = out.get(r.outcome, 0) + 1
        return out
