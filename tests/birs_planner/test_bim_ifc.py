"""IFC import: the bundled sample building, the real shared models, and bad input."""
import pytest

from birs_planner import bim
from conftest import SAMPLE_IFC, run_file, run_script, shared_path


def by_name(building):
    return {r.name: r for r in building.rooms}


def test_sample_counts(sample_building):
    b = sample_building
    assert b.schema == "IFC4"
    assert len(b.rooms) == 18 and len(b.rooms_on("Niveau 0")) == 15  # Niveau 1 has 3 (test_sample_two_storeys)
    assert len(b.doors) == 21 and len([d for d in b.doors if d.storey == "Niveau 0"]) == 18
    assert [s.name for s in b.storeys] == ["Niveau 0", "Niveau 1"]
    s = b.summary()
    assert s["curtain_walls"] == 1
    assert s["walls_by_material"]["Glass"] == 1
    assert set(s["walls_by_material"]) == {"Concrete", "Concrete block", "Glass", "Gypsum board"}


def test_sample_rooms_geometry_and_site_knowledge(sample_building):
    rooms = by_name(sample_building)
    w = rooms["W"]
    assert w.long_name == "CORRIDOR OUEST"
    assert w.center == pytest.approx((2.0, 15.0), abs=1e-6)
    # W has a quantity set: NetFloorArea = 3.8 * 29.8; E has none: footprint 8 x 30
    assert w.area_m2 == pytest.approx(3.8 * 29.8)
    assert rooms["E"].area_m2 == pytest.approx(240.0)
    xs = [p[0] for p in rooms["E"].footprint]
    ys = [p[1] for p in rooms["E"].footprint]
    assert (min(xs), max(xs), min(ys), max(ys)) == pytest.approx((56, 64, 0, 30))
    assert bim.polygon_area(rooms["E"].footprint) > 0  # counter-clockwise
    assert rooms["S1"].hazard_level == "high"
    assert rooms["S1"].construction_activity == "Concrete slab pouring"
    assert rooms["M103"].hazard_level == "low"
    assert rooms["S2"].last_scan is None
    assert bim.format_time(rooms["W"].last_scan).startswith("2026-11-28")
    # area classes present: < 50, 50-100, > 100
    areas = [r.area_m2 for r in sample_building.rooms]
    assert any(a < 50 for a in areas) and any(50 <= a <= 100 for a in areas) and any(a > 100 for a in areas)


def test_sample_curtain_wall_bounds_only_the_north_corridor(sample_building):
    with_cw = [r.name for r in sample_building.rooms if sample_building.has_curtain_wall(r)]
    assert with_cw == ["N"]
    assert "Glass" in sample_building.wall_materials(by_name(sample_building)["N"])


@pytest.mark.parametrize("door,back,swing,has_swing", [
    ("D01", "W", "S1", True),
    ("D02", "S1", "S2", False),   # sliding
    ("D06", "R001", "W", True),   # swings into W
    ("D08", "S2", "R002", True),
    ("D18", bim.OUTSIDE, "W", True),
])
def test_sample_doors_join_rooms_by_swing_side(sample_building, door, back, swing, has_swing):
    names = {r.id: r.name for r in sample_building.rooms}
    names[bim.OUTSIDE] = bim.OUTSIDE
    d = next(d for d in sample_building.doors if d.name == door)
    assert (names[d.back_room], names[d.swing_room]) == (back, swing)
    assert d.has_swing is has_swing


def test_door_operation_type_falls_back_to_the_door_type(sample_building):
    # the generator sets IfcDoor.OperationType on odd doors only; even ones come from IfcDoorType
    ops = {d.name: d.operation_type for d in sample_building.doors}
    assert ops["D04"] == "SINGLE_SWING_LEFT" and ops["D02"] == "SLIDING_TO_LEFT"
    assert ops["D18"] == "DOUBLE_DOOR_SINGLE_SWING"


def test_door_swing_is_the_placement_y_axis(sample_building):
    d = next(d for d in sample_building.doors if d.name == "D08")  # on the wall y=4, swings south
    assert d.swing_direction == pytest.approx((0.0, -1.0), abs=1e-9)
    assert d.center[:2] == pytest.approx((31.0, 4.0), abs=0.05)


def test_sample_generator_is_reproducible(tmp_path):
    out = tmp_path / "sample_floor.ifc"
    proc = run_file(SAMPLE_IFC.parent / "generate_sample_floor.py", "-o", out)
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes() == SAMPLE_IFC.read_bytes(), "committed sample_floor.ifc is not what the script makes"


# -- the real models in ../shared/data/ifc -----------------------------------------------------
SHARED_EXPECTED = {
    # file: (schema, rooms, doors, min doors joining two rooms, storeys, min walls, curtain walls)
    "AC20-FZK-Haus.ifc": ("IFC4", 7, 5, 3, 2, 13, 0),
    "duplex.ifc": ("IFC2X3", 21, 14, 8, 4, 57, 0),
    "Office_A_20110811.ifc": ("IFC2X3", 99, 102, 80, 3, 487, 0),
    "Ifc4_SampleHouse.ifc": ("IFC4", 4, 3, 1, 2, 5, 2),
}


