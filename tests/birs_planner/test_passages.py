"""Door-less passages: found where the robot can pass, never through a wall; the rooms each
storey's passages join, on synthetic floors and on the public IFC models."""
import json

import numpy as np
import pytest

from birs_planner import bim

from birs_planner.grid import rasterize as bim_grid
from birs_planner.bim.passages import PassageParams, find_passages
from birs_planner.planning.planner import Planner, PlanningError
from birs_planner.model.transitions import find_transitions
from birs_planner.model.weights import Weights
from conftest import run_script, shared_path


# -- synthetic floors ----------------------------------------------------------------------------
def box(x0, y0, x1, y1, z0=0.0, z1=2.5):
    """Closed box mesh with outward faces."""
    v = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0), (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    f = [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5],
         [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]]
    return bim.Mesh(np.array(v, dtype=float), np.array(f))


def wall(name, x0, y0, x1, y1, storey="L0", z0=0.0):
    return bim.Element(id=name, name=name, ifc_class="IfcWall", category="wall", material_class="drywall",
                       storey=storey, mesh=box(x0, y0, x1, y1, z0, z0 + 2.5))


def rect(x0, y0, x1, y1):
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def two_rooms(gap=0.0, walls=(), doors=(), storey_b="L0"):
    """Rooms A (0..4 x 0..4) and B (4+gap..8 x 0..4) on storey L0 (B optionally elsewhere)."""
    rooms = [bim.Room(id="A", name="A", storey="L0", footprint=rect(0, 0, 4, 4), center=(2, 2), area_m2=16),
             bim.Room(id="B", name="B", storey=storey_b, footprint=rect(4 + gap, 0, 8, 4), center=(6, 2), area_m2=16)]
    storeys = [bim.Storey("L0", "L0", 0.0), bim.Storey("L1", "L1", 3.0)]
    return bim.Building(name="two rooms", storeys=storeys, rooms=rooms, elements=list(walls), doors=list(doors))


def passages_of(building, **params):
    return find_passages(building, (), PassageParams(**params))


def test_rooms_sharing_a_wall_free_boundary_get_one_open_boundary():
    found = passages_of(two_rooms())
    assert len(found) == 1
    p = found[0]
    assert p.kind == "open_boundary" and set(p.rooms) == {"A", "B"} and p.storey == "L0"
    assert p.width == pytest.approx(4.0, abs=0.15)
    assert p.center == pytest.approx((4.0, 2.0), abs=0.1)
    assert abs(p.normal[0]) == pytest.approx(1.0)  # across the boundary x = 4


def test_a_wall_between_rooms_is_never_a_passage():
    party_wall = wall("party", 3.95, 0.0, 4.05, 4.0)
    assert passages_of(two_rooms(walls=[party_wall])) == []
    # the same with the wall filling a 0.1 m gap between the footprints
    assert passages_of(two_rooms(gap=0.1, walls=[wall("party", 4.0, 0.0, 4.1, 4.0)])) == []


@pytest.mark.parametrize("gap_width, found", [(1.0, True), (0.75, True), (0.5, False)])
def test_a_gap_in_the_wall_is_a_passage_when_the_robot_fits(gap_width, found):
    y0, y1 = 2.0 - gap_width / 2, 2.0 + gap_width / 2
    walls = [wall("w1", 3.95, 0.0, 4.05, y0), wall("w2", 3.95, y1, 4.05, 4.0)]
    result = passages_of(two_rooms(walls=walls))
    if not found:
        assert result == []
        return
    assert len(result) == 1
    assert result[0].width == pytest.approx(gap_width, abs=0.1)
    assert result[0].center[1] == pytest.approx(2.0, abs=0.05)


def test_min_width_is_the_robots_width_plus_clearance():
    walls = [wall("w1", 3.95, 0.0, 4.05, 1.6), wall("w2", 3.95, 2.4, 4.05, 4.0)]  # a 0.8 m gap
    assert len(passages_of(two_rooms(walls=walls))) == 1
    assert passages_of(two_rooms(walls=walls), min_width=1.0) == []


def test_a_door_is_not_also_an_open_boundary():
    walls = [wall("w1", 3.95, 0.0, 4.05, 1.5), wall("w2", 3.95, 2.5, 4.05, 4.0)]
    door = bim.Door(id="D", name="D", storey="L0", center=(4.0, 2.0, 0.0), swing_direction=(1.0, 0.0), width=1.0,
                    back_room="A", swing_room="B")
    assert passages_of(two_rooms(walls=walls, doors=[door])) == []


