"""Scan campaigns in the BIRS XML database (bim/xml.py, birs.xsd) and in the planner
server's store (BuildingStore.record_campaign)."""
import copy
import datetime as dt

import pytest

from birs_planner import bim
from birs_planner.model.building import BuildingError
from birs_planner.model.campaign import (ACTIVE, CANCELLED, DONE, NOT_REACHED, PENDING, ROOM_OUTCOMES, SKIPPED_CLOSED,
                                         SKIPPED_HAZARD, SKIPPED_UNREACHABLE, TIMED_OUT, Campaign, CampaignRoom)
from birs_planner.planning.store import BuildingStore
from conftest import SAMPLE_NOW

T0 = dt.datetime(2026, 12, 1, 9, 0, 0, 250000, tzinfo=dt.timezone.utc)


def at(seconds):
    return T0 + dt.timedelta(seconds=seconds)


def campaigns_of(building):
    """Two campaigns: one per outcome kind over the rooms (viewpoints, measured and unmeasured
    coverages, a fleet's robots), and a lone robot's still running."""
    ids = [r.id for r in building.rooms]
    rooms = []
    for k, outcome in enumerate(ROOM_OUTCOMES):
        finished = outcome not in (PENDING, ACTIVE)
        rooms.append(CampaignRoom(
            ids[k], robot="jackal1" if k % 2 else "jackal_2", outcome=outcome,
            reason=f"why {outcome} <&> \"quoted\"" if k % 3 else "",
            viewpoints=[(1.25 * k, -0.1 * k), (0.1 + k, 1.0 / 3.0)] if k % 2 == 0 else [],
            predicted=None if k == 1 else 0.1 * k, viewpoints_driven=k % 3,
            coverage_before=None if k in (0, 4) else 0.05 * k, coverage_after=0.1 * k if finished else None,
            distance_m=0.0 if k == 0 else 3.3 * k, started=at(60 * k) if outcome != PENDING else None,
            ended=at(60 * k + 30) if finished else None))
    fleet = Campaign(id="campaign-20261201-090000", storey="Niveau 0", state="aborted",
                     message="campaign aborted: 1 of 9 room(s) done", older_than_days=14.5, coverage_target=0.75,
                     confirm_hazard=True, return_to_start=True, max_duration=1800.0, robots=["jackal1", "jackal_2"],
                     started=at(0), ended=at(900), report="/tmp/birs/reports/c1", rooms=rooms)
    lone = Campaign(id="campaign-20261202-080000", storey="Niveau 0", started=at(86400), rooms=[
        CampaignRoom(ids[-1], reason="never scanned", viewpoints=[(2.0, 15.0)], predicted=0.9),
        CampaignRoom(ids[-2], outcome=DONE, coverage_before=0.0, coverage_after=1.0, viewpoints_driven=1,
                     started=at(86401), ended=at(86460))])
    return [fleet, lone]


# -- the XML database --------------------------------------------------------------------------------
def test_campaigns_survive_a_write_and_read_unchanged(building, tmp_path):
    building.campaigns = campaigns_of(building)
    assert {r.outcome for r in building.campaigns[0].rooms} == set(ROOM_OUTCOMES)
    path = tmp_path / "b.birs.xml"
    bim.save(building, str(path))
    back = bim.read(str(path))
    assert back.campaigns == building.campaigns
    assert back == building
    assert back.campaigns[0].rooms[1].predicted is None and back.campaigns[0].rooms[0].coverage_before is None
    assert back.campaigns[1].rooms[0].robot == "" and back.campaigns[1].robots == []
    assert back.campaigns[0].started.tzinfo is not None


def test_a_database_without_campaigns_has_no_campaigns_element_and_reads_as_none(building, tmp_path):
    path = tmp_path / "b.birs.xml"
    bim.save(building, str(path))
    assert b"<campaigns" not in path.read_bytes()
    assert bim.read(str(path)).campaigns == []


def test_the_schema_refuses_an_unknown_room_outcome(building, tmp_path):
    building.campaigns = campaigns_of(building)
    building.campaigns[1].rooms[0].outcome = "lost"
    with pytest.raises(BuildingError, match="refusing to write"):
        bim.save(building, str(tmp_path / "never.birs.xml"))
    assert not (tmp_path / "never.birs.xml").exists()
    building.campaigns[1].rooms[0].outcome = SKIPPED_HAZARD
    path = tmp_path / "b.birs.xml"
    bim.save(building, str(path))
    path.write_bytes(path.read_bytes().replace(b'outcome="skipped: hazard"', b'outcome="skipped: bored"'))
    with pytest.raises(BuildingError, match="outcome") as err:
        bim.read(str(path))
    assert "does not match the BIRS schema" in str(err.value)


