"""Routes on the sample building (the paper's scenario) and on small synthetic buildings."""
import itertools
import random

import networkx as nx
import pytest

from birs_planner import bim
from birs_planner.planning.planner import Planner, PlanningError, mark_visited
from conftest import SAMPLE_IFC, SAMPLE_NOW, run_script


def rooms(route):
    return [s.name for s in route.steps if s.kind == "room"]


def test_hazard_forces_the_other_corridor(building):
    route = Planner(building).plan("W", "E", now=SAMPLE_NOW)
    assert rooms(route) == ["CORRIDOR OUEST", "CORRIDOR NORD", "CORRIDOR EST"]
    assert route.avoided_hazards == ["CORRIDOR SUD 1"]
    assert not route.warning and route.hazard_rooms == []
    assert "detour" in route.message and "CORRIDOR SUD 1" in route.message
    # the weight is the sum of its parts: W 26 + D04 push 2 + N 30 + D05 push 2 + E 22
    assert [s.weight for s in route.steps] == [26, 2, 30, 2, 22]
    assert route.total_weight == 82


def test_without_hazard_the_shorter_corridor_wins(building):
    building.room("S1").hazard_level = "none"
    route = Planner(building).plan("W", "E", now=SAMPLE_NOW)
    assert rooms(route) == ["CORRIDOR OUEST", "CORRIDOR SUD 1", "CORRIDOR SUD 2", "CORRIDOR EST"]
    assert route.avoided_hazards == [] and not route.warning
    assert route.total_weight == 78


def test_every_alternative_blocked_returns_the_hazardous_route_with_warning(building):
    for name in ("N", "R001"):
        building.room(name).hazard_level = "high"
    route = Planner(building).plan("W", "E", now=SAMPLE_NOW)
    assert route.warning
    assert route.hazard_rooms == ["CORRIDOR SUD 1"]
    assert "WARNING" in route.message and "confirm" in route.message
    assert rooms(route) == ["CORRIDOR OUEST", "CORRIDOR SUD 1", "CORRIDOR SUD 2", "CORRIDOR EST"]


def test_return_trip_differs_after_mark_visited(building):
    planner = Planner(building)
    out = planner.plan("W", "E", now=SAMPLE_NOW)
    mark_visited(building, out.room_ids, SAMPLE_NOW)
    back = planner.plan("E", "W", now=SAMPLE_NOW)
    assert rooms(back) == ["CORRIDOR EST", "CORRIDOR SUD 2", "ENTREPOT 2", "ENTREPOT 1", "CORRIDOR OUEST"]
    assert set(back.room_ids[1:-1]).isdisjoint(out.room_ids)
    # without the visit, the return would have used the north corridor again
    fresh = Planner(bim.read(str(SAMPLE_IFC))).plan("E", "W", now=SAMPLE_NOW)
    assert "CORRIDOR NORD" in rooms(fresh)


def test_waypoints_alternate_room_and_door_centres(building):
    route = Planner(building).plan("W", "E", now=SAMPLE_NOW)
    assert [s.kind for s in route.steps] == ["room", "door", "room", "door", "room"]
    assert route.waypoints[0] == building.room("W").center
    d04 = next(d for d in building.doors if d.name == "D04")
    assert route.waypoints[1] == pytest.approx(d04.center[:2])


def test_unknown_room_and_no_route(building):
    planner = Planner(building)
    with pytest.raises(PlanningError, match="unknown room 'Z9'"):
        planner.plan("W", "Z9", now=SAMPLE_NOW)
    isolated = building.room("M105")
    building.doors = [d for d in building.doors if isolated.id not in d.rooms]
    with pytest.raises(PlanningError, match="no route from CORRIDOR OUEST to ATELIER"):
        Planner(building).plan("W", "M105", now=SAMPLE_NOW)


def test_same_room_route(building):
    route = Planner(building).plan("S2", "S2", now=SAMPLE_NOW)
    assert rooms(route) == ["CORRIDOR SUD 2"] and route.total_weight == route.steps[0].weight


def test_outside_only_when_no_indoor_route(building):
    """Cut W off indoors except through a new exterior door of E: the route goes outside."""
    w = building.room("W")
    e = building.room("E")
    building.doors = [d for d in building.doors if w.id not in d.rooms or bim.OUTSIDE in d.rooms]
    building.doors.append(bim.Door(id="ext-E", name="DE", center=(64.0, 15.0, 0.0), swing_direction=(-1.0, 0.0),
                                   operation_type="SINGLE_SWING_LEFT", back_room=bim.OUTSIDE, swing_room=e.id))
    route = Planner(building).plan("W", "E", now=SAMPLE_NOW)
    assert route.via_outside and rooms(route) == ["CORRIDOR OUEST", bim.OUTSIDE, "CORRIDOR EST"]
    assert "outside" in route.message
    # with an indoor route available, outside is never used even if it were cheaper
    assert not Planner(building).plan("E", "S2", now=SAMPLE_NOW).via_outside


