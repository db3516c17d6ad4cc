"""The BIRS XML database: lossless round trip, schema validation, atomic writes."""
import os

import pytest

from birs_planner import bim
from birs_planner.bim import xml as bxml
from birs_planner.planning.store import BuildingStore


def test_ifc_to_xml_to_model_round_trip(tmp_path, sample_building):
    path = tmp_path / "sample.birs.xml"
    bim.save(sample_building, path)
    again = bim.read(str(path))
    assert again == sample_building
    # meshes survive bit for bit, not just approximately
    wall = next(e for e in sample_building.elements if e.category == "wall")
    assert (again.element_by_id(wall.id).mesh.vertices == wall.mesh.vertices).all()
    # and a second write of the re-read model is byte-identical
    path2 = tmp_path / "again.birs.xml"
    bim.save(again, path2)
    assert path.read_bytes() == path2.read_bytes()


def test_round_trip_keeps_learned_knowledge(tmp_path, building):
    building.rooms[0].last_scan = bim.parse_time("2026-12-02T10:30:00Z")
    building.rooms[0].last_scan_by = "jackal2"  # a fleet: who scanned it
    building.rooms[0].construction_activity = "Électricité — <tirage de câbles> & tests"
    building.rooms[0].equipment_ids = ["id34"]
    building.equipment.append(bim.Equipment(id="id34", name="Welder", position=(6.62, 1.44, 1.66),
                                            room_id=building.rooms[0].id, covariance_xy=(0.01, 0, 0, 0.02),
                                            n_ranges=70, source="uwb", stamp=bim.parse_time("2026-12-02"),
                                            robots=["jackal1", "jackal2"]))
    building.changes.append(bim.MapChange(id="c1", kind="new_obstacle", center=(10.0, 5.5), size=(1.2, 0.8),
                                          room_id=building.rooms[3].id, cells=380,
                                          first_seen=bim.parse_time("2026-12-02T10:00:00"),
                                          last_seen=bim.parse_time("2026-12-02T10:05:00"),
                                          seen_by=["jackal2", "jackal1"]))
    building.weights = building.weights.with_values(hazard_high=900.0)
    path = tmp_path / "db.birs.xml"
    bim.save(building, path)
    assert bim.read(str(path)) == building


def test_xsd_rejects_a_robot_name_that_is_not_a_ros_name(tmp_path, building):
    building.rooms[0].last_scan_by = "robot 1"
    with pytest.raises(bim.BuildingError, match="last_scan_by"):
        bim.save(building, tmp_path / "db.birs.xml")
    assert not (tmp_path / "db.birs.xml").exists()


def _corrupt(tmp_path, sample_building, old, new):
    path = tmp_path / "bad.birs.xml"
    bim.save(sample_building, path)
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    return path


def test_xsd_rejects_unknown_hazard_level(tmp_path, sample_building):
    path = _corrupt(tmp_path, sample_building, 'hazard_level="high"', 'hazard_level="extreme"')
    with pytest.raises(bim.BuildingError, match=r"bad.birs.xml:\d+: does not match the BIRS schema.*hazard_level"):
        bim.read(str(path))


def test_xsd_rejects_negative_weight(tmp_path, sample_building):
    path = _corrupt(tmp_path, sample_building, 'door_pull="6.0"', 'door_pull="-6.0"')
    with pytest.raises(bim.BuildingError, match="door_pull"):
        bim.read(str(path))


def test_xsd_rejects_duplicate_room_ids(tmp_path, sample_building):
    first, second = sample_building.rooms[0].id, sample_building.rooms[1].id
    path = _corrupt(tmp_path, sample_building, f'<room id="{second}"', f'<room id="{first}"')
    with pytest.raises(bim.BuildingError, match="schema"):
        bim.read(str(path))


def test_reference_to_unknown_room_is_rejected(tmp_path, sample_building):
    door = sample_building.doors[0]
    path = _corrupt(tmp_path, sample_building, f'swing_room="{door.swing_room}"', 'swing_room="nowhere"')
    with pytest.raises(bim.BuildingError, match="joins unknown room 'nowhere'"):
        bim.read(str(path))


@pytest.mark.parametrize("content,expected", [
    ("<birs version='1'><rooms>", "not well-formed XML"),
    ("<html><body>hi</body></html>", "expected <birs>"),
    ("", "empty file"),
])
def test_bad_xml_files(tmp_path, content, expected):
    path = tmp_path / "x.birs.xml"
    path.write_text(content)
    with pytest.raises(bim.BuildingError, match=expected):
        bim.read(str(path))


def test_invalid_model_is_never_written(tmp_path, building):
    path = tmp_path / "db.birs.xml"
    bim.save(building, path)
    before = path.read_bytes()
    building.rooms[0].hazard_level = "extreme"
    with pytest.raises(bim.BuildingError, match="refusing to write an invalid BIRS database"):
        bim.save(building, path)
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["db.birs.xml"]


