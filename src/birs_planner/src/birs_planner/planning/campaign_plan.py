"""A whole scan campaign planned at once: which rooms, which robot takes which, in which order,
where to stand in each, and what it is expected to cost (planning.campaign chooses and orders,
planning.viewpoints places the spots). The campaign server drives it, ``birs_campaign`` prints it.

    plan = plan_campaign(building, grid, {"": (x, y)}, now, older_than_days=30)
    campaign = plan.to_campaign("c-20261201-1200")

**Fleet.** With several robots each gets a tour (``split_rooms``): rooms are handed out one by
one, the farthest from every robot first, each to the robot whose estimated finishing time grows
the least, then single rooms move from the robot that finishes last to another while that
lowers the last finishing time (the makespan). The split's estimate of a robot's time is a
nearest-neighbour tour over straight lines between room centres at ``speed``; each robot's own
tour is then ordered by the paper's weights (order_tour), as a lone robot's is.

**Estimates.** Distance: the straight legs of the semantic route between consecutive rooms
(room and door centres, from the previous room's last viewpoint) and between a room's
viewpoints; the driven path is longer round furniture. Time: that distance at ``speed`` plus
``dwell_s`` per viewpoint (the merger needs a scan or two to count what the lidar saw).
"""
from dataclasses import dataclass, field
import math

import numpy as np

from birs_planner.model.campaign import Campaign, CampaignRoom, SKIPPED_HAZARD, SKIPPED_UNREACHABLE
from birs_planner.model.elements import polyline_length
from birs_planner.planning.campaign import CampaignError, order_tour, select_rooms
from birs_planner.planning.planner import Planner, PlanningError
from birs_planner.planning.viewpoints import ViewpointParams, plan_viewpoints

DEFAULT_SPEED, DEFAULT_DWELL_S = 0.8, 2.0


@dataclass
class PlannedRoom:
    room_id: str
    label: str
    robot: str
    why: str  #: why it was selected
    entry: tuple  #: (x, y) where the route enters it (its door, or its centre)
    viewpoints: list  #: [(x, y)] in visiting order
    predicted: float
    plan_note: str  #: why the target is not predicted ("" when it is)
    distance_m: float  #: estimated, from the previous room's last spot through this room's spots
    time_s: float


@dataclass
class CampaignPlan:
    storey: str
    coverage_target: float
    rooms: list = field(default_factory=list)  #: PlannedRoom, each robot's in its visiting order
    skipped: list = field(default_factory=list)  #: [(room id, outcome, why)]: hazard, unreachable
    not_selected: list = field(default_factory=list)  #: [(room id, why not)] (recent enough)
    tour_weight: dict = field(default_factory=dict)  #: robot -> the paper's weight of its tour

    def tour(self, robot):
        return [r for r in self.rooms if r.robot == robot]

    @property
    def robots(self):
        return sorted({r.robot for r in self.rooms})

    @property
    def distance_m(self):
        return sum(r.distance_m for r in self.rooms)

    def time_s(self, robot=None):
        """Estimated time of ``robot``'s tour, or of the longest one (the makespan)."""
        if robot is not None:
            return sum(r.time_s for r in self.tour(robot))
        return max((self.time_s(name) for name in self.robots), default=0.0)

    def to_campaign(self, identifier, **request):
        """A bim.Campaign of this plan, every room pending (and the skipped ones already ended);
        ``request``: the Campaign fields of the request (older_than_days, confirm_hazard, ...)."""
        c = Campaign(id=identifier, storey=self.storey, coverage_target=self.coverage_target, **request)
        c.rooms = [CampaignRoom(room_id=r.room_id, robot=r.robot, reason=r.why, viewpoints=list(r.viewpoints),
                                predicted=r.predicted) for r in self.rooms]
        c.rooms += [CampaignRoom(room_id=room_id, outcome=outcome, reason=why) for room_id, outcome, why in self.skipped]
        return c

    def to_json(self, building):
        label = {r.id: r.label for r in building.rooms}
        return {
            "storey": self.storey, "coverage_target": self.coverage_target,
            "distance_m": round(self.distance_m, 1), "time_s": round(self.time_s(), 1),
            "robots": [{"robot": name, "tour_weight": round(self.tour_weight.get(name, 0.0), 3),
                        "distance_m": round(sum(r.distance_m for r in self.tour(name)), 1),
                        "time_s": round(self.time_s(name), 1)} for name in self.robots],
            "rooms": [{"room_id": r.room_id, "room": r.label, "robot": r.robot, "why": r.why,
                       "entry": [round(v, 3) for v in r.entry],
                       "viewpoints": [[round(x, 3), round(y, 3)] for x, y in r.viewpoints],
                       "predicted_coverage": round(r.predicted, 3), "note": r.plan_note,
                       "distance_m": round(r.distance_m, 1), "time_s": round(r.time_s, 1)} for r in self.rooms],
            "skipped": [{"room_id": i, "room": label.get(i, i), "outcome": o, "why": w} for i, o, w in self.skipped],
            "not_selected": [{"room_id": i, "room": label.get(i, i), "why": w} for i, w in self.not_selected],
        }