def test_a_campaign_naming_an_unknown_room_is_refused_on_read(building, tmp_path):
    building.campaigns = campaigns_of(building)
    building.campaigns[1].rooms[1].room_id = "0NoSuchRoomAnywhere0000"
    path = tmp_path / "b.birs.xml"
    bim.save(building, str(path))  # the schema cannot know the rooms
    with pytest.raises(BuildingError, match="campaign campaign-20261202-080000 visits unknown room "
                                            "'0NoSuchRoomAnywhere0000'"):
        bim.read(str(path))


# -- BuildingStore.record_campaign ----------------------------------------------------------------------
@pytest.fixture
def store(building, tmp_path):
    path = tmp_path / "store.birs.xml"
    bim.save(building, str(path))
    return BuildingStore.open(str(path), now=SAMPLE_NOW)


def turn(room_id, coverage_after, outcome=DONE):
    return CampaignRoom(room_id, outcome=outcome, coverage_before=0.0, coverage_after=coverage_after,
                        started=at(0), ended=at(60))


def test_record_campaign_appends_replaces_in_place_and_only_raises_coverage(store):
    a, b, c = (store.building.room(n) for n in ("BUREAU", "ATELIER", "ENTREPOT 2"))
    first = Campaign(id="c1", storey="Niveau 0", rooms=[turn(a.id, 0.6), turn(b.id, None, SKIPPED_UNREACHABLE)])
    assert store.record_campaign(first) == [a]
    assert (a.coverage, b.coverage) == (0.6, None)
    second = Campaign(id="c2", storey="Niveau 0", rooms=[turn(c.id, 0.3)])
    store.record_campaign(second)
    assert [x.id for x in store.building.campaigns] == ["c1", "c2"]
    again = Campaign(id="c1", storey="Niveau 0", state="succeeded",
                     rooms=[turn(a.id, 0.4), turn(b.id, 0.9), turn(c.id, 0.2, NOT_REACHED)])
    raised = store.record_campaign(again)
    assert [x.id for x in store.building.campaigns] == ["c1", "c2"]  # in place, not moved to the end
    assert store.building.campaigns[0] is again and store.building.campaigns[0].state == "succeeded"
    assert raised == [b]
    assert (a.coverage, b.coverage, c.coverage) == (0.6, 0.9, 0.3)  # never lowered


def test_record_campaign_refuses_an_unknown_room_and_changes_nothing(store):
    a = store.building.room("BUREAU")
    store.record_campaign(Campaign(id="c1", storey="Niveau 0", rooms=[turn(a.id, 0.5)]))
    before_file = open(store.database_path, "rb").read()
    before = copy.deepcopy(store.building)
    bad = Campaign(id="c1", storey="Niveau 0", state="succeeded",
                   rooms=[turn(a.id, 0.95), turn("0NoSuchRoomAnywhere0000", 0.9)])
    with pytest.raises(KeyError, match="0NoSuchRoomAnywhere0000"):
        store.record_campaign(bad)
    assert store.building == before and a.coverage == 0.5
    assert store.building.campaigns[0].state == "running"
    assert open(store.database_path, "rb").read() == before_file


def test_a_failed_write_puts_memory_back(store, monkeypatch):
    a = store.building.room("BUREAU")
    store.record_campaign(Campaign(id="c1", storey="Niveau 0", rooms=[turn(a.id, 0.5)]))

    def disk_full(building, path):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(bim, "save", disk_full)
    with pytest.raises(OSError):
        store.record_campaign(Campaign(id="c1", storey="Niveau 0", state="succeeded", rooms=[turn(a.id, 0.9)]))
    with pytest.raises(OSError):
        store.record_campaign(Campaign(id="c9", storey="Niveau 0", rooms=[turn(a.id, 0.9)]))
    assert [(c.id, c.state) for c in store.building.campaigns] == [("c1", "running")]
    assert a.coverage == 0.5


def test_recorded_campaigns_persist_across_open(store):
    ids = [r.id for r in store.building.rooms]
    for c in campaigns_of(store.building):
        store.record_campaign(c)
    reopened = BuildingStore.open(store.database_path, now=SAMPLE_NOW)
    assert reopened.building.campaigns == store.building.campaigns
    assert [r.coverage for r in reopened.building.rooms] == [r.coverage for r in store.building.rooms]
    assert reopened.building.room_by_id(ids[2]).coverage == pytest.approx(0.2)  # raised by a coverage_after


def test_the_snapshot_get_building_answers_from_has_the_campaigns(store):
    for c in campaigns_of(store.building):
        store.record_campaign(c)
    assert store.snapshot().campaigns == store.building.campaigns


def test_outcome_constants_match_the_schema():
    """Every outcome the model knows is one the XSD accepts (and no other)."""
    from lxml import etree
    xsd = etree.parse(bim.xml.SCHEMA_PATH)
    ns = {"xs": "http://www.w3.org/2001/XMLSchema"}
    values = xsd.xpath("//xs:simpleType[@name='campaignRoomOutcome']//xs:enumeration/@value", namespaces=ns)
    assert tuple(values) == ROOM_OUTCOMES
    assert {CANCELLED, TIMED_OUT, SKIPPED_CLOSED} <= set(values)
