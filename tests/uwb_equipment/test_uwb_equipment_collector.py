"""The locator node's helpers: per-anchor range collection, anchor heights, RViz markers."""
import math

import numpy as np
import pytest

from uwb_equipment.anchors import AnchorTable, load_anchor_file
from uwb_equipment.collector import CollectorParams, RangeCollector

ANCHOR = (3.52, -2.72, 1.86)
TAG_Z = 0.78


def winding(n):
    s = np.linspace(0.0, 1.0, n)
    return np.column_stack([0.5 + 4.5 * s, 1.2 * np.sin(3.0 * np.pi * s)])


def true_range(x, y, anchor=ANCHOR):
    return math.dist((x, y, TAG_Z), anchor)


def test_an_anchor_is_ready_after_min_positions_spread_positions_and_is_located():
    collector = RangeCollector(CollectorParams(min_positions=70))
    rng = np.random.default_rng(3)
    for k, (x, y) in enumerate(winding(900)):  # ~3 cm apart: most samples are too close
        collector.add("id38", x, y, TAG_Z, true_range(x, y) + rng.normal(0.0, 0.05))
        if collector.ready("id38"):
            break
    assert collector.count("id38") == 70 and 200 < k < 900
    fit = collector.solve("id38", ANCHOR[2])
    assert fit.n == 70 and math.dist(fit.xy, ANCHOR[:2]) < 0.05
    collector.clear("id38")
    assert collector.count("id38") == 0 and "0 of 70 positions" in collector.problem("id38")


def test_positions_closer_than_min_spacing_are_not_kept_per_anchor():
    collector = RangeCollector()
    assert collector.add("a", 1.0, 1.0, TAG_Z, 2.0)
    assert not collector.add("a", 1.05, 1.05, TAG_Z, 2.0)  # 7 cm from the first
    assert collector.add("b", 1.05, 1.05, TAG_Z, 2.0)  # each anchor has its own positions
    assert collector.add("a", 1.1, 1.0, TAG_Z, 2.0)
    assert (collector.count("a"), collector.count("b")) == (2, 1)
    assert collector.anchors() == ["a", "b"]


def test_a_straight_drive_is_never_ready_and_says_why():
    collector = RangeCollector(CollectorParams(min_positions=20))
    for x in np.arange(0.0, 5.0, 0.1):
        collector.add("a", x, 0.0, TAG_Z, true_range(x, 0.0))
    assert collector.count("a") >= 20 and not collector.ready("a")
    assert "colinear" in collector.problem("a")
    with pytest.raises(ValueError, match="colinear"):
        collector.solve("a", ANCHOR[2])


def test_max_positions_drops_the_oldest_and_frees_their_place():
    collector = RangeCollector(CollectorParams(min_positions=4, max_positions=5))
    for x in range(7):
        collector.add("a", float(x), 0.0, TAG_Z, 1.0)
    assert collector.count("a") == 5
    assert collector.add("a", 0.0, 0.0, TAG_Z, 1.0)  # position 0 was dropped, so it is new again


def test_solve_uses_count_positions_spread_over_the_path():
    collector = RangeCollector(CollectorParams(min_positions=10))
    for x, y in winding(400):
        collector.add("a", x, y, TAG_Z, true_range(x, y))
    assert collector.count("a") > 70
    fit = collector.solve("a", ANCHOR[2], count=12)
    assert fit.n == 12 and math.dist(fit.xy, ANCHOR[:2]) < 1e-3
    assert collector.ready("a", min_positions=70) and not collector.ready("a", min_positions=500)


@pytest.mark.parametrize("args, message", [
    (("", 0.0, 0.0, TAG_Z, 1.0), "empty anchor id"),
    (("a", 0.0, 0.0, TAG_Z, float("nan")), "anchor a: non-finite sample"),
    (("a", float("inf"), 0.0, TAG_Z, 1.0), "anchor a: non-finite sample"),
    (("a", 0.0, 0.0, TAG_Z, -1.0), "anchor a: negative range -1.0"),
])
def test_bad_samples_raise_a_specific_value_error(args, message):
    with pytest.raises(ValueError) as info:
        RangeCollector().add(*args)
    assert message in str(info.value)


def test_collector_parameters_are_checked():
    with pytest.raises(ValueError, match="min_positions must be at least 4"):
        RangeCollector(CollectorParams(min_positions=3))
    with pytest.raises(ValueError, match="max_positions .* must be at least min_positions"):
        RangeCollector(CollectorParams(min_positions=70, max_positions=10))
    with pytest.raises(ValueError, match="no ranges collected"):
        RangeCollector().solve("nobody", 1.8)


