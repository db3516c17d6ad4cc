"""birs_planner.reporting.export: the export service's directories and its all-or-nothing rule."""
import datetime as dt
import os

import pytest

from birs_planner import bim

from birs_planner.reporting import export
from conftest import SAMPLE_IFC

NOW = dt.datetime(2026, 12, 1, 10, 30, 5, tzinfo=dt.timezone.utc)


@pytest.mark.parametrize("name", ["../escape", "/tmp/x", ".hidden", "a/b", "", "x" * 65, "bad name"])
def test_export_names_stay_one_directory_under_the_root(tmp_path, name):
    if name == "":
        assert export.export_directory(str(tmp_path), "", NOW) == str(tmp_path / "20261201-103005")
        return
    with pytest.raises(ValueError, match="export name"):
        export.export_directory(str(tmp_path), name, NOW)


def test_export_to_directory_with_and_without_a_source_ifc(tmp_path, building):
    building.source = str(SAMPLE_IFC)
    building.equipment = [bim.Equipment(id="T1", position=(building.rooms[0].center + (1.0,)))]
    directory, files, lines = export.export_to_directory(building, str(tmp_path), "m1", "2.1", now=NOW)
    assert sorted(os.path.basename(f) for f in files) == sorted([export.AS_FOUND_FILE, export.BCF_FILE,
                                                                 *export.REPORT_FILES])
    assert all(os.path.isfile(f) for f in files) and len(lines) == 3
    assert [q.id for q in bim.read(os.path.join(directory, export.AS_FOUND_FILE)).equipment] == ["T1"]
    # every date written is the stack's clock (NOW), also the owner histories ifcopenshell adds
    import ifcopenshell
    model = ifcopenshell.open(os.path.join(directory, export.AS_FOUND_FILE))
    original = {h.CreationDate for h in ifcopenshell.open(str(SAMPLE_IFC)).by_type("IfcOwnerHistory")}
    added = [h for h in model.by_type("IfcOwnerHistory") if h.CreationDate not in original]
    assert added or model.schema != "IFC2X3"
    assert {h.CreationDate for h in added} <= {int(NOW.timestamp())}, [h.CreationDate for h in added]
    import json
    with open(os.path.join(directory, "report.json")) as f:
        assert json.load(f)["generated"].startswith("2026-12-01T10:30:05")
    # a database not made from an IFC: the BCF only, and the reply says why
    building.source = ""
    directory, files, lines = export.export_to_directory(building, str(tmp_path), "m2", "3.0", now=NOW)
    assert [os.path.basename(f) for f in files] == [export.BCF_FILE, *export.REPORT_FILES]
    assert "no as-found IFC" in lines[-1] and "names none" in lines[-1]
    # a bad version is refused before the directory is made
    with pytest.raises(ValueError, match="BCF version"):
        export.export_to_directory(building, str(tmp_path), "m3", "4.0", now=NOW)
    assert sorted(os.listdir(tmp_path)) == ["m1", "m2"]
