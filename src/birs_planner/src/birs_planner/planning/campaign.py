"""Scan campaigns: which rooms of a storey need scanning, and in which order to visit them.

    selection = select_rooms(building, storey, now, older_than_days=14)
    w = planner.room_weights([start_room] + selection.rooms, now=now)
    order, total = order_tour(w)            # indices into selection.rooms, from the start room

**Which rooms.** A room needs a scan when its last scan is older than ``older_than_days`` at the
stack's clock (never scanned counts as older; 0 = any age), or when it was scanned but the laser
saw less than ``coverage_target`` of its floor (the coverage the merger measured, stored with the
room): driving to a room's centre does not mean seeing the room.

**Which order.** The tour starts in the robot's room and visits every selected room once; what
it weighs is the sum of the paper's route weights between consecutive rooms (the semantic
planner's: rooms entered, doors crossed, hazards as the planner weighs them; Planner.room_weights).
The weights are directed (a door pushed open weighs differently from one pulled), so this is an
asymmetric travelling-salesman path:

* up to ``EXACT_MAX_ROOMS`` rooms exactly, by Held-Karp dynamic programming (Held & Karp, "A
  dynamic programming approach to sequencing problems", 1962): O(2^n n^2), 0.1 s for 12 rooms;
* beyond, cheapest insertion (Rosenkrantz, Stearns & Lewis, 1977), then 2-opt and Or-opt moves
  (Or, 1976) until none shortens the tour, from several first rooms (``STARTS``). 2-opt reverses
  a stretch of the tour, which on directed weights changes the cost of the stretch itself: prefix
  sums of the forward and backward costs along the tour make each move O(1) to evaluate.

Everything is deterministic: ties go to the lower index.
"""
from dataclasses import dataclass, field
import itertools
import math

import numpy as np

from birs_planner.model.building import BuildingError
from birs_planner.model.elements import OUTSIDE
from birs_planner.planning.hypergraph import resolve_now, scan_age_days

#: Held-Karp up to this many rooms (4096 subsets x 12 x 12); the heuristic beyond
EXACT_MAX_ROOMS = 12
#: The heuristic's local search runs from this many first rooms (the nearest to the start) and
#: keeps the best tour, up to MULTI_START_MAX_ROOMS rooms; one run beyond (0.7 s for 200 rooms).
#: One start was up to 11 % above the optimum on 10-room storeys, 8 starts 1.7 % (tests/birs_planner/test_campaign.py)
STARTS, MULTI_START_MAX_ROOMS = 8, 100


class CampaignError(ValueError):
    """A campaign request that cannot be planned (an unknown room or storey); says which."""


@dataclass
class Selection:
    """The rooms a campaign visits, in the building's order, and those it leaves out, with why."""

    storey: str
    rooms: list = field(default_factory=list)  #: room ids
    reasons: dict = field(default_factory=dict)  #: room id -> why it is selected ("never scanned", ...)
    skipped: list = field(default_factory=list)  #: [(room id, why not)]


def select_rooms(building, storey, now, rooms=(), older_than_days=0.0, coverage_target=0.8):
    """The rooms of ``storey`` ("" = the building's active choice, Building.storey_name) that need
    a scan at ``now`` (the stack's clock: a datetime or ISO text); ``rooms``: only these (ids or
    names; empty = every room of the storey)."""
    if older_than_days < 0 or not math.isfinite(older_than_days):
        raise CampaignError(f"older_than_days must be >= 0, got {older_than_days}")
    if not 0.0 < coverage_target <= 1.0:
        raise CampaignError(f"coverage_target must be in (0, 1], got {coverage_target}")
    try:
        name = building.storey_name(storey)
    except (KeyError, ValueError, BuildingError) as exc:
        raise CampaignError(str(exc.args[0] if exc.args else exc)) from None
    now = resolve_now(now)
    on_storey = [r for r in building.rooms_on(name) if r.id != OUTSIDE]
    if rooms:
        wanted = set()
        for key in rooms:
            try:
                room = building.room(key)
            except (KeyError, ValueError, BuildingError) as exc:
                raise CampaignError(str(exc.args[0] if exc.args else exc)) from None
            if room.storey != name:
                raise CampaignError(f"room {room.label} is on storey {room.storey or '(none)'}, not {name}")
            wanted.add(room.id)
        candidates = [r for r in on_storey if r.id in wanted]
    else:
        candidates = on_storey
    out = Selection(storey=name)
    for room in candidates:
        age = scan_age_days(room.last_scan, now)
        if math.isnan(age):
            why = "never scanned"
        elif age > older_than_days or older_than_days == 0:
            why = f"last scanned {age:.1f} days ago"
        elif room.coverage is not None and room.coverage < coverage_target:
            why = f"coverage {room.coverage:.0%} < {coverage_target:.0%}"
        else:
            out.skipped.append((room.id, f"scanned {age:.1f} days ago, coverage "
                                         + ("not measured" if room.coverage is None else f"{room.coverage:.0%}")))
            continue
        out.rooms.append(room.id)
        out.reasons[room.id] = why
    return out