def plan_campaign(building, grid, starts, now, storey="", rooms=(), older_than_days=0.0, coverage_target=0.8,
                  confirm_hazard=False, return_to_start=False, weights=None, speed=DEFAULT_SPEED,
                  dwell_s=DEFAULT_DWELL_S, viewpoint_params=None, planner=None):
    """The campaign over the rooms ``select_rooms`` picks on ``storey`` ("" = the building's
    active one) at ``now`` (the stack's clock), for the robots ``starts`` ({robot name: (x, y)};
    "" = the only robot), on ``grid`` (the storey's BIM grid). Raises CampaignError for an
    unknown room or storey, or a robot outside every room of the storey."""
    if not starts:
        raise CampaignError("no robot to run the campaign")
    if not speed > 0 or not dwell_s >= 0:
        raise CampaignError(f"speed must be > 0 and dwell_s >= 0, got {speed}, {dwell_s}")
    selection = select_rooms(building, storey, now, rooms, older_than_days, coverage_target)
    planner = planner or Planner(building)
    params = viewpoint_params or ViewpointParams()
    params = ViewpointParams(**dict(params.__dict__, target=coverage_target))
    start_rooms = {}
    for robot, (x, y) in starts.items():
        room = building.room_at(x, y, selection.storey)
        if room is None:
            who = f"robot {robot}" if robot else "the robot"
            raise CampaignError(f"{who} at ({x:.2f}, {y:.2f}) is in no room of storey {selection.storey}")
        start_rooms[robot] = room.id
    out = CampaignPlan(selection.storey, coverage_target, not_selected=list(selection.skipped))
    by_id = {r.id: r for r in building.rooms}
    candidates = []
    for room_id in selection.rooms:
        if by_id[room_id].hazard_level == "high" and not confirm_hazard:
            out.skipped.append((room_id, SKIPPED_HAZARD, "high-hazard room: start the campaign with "
                                                         "confirm_hazard to scan it"))
        else:
            candidates.append(room_id)
    names = sorted(starts)
    w = planner.room_weights([start_rooms[n] for n in names] + candidates, weights, now)
    k = len(names)
    reachable = []
    for j, room_id in enumerate(candidates):
        if not np.isfinite(w[:k, k + j]).any():
            out.skipped.append((room_id, SKIPPED_UNREACHABLE, "no route from the robot's room on the BIM"))
            continue
        crossed = None if confirm_hazard else _hazards_on_the_way(planner, start_rooms, room_id, weights, now)
        if crossed:
            out.skipped.append((room_id, SKIPPED_HAZARD, f"reached only through high-hazard room(s) {crossed}: start "
                                                         "the campaign with confirm_hazard to scan it"))
        else:
            reachable.append(room_id)
    keep = list(range(k)) + [k + candidates.index(r) for r in reachable]
    w = w[np.ix_(keep, keep)]
    centres = [tuple(starts[n]) for n in names] + [tuple(by_id[r].center) for r in reachable]
    tours = split_rooms(w, centres, k, speed) if k > 1 else [list(range(1, len(reachable) + 1))]
    for robot_index, name in enumerate(names):
        members = tours[robot_index]
        sub = w[np.ix_([robot_index] + members, [robot_index] + members)]
        try:
            order, total = order_tour(sub, return_to_start)
        except CampaignError:
            raise CampaignError(f"robot {name or '(the only one)'} cannot reach every room given to it") from None
        out.tour_weight[name] = total
        here, previous = tuple(starts[name]), start_rooms[name]
        for position in order:
            room = by_id[reachable[members[position - 1] - k]]
            entry, legs = _entry(planner, previous, room, weights, now, here)
            vp = plan_viewpoints(grid, room, entry, params)
            spots = vp.viewpoints or [tuple(room.center)]
            distance = legs + polyline_length([entry] + spots)
            out.rooms.append(PlannedRoom(room.id, room.label, name, selection.reasons[room.id], entry, vp.viewpoints,
                                         vp.predicted, vp.reason, distance, distance / speed + dwell_s * len(spots)))
            here, previous = spots[-1], room.id
    return out