# -- anchor heights ----------------------------------------------------------------------------------
SIM_ANCHORS = """\
anchors:
  - {id: A1, name: "Fire extinguisher W", x: 2.0, y: 25.0, z: 1.5}
  - {id: A2, x: 4.2, y: 10.0, z: 1.2}
"""


def test_anchor_file_in_the_simulators_format_gives_names_and_heights_only(tmp_path):
    path = tmp_path / "anchors.yaml"
    path.write_text(SIM_ANCHORS)
    anchors = load_anchor_file(str(path))
    assert set(anchors) == {"A1", "A2"}
    assert anchors["A1"].name == "Fire extinguisher W" and anchors["A1"].z == 1.5
    assert not hasattr(anchors["A1"], "x")  # the ground truth never reaches the solver
    table = AnchorTable.from_params(anchor_heights={"A2": 1.3, "B7": 2.0}, anchors=str(path), default_z=1.75)
    assert table.height("A1") == (1.5, True)
    assert table.height("A2") == (1.3, True)  # anchor_heights wins over the file
    assert table.height("Z9") == (1.75, False)
    assert table.name("A1") == "Fire extinguisher W" and table.name("A2") == "A2"


def test_anchor_list_given_as_a_parameter_and_no_default_height():
    table = AnchorTable.from_params(anchors=[{"id": 34, "name": "pump", "x": 0, "y": 0, "z": 1.66}])
    assert table.height("34") == (1.66, True)
    with pytest.raises(KeyError, match="no height configured for anchor id36"):
        table.height("id36")


@pytest.mark.parametrize("text, message", [
    ("anchors: [{id: A1, x: 1, y: 2}]", "anchor 0 must be a mapping with at least 'id' and 'z'"),
    ("anchors: [{id: A1, z: high}]", "anchor A1: height must be a number of metres"),
    ("anchors: {A1: 1.5}", "expected a list of anchors"),
    ("anchors: [{id: A1, z: 1.5", "not valid YAML"),
])
def test_bad_anchor_files_name_the_file_and_the_problem(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ValueError) as info:
        AnchorTable.from_params(anchors=str(path))
    assert message in str(info.value) and str(path) in str(info.value)


def test_missing_anchor_file_and_bad_heights():
    with pytest.raises(ValueError, match="cannot read anchor file"):
        load_anchor_file("/nonexistent/anchors.yaml")
    with pytest.raises(ValueError, match=r"anchor_heights\[A1\]: height must be finite"):
        AnchorTable.from_params(anchor_heights={"A1": float("nan")})


# -- markers -----------------------------------------------------------------------------------------
def test_markers_sphere_label_and_covariance_ellipse():
    from birs_msgs.msg import Equipment
    from visualization_msgs.msg import Marker
    from uwb_equipment.markers import covariance_ellipse, equipment_markers

    outline = covariance_ellipse([[0.04, 0.0], [0.0, 0.01]], n_sigma=2.0)
    np.testing.assert_allclose(np.abs(outline).max(axis=0), [0.4, 0.2], atol=1e-3)
    rotated = covariance_ellipse([[0.025, 0.015], [0.015, 0.025]], n_sigma=1.0)  # axes along the diagonals
    radii = np.hypot(rotated[:, 0], rotated[:, 1])
    assert math.isclose(radii.max(), 0.2, rel_tol=1e-3) and math.isclose(radii.min(), 0.1, rel_tol=1e-2)

    items = [Equipment(id="id40", name="pump", n_ranges=70, covariance_xy=[0.04, 0.0, 0.0, 0.01]),
             Equipment(id="id34", n_ranges=70, covariance_xy=[0.01, 0.0, 0.0, 0.01])]
    items[0].position.x, items[0].position.y, items[0].position.z = 4.4, 2.65, 1.87
    markers = equipment_markers(items, "map").markers
    assert [(m.ns, m.id) for m in markers] == [
        ("equipment", 0), ("equipment_labels", 0), ("equipment_covariance", 0),
        ("equipment", 1), ("equipment_labels", 1), ("equipment_covariance", 1)]
    sphere, label, ellipse = markers[3:]
    assert sphere.type == Marker.SPHERE and (sphere.pose.position.x, sphere.pose.position.y) == (4.4, 2.65)
    assert label.text.startswith("pump (70 ranges, sd 0.20/0.10 m)")
    assert ellipse.type == Marker.LINE_STRIP and math.isclose(max(p.x for p in ellipse.points), 0.4, rel_tol=1e-3)
    assert all(m.header.frame_id == "map" for m in markers)