@pytest.fixture(scope="module", params=sorted(SHARED_EXPECTED))
def shared_model(request, shared_ifc):
    return request.param, shared_ifc(request.param)


def test_shared_models_import_with_sensible_counts(shared_model):
    name, b = shared_model
    schema, rooms, doors, joined, storeys, walls, curtain = SHARED_EXPECTED[name]
    s = b.summary()
    assert b.schema == schema
    assert (s["rooms"], s["doors"], len(s["storeys"])) == (rooms, doors, storeys)
    interior = [d for d in b.doors if d.joins() and bim.OUTSIDE not in d.rooms]
    assert len(interior) >= joined
    assert s["walls"] >= walls
    assert sum(1 for e in b.elements if e.ifc_class == "IfcCurtainWall") == curtain
    for r in b.rooms:
        assert r.area_m2 > 0 and len(r.footprint) >= 3
        assert r.contains(*r.center), f"{name}: centre of {r.name} outside its footprint"
    for d in b.doors:
        assert abs(1 - (d.swing_direction[0] ** 2 + d.swing_direction[1] ** 2)) < 1e-6


def test_sample_house_glass_is_curtain_wall_but_fiberglass_is_not(shared_model):
    name, b = shared_model
    if name != "Ifc4_SampleHouse.ifc":
        pytest.skip("only about Ifc4_SampleHouse")
    curtain = [e for e in b.elements if e.is_curtain_wall]
    assert curtain and all(e.material_class == "glass" for e in curtain)
    assert not any("Fiberglass Batt" in e.materials for e in curtain)
    assert any("repaired" in w for w in b.warnings)  # the file has a raw backslash in a string


# -- bad input: precise one-line errors, no traceback ------------------------------------------
def _truncated(tmp_path):
    p = tmp_path / "truncated.ifc"
    data = SAMPLE_IFC.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    return p


def _malformed(tmp_path):
    p = tmp_path / "malformed.ifc"
    text = SAMPLE_IFC.read_text()
    p.write_text(text.replace("DATA;\n", "DATA;\n#999999=IFCWALL('x',,,,;\n", 1))
    return p


def _no_space(tmp_path):
    import ifcopenshell.api
    f = ifcopenshell.api.run("project.create_file", version="IFC4")
    ifcopenshell.api.run("root.create_entity", f, ifc_class="IfcProject", name="empty")
    p = tmp_path / "nospace.ifc"
    f.write(str(p))
    return p


def _text(tmp_path):
    p = tmp_path / "notes.ifc"
    p.write_text("these are meeting notes, not a building\n")
    return p


def _empty(tmp_path):
    p = tmp_path / "empty.ifc"
    p.write_bytes(b"")
    return p


def _bad_schema(tmp_path):
    p = tmp_path / "future.ifc"
    p.write_text(SAMPLE_IFC.read_text().replace("FILE_SCHEMA(('IFC4'))", "FILE_SCHEMA(('IFC9'))"))
    return p


BAD_INPUTS = [
    (_empty, "empty file"),
    (_text, "not an IFC file"),
    (_truncated, "truncated"),
    (_malformed, "malformed IFC"),
    (_no_space, "no IfcSpace"),
    (_bad_schema, "unsupported schema"),
    (lambda tmp: tmp / "missing.ifc", "no such file"),
]


@pytest.mark.parametrize("make,expected", BAD_INPUTS, ids=[e for _, e in BAD_INPUTS])
def test_bad_ifc_raises_a_specific_error(tmp_path, make, expected):
    path = make(tmp_path)
    with pytest.raises(bim.BuildingError) as err:
        bim.read(str(path))
    assert expected in str(err.value) and str(path) in str(err.value)


@pytest.mark.parametrize("make,expected", BAD_INPUTS, ids=[e for _, e in BAD_INPUTS])
def test_birs_import_cli_bad_input_one_line_nonzero(tmp_path, make, expected):
    path = make(tmp_path)
    proc = run_script("birs_planner", "birs_import", path, "-o", tmp_path / "out.birs.xml")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert expected in lines[0] and str(path) in lines[0] and "Traceback" not in proc.stderr
    assert not (tmp_path / "out.birs.xml").exists()


def _with_pset(tmp_path, props):
    import ifcopenshell
    import ifcopenshell.api
    import ifcopenshell.util.element as ue
    f = ifcopenshell.open(str(SAMPLE_IFC))
    space = next(s for s in f.by_type("IfcSpace") if s.Name == "S2")
    pset = f.by_id(ue.get_pset(space, "Pset_BIRS")["id"])
    ifcopenshell.api.run("pset.edit_pset", f, pset=pset, properties=props)
    p = tmp_path / "edited.ifc"
    f.write(str(p))
    return p


