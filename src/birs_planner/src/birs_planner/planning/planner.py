"""Lowest-weight room/door route on the building hypergraph.

Route weight ``W = sum(W_V of every room on the route, start and goal included)
+ sum(W_E of every door or door-less passage crossed)``. The lowest W wins; ties go to fewer doors, then to the
lexicographically smaller sequence of room GlobalIds, so a route never depends on dict order.

Search: crossing door ``d`` from room ``u`` into ``v`` costs ``W_E(d, u->v) + W_V(v)``, and the
route starts with ``W_V(start)``, so a plain shortest path (scipy's C Dijkstra) gives the lowest
W. Ties are then resolved exactly on the shortest-path DAG: fewest doors by a breadth-first pass
over the tight edges, smallest id sequence by a greedy walk over the edges that stay optimal.

"outside" (the far side of exterior doors) is only used when no indoor route exists.

Storeys: a route changes storey only by a lift (or a passable ramp) of the hypergraph, which
weighs ``w_lift``, and says so ("lift ASCENSEUR A1 from Niveau 0 to Niveau 1"); "outside" is only
ever entered and left on the start room's storey (an exterior door of another storey is no
staircase). Start and goal on storeys no transition joins is a PlanningError naming both.

Hazards: a route crossing a high-hazard room comes back with ``warning`` (the supervisor must
confirm). When the same search with ``w_h = 0`` would cross high-hazard rooms that the chosen
route avoids, those are reported in ``avoided_hazards`` with a detour message.

Fleet: ``busy`` names the narrow doors and passages other robots' routes cross
(birs_planner.planning.fleet); each weighs ``w_busy`` more. The route's busy links it still crosses are in
``busy_links`` (the robot waits there for its turn); those the busy-blind route would cross and
this one goes around are in ``avoided_busy``.
"""
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import numpy as np

from birs_planner.bim import OUTSIDE, format_time
from birs_planner.planning.hypergraph import LIFT, Hypergraph, resolve_now


class PlanningError(Exception):
    """Unknown room or no route; the message says which."""


@dataclass
class Step:
    kind: str  #: "room", "door", "passage" (a door-less one) or "lift" (a ride, or a passable ramp)
    id: str
    name: str
    position: Tuple[float, float]
    weight: float
    pushed: Optional[bool] = None  #: doors only
    passage_kind: str = ""  #: passages: "opening", "virtual" or "open_boundary"; lifts: "lift" or "ramp"
    storey: str = ""  #: the step's storey; a lift: the storey it arrives on
    from_storey: str = ""  #: lifts only: the storey it leaves


@dataclass
class Route:
    start: str
    goal: str
    steps: List[Step]
    total_weight: float
    warning: bool = False
    hazard_rooms: List[str] = field(default_factory=list)  #: high-hazard rooms crossed (names)
    avoided_hazards: List[str] = field(default_factory=list)  #: avoided thanks to the hazard weight
    via_outside: bool = False
    message: str = ""
    now: str = ""
    storey: str = ""  #: the storey the route starts on
    busy_links: List[str] = field(default_factory=list)  #: narrow links crossed that other robots use (ids)
    avoided_busy: List[str] = field(default_factory=list)  #: narrow links in use that the route goes around (ids)

    @property
    def room_ids(self):
        return [s.id for s in self.steps if s.kind == "room" and s.id != OUTSIDE]

    @property
    def door_ids(self):
        return [s.id for s in self.steps if s.kind == "door"]

    @property
    def passage_ids(self):
        """Door-less passages crossed."""
        return [s.id for s in self.steps if s.kind == "passage"]

    @property
    def lift_steps(self):
        return [s for s in self.steps if s.kind == "lift"]

    @property
    def storeys(self):
        """Every storey the route is on, in order."""
        return [self.storey] + [s.storey for s in self.lift_steps]

    @property
    def waypoints(self):
        return [s.position for s in self.steps if s.id != OUTSIDE]

    def to_json(self):
        return {
            "semantic_path": [dict({"kind": s.kind, "id": s.id, "name": s.name, "weight": s.weight,
                                    "storey": s.storey},
                                   **({"passage_kind": s.passage_kind} if s.kind == "passage" else {}),
                                   **({"from_storey": s.from_storey, "transition_kind": s.passage_kind}
                                      if s.kind == "lift" else {}))
                              for s in self.steps],
            "storey": self.storey,
            "storeys": self.storeys,
            "waypoints": [[float(x), float(y)] for x, y in self.waypoints],
            "total_weight": self.total_weight,
            "warning": self.warning,
            "hazard_rooms": list(self.hazard_rooms),
            "avoided_hazards": list(self.avoided_hazards),
            "busy_links": list(self.busy_links),
            "avoided_busy": list(self.avoided_busy),
            "message": self.message,
        }


