"""BCF export of the robot's findings (issue 20): read back with IfcOpenShell's BCF library,
valid against buildingSMART's schemas, stable GUIDs, viewpoints on the findings."""
import datetime as dt
import os
import zipfile

import numpy as np
import pytest

from birs_planner import bim

from birs_planner.reporting import bcf_export
from birs_planner.model.equipment import describe
from conftest import run_script, shared_path

SEEN = dt.datetime(2026, 12, 1, 10, 30, tzinfo=dt.timezone.utc)
#: which schema each file of a BCF package follows
SCHEMAS = (("markup.bcf", "markup.xsd"), (".bcfv", "visinfo.xsd"), ("project.bcfp", "project.xsd"),
           ("bcf.version", "version.xsd"), ("extensions.xml", "extensions.xsd"))


def a_wall(building):
    storey = building.storey_name()
    walls = [e for e in building.elements_on(storey) if e.category == "wall" and e.mesh is not None]
    return max(walls, key=lambda e: np.ptp(e.mesh.vertices[:, 0]) * np.ptp(e.mesh.vertices[:, 1]) or
               max(np.ptp(e.mesh.vertices[:, 0]), np.ptp(e.mesh.vertices[:, 1])))


@pytest.fixture
def found(building):
    """The sample building with a new obstacle, a missing wall piece and two located items."""
    corridor, east = building.room("CORRIDOR OUEST"), building.room("CORRIDOR EST")
    wall = a_wall(building)
    lo, hi = wall.mesh.vertices[:, :2].min(axis=0), wall.mesh.vertices[:, :2].max(axis=0)
    mid = (lo + hi) / 2
    building.changes = [
        bim.MapChange(id="C1", kind="new_obstacle", center=(corridor.center[0] + 0.5, corridor.center[1]),
                      size=(1.2, 0.8), room_id=corridor.id, cells=384, first_seen=SEEN, last_seen=SEEN),
        bim.MapChange(id="C2", kind="missing_element", center=tuple(mid), size=(min(hi[0] - lo[0], 1.0) + 0.01,
                                                                                min(hi[1] - lo[1], 1.0) + 0.01),
                      cells=80, first_seen=SEEN)]
    building.equipment = [
        bim.Equipment(id="UWB-7", name="generator", position=(east.center[0], east.center[1] + 1.0, 1.2),
                      room_id=east.id, covariance_xy=(0.01, 0.0, 0.0, 0.02), n_ranges=90, source="uwb", stamp=SEEN),
        bim.Equipment(id="UWB-8", name="laser level", position=(east.center[0] - 2.0, east.center[1], 0.5),
                      source="manual")]
    return building, wall


def load(path):
    from bcf.bcfxml import load as load_bcf
    return load_bcf(path)


def camera_of(viewpoint):
    return viewpoint.visualization_info.orthogonal_camera


@pytest.mark.parametrize("version", bcf_export.BCF_VERSIONS)
def test_bcf_reads_back_one_topic_per_finding_with_viewpoint_and_snapshot(tmp_path, found, version):
    building, wall = found
    path = tmp_path / "findings.bcfzip"
    count = bcf_export.write_bcf(building, str(path), version)
    expected = {f.key: f for f in bcf_export.findings(building)}
    assert count == len(expected) == 4
    with load(path) as bcf:
        assert bcf.version.version_id == version
        topics = bcf.topics
        assert len(topics) == 4 and len(set(topics)) == 4
        by_title = {h.topic.title: h for h in topics.values()}
        for finding in expected.values():
            handler = by_title[finding.title]
            topic = handler.topic
            assert topic.guid == bcf_export.finding_guid(building, finding)
            assert topic.topic_type and topic.topic_status == "Open" and topic.creation_author
            assert finding.description == topic.description
            (viewpoint,) = handler.viewpoints.values()
            camera = camera_of(viewpoint)
            assert abs(camera.camera_view_point.x - finding.center[0]) <= 0.1
            assert abs(camera.camera_view_point.y - finding.center[1]) <= 0.1
            assert (camera.camera_direction.x, camera.camera_direction.y, camera.camera_direction.z) == (0, 0, -1)
            assert viewpoint.snapshot[:8] == b"\x89PNG\r\n\x1a\n"
            selected = viewpoint.get_selected_guids()
            assert finding.space_guid in selected or not finding.space_guid
        # the room and the wall the scans saw through are the missing element's components
        missing = by_title[expected["change/C2"].title]
        assert expected["change/C2"].space_guid, "a wall lies between rooms: the nearest one is named"
        assert wall.id in next(iter(missing.viewpoints.values())).get_selected_guids()
        assert "IfcWall" in missing.topic.description or wall.ifc_class in missing.topic.description
        obstacle = by_title[expected["change/C1"].title].topic
        assert "CORRIDOR OUEST" in obstacle.title and "1.20 m x 0.80 m" in obstacle.description
        assert obstacle.creation_date.to_datetime() == SEEN
        item = by_title[expected["equipment/UWB-7"].title].topic
        # sqrt(0.02): the largest standard deviation, the figure register_equipment answers (equipment.describe)
        assert "CORRIDOR EST" in item.title
        assert "uncertainty 0.14 m (largest standard deviation, 1 sigma)" in item.description
        assert "sd 0.141 m" in describe(building.equipment[0])


