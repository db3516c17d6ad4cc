"""The sample building's two storeys (issue 37): Niveau 1 above the east part of Niveau 0, joined
to it by the lift ASCENSEUR A1, and Niveau 0 as it was when the sample had one storey."""
import hashlib

import pytest

from birs_planner.cli import import_main, run
from birs_planner.grid.gridmap import FREE, OCCUPIED
from birs_planner.grid.rasterize import rasterize
from birs_planner.model.transitions import find_transitions
from conftest import SAMPLE_IFC

LIFT_SPOT = (61.5, 15.0)

#: Niveau 0's grid at the default resolution (0.05 m), measured on the one-storey sample.
NIVEAU_0_GRID_SHAPE = (644, 1324)  # rows, columns
NIVEAU_0_GRID_ORIGIN = (-1.1, -1.1)
#: sha1 of the sorted GlobalIds of Niveau 0 (storey, rooms, doors, elements but the lift), and
#: their number, measured on the one-storey sample: the second storey changed none of them.
NIVEAU_0_IDS = (82, "4be631355dc6f5c3486462173f63fa3493105607")


def names(building):
    by_id = {r.id: r.name for r in building.rooms}
    by_id["outside"] = "outside"
    return by_id


def cell(grid, x, y):
    col, row = grid.world_to_cell(x, y)
    return int(grid.occupancy[row, col])


@pytest.fixture(scope="module")
def grid_1(sample_building):
    return rasterize(sample_building, storey="Niveau 1")


@pytest.fixture(scope="module")
def grid_0(sample_building):
    return rasterize(sample_building, storey="Niveau 0")


def test_two_storeys_with_niveau_0_the_default(sample_building):
    assert [(s.name, s.elevation) for s in sample_building.storeys] == [("Niveau 0", 0.0), ("Niveau 1", 3.5)]
    assert sample_building.storey_name() == "Niveau 0"  # the most rooms: the stack's default storey
    assert len(sample_building.rooms_on("Niveau 0")) == 15


def test_niveau_1_rooms_and_their_site_status(sample_building):
    rooms = {r.name: r for r in sample_building.rooms_on("Niveau 1")}
    assert {name: r.long_name for name, r in rooms.items()} == {
        "E1": "PALIER EST", "P101": "PLATEAU NORD", "P102": "PLATEAU SUD"}
    assert {name: r.area_m2 for name, r in rooms.items()} == pytest.approx({"E1": 240.0, "P101": 336.0, "P102": 384.0})
    assert {name: (r.last_scan.date().isoformat() if r.last_scan else None, r.hazard_level, r.construction_activity)
            for name, r in rooms.items()} == {
        "E1": ("2026-11-20", "none", ""), "P101": ("2026-11-05", "none", ""), "P102": (None, "low", "Faux-plafond")}


def test_niveau_1_doors_join_its_rooms_at_its_floor(sample_building):
    room = names(sample_building)
    doors = {d.name: d for d in sample_building.doors if d.storey == "Niveau 1"}
    # (back room, room it swings into)
    assert {name: (room[d.back_room], room[d.swing_room]) for name, d in doors.items()} == {
        "D101": ("E1", "P101"), "D102": ("E1", "P102"), "D103": ("P101", "P102")}
    for name, (x, y) in {"D101": (56, 23), "D102": (56, 8), "D103": (44, 16)}.items():
        assert doors[name].center == pytest.approx((x, y, 3.5), abs=0.05)
    # Niveau 0 keeps its 18 doors, all between its own rooms (or outside)
    ground = {r.id for r in sample_building.rooms_on("Niveau 0")} | {"outside"}
    doors_0 = [d for d in sample_building.doors if d.storey == "Niveau 0"]
    assert len(doors_0) == 18 and all({d.back_room, d.swing_room} <= ground for d in doors_0)


def test_niveau_1_walls_stand_on_its_floor(sample_building):
    walls = [e for e in sample_building.elements if e.storey == "Niveau 1" and e.category == "wall"]
    assert len(walls) == 6 and {e.material_class for e in walls} == {"concrete"}
    assert all(e.mesh.z_range == pytest.approx((3.5, 6.5)) for e in walls)
    assert not {e.name for e in walls} & {e.name for e in sample_building.elements if e.storey == "Niveau 0"}


def test_the_lift_joins_corridor_e_and_landing_e1(sample_building):
    transitions = find_transitions(sample_building)
    assert len(transitions) == 1
    lift = transitions[0]
    assert (lift.kind, lift.name, lift.storeys, lift.passable) == (
        "lift", "ASCENSEUR A1", ["Niveau 0", "Niveau 1"], True)
    assert lift.position == pytest.approx(LIFT_SPOT, abs=0.3)
    assert sample_building.room_at(*lift.position, "Niveau 0").name == "E"
    assert sample_building.room_at(*lift.position, "Niveau 1").name == "E1"
    car = next(e for e in sample_building.elements if e.category == "lift")
    assert (car.ifc_class, car.storey) == ("IfcTransportElement", "Niveau 0")
    assert car.mesh.z_range == pytest.approx((0.0, 6.5))  # the floor of Niveau 0 to the ceiling of Niveau 1


def test_niveau_1_grid_free_at_the_lift_its_rooms_and_doors(sample_building, grid_1):
    assert cell(grid_1, *LIFT_SPOT) == FREE
    for r in sample_building.rooms_on("Niveau 1"):
        assert cell(grid_1, *r.center) == FREE, r.name
    for x, y in ((56, 23), (56, 8), (44, 16)):  # its open doors
        assert cell(grid_1, x, y) == FREE, (x, y)
    assert cell(grid_1, 56, 15) == OCCUPIED  # the wall between E1 and the plateaus
    # only Niveau 1's walls: x = 32 is a wall up there, inside M103 down here, and the other way round
    assert cell(grid_1, 32, 15) == OCCUPIED
    assert cell(grid_1, 34, 12) == FREE
    assert grid_1.origin[0] > 30.0  # the grid covers Niveau 1's outline x >= 32 only


def test_niveau_0_grid_as_it_was(sample_building, grid_0):
    assert grid_0.occupancy.shape == NIVEAU_0_GRID_SHAPE
    assert grid_0.origin == pytest.approx(NIVEAU_0_GRID_ORIGIN)
    assert rasterize(sample_building).digest() == grid_0.digest()  # the default storey
    assert cell(grid_0, *LIFT_SPOT) == FREE  # a lift's car is no obstacle
    assert cell(grid_0, 32, 15) == FREE and cell(grid_0, 34, 12) == OCCUPIED


def test_niveau_0_global_ids_as_they_were(sample_building):
    b = sample_building
    ids = sorted([s.id for s in b.storeys if s.name == "Niveau 0"] + [r.id for r in b.rooms_on("Niveau 0")]
                 + [d.id for d in b.doors if d.storey == "Niveau 0"]
                 + [e.id for e in b.elements if e.storey == "Niveau 0" and e.category != "lift"])
    assert (len(ids), hashlib.sha1(" ".join(ids).encode()).hexdigest()) == NIVEAU_0_IDS


def test_birs_import_lists_the_lift_between_the_two_storeys(capsys):
    assert run(import_main, [str(SAMPLE_IFC), "-q"]) == 0
    out = capsys.readouterr().out
    assert "storey transitions: 1 storey pair joined" in out
    assert "Niveau 0 <-> Niveau 1:" in out
    assert "lift ASCENSEUR A1 at (61.50, 15.00): passable" in out