def describe_ride(step):
    """"lift ASCENSEUR A1 from Niveau 0 to Niveau 1" of a lift step."""
    return f"{step.passage_kind or 'lift'} {step.name} from {step.from_storey or '(none)'} to {step.storey or '(none)'}"


def _describe(rooms):
    return ", ".join(f"{r.label}" + (f" ({r.construction_activity})" if r.construction_activity else "")
                     for r in rooms)


class Planner:
    """Plans on one building. Rebuild (``Planner(building)``) after adding or removing doors or
    walls; site knowledge (scan dates, hazards, weights) is read afresh on every plan.
    ``transitions``: lifts, stairs and ramps (default: the model's, see Hypergraph)."""

    def __init__(self, building, transitions=None):
        self.building = building
        self.graph = Hypergraph(building, transitions)

    @property
    def transitions(self):
        return self.graph.transitions

    # -- public API ------------------------------------------------------------------------
    def plan(self, start, goal, weights=None, now=None, busy=()):
        """The lowest-weight route; ``busy``: ids of narrow links other robots' routes cross."""
        b, g = self.building, self.graph
        weights = weights or b.weights
        now = resolve_now(now)
        try:
            s_room, g_room = g.find_room(start), g.find_room(goal)
        except KeyError as exc:
            raise PlanningError(exc.args[0]) from None
        s, t = g.index[s_room.id], g.index[g_room.id]
        g.refresh_site_knowledge()
        wv, wv_blind = g.node_weights_with_and_without_hazards(weights, now)
        we_free = g.edge_weights(weights)
        busy_edges = g.edges_of_links(busy)
        we = we_free + weights.w_busy * busy_edges if busy_edges.any() else we_free
        edges, via_outside = self._search(s, t, wv, we)
        if edges is None:
            raise PlanningError(self._no_route(s_room, g_room))
        route = self._route(s_room, g_room, s, edges, wv, we, via_outside)
        route.now = format_time(now)
        route.storey = s_room.storey

        crossed = [g.rooms[g.index[rid]] for rid in route.room_ids]
        high = [r for r in crossed if r.hazard_level == "high"]
        route.hazard_rooms = [r.label for r in high]
        route.warning = bool(high)
        avoided = []
        if np.any(wv != wv_blind):  # some hazard weighs: would the hazard-blind route cross it?
            blind_edges, _ = self._search(s, t, wv_blind, we)
            blind_nodes = [s] + [int(g.head[k]) for k in blind_edges]
            route_rooms = set(route.room_ids)
            avoided = [g.rooms[i] for i in blind_nodes if i != g.outside and g.rooms[i].hazard_level == "high"
                       and g.rooms[i].id not in route_rooms]
        route.avoided_hazards = [r.label for r in avoided]
        if busy_edges.any():
            busy_ids = {g.links[g.link_index[k]].id for k in np.flatnonzero(busy_edges)}
            route.busy_links = [i for i in route.door_ids + route.passage_ids if i in busy_ids]
            if weights.w_busy > 0:
                blind_edges, _ = self._search(s, t, wv, we_free)
                crossed = set(route.busy_links)
                blind_links = [g.edge_via(k).id for k in blind_edges]
                route.avoided_busy = [i for i in blind_links if i in busy_ids and i not in crossed]
        passages = f", {len(route.passage_ids)} door-less passages" if route.passage_ids else ""
        rides = "".join(f", {describe_ride(step)}" for step in route.lift_steps)
        summary = (f"{s_room.label} -> {g_room.label}: {len(route.room_ids)} rooms, "
                   f"{len(route.door_ids)} doors{passages}{rides}, weight {route.total_weight:g}")
        if route.warning:
            route.message = (f"WARNING: no safe route; the best route crosses high-hazard room(s) "
                             f"{_describe(high)}: the supervisor must confirm before the robot moves. "
                             + summary)
        elif avoided:
            route.message = (f"detour taken to avoid high-hazard room(s) {_describe(avoided)}. " + summary)
        else:
            route.message = summary
        if via_outside:
            route.message += " (no indoor route: goes outside through exterior doors)"
        if route.avoided_busy:
            route.message += f" (goes around {', '.join(b.link_names(route.avoided_busy))}, in use by another robot)"
        if route.busy_links:
            route.message += f" (waits for {', '.join(b.link_names(route.busy_links))}, in use by another robot)"
        return route

    def _no_route(self, s_room, g_room):
        if s_room.storey == g_room.storey:
            return (f"no route from {s_room.label} to {g_room.label} on storey {s_room.storey or '(none)'}: no chain "
                    "of doors or passages joins them")
        joining = [t for t in self.graph.transitions if t.passable and t.joins(s_room.storey, g_room.storey)]
        why = ("no chain of doors, passages and lifts joins them" if joining else
               "no lift or passable ramp joins those storeys (a ground robot does not take stairs; a hoist the "
               "model lacks goes into a site file)")
        return (f"no route from {s_room.label} on storey {s_room.storey or '(none)'} to {g_room.label} on storey "
                f"{g_room.storey or '(none)'}: {why}")

    def _allowed(self, s):
        """(indoor edges of every storey and the rides between them, the same with the outside on
        s's storey): the outside is tried only where no indoor route exists."""
        g = self.graph
        indoor = (g.tail != g.outside) & (g.head != g.outside)
        return indoor, indoor | (g.storey == g.room_storey[s])

    # -- search ------------------------------------------------------------------------------
    def _search(self, s, t, wv, we):
        """Edge indices of the best route s -> t, trying indoor-only first; (None, False) if none."""
        if s == t:
            return [], False
        indoor, with_outside = self._allowed(s)
        edges = self._best_edges(s, t, wv, we, indoor)
        if edges is not None:
            return edges, False
        edges = self._best_edges(s, t, wv, we, with_outside)
        return edges, edges is not None

    def room_weights(self, room_ids, weights=None, now=None):
        """(K, K) lowest route weights between the rooms ``room_ids`` (one storey): entry [i, j] is
        what plan(room i, room j) totals without room i's own weight (the rooms entered and the
        doors crossed), inf where no route joins them; indoor routes first, as plan() has it.
        What a tour through those rooms weighs is the sum along it (planning.campaign)."""
        from scipy.sparse.csgraph import dijkstra  # see _edge_graph
        g, weights = self.graph, weights or self.building.weights
        try:
            nodes = [g.index[g.find_room(r).id] for r in room_ids]
        except KeyError as exc:
            raise PlanningError(exc.args[0]) from None
        if len({int(g.room_storey[i]) for i in nodes}) > 1:
            raise PlanningError("the rooms are on several storeys: a campaign covers one storey")
        if not nodes:
            return np.zeros((0, 0))
        g.refresh_site_knowledge()
        wv = g.node_weights(weights, resolve_now(now))
        we = g.edge_weights(weights)
        level = g.storey == g.room_storey[nodes[0]]  # a campaign's tour stays on its storey
        indoor = level & (g.tail != g.outside) & (g.head != g.outside)
        out = np.full((len(nodes), len(nodes)), np.inf)
        for allowed in (indoor, level):  # through the outside only where no indoor route exists
            graph = self._edge_graph(wv, we, allowed)[0]
            if graph is not None:
                out = np.where(np.isfinite(out), out, dijkstra(graph, directed=True, indices=nodes)[:, nodes])
        np.fill_diagonal(out, 0.0)
        return out

    def _edge_graph(self, wv, we, allowed):
        """(sparse matrix of each allowed edge's cost: its link's weight and the weight of the room
        it enters; the edge indices, costs, tails, heads kept) or (None, ...) without edges."""
        # here, not at the top: the planner server starts without scipy (0.1 s of CPU)
        import scipy.sparse as sp
        g = self.graph
        idx = np.flatnonzero(allowed)
        if not idx.size:
            return None, idx, None, None, None
        cost = we[idx] + wv[g.head[idx]]
        tail, head = g.tail[idx], g.head[idx]
        if g.has_parallel_links:
            # parallel links between the same rooms: keep the cheapest (then smallest link index)
            order = np.lexsort((g.via_rank[idx], cost, head, tail))
            keep = np.ones(order.size, dtype=bool)
            keep[1:] = (tail[order][1:] != tail[order][:-1]) | (head[order][1:] != head[order][:-1])
            sel = order[keep]
            idx, cost, tail, head = idx[sel], cost[sel], tail[sel], head[sel]
        return sp.csr_matrix((cost, (tail, head)), shape=(g.n, g.n)), idx, cost, tail, head

    def _best_edges(self, s, t, wv, we, allowed):
        import scipy.sparse as sp
        from scipy.sparse.csgraph import breadth_first_order, dijkstra
        g = self.graph
        n = g.n
        graph, idx, cost, tail, head = self._edge_graph(wv, we, allowed)
        if graph is None:
            return None
        dist = dijkstra(graph, directed=True, indices=s)
        if not np.isfinite(dist[t]):
            return None
        # tight edges lie on some lowest-weight path; every path of tight edges from s is optimal
        scale = 1e-9 * (1.0 + np.abs(dist[head]))
        with np.errstate(invalid="ignore"):
            tight = np.isfinite(dist[tail]) & (np.abs(dist[tail] + cost - dist[head]) <= scale)
        ti, th = tail[tight], head[tight]
        hops = dijkstra(sp.csr_matrix((np.ones(ti.size), (ti, th)), shape=(n, n)),
                        directed=True, unweighted=True, indices=s)
        fewest = hops[th] == hops[ti] + 1
        ti, th, tidx = ti[fewest], th[fewest], idx[tight][fewest]
        # nodes that can still reach t along optimal, fewest-door edges
        back = sp.csr_matrix((np.ones(ti.size), (th, ti)), shape=(n, n))
        can_reach = np.zeros(n, dtype=bool)
        can_reach[breadth_first_order(back, t, directed=True, return_predecessors=False)] = True
        # greedy walk: the smallest next room id keeps the id sequence lexicographically smallest
        keep = can_reach[th]
        ti, th, tidx = ti[keep], th[keep], tidx[keep]
        order = np.lexsort((g.via_rank[tidx], g.id_rank[th], ti))
        ti, th, tidx = ti[order], th[order], tidx[order]
        path, u = [], s
        while u != t:
            first = int(np.searchsorted(ti, u))  # the smallest-rank successor of u comes first
            path.append(int(tidx[first]))
            u = int(th[first])
        return path

    def _route(self, s_room, g_room, s, edges, wv, we, via_outside):
        g = self.graph
        steps = [Step("room", s_room.id, s_room.label, tuple(s_room.center), float(wv[s]), storey=s_room.storey)]
        total = float(wv[s])
        storey = s_room.storey
        for k in edges:
            via = g.edge_via(k)
            v = g.head[k]
            if g.edge_class[k] == LIFT:
                arrive = g.rooms[v].storey
                steps.append(Step("lift", via.id, via.name, tuple(via.position), float(we[k]), storey=arrive,
                                  from_storey=storey, passage_kind=via.kind))
                storey = arrive
            elif via.kind == "door":
                steps.append(Step("door", via.id, via.name, (via.center[0], via.center[1]), float(we[k]),
                                  pushed=bool(g.pushed[k]), storey=storey))
            else:
                steps.append(Step("passage", via.id, via.name, (via.center[0], via.center[1]), float(we[k]),
                                  passage_kind=via.kind, storey=storey))
            if v == g.outside:
                steps.append(Step("room", OUTSIDE, OUTSIDE, steps[-1].position, 0.0, storey=storey))
            else:
                room = g.rooms[v]
                steps.append(Step("room", room.id, room.label, tuple(room.center), float(wv[v]), storey=room.storey))
            total += float(we[k]) + float(wv[v])
        return Route(start=s_room.id, goal=g_room.id, steps=steps, total_weight=total, via_outside=via_outside)


def mark_visited(building, rooms, when=None, robot=""):
    """Set the last-scan date of ``rooms`` (names or ids) to ``when`` (default now), by ``robot``.

    Returns the Room objects; raises KeyError naming an unknown room before changing anything.
    """
    when = resolve_now(when)
    found = [building.room(r) for r in rooms]
    for room in found:
        room.last_scan, room.last_scan_by = when, robot
    return found