@pytest.mark.parametrize("version", bcf_export.BCF_VERSIONS)
def test_every_xml_file_validates_against_buildingsmarts_schema(tmp_path, found, version):
    from lxml import etree
    schemas = shared_path("data", "bcf", version)
    path = tmp_path / "findings.bcfzip"
    bcf_export.write_bcf(found[0], str(path), version)
    checked = 0
    with zipfile.ZipFile(path) as z:
        for name in z.namelist():
            if name.endswith("/") or name.endswith(".png"):
                continue
            xsd = next(x for suffix, x in SCHEMAS if name.endswith(suffix))
            schema = etree.XMLSchema(etree.parse(str(schemas / xsd)))
            assert schema.validate(etree.fromstring(z.read(name))), f"{name}: {schema.error_log.last_error}"
            checked += 1
    assert checked == 2 + 2 * 4 + (1 if version == "3.0" else 0)  # project, version, (extensions), 4 x 2


def test_guids_are_stable_across_exports_and_follow_the_finding(tmp_path, found):
    building, _ = found
    first, second = tmp_path / "a.bcfzip", tmp_path / "b.bcfzip"
    bcf_export.write_bcf(building, str(first))
    bcf_export.write_bcf(building, str(second))
    with load(first) as a, load(second) as b:
        assert sorted(a.topics) == sorted(b.topics)
        assert a.project.project_id == b.project.project_id
        views = lambda bcf: sorted(v for h in bcf.topics.values() for v in h.viewpoints)  # noqa: E731
        assert views(a) == views(b)
    # a moved item is the same topic (its GUID comes from its tag), a new change is a new one
    building.equipment[0].position = (1.0, 2.0, 0.0)
    building.changes.append(bim.MapChange(id="C3", kind="new_obstacle", center=(5.0, 5.0), size=(0.5, 0.5)))
    bcf_export.write_bcf(building, str(second))
    with load(first) as a, load(second) as b:
        assert set(a.topics) < set(b.topics) and len(b.topics) == 5


def test_a_building_without_findings_gives_a_valid_empty_bcf(tmp_path, building):
    building.changes, building.equipment = [], []
    path = tmp_path / "none.bcfzip"
    assert bcf_export.write_bcf(building, str(path)) == 0
    with load(path) as bcf:
        assert bcf.topics == {}


def test_snapshot_marks_the_finding_in_red_at_the_centre(found):
    building, _ = found
    from PIL import Image
    import io
    finding = next(f for f in bcf_export.findings(building) if f.key == "change/C1")
    picture = np.asarray(Image.open(io.BytesIO(bcf_export.Snapshots(building).png(finding))).convert("RGB"))
    size = picture.shape[0]
    assert picture.shape == (size, size, 3) and size >= 400
    red = np.all(picture == (220, 20, 20), axis=2)
    rows, cols = np.nonzero(red)
    # the box is 1.2 m x 0.8 m around the centre: wider than tall, centred
    assert abs((cols.min() + cols.max()) / 2 - size / 2) < 3 and abs((rows.min() + rows.max()) / 2 - size / 2) < 3
    assert (cols.max() - cols.min()) / (rows.max() - rows.min()) == pytest.approx(1.5, rel=0.1)


def test_birs_export_cli(tmp_path, found):
    building, _ = found
    database = tmp_path / "site.birs.xml"
    bim.save(building, str(database))
    out = tmp_path / "findings.bcfzip"
    r = run_script("birs_planner", "birs_export", database, "--bcf", out, "--bcf-version", "3.0")
    assert r.returncode == 0, r.stderr
    assert "4 topics" in r.stdout and "1 missing element" in r.stdout and "2 equipment" in r.stdout
    with load(out) as bcf:
        assert bcf.version.version_id == "3.0" and len(bcf.topics) == 4
    assert run_script("birs_planner", "birs_export", "--help").returncode == 0


@pytest.mark.parametrize("case, message", [
    ("empty", "empty file"),
    ("nothing", "nothing to export"),
    ("no_dir", "does not exist"),
    ("is_dir", "is a directory"),
])
def test_birs_export_bad_input_is_one_line_and_writes_nothing(tmp_path, found, case, message):
    database = tmp_path / "site.birs.xml"
    bim.save(found[0], str(database))
    out = tmp_path / "findings.bcfzip"
    args = [database, "--bcf", out]
    if case == "empty":
        database.write_bytes(b"")
    elif case == "nothing":
        args = [database]
    elif case == "no_dir":
        args = [database, "--bcf", tmp_path / "missing" / "f.bcfzip"]
    else:
        args = [database, "--bcf", tmp_path]
    r = run_script("birs_planner", "birs_export", *args)
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not out.exists() and not list(tmp_path.glob("*.tmp"))
    assert sorted(os.listdir(tmp_path)) == ["site.birs.xml"]
