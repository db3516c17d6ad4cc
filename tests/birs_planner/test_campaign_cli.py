"""birs_campaign (birs_planner.cli.campaign_main): the offline scan-campaign planner, run in-process
on the sample building (no ROS master). Each plan costs seconds (viewpoints per room), so the
full-storey runs are module-scoped and shared by the tests that read them."""
import contextlib
import io
import json
import re

import pytest

from birs_planner.cli import campaign_main, run
from birs_planner.model.campaign import SKIPPED_HAZARD
from birs_planner.model.elements import parse_time

from conftest import SAMPLE_IFC, SAMPLE_NOW, run_script

OLDER_THAN = 30
BASE = [str(SAMPLE_IFC), "--now", SAMPLE_NOW, "--older-than", str(OLDER_THAN)]


class Run:
    def __init__(self, argv):
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            self.code = run(campaign_main, argv)
        self.stdout, self.stderr = out.getvalue(), err.getvalue()

    @property
    def errors(self):
        """stderr without the progress lines."""
        return [line for line in self.stderr.splitlines() if not line.startswith("  .. ")]


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """``campaign(*args)``: a run of birs_campaign BASE + args, each distinct one run once; the
    model cache in a temporary ROS_HOME, not the user's."""
    runs = {}
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ROS_HOME", str(tmp_path_factory.mktemp("ros_home")))

        def get(*args):
            if args not in runs:
                runs[args] = Run(BASE + list(args))
            return runs[args]
        yield get


@pytest.fixture(scope="module")
def plan(campaign):
    r = campaign("--json")
    assert r.code == 0, r.stderr
    return json.loads(r.stdout)  # the whole stdout: one JSON object, nothing else


def old_rooms(building):
    """Ids of the rooms last scanned over OLDER_THAN days before SAMPLE_NOW (or never)."""
    now = parse_time(SAMPLE_NOW)
    return {r.id for r in building.rooms_on(building.storey_name())
            if r.last_scan is None or (now - r.last_scan).total_seconds() > OLDER_THAN * 86400}


def test_the_campaign_takes_the_rooms_scanned_over_30_days_ago(plan, sample_building):
    expected = old_rooms(sample_building)
    assert expected and len(expected) < len(sample_building.rooms)  # the filter must filter
    planned = {r["room_id"] for r in plan["rooms"]}
    skipped = {r["room_id"] for r in plan["skipped"]}
    assert planned | skipped == expected and not planned & skipped
    assert {r["room_id"] for r in plan["not_selected"]} == \
        {r.id for r in sample_building.rooms_on(plan["storey"])} - expected
    assert plan["storey"] == "Niveau 0" and plan["now"].startswith(SAMPLE_NOW)


def test_the_high_hazard_room_is_skipped_without_confirmation(plan, sample_building):
    high = {r.id for r in sample_building.rooms if r.hazard_level == "high"} & old_rooms(sample_building)
    assert high, "the sample building has an old high-hazard room"
    assert {r["room_id"] for r in plan["skipped"] if r["outcome"] == SKIPPED_HAZARD} == high
    assert not high & {r["room_id"] for r in plan["rooms"]}


def test_each_room_has_viewpoints_inside_it_and_estimates(plan, sample_building):
    assert plan["rooms"]
    for r in plan["rooms"]:
        room = sample_building.room(r["room_id"])
        assert r["viewpoints"] and all(room.contains(x, y) for x, y in r["viewpoints"]), r
        assert 0 < r["predicted_coverage"] <= 1 and r["distance_m"] > 0 and r["time_s"] > 0
    assert plan["distance_m"] == pytest.approx(sum(r["distance_m"] for r in plan["rooms"]), abs=0.2)
    assert plan["tour_weight"] > 0
    assert plan["tour_weight"] == pytest.approx(sum(r["tour_weight"] for r in plan["robots"]))
    # the default start: the centre of the room with the exterior door (CORRIDOR OUEST)
    assert plan["starts"] == {"": list(sample_building.room("W").center)}


