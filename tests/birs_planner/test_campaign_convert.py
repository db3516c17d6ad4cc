"""Scan campaigns between the model and birs_msgs/Campaign (ros/convert_campaign.py): the round
trip, -1 for what was not measured, and a clear ValueError naming the field of a bad message."""
import copy
import math

import pytest

from birs_planner.ros.convert import UNMEASURED
from birs_planner.ros.convert_campaign import campaign_from_msg, campaign_to_msg
from test_campaign_store import campaigns_of


@pytest.fixture
def campaigns(sample_building):
    return campaigns_of(sample_building)


def test_a_campaign_comes_back_from_its_message_unchanged(campaigns, sample_building):
    for c in campaigns:
        msg = campaign_to_msg(c, sample_building)
        assert campaign_from_msg(msg) == c
        assert campaign_from_msg(campaign_to_msg(c)) == c  # without a building: no labels, same campaign
    fleet = campaign_to_msg(campaigns[0], sample_building)
    first = campaigns[0].rooms
    assert fleet.rooms[1].predicted == UNMEASURED and first[1].predicted is None
    assert fleet.rooms[0].coverage_before == UNMEASURED and fleet.rooms[0].coverage_after == UNMEASURED
    assert fleet.rooms[2].coverage_after == pytest.approx(first[2].coverage_after)
    assert fleet.rooms[0].room == sample_building.room_by_id(first[0].room_id).label
    assert [(p.x, p.y) for p in fleet.rooms[0].viewpoints] == first[0].viewpoints
    assert fleet.started == "2026-12-01T09:00:00.250000+00:00" and fleet.rooms[0].started == ""


def test_zero_is_measured_and_not_confused_with_unmeasured(campaigns):
    c = campaigns[1]
    c.rooms[1].coverage_before, c.rooms[1].coverage_after, c.rooms[1].predicted = 0.0, 0.0, 0.0
    msg = campaign_to_msg(c)
    assert msg.rooms[1].coverage_before == 0.0
    back = campaign_from_msg(msg).rooms[1]
    assert (back.coverage_before, back.coverage_after, back.predicted) == (0.0, 0.0, 0.0)


def bad(campaign, change):
    msg = campaign_to_msg(campaign)
    change(msg)
    return msg


@pytest.mark.parametrize("change, field", [
    (lambda m: setattr(m, "state", "finished"), "state"),
    (lambda m: setattr(m, "id", "two words"), "id"),
    (lambda m: setattr(m, "coverage_target", 1.5), "coverage_target"),
    (lambda m: setattr(m, "max_duration", math.inf), "max_duration"),
    (lambda m: setattr(m, "older_than_days", -1.0), "older_than_days"),
    (lambda m: setattr(m.rooms[0], "outcome", "lost"), "outcome"),
    (lambda m: setattr(m.rooms[0], "coverage_after", 1.2), "coverage_after"),
    (lambda m: setattr(m.rooms[0], "coverage_before", 7.0), "coverage_before"),
    (lambda m: setattr(m.rooms[0], "predicted", 1.01), "predicted"),
    (lambda m: setattr(m.rooms[0].viewpoints[0], "x", math.nan), "viewpoints"),
    (lambda m: setattr(m.rooms[0].viewpoints[0], "y", -math.inf), "viewpoints"),
    (lambda m: setattr(m.rooms[0], "distance_m", -2.0), "distance_m"),
    (lambda m: setattr(m.rooms[0], "robot", "2nd robot"), "robot"),
    (lambda m: setattr(m, "robots", ["jackal1", "jackal-2"]), "robot"),
    (lambda m: setattr(m.rooms[0], "started", "yesterday"), "started"),
])
def test_a_bad_message_is_refused_naming_the_field(campaigns, change, field):
    c = copy.deepcopy(campaigns[0])
    c.rooms[0].viewpoints = [(1.0, 2.0)]
    with pytest.raises(ValueError, match=field):
        campaign_from_msg(bad(c, change))

