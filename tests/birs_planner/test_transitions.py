"""Storey transitions (issue 37, first part): lifts, stairs and ramps found in the building model
(model.transitions), the site file (bim.site_file) and birs_import's listing."""
import numpy as np
import pytest

from birs_planner import bim
from birs_planner.bim.site_file import SiteFileError, read_site_file, with_site_lifts
from birs_planner.cli import import_main, run
from birs_planner.model.transitions import (DEFAULT_MAX_RAMP_SLOPE, find_transitions, is_lift_name,
                                            transitions_by_storey_pair)


@pytest.mark.parametrize("name, lift", [
    ("M_Elevator-Hydraulic:3500 lbs:3500 lbs:215470", True),  # Office_A's car, a Revit IfcFlowTerminal
    ("124 ELEV", True), ("Aufzug", True), ("Lift 2", True), ("Ascenseur", True), ("hoist_north", True),
    ("123 ELEV EQ RM", False),  # the lift's equipment room is not the lift
    ("Lift machine room", False), ("Elevation", False), ("Shoplifter", False), ("", False),
])
def test_lift_names(name, lift):
    assert is_lift_name(name) is lift


def box(x0, x1, y0, y1, z0, z1):
    v = np.array([(x, y, z) for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)], dtype=float)
    return bim.Mesh(v, np.array([[0, 1, 2]], dtype=np.int64))


def square(x0, y0, size):
    return [(x0, y0), (x0 + size, y0), (x0 + size, y0 + size), (x0, y0 + size)]


@pytest.fixture
def two_storeys():
    """Ground (0 m) and first (3 m) floor, one 10 m room each, and a roof (6 m) without rooms."""
    b = bim.Building(name="two", storeys=[bim.Storey("g", "Ground", 0.0), bim.Storey("f", "First", 3.0),
                                          bim.Storey("r", "Roof", 6.0)])
    for storey in ("Ground", "First"):
        b.rooms.append(bim.Room(id=f"hall_{storey}", name=f"Hall {storey}", storey=storey, footprint=square(0, 0, 10),
                                center=(5.0, 5.0), area_m2=100.0))
    return b


def element(eid, ifc_class, storey, mesh, name="", category="other", parent=""):
    return bim.Element(id=eid, name=name, ifc_class=ifc_class, category=category, material_class="other",
                       storey=storey, parent_id=parent, mesh=mesh)


def test_a_stair_joins_the_storeys_it_climbs_and_is_never_passable(two_storeys):
    b = two_storeys
    b.elements.append(element("st", "IfcStair", "Ground", None, name="Stair"))
    b.elements.append(element("fl", "IfcStairFlight", "Ground", box(1, 2, 1, 5, 0.0, 3.0), parent="st"))
    (stair,) = find_transitions(b)
    assert (stair.kind, stair.storeys, stair.passable) == ("stair", ["Ground", "First"], False)
    assert stair.position == pytest.approx((1.5, 3.0))  # from its flight's geometry


def test_a_ramp_is_passable_within_the_slope_limit(two_storeys):
    b = two_storeys
    b.elements.append(element("gentle", "IfcRamp", "Ground", box(0, 40, 0, 2, 0.0, 3.0)))  # 3 m over 40 m
    b.elements.append(element("steep", "IfcRamp", "Ground", box(0, 10, 3, 5, 0.0, 3.0)))  # 3 m over 10 m
    ramps = {t.id: t for t in find_transitions(b)}
    assert ramps["gentle"].slope == pytest.approx(0.075) and ramps["gentle"].passable
    assert ramps["steep"].slope == pytest.approx(0.3) and not ramps["steep"].passable
    assert find_transitions(b, max_ramp_slope=0.35)[1].passable  # the robot's limit is a parameter
    assert DEFAULT_MAX_RAMP_SLOPE == pytest.approx(1 / 12)


def test_a_lift_space_serves_every_storey_with_a_room_at_its_spot(two_storeys):
    b = two_storeys
    b.rooms.append(bim.Room(id="lift", name="Lift", storey="Ground", footprint=square(8, 8, 1.5), center=(8.7, 8.7)))
    b.rooms.append(bim.Room(id="eq", name="ELEV EQ RM", storey="Ground", footprint=square(0, 8, 1.5), center=(0.7, 8.7)))
    (lift,) = find_transitions(b)
    assert (lift.kind, lift.storeys, lift.passable) == ("lift", ["Ground", "First"], True)  # not the roof: no rooms
    assert "space Lift" in lift.source
    assert transitions_by_storey_pair([lift]) == {("Ground", "First"): [lift]}


def test_a_lift_car_modelled_over_its_travel_serves_the_storeys_it_spans(two_storeys):
    b = two_storeys
    b.rooms[1].footprint = square(20, 20, 5)  # nothing on First at the lift's spot: the geometry decides
    b.rooms[1].center = (22.5, 22.5)
    b.elements.append(element("car", "IfcTransportElement", "Ground", box(3, 4.5, 3, 4.5, 0.0, 5.5), category="lift"))
    (lift,) = find_transitions(b)
    assert lift.storeys == ["Ground", "First"]
    assert lift.position == pytest.approx((3.75, 3.75))


def test_a_lift_on_one_storey_only_is_no_transition(two_storeys):
    b = two_storeys
    b.rooms[1].footprint = square(20, 20, 5)
    b.rooms.append(bim.Room(id="lift", name="Lift", storey="Ground", footprint=square(8, 8, 1.5), center=(8.7, 8.7)))
    (lift,) = find_transitions(b)
    assert lift.storeys == ["Ground"] and not lift.passable and "one storey only" in lift.source
    assert transitions_by_storey_pair([t for t in find_transitions(b) if len(t.storeys) > 1]) == {}