def test_confirm_hazard_scans_the_high_hazard_room(campaign, sample_building):
    hazard = next(r for r in sample_building.rooms if r.hazard_level == "high")
    r = campaign("--json", "--confirm-hazard", "--rooms", hazard.name)
    assert r.code == 0, r.stderr
    out = json.loads(r.stdout)
    assert [x["room_id"] for x in out["rooms"]] == [hazard.id] and out["skipped"] == []


def test_text_output_names_each_room_in_order_and_the_totals(campaign, plan):
    r = campaign()
    assert r.code == 0, r.stderr
    text = r.stdout
    assert text.startswith("scan campaign on storey Niveau 0, clock 2026-12-01")
    positions = [text.index(f". {room['room']}: {room['why']}") for room in plan["rooms"]]
    assert positions == sorted(positions)  # in visiting order
    for room in plan["skipped"]:
        assert f"{room['room']} ({room['outcome']}): {room['why']}" in text
    assert "start: (2.00, 15.00), the centre of CORRIDOR OUEST (the first room with an exterior door" in text
    assert f"not selected: {len(plan['not_selected'])} rooms" in text
    assert f"total: about {plan['distance_m']:.1f} m" in text and f"route weight {plan['tour_weight']:g}" in text
    shown = [[float(v) for v in re.findall(r"-?\d+\.\d+", line)] for line in text.splitlines()
             if line.strip().startswith("viewpoints:")]
    assert [pytest.approx([v for xy in room["viewpoints"] for v in xy], abs=0.006) for room in plan["rooms"]] == shown


def test_a_fleet_splits_the_rooms_among_its_robots(campaign):
    r = campaign("--json", "--rooms", "ENTREPOT 2", "ATELIER", "--robots", "jackal1", "jackal2",
                 "--starts", "2,15", "60,15")
    assert r.code == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["starts"] == {"jackal1": [2.0, 15.0], "jackal2": [60.0, 15.0]}
    assert {x["room"] for x in out["rooms"]} == {"ENTREPOT 2", "ATELIER"}
    assert {x["robot"] for x in out["rooms"]} <= {"jackal1", "jackal2"}
    assert out["time_s"] == pytest.approx(max(x["time_s"] for x in out["robots"]), abs=0.2)  # the makespan


@pytest.mark.parametrize("args,expected", [
    (["--storey", "Level 9"], "unknown storey 'Level 9' (known: Niveau 0, Niveau 1)"),
    (["--rooms", "Narnia"], "unknown room 'Narnia'"),
    (["--start-room", "Narnia"], "unknown room 'Narnia'"),
    (["--coverage", "1.5"], "--coverage must be in (0, 1], got 1.5"),
    (["--older-than", "-1"], "--older-than must be >= 0 days, got -1"),
    (["--now", "soon"], "--now: expected an ISO 8601 date"),
    (["--start", "500", "500"], "(500.00, 500.00) is in no room of storey Niveau 0"),
    (["--robots", "jackal1", "jackal2", "--starts", "2,15"], "--starts must give one X,Y per robot (2), got 1"),
    (["--robots", "jackal1", "--starts", "2;15"], "--starts: expected X,Y"),
])
def test_bad_input_is_one_line_and_exit_2(campaign, args, expected):
    r = campaign(*args)
    assert r.code == 2, r.stdout + r.stderr
    assert len(r.errors) == 1 and expected in r.errors[0], r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""


def test_a_missing_building_file(tmp_path):
    r = Run([str(tmp_path / "nowhere.ifc"), "--now", SAMPLE_NOW])
    assert r.code == 2 and r.errors == [r.errors[0]] and "nowhere.ifc: no such file" in r.errors[0]


def test_the_script_wraps_campaign_main_and_explains_itself():
    proc = run_script("birs_planner", "birs_campaign", "--help")
    assert proc.returncode == 0, proc.stderr
    assert "scan campaign" in proc.stdout and "example" in proc.stdout and "--confirm-hazard" in proc.stdout