def tour_weight(weights, order, return_to_start=False):
    """What visiting ``order`` (indices 1..n of ``weights``, 0 being the start) weighs."""
    path = [0] + list(order) + ([0] if return_to_start else [])
    return float(sum(weights[a, b] for a, b in zip(path, path[1:])))


def order_tour(weights, return_to_start=False):
    """(order, total weight): the visiting order of rooms 1..n of the (n + 1, n + 1) directed
    ``weights`` (row/column 0: the start), every room once, ending in the last room (or back at
    the start). Raises CampaignError when some room cannot be reached from the start."""
    w = np.asarray(weights, dtype=np.float64)
    n = w.shape[0] - 1
    if w.shape != (n + 1, n + 1) or n < 0:
        raise CampaignError(f"weights must be a square matrix with the start first, got shape {w.shape}")
    if n == 0:
        return [], 0.0
    unreachable = [k for k in range(1, n + 1) if not np.isfinite(w[0, k])]
    if unreachable:
        raise CampaignError(f"no route from the start to room(s) {unreachable} (indices into the weights)")
    order = _held_karp(w, return_to_start) if n <= EXACT_MAX_ROOMS else heuristic_tour(w, return_to_start)
    return order, tour_weight(w, order, return_to_start)


def heuristic_tour(weights, return_to_start=False):
    """The order order_tour takes beyond EXACT_MAX_ROOMS rooms: cheapest insertion and local
    search from the ``STARTS`` first rooms nearest to the start, the best kept."""
    w = np.asarray(weights, dtype=np.float64)
    n = w.shape[0] - 1
    starts = STARTS if n <= MULTI_START_MAX_ROOMS else 1
    firsts = 1 + np.argsort(w[0, 1:], kind="stable")[:starts]
    tours = [_improve(w, _cheapest_insertion(w, return_to_start, int(f)), return_to_start) for f in firsts]
    return min(tours, key=lambda t: tour_weight(w, t, return_to_start))  # min: the first among equals


def brute_force_tour(weights, return_to_start=False):
    """The optimum by trying every order (tests and benchmarks, n <= 8)."""
    w = np.asarray(weights, dtype=np.float64)
    best = min(itertools.permutations(range(1, w.shape[0])), key=lambda p: (tour_weight(w, p, return_to_start), p))
    return list(best), tour_weight(w, best, return_to_start)


def _held_karp(w, return_to_start):
    """Exact: cost[mask, j] = the cheapest path from the start through the rooms of ``mask``
    ending in room j (bit j - 1 of mask)."""
    n = w.shape[0] - 1
    full = (1 << n) - 1
    cost = np.full((1 << n, n), np.inf)
    parent = np.full((1 << n, n), -1, dtype=np.int64)
    for j in range(n):
        cost[1 << j, j] = w[0, j + 1]
    between = w[1:, 1:]
    for mask in range(1, full + 1):
        if mask & (mask - 1) == 0:
            continue  # one room: set above
        members = [j for j in range(n) if mask >> j & 1]
        for j in members:
            prev = mask ^ (1 << j)
            candidates = cost[prev] + between[:, j]
            i = int(np.argmin(candidates))  # argmin: the lowest index among equals
            cost[mask, j], parent[mask, j] = candidates[i], i
    final = cost[full] + (w[1:, 0] if return_to_start else 0.0)
    j, mask, order = int(np.argmin(final)), full, []
    while j >= 0:
        order.append(j + 1)
        mask, j = mask ^ (1 << j), int(parent[mask, j])
    return order[::-1]