@pytest.mark.parametrize("crash_in", ["fsync", "replace"])
def test_crash_during_write_keeps_previous_database(tmp_path, building, monkeypatch, crash_in):
    path = tmp_path / "db.birs.xml"
    bim.save(building, path)
    before = path.read_bytes()
    building.rooms[0].hazard_level = "high"

    def crash(*_args, **_kw):
        raise KeyboardInterrupt("simulated power cut")
    monkeypatch.setattr(bxml.os, crash_in, crash)
    with pytest.raises(KeyboardInterrupt):
        bim.save(building, path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert bim.read(str(path)).rooms[0].hazard_level == "none"
    assert os.listdir(tmp_path) == ["db.birs.xml"], "temporary file left behind"


def test_crash_mid_write_in_another_process_keeps_database(tmp_path, building):
    """A process killed while writing (SIGKILL after half the bytes) leaves the old file intact."""
    import signal
    import subprocess
    import sys
    path = tmp_path / "db.birs.xml"
    bim.save(building, path)
    before = path.read_bytes()
    code = f"""
import os, sys
sys.path[:0] = {sys.path!r}
from birs_planner import bim
from birs_planner.bim import xml as bxml
b = bim.read({str(path)!r})
real_fdopen = os.fdopen
class Half:
    def __init__(self, f): self.f = f
    def __enter__(self): return self
    def __exit__(self, *a): self.f.close()
    def write(self, data):
        self.f.write(data[: len(data) // 2]); self.f.flush()
        os.kill(os.getpid(), 9)
    def flush(self): pass
    def fileno(self): return self.f.fileno()
bxml.os.fdopen = lambda fd, mode: Half(real_fdopen(fd, mode))
b.rooms[0].hazard_level = "high"
bim.save(b, {str(path)!r})
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    assert path.read_bytes() == before
    # the killed write's temp file is left; the store (the database's one writer) removes it on open
    (tmp_path / "db.birs.xml.bak").write_text("not a temp file of ours")
    leftovers = bxml.stale_temp_files(path)
    assert len(leftovers) == 1 and leftovers[0].endswith(".tmp")
    store = BuildingStore.open(str(path), str(path))
    assert bxml.stale_temp_files(path) == [] and (tmp_path / "db.birs.xml.bak").exists()
    assert any("removed 1 unfinished write(s)" in note for note in store.notes), store.notes
    assert store.building.rooms[0].hazard_level == "none"


def test_new_database_file_is_readable_by_others(tmp_path, building):
    path = tmp_path / "db.birs.xml"
    old = os.umask(0o022)
    try:
        bim.save(building, path)
    finally:
        os.umask(old)
    assert (path.stat().st_mode & 0o777) == 0o644


# -- the source IFC of a database that was moved -------------------------------------------------
def _database_beside_its_ifc(folder):
    """A copy of the sample IFC and a database made from it, in ``folder``."""
    import shutil
    from conftest import SAMPLE_IFC
    folder.mkdir(parents=True)
    ifc = folder / "house.ifc"
    shutil.copyfile(SAMPLE_IFC, ifc)
    database = folder / "house.birs.xml"
    bim.save(bim.read(str(ifc)), database)
    return ifc, database


def test_a_database_moved_with_its_ifc_still_finds_it(tmp_path):
    from birs_planner.bim import source
    ifc, database = _database_beside_its_ifc(tmp_path / "site-a" / "model")
    root = bxml.etree.parse(str(database)).getroot()
    assert root.get("source") == str(ifc) and root.get("source_relative") == "house.ifc"
    assert root.get("source_sha256") == source.file_sha256(str(ifc))
    moved = tmp_path / "laptop" / "copy"
    (tmp_path / "site-a").rename(tmp_path / "laptop")  # the old absolute path is gone
    (tmp_path / "laptop" / "model").rename(moved)
    again = bim.read(str(moved / "house.birs.xml"))
    assert again.source == str(moved / "house.ifc")
    assert source.locate(again) == str(moved / "house.ifc")
    # moved apart, but the IFC copied beside the database under its name: found by name, checked by hash
    alone = tmp_path / "elsewhere"
    alone.mkdir()
    (moved / "house.birs.xml").rename(alone / "house.birs.xml")
    (moved / "house.ifc").rename(alone / "house.ifc")
    assert source.locate(bim.read(str(alone / "house.birs.xml"))) == str(alone / "house.ifc")


def test_a_different_or_missing_source_ifc_is_a_clear_error(tmp_path):
    from birs_planner.bim import source
    ifc, database = _database_beside_its_ifc(tmp_path / "a")
    ifc.write_bytes(ifc.read_bytes() + b"\n/* edited */\n")  # same name, other content
    with pytest.raises(bim.BuildingError) as err:
        source.locate(bim.read(str(database)))
    text = str(err.value)
    assert "with SHA-256" in text and f"{ifc} (another file: SHA-256" in text
    ifc.unlink()
    with pytest.raises(bim.BuildingError, match=f"looked for {ifc} \\(not found\\)"):
        source.locate(bim.read(str(database)))
    # birs_export says the same, and which option fixes it
    from conftest import run_script
    proc = run_script("birs_planner", "birs_export", database, "--as-found", tmp_path / "out.ifc")
    assert proc.returncode == 2 and f"{ifc} (not found)" in proc.stderr and "--ifc" in proc.stderr, proc.stderr
    assert not (tmp_path / "out.ifc").exists()
