"""The mission report's "Scan campaigns" section (issue 36): each room's turn, how it ended and why,
its coverage before and after; ``campaign_id`` keeps one campaign."""
import datetime as dt
import html
import json
import os

import pytest

from birs_planner import bim
from birs_planner.model.campaign import DONE, NOT_REACHED, SKIPPED_UNREACHABLE, Campaign, CampaignRoom
from birs_planner.reporting import report

T0 = dt.datetime(2026, 12, 1, 9, 0, 0, tzinfo=dt.timezone.utc)
UNREACHABLE_WHY = "no path from CORRIDOR NORD: door <D12> locked & no other way"
NOT_REACHED_WHY = "the laser saw 62 % after 3 viewpoints: shelves block the rest"


def at(seconds):
    return T0 + dt.timedelta(seconds=seconds)


def campaign(building, campaign_id="c1"):
    """Three turns: done (35 % -> 86 %), target not reached (20 % -> 62 %), skipped as unreachable."""
    office, lab, store = (building.room(name) for name in ("BUREAU", "LABORATOIRE", "ENTREPOT 1"))
    return Campaign(
        id=campaign_id, storey=building.storey_name(), state="succeeded", message="every room had its turn",
        older_than_days=7.0, coverage_target=0.8, robots=["jackal1"], started=at(0), ended=at(600.04),
        report="/tmp/campaigns/c1", rooms=[
            CampaignRoom(office.id, robot="jackal1", outcome=DONE, reason="coverage 86 % >= target 80 %",
                         viewpoints=[(1.0, 2.0), (3.0, 2.0)], predicted=0.9, viewpoints_driven=2,
                         coverage_before=0.35, coverage_after=0.86, distance_m=12.3456, started=at(10), ended=at(200)),
            CampaignRoom(lab.id, robot="jackal1", outcome=NOT_REACHED, reason=NOT_REACHED_WHY,
                         viewpoints=[(5.0, 5.0), (6.0, 5.0), (7.0, 5.0)], predicted=0.7, viewpoints_driven=3,
                         coverage_before=0.2, coverage_after=0.62, distance_m=20.0, started=at(200), ended=at(500)),
            CampaignRoom(store.id, robot="jackal1", outcome=SKIPPED_UNREACHABLE, reason=UNREACHABLE_WHY,
                         started=at(500), ended=at(500)),
        ])


def campaign_section(page):
    start = page.index("<h2>Scan campaigns</h2>")
    return page[start:page.index("<h2>Findings</h2>", start)]


def test_the_report_lists_each_campaign_room_with_outcome_reason_and_coverage(building):
    building.campaigns = [campaign(building)]
    (c,) = report.build_report(building, now=at(1000))["campaigns"]
    assert (c["id"], c["state"], c["storey"], c["message"]) == ("c1", "succeeded", "Niveau 0", "every room had its turn")
    assert (c["started"], c["ended"], c["duration_s"]) == (bim.format_time(at(0)), bim.format_time(at(600.04)), 600.0)
    assert (c["coverage_target"], c["older_than_days"], c["robots"], c["report"]) == (0.8, 7.0, ["jackal1"],
                                                                                        "/tmp/campaigns/c1")
    assert c["distance_m"] == 32.35 and c["counts"] == {DONE: 1, NOT_REACHED: 1, SKIPPED_UNREACHABLE: 1}
    done, short, skipped = c["rooms"]
    assert [r["room"] for r in c["rooms"]] == ["BUREAU", "LABORATOIRE", "ENTREPOT 1"]
    assert done["room_id"] == building.room("BUREAU").id and done["robot"] == "jackal1"
    assert [r["outcome"] for r in c["rooms"]] == [DONE, NOT_REACHED, SKIPPED_UNREACHABLE]
    assert (short["reason"], skipped["reason"]) == (NOT_REACHED_WHY, UNREACHABLE_WHY)
    assert (done["coverage_before"], done["coverage_after"], done["predicted"]) == (0.35, 0.86, 0.9)
    assert (short["coverage_before"], short["coverage_after"], short["predicted"]) == (0.2, 0.62, 0.7)
    # a skipped room was never measured nor planned: None stays None, not 0
    assert (skipped["coverage_before"], skipped["coverage_after"], skipped["predicted"]) == (None, None, None)
    assert [(r["viewpoints_driven"], r["viewpoints_planned"]) for r in c["rooms"]] == [(2, 2), (3, 3), (0, 0)]
    assert [r["distance_m"] for r in c["rooms"]] == [12.35, 20.0, 0.0]
    assert (done["started"], done["ended"]) == (bim.format_time(at(10)), bim.format_time(at(200)))


