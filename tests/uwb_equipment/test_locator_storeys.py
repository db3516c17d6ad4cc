"""The locator on a building of several storeys (uwb_equipment.anchors, uwb_equipment.locating):
anchors name their storey (none: the start storey), only the active storey's anchors are
located, a storey change drops the ranges collected, and an estimate is registered and shown
only while the stack is on its storey."""
import types

import numpy as np
import pytest

from uwb_equipment.anchors import AnchorInfo, AnchorTable, parse_anchor_list
from uwb_equipment.collector import CollectorParams, RangeCollector
from uwb_equipment.locating import Locating, anchor_table
from locator_log import Log

ANCHORS = [{"id": "A1", "name": "Fire extinguisher W", "x": 2.0, "y": 25.0, "z": 1.5},  # no storey: the start one
           {"id": "B1", "name": "Pump upstairs", "x": 3.0, "y": 2.0, "z": 1.8, "storey": "Niveau 1"},
           {"id": "C0", "x": 3.0, "y": 2.0, "z": 1.8, "storey": "Niveau 0"}]


def make_locating(anchors=ANCHORS, default_z=1.75):
    log, published, registered = Log(), [], []

    def make_item(anchor_id, anchor_z, estimate):
        return types.SimpleNamespace(id=anchor_id, quality="good", covariance_xy=estimate.fit.covariance_xy,
                                     room_id="", xy=estimate.fit.xy)

    def register(item):
        registered.append(item.id)
        return True, "R", "stored"

    loc = Locating(RangeCollector(CollectorParams(min_positions=20)), AnchorTable(parse_anchor_list(anchors), default_z),
                   make_item, lambda new, old: (True, "better"), lambda item, located: published.append(
                       (item.id, sorted(i.id for i in located))), register, log, now=lambda: 100.0)
    return loc, log, published, registered


def feed(loc, anchor_id, z=1.8, n=20):
    """``n`` well-spread ranges of ``anchor_id`` at (3, 2, z), through check_range as the node does."""
    for k in range(n):
        x, y = 0.5 + (k % 5) * 1.2, 0.5 + (k // 5) * 1.2
        checked = loc.check_range(anchor_id, float(np.linalg.norm([x - 3.0, y - 2.0, 0.3 - z])))
        if checked is not None:
            loc.add_sample(*checked, x, y, 0.3, float(np.linalg.norm([x - 3.0, y - 2.0, 0.3 - z])), "")


def test_anchor_entries_name_their_storey_or_are_on_the_start_storey():
    anchors = parse_anchor_list(ANCHORS)
    assert anchors["A1"] == AnchorInfo("A1", "Fire extinguisher W", 1.5, "")
    assert anchors["B1"].storey == "Niveau 1" and anchors["C0"].storey == "Niveau 0"
    with pytest.raises(ValueError, match=r"anchors: anchor A1 is listed on storeys \(start\) and Niveau 1: an id "
                                         "names one anchor of the building"):
        parse_anchor_list(ANCHORS + [{"id": "A1", "z": 1.0, "storey": "Niveau 1"}])
    with pytest.raises(ValueError, match="anchor B2: storey must be a storey name, got 1"):
        parse_anchor_list([{"id": "B2", "z": 1.0, "storey": 1}])
    # a height set by ~anchor_heights keeps the file's storey; an anchor of heights alone is where it is heard
    table = anchor_table(ANCHORS, {"B1": 2.0, "H9": 1.0}, 1.75, Log())
    assert table.anchors["B1"] == AnchorInfo("B1", "Pump upstairs", 2.0, "Niveau 1")
    assert table.anchors["H9"].storey is None


@pytest.mark.parametrize("anchor_id, storey, start, expected", [
    ("A1", None, None, True),              # no storey known yet: the stack is on its start storey
    ("B1", None, None, False),             # ... which a named storey may not be: it waits to be told
    ("A1", "Niveau 0", "Niveau 0", True),
    ("A1", "Niveau 1", "Niveau 0", False),  # upstairs now: the start storey's anchors are below
    ("B1", "Niveau 1", "Niveau 0", True),
    ("C0", "Niveau 1", "Niveau 0", False),
    ("Z9", "Niveau 1", "Niveau 0", True),   # not configured: on the storey it is heard on
])
def test_which_anchors_count_on_a_storey(anchor_id, storey, start, expected):
    table = AnchorTable(parse_anchor_list(ANCHORS), 1.75)
    assert table.on_storey(anchor_id, storey, start) is expected


def test_only_the_active_storeys_anchors_are_located_and_a_switch_drops_the_ranges_collected():
    loc, log, published, _ = make_locating()
    assert loc.follow_storey("Niveau 0")
    assert not loc.follow_storey("Niveau 0") and not loc.follow_storey("")  # no change; a map of no storey
    assert loc.start_storey == "Niveau 0"
    feed(loc, "B1")  # heard through the ceiling: ignored
    assert loc.collector.count("B1") == 0 and "B1" not in loc.located
    assert log.texts("warn") == ["anchor B1 is on storey Niveau 1, the stack on Niveau 0: its ranges are ignored"]
    feed(loc, "C0", n=10)
    assert loc.collector.count("C0") == 10
    assert loc.follow_storey("Niveau 1")
    assert loc.collector.anchors() == [] or loc.collector.count("C0") == 0  # positions of the storey left
    assert log.texts("info")[-1] == "locating on storey Niveau 1 (was Niveau 0); 10 range(s) of the storey left dropped"
    feed(loc, "C0", n=10)
    assert loc.collector.count("C0") == 0
    feed(loc, "B1")
    assert "B1" in loc.located and published[-1] == ("B1", ["B1"])


def test_an_estimate_is_registered_and_shown_only_while_the_stack_is_on_its_storey():
    loc, log, published, registered = make_locating()
    loc.follow_storey("Niveau 0")
    feed(loc, "C0")
    assert [i.id for i in loc.located_here()] == ["C0"]
    loc.follow_storey("Niveau 1")  # before the registration timer ran
    assert log.texts("info")[-1].endswith("; C0 registered when back on their storey")
    loc.register_pending()
    assert registered == [] and "C0" in loc.pending  # upstairs the planner would give it a room of Niveau 1
    assert loc.located_here() == []
    feed(loc, "B1")
    assert published[-1] == ("B1", ["B1"])  # the markers of this storey only
    loc.register_pending()
    assert registered == ["B1"]
    loc.follow_storey("Niveau 0")
    loc.register_pending()
    assert registered == ["B1", "C0"] and not loc.pending
    assert [i.id for i in loc.located_here()] == ["C0"]


def test_before_any_storey_is_known_the_start_storeys_anchors_are_located_and_registered_on_it():
    loc, _, _, registered = make_locating(anchors=[{"id": "A1", "z": 1.8}])
    feed(loc, "A1")  # no /semantic_map yet: on the start storey
    assert "A1" in loc.located and loc.pending["A1"][2] is None
    loc.follow_storey("Niveau 1", start_storey="Niveau 0")  # a respawned locator, the stack upstairs
    loc.register_pending()
    assert registered == [] and loc.located_here() == []
    loc.follow_storey("Niveau 0")
    loc.register_pending()
    assert registered == ["A1"]