def test_footprints_a_wall_thickness_apart_with_no_wall_are_joined_farther_ones_not():
    assert len(passages_of(two_rooms(gap=0.3))) == 1
    assert passages_of(two_rooms(gap=0.6)) == []


def test_rooms_of_different_storeys_are_never_joined():
    assert passages_of(two_rooms(storey_b="L1")) == []


def test_furniture_along_the_boundary_narrows_the_passage():
    desk = bim.Element(id="desk", name="desk", ifc_class="IfcFurnishingElement", category="furniture",
                       material_class="furniture", storey="L0", mesh=box(3.8, 0.0, 4.2, 3.0, 0.0, 0.8))
    found = passages_of(two_rooms(walls=[desk]))
    assert len(found) == 1 and found[0].width == pytest.approx(1.0, abs=0.15)
    assert found[0].center[1] == pytest.approx(3.5, abs=0.1)


def test_passage_strip_is_free_in_the_grid_and_planned_through_with_w_opening():
    b = two_rooms(gap=0.3)
    b.passages = find_passages(b)
    g = bim_grid.rasterize(b, storey="L0")
    col, row = g.world_to_cell(4.15, 2.0)  # in the gap between the footprints: no room covers it
    assert g.occupancy[row, col] == 0
    plain = bim_grid.rasterize(two_rooms(gap=0.3), storey="L0")
    assert plain.occupancy[row, col] == -1  # without the passage it would be unknown
    planner = Planner(b)
    route = planner.plan("A", "B")
    assert [s.kind for s in route.steps] == ["room", "passage", "room"]
    assert route.steps[1].passage_kind == "open_boundary"
    w_v = route.steps[0].weight + route.steps[2].weight
    assert route.total_weight == pytest.approx(w_v + 2.0)
    route5 = planner.plan("A", "B", weights=Weights(w_opening=5.0))
    assert route5.total_weight == pytest.approx(w_v + 5.0)


def test_parameters_are_checked():
    with pytest.raises(ValueError, match="min_width"):
        PassageParams(min_width=0)
    with pytest.raises(ValueError, match="resolution"):
        PassageParams(resolution=2.0)


# -- one storey at a time ----------------------------------------------------------------------------
def stacked():
    """Room A on L0 and room B right above it on L1, plus C beside A on L0 through a door."""
    rooms = [bim.Room(id="A", name="A", storey="L0", footprint=rect(0, 0, 4, 4), center=(2, 2), area_m2=16),
             bim.Room(id="B", name="B", storey="L1", footprint=rect(0, 0, 4, 4), center=(2, 2), area_m2=16),
             bim.Room(id="C", name="C", storey="L0", footprint=rect(4, 0, 8, 4), center=(6, 2), area_m2=16),
             bim.Room(id="D", name="D", storey="L1", footprint=rect(4, 0, 8, 4), center=(6, 2), area_m2=16)]
    doors = [bim.Door(id="d0", name="d0", storey="L0", center=(4, 2, 0), swing_direction=(1, 0), width=1,
                      back_room="A", swing_room="C"),
             bim.Door(id="d1", name="d1", storey="L1", center=(4, 2, 3), swing_direction=(1, 0), width=1,
                      back_room="B", swing_room="D"),
             # exterior doors on both storeys: "outside" must not become a staircase
             bim.Door(id="x0", name="x0", storey="L0", center=(0, 2, 0), swing_direction=(1, 0), width=1,
                      back_room=bim.OUTSIDE, swing_room="A"),
             bim.Door(id="x1", name="x1", storey="L1", center=(8, 2, 3), swing_direction=(1, 0), width=1,
                      back_room="D", swing_room=bim.OUTSIDE)]
    return bim.Building(name="stacked", storeys=[bim.Storey("L0", "L0", 0.0), bim.Storey("L1", "L1", 3.0)],
                        rooms=rooms, doors=doors)


def test_room_at_only_matches_rooms_of_the_storey_asked():
    b = stacked()
    assert b.room_at(2, 2, "L0").id == "A"
    assert b.room_at(2, 2, "L1").id == "B"
    assert b.room_at(2, 2, "L2") is None