def test_the_html_has_a_scan_campaigns_section_after_the_missions(building):
    building.campaigns = [campaign(building)]
    page = report.render_html(report.build_report(building, now=at(1000)))
    assert page.index("<h2>Missions</h2>") < page.index("<h2>Scan campaigns</h2>") < page.index("<h2>Findings</h2>")
    assert "1 scan campaign(s)" in page
    section = campaign_section(page)
    assert "Campaign c1: succeeded" in section and "Storey Niveau 0" in section
    assert "coverage target 80 %" in section and "rooms: 1 done, 1 target not reached, 1 skipped" in section
    assert "every room had its turn" in section
    rows = section.split("<tr>")[2:]  # after the heading row
    assert len(rows) == 3
    office, lab, store = rows
    assert all(s in office for s in ("BUREAU", "jackal1", DONE, "35 %", "86 %", "90 %", "2 / 2", "12.35 m"))
    assert all(s in lab for s in ("LABORATOIRE", NOT_REACHED, "20 %", "62 %", "70 %", "3 / 3", "20.00 m"))
    assert NOT_REACHED_WHY in lab
    # the skipped room says why, escaped as every other cell
    assert "ENTREPOT 1" in store and SKIPPED_UNREACHABLE in store and html.escape(UNREACHABLE_WHY) in store
    assert "<D12>" not in page
    assert store.count("<td>–</td>") == 3  # coverage before, after, predicted: not measured


def test_campaign_id_keeps_only_that_campaign_and_the_report_files_have_it(tmp_path, building):
    building.campaigns = [campaign(building, "c1"), campaign(building, "c2")]
    all_of_them = report.build_report(building, now=at(1000))
    assert [c["id"] for c in all_of_them["campaigns"]] == ["c1", "c2"]
    only = report.build_report(building, now=at(1000), campaign_id="c2")
    assert [c["id"] for c in only["campaigns"]] == ["c2"]
    assert (only["missions"], only["rooms"]) == (all_of_them["missions"], all_of_them["rooms"])
    report.write_report(building, str(tmp_path / "r"), now=at(1000), campaign_id="c1")
    written = json.load(open(tmp_path / "r" / report.JSON_FILE, encoding="utf-8"))
    assert [c["id"] for c in written["campaigns"]] == ["c1"]
    page = open(tmp_path / "r" / report.HTML_FILE, encoding="utf-8").read()
    assert "Campaign c1:" in page and "Campaign c2:" not in page


def test_an_unknown_campaign_id_is_a_key_error_naming_the_known_ones(tmp_path, building):
    building.campaigns = [campaign(building, "c1"), campaign(building, "c2")]
    with pytest.raises(KeyError, match=r"'c9'.*c1, c2"):
        report.build_report(building, campaign_id="c9")
    with pytest.raises(KeyError, match="c1, c2"):
        report.write_report(building, str(tmp_path / "r"), campaign_id="c9")
    assert not os.path.exists(tmp_path / "r")  # nothing written
    building.campaigns = []
    with pytest.raises(KeyError, match="none"):
        report.build_report(building, campaign_id="c1")


def test_a_building_without_campaigns_has_none_in_the_report(building):
    assert building.campaigns == []
    data = report.build_report(building, now=at(1000))
    assert data["campaigns"] == []
    page = report.render_html(data)
    assert "Scan campaigns" not in page and "scan campaign(s)" not in page


def test_campaign_markers_colour_each_rooms_viewpoints_by_its_outcome(building):
    from visualization_msgs.msg import Marker

    from birs_planner.reporting.markers import CAMPAIGN_COLOURS, CAMPAIGN_ENDED_BADLY, campaign_markers
    c = campaign(building)
    out = campaign_markers(c, building, "map")
    assert out.markers[0].action == Marker.DELETEALL  # a new state replaces the last one whole
    spheres = [m for m in out.markers if m.type == Marker.SPHERE]
    assert len(spheres) == sum(len(r.viewpoints) for r in c.rooms) > 0
    for i, turn in enumerate(c.rooms):
        colour = CAMPAIGN_COLOURS.get(turn.outcome, CAMPAIGN_ENDED_BADLY)
        mine = [m for m in spheres if m.id // 100 == i]
        assert [(m.pose.position.x, m.pose.position.y) for m in mine] == [tuple(v) for v in turn.viewpoints]
        assert all((m.color.r, m.color.g, m.color.b) == pytest.approx(colour[:3]) for m in mine)
        label = next(m for m in out.markers if m.type == Marker.TEXT_VIEW_FACING and m.id == i * 100 + 98)
        assert label.text == f"{i + 1}. {turn.outcome}"
