"""The building as a directed hypergraph: rooms are nodes, each passage a hyperedge each way.

Passages are the doors and the door-less passages (:mod:`birs_planner.bim.passages`: unfilled
openings, virtual boundaries, open boundaries); every one joins two rooms of one storey. Storeys
are joined by the lifts (and passable ramps) of :mod:`birs_planner.model.transitions`: a lift is a
hyperedge between the rooms at its spot on each storey it serves, one directed edge per pair.

Weights follow the paper (section 3), with every value a :class:`~birs_planner.model.weights.Weights`
parameter:

* node ``W_V = w_m + w_a + w_s + w_h`` — wall material (curtain wall or not), room area
  class, scan age class, hazard level;
* hyperedge ``W_E`` — ``door_push`` when the door is pushed in that direction of travel (it
  swings into the room being entered) or has no swing, ``door_pull`` otherwise; ``w_opening``
  for a door-less passage, either way; ``w_lift`` for a lift ride (or a passable ramp) between
  two storeys.

Weights are computed for all rooms at once from arrays (:func:`node_weights`), so a
100 000-room building is re-weighted in milliseconds; :meth:`Hypergraph.to_networkx` gives the
same graph as a ``networkx.MultiDiGraph`` for inspection and as a reference in tests.
"""
from dataclasses import dataclass
import math

import numpy as np

from birs_planner.bim import OUTSIDE, now_utc, parse_time
from birs_planner.model.transitions import find_transitions, landing_room

HAZARD_CODES = {"none": 0, "low": 1, "high": 2}
SECONDS_PER_DAY = 86400.0


def node_weight_terms(area_m2, curtain_wall, scan_age_days, hazard_code, weights):
    """Vectorised (w_m, w_a, w_s, w_h). ``scan_age_days`` is NaN for never-scanned rooms."""
    w = weights
    area = np.asarray(area_m2, dtype=float)
    age = np.asarray(scan_age_days, dtype=float)
    hazard = np.asarray(hazard_code)
    w_m = np.where(np.asarray(curtain_wall, dtype=bool), w.material_curtain_wall, w.material_other)
    w_a = np.where(area < w.area_small_below_m2, w.area_small,
                   np.where(area <= w.area_large_above_m2, w.area_medium, w.area_large))
    with np.errstate(invalid="ignore"):
        w_s = np.where(np.isnan(age) | (age > w.scan_old_above_days), w.scan_old,
                       np.where(age < w.scan_recent_below_days, w.scan_recent, w.scan_medium))
    w_h = np.where(hazard == HAZARD_CODES["high"], w.hazard_high,
                   np.where(hazard == HAZARD_CODES["low"], w.hazard_low, 0.0))
    return w_m, w_a, w_s, w_h


def node_weights(area_m2, curtain_wall, scan_age_days, hazard_code, weights):
    """Vectorised W_V = w_m + w_a + w_s + w_h."""
    w_m, w_a, w_s, w_h = node_weight_terms(area_m2, curtain_wall, scan_age_days, hazard_code, weights)
    return w_m + w_a + w_s + w_h


def scan_age_days(last_scan, now):
    """Days since the last scan (NaN when never scanned); a future date counts as just scanned."""
    if last_scan is None:
        return math.nan
    return max(0.0, (now - last_scan).total_seconds() / SECONDS_PER_DAY)


def resolve_now(now):
    """None -> wall clock; text -> parsed ISO 8601; datetime -> as is (UTC if naive)."""
    if now is None or now == "":
        return now_utc()
    return parse_time(now, "now")


@dataclass
class WeightBreakdown:
    """The four terms of one room's W_V, for people and tests."""

    material: float
    area: float
    scan: float
    hazard: float

    @property
    def total(self):
        return self.material + self.area + self.scan + self.hazard


def room_weight_breakdown(building, room, weights, now):
    """W_V of one room as its four terms (the same code as the vectorised weights)."""
    terms = node_weight_terms(room.area_m2, building.has_curtain_wall(room), scan_age_days(room.last_scan, now),
                              HAZARD_CODES[room.hazard_level], weights)
    return WeightBreakdown(*(float(t) for t in terms))