def test_default_storey_is_the_one_with_most_rooms_and_unknown_names_are_errors():
    b = stacked()
    b.rooms.append(bim.Room(id="E", name="E", storey="L1", footprint=rect(8, 0, 9, 1), center=(8.5, 0.5)))
    assert b.storey_name() == "L1"
    assert b.storey_name("L0") == "L0"
    with pytest.raises(ValueError, match="unknown storey 'L9'.*L0, L1"):
        b.storey("L9")


def test_a_tie_for_most_rooms_goes_to_the_storey_with_an_entrance_then_the_lowest():
    b = stacked()  # two rooms on each storey, an exterior door on each
    assert b.default_storey()[0].name == "L0"
    assert b.default_storey()[1] == "most rooms (2, tied with L1), the lowest with an entrance"
    b.doors = [d for d in b.doors if d.id != "x0"]  # only L1 has an entrance now
    assert b.default_storey()[0].name == "L1" and b.storey_name() == "L1"
    assert b.default_storey()[1] == "most rooms (2, tied with L0), has an entrance"
    b.doors = [d for d in b.doors if d.id != "x1"]  # no entrance anywhere: the lowest
    assert b.default_storey() == (b.storeys[0], "most rooms (2, tied with L1), the lowest")
    b.rooms.append(bim.Room(id="E", name="E", storey="L1", footprint=rect(8, 0, 9, 1), center=(8.5, 0.5)))
    assert b.default_storey() == (b.storeys[1], "most rooms (3)")
    assert bim.Building(name="empty").default_storey() == (None, "no storeys")


def test_a_plan_across_storeys_without_a_lift_fails_naming_both_storeys():
    planner = Planner(stacked())
    with pytest.raises(PlanningError, match="no route from A on storey L0 to D on storey L1: no lift or passable "
                                            "ramp joins those storeys"):
        planner.plan("A", "D")


def test_routes_never_leave_the_storey_even_through_outside():
    b = stacked()
    b.doors = [d for d in b.doors if d.id != "d0"]  # A and C: no indoor way any more
    with pytest.raises(PlanningError, match="no route from A to C on storey L0"):
        Planner(b).plan("A", "C")


# -- the public IFC models ---------------------------------------------------------------------------
def island_names(building, storey):
    return [sorted(r.name for r in island) for island in building.islands(storey)]


def test_fzk_haus_ground_floor_is_one_island(shared_ifc):
    b = shared_ifc("AC20-FZK-Haus.ifc")
    assert island_names(b, "Erdgeschoss") == [["1", "2", "3", "4", "5", "6"]]
    kinds = {p.kind for p in b.passages}
    assert "virtual" in kinds  # the kitchen, living room and hall are open to each other


def test_duplex_level_1_two_flats_never_joined_through_the_party_wall(shared_ifc):
    b = shared_ifc("duplex.ifc")
    islands = island_names(b, "Level 1")
    assert islands == [["A101", "A102", "A103", "A104", "A105"], ["B101", "B102", "B103", "B104", "B105"]]
    names = {r.id: r.name for r in b.rooms}
    for link in b.links():
        if link.joins() and bim.OUTSIDE not in link.rooms:
            flats = {names[r][0] for r in link.rooms}
            assert len(flats) == 1, f"{link.kind} {link.name} joins both flats"
    route = Planner(b).plan("A101", "A103")  # Foyer -> Kitchen: through the open plan
    assert not route.via_outside and route.passage_ids


def test_office_a_each_storey_one_island_but_the_rooms_reached_from_outside_only(shared_ifc):
    b = shared_ifc("Office_A_20110811.ifc")
    level1 = island_names(b, "Level 1")
    assert len(level1[0]) == 58 and {"101", "121", "157", "140"} <= set(level1[0])
    # 108 ELEC RM and 118 MECH RM are plant rooms entered from the outside only: their one door
    # is an exterior double door
    assert level1[1:] == [["108"], ["118"]]
    for name in ("108", "118"):
        doors = b.doors_of(b.room(name).id)
        assert len(doors) == 1 and bim.OUTSIDE in doors[0].rooms
    assert len(island_names(b, "Level 2")) == 1


@pytest.mark.parametrize("model, storey", [("AC20-FZK-Haus.ifc", "Erdgeschoss"), ("duplex.ifc", "Level 1"),
                                           ("duplex.ifc", "Level 2"), ("Office_A_20110811.ifc", "Level 1"),
                                           ("Office_A_20110811.ifc", "Level 2")])