def test_bad_pset_date_names_the_space(tmp_path):
    p = _with_pset(tmp_path, {"LastScanDate": "last tuesday"})
    with pytest.raises(bim.BuildingError, match=r"IfcSpace #\d+ S2: Pset_BIRS.LastScanDate"):
        bim.read(str(p))


def test_bad_pset_hazard_names_the_space(tmp_path):
    p = _with_pset(tmp_path, {"HazardLevel": "extreme"})
    with pytest.raises(bim.BuildingError, match=r"S2: Pset_BIRS.HazardLevel: expected none, low or high"):
        bim.read(str(p))


def test_birs_import_cli_writes_database_and_summary(tmp_path):
    out = tmp_path / "sample.birs.xml"
    proc = run_script("birs_planner", "birs_import", SAMPLE_IFC, "-o", out)
    assert proc.returncode == 0, proc.stderr
    assert "rooms:         18" in proc.stdout and "curtain walls: 1" in proc.stdout  # of both storeys
    assert bim.read(str(out)) == bim.read(str(SAMPLE_IFC))


@pytest.mark.parametrize("script,args", [
    ("birs_import", ["-q", SAMPLE_IFC, "-o", "{file}/sub/out.birs.xml"]),
    ("birs_rasterize", [SAMPLE_IFC, "-o", "{file}/map"]),
    ("birs_export", [SAMPLE_IFC, "--bcf", "{file}/findings.bcfzip"]),
    ("birs_export", [SAMPLE_IFC, "--report", "{file}/report"]),
])
def test_an_output_under_a_regular_file_says_it_is_a_file(tmp_path, script, args):
    blocker = tmp_path / "notes.txt"
    blocker.write_text("a file, not a directory\n")
    proc = run_script("birs_planner", script, *[str(a).replace("{file}", str(blocker)) for a in args])
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert proc.stderr.strip().splitlines()[-1].endswith(f"{blocker} is a file, not a directory"), proc.stderr
    assert "does not exist" not in proc.stderr and "Traceback" not in proc.stderr
    assert blocker.read_text() == "a file, not a directory\n"


def test_atomic_writes_and_directories_name_the_file_in_the_way(tmp_path):
    from birs_planner.common.atomic_file import FileInTheWay, ensure_directory, file_in_the_way, write_bytes
    blocker = tmp_path / "a"
    blocker.write_bytes(b"x")
    assert file_in_the_way(tmp_path / "a" / "b" / "c") == str(blocker)
    assert file_in_the_way(tmp_path / "new" / "dir") is None
    with pytest.raises(FileInTheWay, match=f"{blocker} is a file, not a directory"):
        write_bytes(str(blocker / "out.bin"), b"data")
    with pytest.raises(OSError, match=f"{blocker} is a file, not a directory"):
        ensure_directory(str(blocker / "b"))
    with pytest.raises(OSError, match=f"^{blocker} is a file, not a directory$"):
        ensure_directory(str(blocker))
    ensure_directory(str(tmp_path / "new" / "dir"))
    assert (tmp_path / "new" / "dir").is_dir()


def test_birs_import_help():
    proc = run_script("birs_planner", "birs_import", "--help")
    assert proc.returncode == 0 and "BIRS XML database" in proc.stdout


@pytest.mark.parametrize("name", ["duplex.ifc", "AC20-FZK-Haus.ifc"])
def test_fast_geometry_kernel_gives_the_grid_of_open_cascade(monkeypatch, shared_ifc, name):
    """The import triangulates with CGAL's simple kernel first: the BIM grid and the rooms and
    passages must be those of Open CASCADE, ifcopenshell's reference kernel."""
    from birs_planner.grid import rasterize as bim_grid
    from birs_planner.bim import ifc
    fast = shared_ifc(name)
    monkeypatch.setattr(ifc, "GEOMETRY_LIBRARY", "opencascade")
    reference = ifc.read(str(shared_path("data", "ifc", name)))
    from shapely.geometry import Polygon
    assert [r.id for r in fast.rooms] == [r.id for r in reference.rooms]
    for r1, r2 in zip(fast.rooms, reference.rooms):  # the same outline (its first vertex may differ)
        assert Polygon(r1.footprint).symmetric_difference(Polygon(r2.footprint)).area < 1e-6, r1.name
    assert [(d.back_room, d.swing_room) for d in fast.doors] == [(d.back_room, d.swing_room) for d in reference.doors]
    assert [(p.kind, p.rooms) for p in fast.passages] == [(p.kind, p.rooms) for p in reference.passages]
    for storey in {r.storey for r in fast.rooms}:
        a, b = bim_grid.rasterize(fast, storey=storey), bim_grid.rasterize(reference, storey=storey)
        assert a.occupancy.shape == b.occupancy.shape
        assert (a.occupancy != b.occupancy).mean() < 5e-4, f"{name} {storey}: grids differ"