# -- synthetic buildings: ties, and agreement with networkx on random graphs ----------------------
def grid_building(n, m, rng=None, area=30.0):
    """n x m grid of 5 x 5 m rooms with doors between neighbours."""
    b = bim.Building(name="grid")
    for i, j in itertools.product(range(n), range(m)):
        x, y = 5.0 * i, 5.0 * j
        b.rooms.append(bim.Room(id=f"r{i:03d}_{j:03d}", name=f"r{i}_{j}",
                                footprint=[(x, y), (x + 5, y), (x + 5, y + 5), (x, y + 5)], center=(x + 2.5, y + 2.5),
                                area_m2=area if rng is None else rng.choice([20.0, 70.0, 150.0]),
                                hazard_level="none" if rng is None else rng.choice(["none"] * 9 + ["high"])))
    k = 0
    for i, j in itertools.product(range(n), range(m)):
        for di, dj in ((1, 0), (0, 1)):
            if i + di < n and j + dj < m:
                a, c = f"r{i:03d}_{j:03d}", f"r{i + di:03d}_{j + dj:03d}"
                sw = (float(di), float(dj))
                if rng is not None and rng.random() < 0.5:
                    a, c, sw = c, a, (-sw[0], -sw[1])
                b.doors.append(bim.Door(id=f"d{k:05d}", name=f"d{k}", center=(0, 0, 0), swing_direction=sw,
                                        operation_type="SINGLE_SWING_LEFT", back_room=a, swing_room=c))
                k += 1
    return b


def test_ties_go_to_fewer_doors_then_smaller_ids():
    b = grid_building(3, 3)
    # all rooms weigh 6; from corner to corner every monotone path has 4 doors: ids decide
    route = Planner(b).plan("r0_0", "r2_2", now=SAMPLE_NOW)
    assert route.room_ids == ["r000_000", "r000_001", "r000_002", "r001_002", "r002_002"]
    again = [Planner(b).plan("r0_0", "r2_2", now=SAMPLE_NOW).room_ids for _ in range(3)]
    assert all(r == route.room_ids for r in again)


def test_fewer_doors_beats_smaller_ids_at_equal_weight():
    b = grid_building(1, 3)
    b.weights = b.weights.with_values(material_other=0.0, area_small=0.0, door_push=0.0, door_pull=0.0)
    # a 3-door detour through rooms whose ids sort first, at the same (zero) weight
    for rid in ("a1", "a2"):
        b.rooms.append(bim.Room(id=rid, name=rid, footprint=[(0, 0), (1, 0), (1, 1)], center=(0.5, 0.3)))
    for did, a, c in (("dx1", "r000_000", "a1"), ("dx2", "a1", "a2"), ("dx3", "a2", "r000_002")):
        b.doors.append(bim.Door(id=did, name=did, back_room=a, swing_room=c))
    route = Planner(b).plan("r0_0", "r0_2", now=SAMPLE_NOW)
    assert route.total_weight == 0
    assert route.room_ids == ["r000_000", "r000_001", "r000_002"]  # 2 doors beat 3 smaller-id doors
    b.doors = [d for d in b.doors if d.id != "d00000"]  # cut r0_0 - r0_1: only the detour is left
    assert Planner(b).plan("r0_0", "r0_2", now=SAMPLE_NOW).room_ids == ["r000_000", "a1", "a2", "r000_002"]


@pytest.mark.parametrize("seed", range(5))
def test_route_weight_matches_networkx_on_random_buildings(seed):
    rng = random.Random(seed)
    b = grid_building(6, 7, rng)
    planner = Planner(b)
    g = planner.graph.to_networkx(b.weights, bim.parse_time(SAMPLE_NOW))
    expanded = nx.DiGraph()
    for u, v, data in g.edges(data=True):
        cost = data["weight"] + g.nodes[v]["weight"]
        if not expanded.has_edge(u, v) or expanded[u][v]["weight"] > cost:
            expanded.add_edge(u, v, weight=cost)
    for _ in range(10):
        s, t = rng.sample(b.rooms, 2)
        route = planner.plan(s.id, t.id, now=SAMPLE_NOW)
        expected = nx.dijkstra_path_length(expanded, s.id, t.id) + g.nodes[s.id]["weight"]
        assert route.total_weight == pytest.approx(expected)


def test_birs_plan_cli_json():
    import json
    proc = run_script("birs_planner", "birs_plan", "--building", SAMPLE_IFC, "--from", "W", "--to", "E",
                      "--now", SAMPLE_NOW, "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert [s["name"] for s in out["semantic_path"] if s["kind"] == "room"] == \
        ["CORRIDOR OUEST", "CORRIDOR NORD", "CORRIDOR EST"]
    assert out["total_weight"] == 82 and out["warning"] is False
    assert out["avoided_hazards"] == ["CORRIDOR SUD 1"] and len(out["waypoints"]) == 5
    assert set(out) >= {"semantic_path", "waypoints", "total_weight", "warning", "avoided_hazards", "message"}


@pytest.mark.parametrize("args,expected", [
    (["--from", "W", "--to", "Narnia"], "unknown room 'Narnia'"),
    (["--from", "W", "--to", "E", "--now", "soon"], "ISO 8601"),
])
def test_birs_plan_cli_errors(args, expected):
    proc = run_script("birs_planner", "birs_plan", "--building", SAMPLE_IFC, *args)
    assert proc.returncode == 2
    assert expected in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_birs_plan_cli_no_route(tmp_path, building):
    m105 = building.room("M105")
    building.doors = [d for d in building.doors if m105.id not in d.rooms]
    db = tmp_path / "cut.birs.xml"
    bim.save(building, db)
    proc = run_script("birs_planner", "birs_plan", "--building", db, "--from", "W", "--to", "M105")
    assert proc.returncode == 2 and "no route" in proc.stderr