def test_routes_between_rooms_of_an_island_are_indoor_and_stay_on_the_storey(shared_ifc, model, storey):
    b = shared_ifc(model)
    planner = Planner(b)
    for island in b.islands(storey):
        goals = island[:: max(1, len(island) // 6)]
        for start in island:
            for goal in goals:
                route = planner.plan(start.id, goal.id, now="2026-12-01")
                assert not route.via_outside, f"{start.label} -> {goal.label} goes outside"
                assert route.storey == storey
                assert all(b.room_by_id(rid).storey == storey for rid in route.room_ids)


def test_office_a_entry_needs_the_open_passages(shared_ifc):
    b = shared_ifc("Office_A_20110811.ifc")
    route = Planner(b).plan("121", "101")
    assert not route.via_outside and route.passage_ids
    doors_only = Planner(bim.Building(name=b.name, storeys=b.storeys, rooms=b.rooms, doors=b.doors))
    assert doors_only.plan("121", "101").via_outside  # what the product did before passages


def test_office_a_corridor_121_lies_under_open_office_203(shared_ifc):
    b = shared_ifc("Office_A_20110811.ifc")
    corridor, office = b.room("121"), b.room("203")
    xs = np.linspace(min(x for x, _ in corridor.footprint), max(x for x, _ in corridor.footprint), 80)
    ys = np.linspace(min(y for _, y in corridor.footprint), max(y for _, y in corridor.footprint), 80)
    inside_both = next((x, y) for x in xs for y in ys if corridor.contains(x, y) and office.contains(x, y))
    assert b.room_at(*inside_both, "Level 1").name == "121"
    assert b.room_at(*inside_both, "Level 2").name == "203"


def test_a_cross_storey_plan_without_a_lift_exits_2_naming_both_storeys(model_cache):
    """FZK-Haus: only a stair joins its storeys."""
    path = shared_path("data", "ifc", "AC20-FZK-Haus.ifc")
    r = run_script("birs_planner", "birs_plan", "--building", path, "--from", "Flur", "--to", "Galerie")
    assert r.returncode == 2, r.stderr
    assert "Erdgeschoss" in r.stderr and "Dachgeschoss" in r.stderr and "no lift or passable ramp" in r.stderr
    assert "Traceback" not in r.stderr


def test_office_a_level_1_to_level_2_rides_its_revit_lift(model_cache):
    """The lift is an IfcFlowTerminal with the space 124 ELEV on Level 1 only: on Level 2 it opens
    on the nearest room (its shaft is no room there), and the car is floor on both grids."""
    path = shared_path("data", "ifc", "Office_A_20110811.ifc")
    r = run_script("birs_planner", "birs_plan", "--building", path, "--from", "101", "--to", "203", "--json")
    assert r.returncode == 0, r.stderr
    route = json.loads(r.stdout)
    lifts = [s for s in route["semantic_path"] if s["kind"] == "lift"]
    assert [(s["from_storey"], s["storey"]) for s in lifts] == [("Level 1", "Level 2")]
    assert "M_Elevator-Hydraulic" in lifts[0]["name"] and route["storeys"] == ["Level 1", "Level 2"]
    k = route["semantic_path"].index(lifts[0])
    assert route["semantic_path"][k - 1]["name"] == "ELEV" and route["semantic_path"][k + 1]["storey"] == "Level 2"


def test_office_a_lift_car_is_floor_on_both_storeys(shared_ifc):
    b = shared_ifc("Office_A_20110811.ifc")
    lift = next(t for t in find_transitions(b) if t.kind == "lift")
    for storey in ("Level 1", "Level 2"):
        grid = bim_grid.rasterize(b, storey=storey)
        assert grid.position_problem(*lift.position) == "", storey


def test_birs_import_reports_islands_per_storey():
    path = shared_path("data", "ifc", "duplex.ifc")
    r = run_script("birs_planner", "birs_import", "-q", path)
    assert r.returncode == 0, r.stderr
    out = r.stdout
    assert "storey Level 1 (active by default: most rooms (10" in out
    assert "): 10 rooms; passages: 6 doors, 0 openings, 10 virtual boundaries, 0 open boundaries" in out
    assert "2 islands" in out
    assert "B101 Foyer, B102 Living Room, B103 Kitchen, B104 Bathroom 1, B105 Room" in out
