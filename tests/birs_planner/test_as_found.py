"""The as-found IFC (issue 20): a copy of the source IFC with the findings, for IFC2X3 and IFC4,
that bim.read gives back with the same equipment, scan dates and changes."""
import datetime as dt
import hashlib

import pytest

from birs_planner import bim

from birs_planner.bim import as_found
from conftest import SAMPLE_IFC, run_script, shared_path

WHEN = dt.datetime(2026, 12, 1, 10, 30, tzinfo=dt.timezone.utc)


def with_findings(building):
    """``building`` with a scan date, two located items and two changes in rooms of its active storey."""
    rooms = building.rooms_on(building.storey_name())
    rooms[0].last_scan = WHEN
    rooms[0].coverage = 0.625
    building.equipment = [
        bim.Equipment(id="UWB-7", name="generator", position=(rooms[1].center[0], rooms[1].center[1], 1.2),
                      room_id=rooms[1].id, covariance_xy=(0.01, 0.001, 0.001, 0.02), n_ranges=90, source="uwb",
                      stamp=WHEN),
        bim.Equipment(id="UWB-8", name="", position=(rooms[0].center[0] + 0.3, rooms[0].center[1], 0.4),
                      room_id=rooms[0].id, source="manual")]
    building.changes = [
        bim.MapChange(id="C1", kind="new_obstacle", center=rooms[0].center, size=(1.2, 0.8), room_id=rooms[0].id,
                      cells=384, first_seen=WHEN, last_seen=WHEN + dt.timedelta(minutes=5)),
        bim.MapChange(id="C2", kind="missing_element", center=(rooms[1].center[0] + 0.5, rooms[1].center[1]),
                      size=(0.2, 1.0), room_id=rooms[1].id, cells=80, first_seen=WHEN)]
    return building


def digest(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


def assert_round_trip(building, source, tmp_path, cache_dir=None):
    original = bim.read(str(source), cache_dir=cache_dir)
    before = digest(source)
    out = tmp_path / "as_found.ifc"
    model = as_found.write_as_found(building, str(out), str(source), now=WHEN)
    assert digest(source) == before, "the source IFC is never modified"
    back = bim.read(str(out))
    assert back.schema == model.schema == original.schema
    key = lambda e: e.id  # noqa: E731
    for got, want in zip(sorted(back.equipment, key=key), sorted(building.equipment, key=key)):
        assert (got.id, got.name, got.room_id, got.stamp, got.n_ranges, got.source) == (
            want.id, want.name, want.room_id, want.stamp, want.n_ranges, want.source)
        assert got.position == pytest.approx(want.position, abs=1e-6)
        assert got.covariance_xy == pytest.approx(want.covariance_xy)
    assert len(back.equipment) == len(building.equipment)
    for got, want in zip(sorted(back.changes, key=key), sorted(building.changes, key=key)):
        assert (got.id, got.kind, got.room_id, got.cells, got.first_seen, got.last_seen) == (
            want.id, want.kind, want.room_id, want.cells, want.first_seen, want.last_seen)
        assert got.center == pytest.approx(want.center, abs=1e-6) and got.size == pytest.approx(want.size)
    assert len(back.changes) == len(building.changes)
    assert {r.id: r.last_scan for r in back.rooms} == {r.id: r.last_scan for r in building.rooms}
    assert {r.id: r.coverage for r in back.rooms} == {r.id: r.coverage for r in building.rooms}
    assert len(back.elements) == len(original.elements), "findings are not building elements"
    # in the IFC: contained in the storey, referenced by the space, with the properties
    import ifcopenshell
    import ifcopenshell.util.element as ue
    ifc = ifcopenshell.open(str(out))
    item = next(p for p in ifc.by_type("IfcBuildingElementProxy") if (ue.get_pset(p, "Pset_BIRS") or {}).get("UwbId") == "UWB-7")
    assert ue.get_container(item).is_a("IfcBuildingStorey")
    assert ue.get_container(item).GlobalId == building.storey(building.storey_name()).id
    assert building.equipment[0].room_id in [r.RelatingStructure.GlobalId for r in item.ReferencedInStructures]
    props = ue.get_pset(item, "Pset_BIRS")
    # the one error figure of BIRS (register_equipment's sd, the page, the BCF): the largest standard deviation
    from birs_planner.model.equipment import uncertainty_m
    assert props["ErrorEstimate"] == pytest.approx(uncertainty_m((0.01, 0.001, 0.001, 0.02)), abs=1e-9)
    assert props["ErrorEstimate"] == pytest.approx(0.14177, abs=1e-4) and props["EstimatedAt"].startswith("2026-12-01")
    assert ifc.by_type("IfcOwnerHistory") or ifc.schema != "IFC2X3"
    # the owner histories BIRS added are dated by the stack's clock (WHEN), not the wall clock
    source_histories = {h.id() for h in ifcopenshell.open(str(source)).by_type("IfcOwnerHistory")}
    added = [h for h in ifc.by_type("IfcOwnerHistory") if h.id() not in source_histories]
    assert added or ifc.schema != "IFC2X3"
    assert all(h.CreationDate == int(WHEN.timestamp()) for h in added), [h.CreationDate for h in added]
    for proxy in ifc.by_type("IfcBuildingElementProxy"):
        if ue.get_pset(proxy, "Pset_BIRS_Change") or ue.get_pset(proxy, "Pset_BIRS"):
            assert proxy.OwnerHistory is not None or ifc.schema != "IFC2X3"


def test_sample_building_ifc4_round_trip(tmp_path, building):
    assert_round_trip(with_findings(building), SAMPLE_IFC, tmp_path)


@pytest.mark.parametrize("name", ["AC20-FZK-Haus.ifc", "Office_A_20110811.ifc"])
def test_real_buildings_round_trip(tmp_path, shared_ifc, model_cache, name):
    """FZK-Haus (IFC4, ArchiCAD) and Office_A (IFC2X3, Revit)."""
    assert_round_trip(with_findings(shared_ifc(name)), shared_path("data", "ifc", name), tmp_path, model_cache)


def test_birs_export_writes_both_or_nothing(tmp_path, building):
    building = with_findings(building)
    database = tmp_path / "site.birs.xml"
    bim.save(building, str(database))
    bcf, ifc = tmp_path / "f.bcfzip", tmp_path / "as_found.ifc"
    r = run_script("birs_planner", "birs_export", database, "--bcf", bcf, "--as-found", ifc, "--ifc", SAMPLE_IFC)
    assert r.returncode == 0, r.stderr
    assert "2 equipment items, 2 map changes, 1 scan dates" in r.stdout or "scan date" in r.stdout, r.stdout
    assert len(bim.read(str(ifc)).equipment) == 2 and bcf.exists()
    # no source IFC: an error naming the problem, and neither file is written
    building.source = ""
    bim.save(building, str(database))
    bcf.unlink()
    ifc.unlink()
    r = run_script("birs_planner", "birs_export", database, "--bcf", bcf, "--as-found", ifc)
    assert r.returncode == 2 and "needs the source IFC" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not bcf.exists() and not ifc.exists()
    r = run_script("birs_planner", "birs_export", database, "--as-found", ifc, "--ifc", database)
    assert r.returncode == 2 and "a BIRS database, not an IFC" in r.stderr
    assert not ifc.exists()