def test_the_sample_building_has_its_lift_only(sample_building):
    # the lift is tested in test_sample_two_storeys.py
    assert [(t.kind, t.storeys) for t in find_transitions(sample_building)] == [("lift", ["Niveau 0", "Niveau 1"])]


def test_office_a_lift_from_its_revit_elements_and_its_two_stairs(shared_ifc):
    b = shared_ifc("Office_A_20110811.ifc")
    found = find_transitions(b)
    lifts = [t for t in found if t.kind == "lift" and len(t.storeys) > 1]
    assert len(lifts) == 1
    (lift,) = lifts
    assert "M_Elevator-Hydraulic" in lift.name and lift.source.startswith("IfcFlowTerminal")
    assert lift.storeys == ["Level 1", "Level 2"]  # the car spans to the roof, which has no rooms
    assert b.room_at(*lift.position, "Level 1").name == "124"  # 124 ELEV
    stairs = [t for t in found if t.kind == "stair"]
    assert len(stairs) == 2 and not any(t.passable for t in stairs)
    assert all(t.storeys == ["Level 1", "Level 2"] for t in stairs)
    # the lift's car and doors are kept as elements of category "lift": not walls on the BIM grid
    assert {e.category for e in b.elements if "Elevator" in e.name} == {"lift"}


def test_fzk_haus_spiral_stair(shared_ifc):
    b = shared_ifc("AC20-FZK-Haus.ifc")
    (stair,) = find_transitions(b)
    assert (stair.kind, stair.storeys, stair.passable) == ("stair", ["Erdgeschoss", "Dachgeschoss"], False)


# -- the site file -----------------------------------------------------------------------------------
def write(tmp_path, text):
    p = tmp_path / "site.yaml"
    p.write_text(text)
    return str(p)


def test_a_declared_hoist_is_a_lift_and_replaces_a_found_one_nearby(tmp_path, two_storeys):
    b = two_storeys
    b.rooms.append(bim.Room(id="lift", name="Lift", storey="Ground", footprint=square(8, 8, 1.5), center=(8.7, 8.7)))
    declared = read_site_file(write(tmp_path, "lifts:\n  - {name: hoist_1, x: 8.0, y: 8.0, storeys: [First, g]}\n"), b)
    assert [(t.name, t.kind, t.position, t.storeys) for t in declared] == [("hoist_1", "lift", (8.0, 8.0),
                                                                             ["Ground", "First"])]
    merged = with_site_lifts(find_transitions(b), declared)
    assert [t.name for t in merged] == ["hoist_1"]  # the model's lift 1 m away is the same one
    far = read_site_file(write(tmp_path, "lifts:\n  - {name: hoist_2, x: 2.0, y: 2.0, storeys: [Ground, First]}\n"), b)
    assert sorted(t.name for t in with_site_lifts(find_transitions(b), far)) == ["Lift", "hoist_2"]


@pytest.mark.parametrize("text, expected", [
    ("lifts:\n  - {name: h, x: 50, y: 5, storeys: [Ground, First]}\n", "(50.00, 5.00) is in no room of storey Ground"),
    ("lifts:\n  - {name: h, x: 5, y: 5, storeys: [Ground, Attic]}\n", "Attic"),
    ("lifts:\n  - {name: h, x: 5, y: 5, storeys: [Ground]}\n", "at least two storeys"),
    ("lifts:\n  - {name: h, x: 5, storeys: [Ground, First]}\n", "missing field(s) y"),
    ("lifts:\n  - {name: h, x: 5, y: 5, z: 1, storeys: [Ground, First]}\n", "unknown field(s) z"),
    ("lifts:\n  - {name: h, x: five, y: 5, storeys: [Ground, First]}\n", "x and y must be numbers"),
    ("lifts:\n  - {name: h, x: 5, y: 5, storeys: [Ground, First]}\n  - {name: h, x: 6, y: 6, storeys: [Ground, First]}\n",
     "a name of its own"),
    ("hoists: []\n", "a mapping with the single key 'lifts', got keys ['hoists']"),
    ("lifts: [\n", "not valid YAML"),
])
def test_bad_site_files_are_one_clear_error(tmp_path, two_storeys, text, expected):
    path = write(tmp_path, text)
    with pytest.raises(SiteFileError) as err:
        read_site_file(path, two_storeys)
    assert path in str(err.value) and expected in str(err.value)


def test_birs_import_lists_the_transitions_and_refuses_a_bad_site_file(tmp_path, capsys, shared_ifc):
    shared_ifc("AC20-FZK-Haus.ifc")  # skips without ../shared; imports it into the cache once
    from conftest import shared_path
    ifc = str(shared_path("data", "ifc", "AC20-FZK-Haus.ifc"))
    assert run(import_main, [ifc, "-q"]) == 0
    out = capsys.readouterr().out
    assert "storey transitions: 1 storey pair joined" in out
    assert "Erdgeschoss <-> Dachgeschoss:" in out and "never passable for a wheeled robot" in out
    site = write(tmp_path, "lifts:\n  - {name: hoist, x: 500, y: 0, storeys: [Erdgeschoss, Dachgeschoss]}\n")
    assert run(import_main, [ifc, "-q", "--site", site]) == 2
    assert "is in no room of storey Erdgeschoss" in capsys.readouterr().err