def _cheapest_insertion(w, return_to_start, first=None):
    """Start with room ``first`` (default: the nearest), then insert each remaining room where it
    adds the least, taking first the room whose cheapest insertion is cheapest (vectorised over
    rooms and places)."""
    n = w.shape[0] - 1
    first = 1 + int(np.argmin(w[0, 1:])) if first is None else first
    tour, left = [first], [k for k in range(1, n + 1) if k != first]
    while left:
        path = np.array([0] + tour + ([0] if return_to_start else []))
        a, b, k = path[:-1], path[1:], np.array(left)
        added = w[np.ix_(a, k)].T + w[np.ix_(k, b)] - w[a, b][None, :]  # (rooms left, edges)
        if not return_to_start:  # or after the last room
            added = np.hstack([added, w[path[-1], k][:, None]])
        row, pos = np.unravel_index(int(np.argmin(added)), added.shape)
        tour.insert(int(pos), left.pop(int(row)))
    return tour


def _improve(w, tour, return_to_start):
    """2-opt and Or-opt moves until none shortens the tour (first improvement, fixed scan order)."""
    while _two_opt(w, tour, return_to_start) or _or_opt(w, tour, return_to_start):
        pass
    return tour


def _path(tour, return_to_start):
    return np.array([0] + tour + ([0] if return_to_start else []))


def _shorter(after, before):
    return after < before - 1e-9 * np.maximum(1.0, np.abs(before))


def _two_opt(w, tour, return_to_start):
    """Reverse a stretch tour[i-1 .. j-1] (path positions i..j) when that shortens the tour."""
    path = _path(tour, return_to_start)
    m = len(path)
    forward = np.concatenate([[0.0], np.cumsum(w[path[:-1], path[1:]])])
    backward = np.concatenate([[0.0], np.cumsum(w[path[1:], path[:-1]])])
    last = m - 1 if return_to_start else m  # the positions that may move: 1 .. last - 1
    for i in range(1, last - 1):
        j = np.arange(i + 1, last)
        a, b, c = path[i - 1], path[i], path[j]
        has_next = j + 1 < m
        d = path[np.minimum(j + 1, m - 1)]
        before = w[a, b] + forward[j] - forward[i] + np.where(has_next, w[c, d], 0.0)
        after = w[a, c] + backward[j] - backward[i] + np.where(has_next, w[b, d], 0.0)
        better = np.flatnonzero(_shorter(after, before))
        if better.size:
            jj = int(j[better[0]])
            tour[i - 1:jj] = tour[i - 1:jj][::-1]
            return True
    return False


def _or_opt(w, tour, return_to_start):
    """Move a stretch of 1 to 3 consecutive rooms elsewhere, in the same direction, when that
    shortens the tour; the stretch's own cost is unchanged, so each move costs O(1) to weigh."""
    n = len(tour)
    path = _path(tour, return_to_start)  # the tour is unchanged until a move is made
    for length in (1, 2, 3):
        for i in range(0, n - length + 1):
            seg = tour[i:i + length]
            rest = tour[:i] + tour[i + length:]
            p = path[i]  # before the stretch (path = [0] + tour ...)
            q = path[i + length + 1] if i + length + 1 < len(path) else None
            removed = w[p, seg[0]] + (w[seg[-1], q] - w[p, q] if q is not None else 0.0)
            rp = _path(rest, return_to_start)
            x, y = rp[:-1], rp[1:]  # insert between x and y ...
            gain = removed - (w[x, seg[0]] + w[seg[-1], y] - w[x, y])
            if not return_to_start:  # ... or after the last room
                gain = np.append(gain, removed - w[rp[-1], seg[0]])
            gain[i] = -np.inf  # back where it was
            best = int(np.argmax(gain))
            if gain[best] > 1e-9 * max(1.0, abs(removed)):
                tour[:] = rest[:best] + seg + rest[best:]
                return True
    return False
