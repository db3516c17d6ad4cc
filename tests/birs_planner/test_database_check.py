"""The scenario's final-database check (tools/scenario.py check_database) catches what the demo
once wrote: a position 1.94 m off, an item in the wrong room, a 1970 date, another storey touched."""
import copy
import dataclasses
import datetime as dt
import os
import sys

import pytest

from birs_planner import bim

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
from scenario import check_database  # noqa: E402

UTC = dt.timezone.utc
SPAN = (dt.datetime(2026, 12, 1, tzinfo=UTC), dt.datetime(2026, 12, 1, 0, 10, tzinfo=UTC))
ANCHORS = {"id34": {"x": 59.0, "y": 6.5, "name": "Generator"}}


def write(building, tmp_path, **generator):
    after = copy.deepcopy(building)
    fields = dict(id="id34", name="Generator", position=(58.976, 6.534, 1.0), covariance_xy=(0.001, 0, 0, 0.001),
                  n_ranges=70, source="uwb", stamp=dt.datetime(2026, 12, 1, 0, 3, 56, tzinfo=UTC))
    fields.update(generator)
    item = bim.Equipment(**fields)
    room = after.room_at(item.position[0], item.position[1], after.storey_name())
    item.room_id = room.id if room else ""
    after.equipment = [item]
    path = str(tmp_path / "after.birs.xml")
    bim.save(after, path)
    return path, after


def test_a_right_database_passes(building, tmp_path):
    path, _ = write(building, tmp_path)
    items, problems = check_database(path, building, ANCHORS, SPAN, {"id34": (58.976, 6.534)})
    assert problems == []
    assert items[0]["quality"] == "good" and items[0]["in_database"] == "the survey's estimate"


def test_the_demos_generator_is_caught(building, tmp_path):
    path, _ = write(building, tmp_path, position=(59.099, 4.559, 1.0), covariance_xy=(0.0025, 0, 0, 0.53), n_ranges=120)
    items, problems = check_database(path, building, ANCHORS, SPAN, {"id34": (58.976, 6.534)})
    assert any("1.94 m from the truth" in p for p in problems), problems
    assert items[0]["quality"] == "poor" and items[0]["in_database"] == "another estimate"


def test_a_1970_date_and_a_missing_item_are_caught(building, tmp_path):
    path, _ = write(building, tmp_path, stamp=dt.datetime(1970, 1, 1, 0, 3, 56, tzinfo=UTC))
    _, problems = check_database(path, building, {**ANCHORS, "id36": {"x": 61.5, "y": 22.0}}, SPAN)
    assert any("equipment id34 stamp is 1970" in p for p in problems), problems
    assert "id36: not in the database" in problems


def test_a_room_of_another_storey_touched_is_caught(building, tmp_path):
    other = dataclasses.replace(building.rooms[0], id="up1", name="UP 1", storey="Level 2")
    building.storeys = list(building.storeys) + [dataclasses.replace(building.storeys[0], name="Level 2", id="lvl2")]
    building.rooms.append(other)
    path, after = write(building, tmp_path)
    after.room_by_id("up1").last_scan = dt.datetime(2026, 12, 1, 0, 5, tzinfo=UTC)
    bim.save(after, path)
    _, problems = check_database(path, building, ANCHORS, SPAN, storey=building.storey_name())
    label, active = after.room_by_id("up1").label, building.storey_name()
    assert problems == [f"room {label} of storey Level 2 (not the active {active}) was changed"]