def door_weight(door, entering_room_id, weights):
    """W_E of crossing ``door`` into ``entering_room_id``."""
    return weights.door_push if door.is_pushed_entering(entering_room_id) else weights.door_pull


#: Edge classes: how a hyperedge is weighed.
PULLED, PUSHED, OPENING, LIFT = 0, 1, 2, 3
#: ``storey`` of an edge between two storeys (a lift ride).
BETWEEN_STOREYS = -2


class Hypergraph:
    """Rooms and directed passage hyperedges of one building, with array views for fast search.

    Node ``i`` is ``building.rooms[i]``; the last node is :data:`OUTSIDE` (weight 0). Edge ``k``
    goes ``tail[k] -> head[k]`` through ``links[link_index[k]]`` (``building.links()``: the
    doors, then the door-less passages); ``edge_class[k]`` is PUSHED or PULLED for a door in that
    direction, OPENING for a door-less passage, LIFT for a ride between two storeys through
    ``transitions[transition_index[k]]`` (``link_index`` is -1 there, ``transition_index`` -1
    elsewhere). ``storey[k]`` is the storey code (``storeys.index``) of the edge's room(s),
    BETWEEN_STOREYS for a lift.

    ``transitions``: the building's lifts, stairs and ramps (default: found in the model,
    model.transitions; the planner server adds a site file's); only the passable ones join storeys.
    """

    def __init__(self, building, transitions=None):
        self.building = building
        self.rooms = list(building.rooms)
        self.links = building.links()
        self.transitions = list(find_transitions(building) if transitions is None else transitions)
        self.index = {r.id: i for i, r in enumerate(self.rooms)}
        self.outside = len(self.rooms)
        self.index[OUTSIDE] = self.outside
        self.n = len(self.rooms) + 1
        self.storeys = sorted({r.storey for r in self.rooms})
        code = {name: i for i, name in enumerate(self.storeys)}
        self.room_storey = np.array([code[r.storey] for r in self.rooms] + [-1], dtype=np.int64)
        tails, heads, links, classes, storeys, rides = [], [], [], [], [], []
        for k, link in enumerate(self.links):
            if not link.joins():
                continue
            a, b = link.rooms
            if a not in self.index or b not in self.index:
                continue
            levels = {int(self.room_storey[self.index[r]]) for r in (a, b) if r != OUTSIDE}
            if len(levels) != 1:
                continue  # a link between two storeys is no way for a ground robot
            level = levels.pop()
            for u, v in ((a, b), (b, a)):
                tails.append(self.index[u])
                heads.append(self.index[v])
                links.append(k)
                rides.append(-1)
                storeys.append(level)
                if link.kind == "door":
                    classes.append(PUSHED if link.is_pushed_entering(v) else PULLED)
                else:
                    classes.append(OPENING)
        for k, (u, v) in self._ride_pairs():
            tails.append(u)
            heads.append(v)
            links.append(-1)
            rides.append(k)
            storeys.append(BETWEEN_STOREYS)
            classes.append(LIFT)
        self.tail = np.asarray(tails, dtype=np.int64)
        self.head = np.asarray(heads, dtype=np.int64)
        self.link_index = np.asarray(links, dtype=np.int64)
        self.transition_index = np.asarray(rides, dtype=np.int64)
        # one order over doors, passages and transitions, for deterministic tie breaking
        self.via_rank = np.where(self.link_index >= 0, self.link_index, len(self.links) + self.transition_index)
        self.edge_class = np.asarray(classes, dtype=np.int64)
        self.storey = np.asarray(storeys, dtype=np.int64)
        self.pushed = self.edge_class == PUSHED
        # parallel links (two passages between the same rooms) need a cheapest-of step per search
        pairs = self.tail * max(1, len(self.rooms) + 1) + self.head
        self.has_parallel_links = len(np.unique(pairs)) < len(pairs)
        self.area = np.array([r.area_m2 for r in self.rooms] + [0.0])
        curtain_ids = building.curtain_wall_ids()
        self.curtain = np.array([building.has_curtain_wall(r, curtain_ids) for r in self.rooms] + [False])
        self.hazard = np.array([HAZARD_CODES[r.hazard_level] for r in self.rooms] + [0])
        # exact Name / LongName / GlobalId -> node indices, for fast room lookup
        self.keys = {}
        for i, r in enumerate(self.rooms):
            for key in {r.id, r.name, r.long_name} - {""}:
                self.keys.setdefault(key, set()).add(i)
        # lexicographic rank of room ids, for deterministic tie breaking
        order = sorted(range(self.n), key=lambda i: self.node_id(i))
        self.id_rank = np.empty(self.n, dtype=np.int64)
        self.id_rank[order] = np.arange(self.n)

    def _ride_pairs(self):
        """(transition index, (room node on one storey, room node on another)) for each ordered pair
        of storeys a passable lift or ramp serves, between the rooms it opens on (its landings)."""
        for k, t in enumerate(self.transitions):
            if not t.passable:  # a stair never is
                continue
            at = {}
            for storey in t.storeys:
                room = landing_room(self.building, t, storey)
                if room is not None and room.id in self.index:
                    at[storey] = self.index[room.id]
            for a in at:
                for b in at:
                    if a != b:
                        yield k, (at[a], at[b])

    def find_room(self, key):
        """Room by exact key in O(1); anything else (case, ambiguity, errors) via Building.room."""
        hits = self.keys.get(str(key).strip(), ())
        if len(hits) == 1:
            return self.rooms[next(iter(hits))]
        return self.building.room(key)

    def node_id(self, i):
        return OUTSIDE if i == self.outside else self.rooms[i].id

    def refresh_site_knowledge(self):
        """Re-read hazard levels (and curtain walls) after the building's rooms changed."""
        self.hazard = np.array([HAZARD_CODES[r.hazard_level] for r in self.rooms] + [0])

    def scan_ages(self, now):
        stamps = np.array([r.last_scan.timestamp() if r.last_scan is not None else math.nan for r in self.rooms]
                          + [math.nan])
        with np.errstate(invalid="ignore"):
            return np.maximum(0.0, (now.timestamp() - stamps) / SECONDS_PER_DAY)

    def node_weights(self, weights, now, ignore_hazards=False):
        return self.node_weights_with_and_without_hazards(weights, now)[1 if ignore_hazards else 0]

    def node_weights_with_and_without_hazards(self, weights, now):
        """(W_V, W_V with w_h = 0) for every node; the outside node weighs 0."""
        w_m, w_a, w_s, w_h = node_weight_terms(self.area, self.curtain, self.scan_ages(now), self.hazard, weights)
        blind = w_m + w_a + w_s
        blind[self.outside] = 0.0
        full = blind + w_h
        full[self.outside] = 0.0
        return full, blind

    def edge_weights(self, weights):
        per_class = np.array([weights.door_pull, weights.door_push, weights.w_opening, weights.w_lift])
        return per_class[self.edge_class]

    def edges_of_links(self, link_ids):
        """Boolean mask of the edges (both directions) through the links ``link_ids``."""
        wanted = set(link_ids)
        if not wanted:
            return np.zeros(self.tail.size, dtype=bool)
        hit = np.array([link.id in wanted for link in self.links] + [False], dtype=bool)  # [-1]: a lift
        return hit[self.link_index] if self.link_index.size else np.zeros(0, dtype=bool)

    def edge_via(self, k):
        """The door, passage or transition edge ``k`` goes through."""
        link = int(self.link_index[k])
        return self.links[link] if link >= 0 else self.transitions[int(self.transition_index[k])]

    def to_networkx(self, weights, now):
        """The hypergraph as a networkx.MultiDiGraph (node attr ``weight``; edge attrs ``link`` (the
        door or passage id), ``kind``, ``weight``, ``pushed``)."""
        import networkx as nx
        g = nx.MultiDiGraph()
        wv = self.node_weights(weights, now)
        for i in range(self.n):
            g.add_node(self.node_id(i), weight=float(wv[i]))
        we = self.edge_weights(weights)
        for k in range(len(self.tail)):
            via = self.edge_via(k)
            g.add_edge(self.node_id(self.tail[k]), self.node_id(self.head[k]), key=via.id, link=via.id,
                       kind=via.kind, weight=float(we[k]), pushed=bool(self.pushed[k]))
        return g