def _hazards_on_the_way(planner, start_rooms, room_id, weights, now):
    """The high-hazard rooms every robot's best route to ``room_id`` crosses ("" when some robot
    has a route without: the planner weighs hazards, so it takes a safe route when one exists)."""
    crossed = []
    for start in start_rooms.values():
        try:
            route = planner.plan(start, room_id, weights=weights, now=now)
        except PlanningError:
            continue
        if not route.hazard_rooms:
            return ""
        crossed = route.hazard_rooms
    return ", ".join(crossed)


def _entry(planner, previous, room, weights, now, here):
    """(where the route from room ``previous`` enters ``room``, the route's straight length from
    ``here`` to there)."""
    try:
        route = planner.plan(previous, room.id, weights=weights, now=now)
    except PlanningError:
        return tuple(room.center), math.hypot(room.center[0] - here[0], room.center[1] - here[1])
    points = [here] + [tuple(p) for p in route.waypoints[1:-1]]
    entry = points[-1] if len(points) > 1 else tuple(room.center)
    return entry, polyline_length(points)


def split_rooms(weights, centres, robots, speed=DEFAULT_SPEED):
    """[[row indices] per robot]: rows robots.. of ``weights`` (the first ``robots`` rows are
    the robots' start rooms) handed out so that the last robot finishes early (see the module's
    Fleet). ``centres``: (x, y) of each row, for the time estimates. A room a robot cannot reach
    goes to another."""
    n = len(centres)
    xy = np.asarray(centres, dtype=np.float64)
    d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1]) / speed
    reach = np.isfinite(np.asarray(weights))
    rooms = list(range(robots, n))
    tours = [[] for _ in range(robots)]

    def cost(r, members):
        """Estimated time of robot r's tour over ``members``: nearest neighbour from its start."""
        here, left, total = r, list(members), 0.0
        while left:
            nxt = min(left, key=lambda j: (d[here, j], j))
            total += d[here, nxt]
            here = nxt
            left.remove(nxt)
        return total

    # farthest from every robot first: they decide the split; the near ones fill in
    for j in sorted(rooms, key=lambda j: (-min(d[r, j] for r in range(robots)), j)):
        options = [(cost(r, tours[r] + [j]) - cost(r, tours[r]), r) for r in range(robots) if reach[r, j]]
        if not options:
            continue
        tours[min(options)[1]].append(j)
    improved = True
    while improved:
        improved = False
        times = [cost(r, t) for r, t in enumerate(tours)]
        last = int(np.argmax(times))
        for j in list(tours[last]):
            for r in range(robots):
                if r == last or not reach[r, j]:
                    continue
                moved = cost(r, tours[r] + [j])
                rest = cost(last, [x for x in tours[last] if x != j])
                if max(moved, rest) < times[last] - 1e-9:
                    tours[last].remove(j)
                    tours[r].append(j)
                    improved = True
                    break
            if improved:
                break
    return [sorted(t) for t in tours]
