"""The operator page's scan campaign panel (birs_planner.gui.campaign_panel, its endpoints in
birs_planner.gui.operator_gui, the stack backend's side in gui.stack_backend and the node's in
birs_planner.ros.operator_actions), no ROS master: request validation (400 naming the field), the
access policy (401 without the token, 403 cross-origin, nothing sent), the preview of a
PlanCampaign response, the progress of a campaign from its feedback and result, and cancel."""
import json
from types import SimpleNamespace

import pytest

from birs_planner.gui import campaign_panel as cp
from birs_planner.gui import operator_gui as gui
from birs_planner.gui import stack_backend as sb
from birs_planner.gui.api import BackendUnavailable, Conflict, RequestError
from birs_planner.model.campaign import Campaign, CampaignRoom, DONE, NOT_REACHED, PENDING, SKIPPED_HAZARD
from test_operator_gui_access import TOKEN, call
from test_operator_gui_api import OUT, FakeBackend, request, start_server
from test_operator_gui_backend import BUILDING, CLOCK, FakeStack

PREVIEW = {"rooms": [], "skipped": [], "distance_m": 0.0, "duration_s": 0.0, "message": "nothing to scan"}


class CampaignFakeBackend(FakeBackend):
    """FakeBackend with the campaign requests recorded."""

    def campaign_preview(self, request):
        self.calls.append(("campaign_preview", request))
        return dict(PREVIEW)

    def campaign_start(self, request):
        self.calls.append(("campaign_start", request))
        return "scan campaign started"

    def campaign_cancel(self):
        self.calls.append(("campaign_cancel",))
        return "cancel requested"


@pytest.fixture(scope="module")
def served():
    backend = CampaignFakeBackend()
    server = start_server(backend)  # one for the module: each shutdown waits for the server's 0.5 s poll
    yield backend, server
    server.shutdown()


@pytest.fixture
def fake(served):
    served[0].calls.clear()
    return served


# -- validation -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("path, body, expected", [
    ("/api/campaign/preview", {"older_than_days": -1},
     "older_than_days must be a number of days (0 = any age) in [0, 36500], got -1"),
    ("/api/campaign/preview", {"older_than_days": "30"}, 'older_than_days must be a number of days (0 = any age) '
                                                         'in [0, 36500], got "30"'),
    ("/api/campaign/preview", {"older_than_days": True}, "older_than_days must be a number of days"),
    ("/api/campaign/preview", {"older_than_days": 1e6}, "in [0, 36500], got 1e+06"),
    ("/api/campaign/preview", {"older_than_days": 10 ** 400}, "in [0, 36500], got a number too large"),
    ("/api/campaign/preview", {"coverage_target": 80},
     "coverage_target must be a fraction of the room's floor (0.8 = 80 %) in (0, 1], got 80"),
    ("/api/campaign/preview", {"coverage_target": 0}, "coverage_target must be a fraction of the room's floor "
                                                      "(0.8 = 80 %) in (0, 1], got 0"),
    ("/api/campaign/preview", {"rooms": "E"}, 'rooms must be a list of room names or ids, got "E"'),
    ("/api/campaign/preview", {"rooms": ["E", " "]}, "rooms must not hold an empty name"),
    ("/api/campaign/preview", {"storey": 0}, "storey must be a string, got 0"),
    ("/api/campaign/preview", {"confirm_hazard": "yes"}, 'confirm_hazard must be true or false, got "yes"'),
    ("/api/campaign/preview", {"max_duration": 60}, "unknown field(s): max_duration"),  # a start's field
    ("/api/campaign/start", {"max_duration": -5},
     "max_duration must be a number of seconds (0 = no limit) in [0, 86400], got -5"),
    ("/api/campaign/start", {"max_duration": 1e9}, "in [0, 86400], got 1e+09"),
    ("/api/campaign/start", {"older_than_days": 30, "robot": "jackal1"}, "unknown field(s): robot"),
    ("/api/campaign/start", [30], "request body must be a JSON object, got list"),
    ("/api/campaign/cancel", {"now": 1}, "unknown field(s): now"),
])
def test_bad_campaign_requests_are_400_naming_the_field(fake, path, body, expected):
    backend, server = fake
    status, reply, _ = request(server, "POST", path, body)
    assert status == 400, reply
    assert expected in reply["error"]
    assert backend.calls == []


def test_non_finite_numbers_are_refused(fake):
    backend, server = fake
    for raw, expected in ((b'{"older_than_days": NaN}', "in [0, 36500], got nan"),
                          (b'{"coverage_target": Infinity}', "in (0, 1], got inf")):
        status, reply, _ = request(server, "POST", "/api/campaign/preview", raw=raw)
        assert status == 400 and expected in reply["error"], reply
    assert backend.calls == []


def test_valid_requests_reach_the_backend_as_campaign_requests(fake):
    backend, server = fake
    status, reply, _ = request(server, "POST", "/api/campaign/preview",
                               {"older_than_days": 30, "coverage_target": 0.9, "rooms": [" E ", "W", "E"],
                                "confirm_hazard": True})
    assert (status, reply) == (200, PREVIEW)
    status, reply, _ = request(server, "POST", "/api/campaign/start",
                               {"older_than_days": 7.5, "return_to_start": True, "max_duration": 600, "storey": " L0 "})
    assert (status, reply) == (200, {"message": "scan campaign started"})
    assert request(server, "POST", "/api/campaign/cancel", {})[:2] == (200, {"message": "cancel requested"})
    assert backend.calls == [
        ("campaign_preview", cp.CampaignRequest(older_than_days=30.0, coverage_target=0.9, rooms=("E", "W"),
                                                confirm_hazard=True)),
        ("campaign_start", cp.CampaignRequest(older_than_days=7.5, return_to_start=True, max_duration=600.0,
                                              storey="L0")),
        ("campaign_cancel",)]


def test_an_empty_body_asks_for_every_room_at_the_servers_target(fake):
    backend, server = fake
    assert request(server, "POST", "/api/campaign/preview", {})[0] == 200
    assert backend.calls == [("campaign_preview", cp.CampaignRequest())]
    assert backend.calls[0][1].summary() == ("rooms of any age, coverage target the server's default, "
                                             "confirm_hazard=False, return_to_start=False")


def test_campaign_endpoints_are_post_only_and_status_has_an_idle_campaign(fake):
    _, server = fake
    status, reply, _ = request(server, "GET", "/api/campaign/preview")
    assert (status, reply["error"]) == (405, "no such API endpoint: GET /api/campaign/preview")
    status, reply, _ = request(server, "GET", "/api/status")
    assert status == 200 and reply["campaign"]["state"] == "idle" and reply["campaign"]["result"] is None


# -- access ----------------------------------------------------------------------------------------------
@pytest.fixture
def lan():
    """Bound to every interface, so the token is required (reached here through 127.0.0.1)."""
    backend = CampaignFakeBackend()
    server = gui.OperatorGuiServer(backend, "0.0.0.0", 0, log=lambda _t: None, token=TOKEN).start()
    yield backend, server
    server.shutdown()


def test_campaign_requests_from_the_network_need_the_token(lan):
    backend, server = lan
    for path, body in (("/api/campaign/preview", {"older_than_days": 30}), ("/api/campaign/start", {}),
                       ("/api/campaign/cancel", {})):
        status, reply, _ = call(server, "POST", path, body)
        assert status == 401 and "token" in reply["error"], path
        status, _, _ = call(server, "POST", path, body, {"Authorization": "Bearer " + TOKEN[::-1]})
        assert status == 401, path
        status, _, _ = call(server, "POST", path, body, {"Authorization": f"Bearer {TOKEN}",
                                                         "Origin": "http://evil.example"})
        assert status == 403, path
    assert backend.calls == []
    status, reply, _ = call(server, "POST", "/api/campaign/start", {"older_than_days": 30},
                            {"Authorization": f"Bearer {TOKEN}"})
    assert (status, reply) == (200, {"message": "scan campaign started"})
    assert backend.calls == [("campaign_start", cp.CampaignRequest(older_than_days=30.0))]


# -- preview JSON ------------------------------------------------------------------------------------------
def planned_campaign():
    """What plan_campaign plans: two rooms to visit, a hazardous one skipped."""
    return Campaign(id="planned", storey="L0", coverage_target=0.8, rooms=[
        CampaignRoom("e-id", reason="last scan 40 days ago", viewpoints=[(10.0, 2.0), (12.0, 2.5)], predicted=0.86),
        CampaignRoom("w-id", reason="never scanned", viewpoints=[(2.0, 15.0)], predicted=0.55),
        CampaignRoom("s1-id", outcome=SKIPPED_HAZARD,
                     reason="high-hazard room: start the campaign with confirm_hazard")])


def test_preview_lists_the_rooms_in_visiting_order_and_the_skipped_ones():
    shown = cp.preview_json(planned_campaign(), {"e-id": "CORRIDOR EST", "w-id": "CORRIDOR OUEST"},
                            [40.04, 12.0, 0.0], 31.26, 52.04, "2 room(s) to scan on L0, 1 skipped")
    assert [(r["order"], r["id"], r["label"]) for r in shown["rooms"]] == [(1, "e-id", "CORRIDOR EST"),
                                                                          (2, "w-id", "CORRIDOR OUEST")]
    assert shown["rooms"][0] == {"order": 1, "id": "e-id", "label": "CORRIDOR EST", "robot": "",
                                 "why": "last scan 40 days ago", "viewpoints": [[10.0, 2.0], [12.0, 2.5]],
                                 "predicted": 0.86, "time_s": 40.0}
    assert shown["skipped"] == [{"id": "s1-id", "label": "s1-id", "outcome": SKIPPED_HAZARD,
                                 "why": "high-hazard room: start the campaign with confirm_hazard"}]
    assert (shown["distance_m"], shown["duration_s"], shown["coverage_target"]) == (31.3, 52.0, 0.8)


def test_a_fleets_rooms_are_numbered_per_robot():
    campaign = Campaign(id="planned", storey="L0", rooms=[CampaignRoom("a", robot="jackal1"),
                                                          CampaignRoom("b", robot="jackal2"),
                                                          CampaignRoom("c", robot="jackal1")])
    shown = cp.preview_json(campaign, {}, [1.0, 2.0], 0.0, 0.0, "")
    assert [(r["robot"], r["order"]) for r in shown["rooms"]] == [("jackal1", 1), ("jackal2", 1), ("jackal1", 2)]
    assert shown["rooms"][2]["time_s"] is None and shown["rooms"][0]["predicted"] is None  # not planned


def test_preview_from_a_plan_campaign_response_and_the_request_it_sends():
    pytest.importorskip("rospy", reason="the ROS side needs rospy (run pytest through tools/with_ros.sh)")
    from geometry_msgs.msg import Point
    from birs_msgs.msg import Campaign as CampaignMsg, CampaignRoom as CampaignRoomMsg
    from birs_msgs.srv import PlanCampaignResponse
    from birs_planner.ros import operator_actions

    response = PlanCampaignResponse(
        success=True, message="1 room(s) to scan on L0, 1 skipped", distance_m=18.0, duration_s=26.5,
        room_time_s=[26.5, 0.0], campaign=CampaignMsg(
            id="planned", storey="L0", state="running", coverage_target=0.8, rooms=[
                CampaignRoomMsg(room_id="e-id", room="CORRIDOR EST", outcome="pending", reason="never scanned",
                                viewpoints=[Point(10.0, 2.0, 0.0)], predicted=0.9, coverage_before=-1.0,
                                coverage_after=-1.0),
                CampaignRoomMsg(room_id="s1-id", room="CORRIDOR SUD 1", outcome=SKIPPED_HAZARD, reason="high hazard",
                                predicted=-1.0, coverage_before=-1.0, coverage_after=-1.0)]))
    sent = []

    def fake_call(service, srv_class, **fields):
        sent.append((service, srv_class.__name__, fields))
        return response
    shown = operator_actions.plan_preview(fake_call, cp.CampaignRequest(older_than_days=30.0, coverage_target=0.8,
                                                                        rooms=("E",)), [], [(2.0, 15.0)])
    assert shown["rooms"] == [{"order": 1, "id": "e-id", "label": "CORRIDOR EST", "robot": "", "why": "never scanned",
                               "viewpoints": [[10.0, 2.0]], "predicted": 0.9, "time_s": 26.5}]
    assert shown["skipped"][0]["label"] == "CORRIDOR SUD 1" and shown["message"].startswith("1 room(s)")
    (service, kind, fields), = sent
    assert (service, kind) == ("plan_campaign", "PlanCampaign")
    assert [(p.x, p.y) for p in fields.pop("starts")] == [(2.0, 15.0)]
    assert fields == {"storey": "", "rooms": ["E"], "older_than_days": 30.0, "coverage_target": 0.8,
                      "confirm_hazard": False, "return_to_start": False, "robots": [], "speed": 0.0}

    response.success, response.message = False, "plan_campaign: no room 'Narnia' on storey L0"
    with pytest.raises(RequestError, match="^plan_campaign: no room 'Narnia' on storey L0$"):
        operator_actions.plan_preview(fake_call, cp.CampaignRequest(rooms=("Narnia",)), [], [(2.0, 15.0)])


# -- the stack backend: where the robots are, progress, cancel -----------------------------------------------
class FakeCampaign(cp.CampaignProgress):
    def __init__(self):
        super().__init__("/birs/scan_campaign", clock=CLOCK)
        self.sent, self.cancelled = [], 0

    def send_goal(self, seq, request, robots):
        self.sent.append((seq, request, robots))

    def cancel_goal(self):
        self.cancelled += 1


class CampaignStack(FakeStack):
    def __init__(self, robots=(), poses=None):
        super().__init__(robots, poses)
        self.campaign = FakeCampaign()
        self.planned = []

    def plan_campaign(self, request, robots, starts):
        self.planned.append((request, robots, starts))
        return dict(PREVIEW)


def test_the_lone_robot_is_planned_from_its_pose_a_fleet_from_its_status():
    lone = CampaignStack(poses={"": (2.0, 15.0, 0.3)})
    assert lone.campaign_preview(cp.CampaignRequest(older_than_days=30.0)) == PREVIEW
    assert lone.planned == [(cp.CampaignRequest(older_than_days=30.0), [], [(2.0, 15.0)])]
    lone.poses[""] = LookupError("no map frame")
    with pytest.raises(RequestError, match=r"^the robot's position is unknown \(no map frame\): a campaign is "
                                           "planned from where it is$"):
        lone.campaign_preview(cp.CampaignRequest())
    fleet = CampaignStack(["jackal1", "jackal2"])
    fleet.campaign_preview(cp.CampaignRequest())
    assert fleet.planned == [(cp.CampaignRequest(), ["jackal1", "jackal2"], [])]


def test_start_needs_the_campaign_server_and_refuses_a_second_campaign():
    stack = CampaignStack(poses={"": (2.0, 15.0, 0.0)})
    with pytest.raises(BackendUnavailable, match="^stack not running: /birs/scan_campaign action server unavailable$"):
        stack.campaign_start(cp.CampaignRequest())
    assert stack.status()["campaign"]["available"] is False
    stack.campaign.on_status()
    request = cp.CampaignRequest(older_than_days=30.0, coverage_target=0.8, max_duration=600.0)
    assert stack.campaign_start(request) == ("scan campaign started: rooms older than 30 days, coverage target 80 %, "
                                             "confirm_hazard=False, return_to_start=False, max_duration 600 s")
    assert stack.campaign.sent == [(1, request, [])]
    assert stack.logged[-1].startswith("operator_gui: scan campaign sent (rooms older than 30 days")
    running = stack.status()["campaign"]
    assert (running["state"], running["available"], running["room_index"], running["coverage_target"]) == (
        "running", True, 0, 0.8)
    with pytest.raises(Conflict, match=r"a scan campaign is running \(new, being planned\): cancel it first"):
        stack.campaign_start(request)
    assert len(stack.campaign.sent) == 1


def test_the_fleet_is_sent_with_the_goal():
    stack = CampaignStack(["jackal1", "jackal2"])
    stack.campaign.on_status()
    stack.campaign_start(cp.CampaignRequest())
    assert stack.campaign.sent == [(1, cp.CampaignRequest(), ["jackal1", "jackal2"])]


def feedback(**fields):
    base = dict(campaign_id="campaign-20261201-120000", room_index=2, room_count=5, room="CORRIDOR EST", robot="",
                coverage=0.45, coverage_target=0.8, distance_m=12.34, eta_s=240.0)
    return SimpleNamespace(**dict(base, **fields))


def test_feedback_is_the_progress_and_an_old_goals_is_dropped():
    progress = FakeCampaign()
    progress.send(cp.CampaignRequest(), [])
    progress.on_feedback(1, cp.feedback_json(feedback(coverage=-1.0)))
    state = progress.snapshot()
    assert (state["state"], state["room_index"], state["room_count"], state["room"]) == ("running", 2, 5,
                                                                                         "CORRIDOR EST")
    assert state["coverage"] is None and state["coverage_target"] == 0.8 and state["eta_s"] == 240.0
    assert state["message"] == ""  # no longer "planning"
    progress.on_feedback(1, cp.feedback_json(feedback(room_index=3, coverage=0.5)))
    assert progress.snapshot()["coverage"] == 0.5
    progress.finish(1, "cancelled", "cancelled", None)
    progress.send(cp.CampaignRequest(), [])
    progress.on_feedback(1, cp.feedback_json(feedback(room="old")))  # the first campaign's, late
    assert progress.snapshot()["room"] == "" and not progress.finish(1, "aborted", "old", None)
    with pytest.raises(Conflict, match=r"\(new, being planned\)"):
        progress.send(cp.CampaignRequest(), [])
    progress.on_feedback(2, cp.feedback_json(feedback()))
    with pytest.raises(Conflict, match=r"\(campaign-20261201-120000, room 2 of 5\)"):
        progress.send(cp.CampaignRequest(), [])


def finished_campaign():
    return Campaign(id="campaign-20261201-120000", storey="L0", state="cancelled", rooms=[
        CampaignRoom("e-id", outcome=DONE, reason="never scanned; coverage 85 % >= 80 %", viewpoints=[(1.0, 1.0)],
                     viewpoints_driven=1, coverage_before=None, coverage_after=0.85, distance_m=9.96),
        CampaignRoom("w-id", outcome=NOT_REACHED, reason="3 viewpoints driven, 70 %", coverage_before=0.2,
                     coverage_after=0.7),
        CampaignRoom("s1-id", outcome=SKIPPED_HAZARD, reason="high hazard"),
        CampaignRoom("n-id", outcome=PENDING)])


def test_the_result_gives_each_rooms_outcome_and_coverage_before_and_after():
    result = SimpleNamespace(success=False, rooms_done=1, rooms_not_reached=1, rooms_skipped=1, distance_m=40.04,
                             duration_s=321.0, report="/data/reports/campaign-20261201-120000")
    shown = cp.result_json(result, finished_campaign(), {"e-id": "CORRIDOR EST"})
    assert shown["rooms"][0] == {"id": "e-id", "label": "CORRIDOR EST", "robot": "", "outcome": DONE,
                                 "reason": "never scanned; coverage 85 % >= 80 %", "coverage_before": None,
                                 "coverage_after": 0.85, "viewpoints_driven": 1, "viewpoints": 1, "distance_m": 10.0}
    assert [(r["outcome"], r["coverage_before"], r["coverage_after"]) for r in shown["rooms"][1:]] == [
        (NOT_REACHED, 0.2, 0.7), (SKIPPED_HAZARD, None, None), (PENDING, None, None)]
    assert (shown["campaign_state"], shown["rooms_done"], shown["report"]) == (
        "cancelled", 1, "/data/reports/campaign-20261201-120000")
    progress = FakeCampaign()
    progress.send(cp.CampaignRequest(), [])
    progress.on_feedback(1, cp.feedback_json(feedback()))
    assert progress.finish(1, "cancelled", "cancelled after 1 room", shown)
    state = progress.snapshot()
    assert (state["state"], state["outcome"], state["message"], state["eta_s"], state["distance_m"]) == (
        "finished", "cancelled", "cancelled after 1 room", None, 40.0)
    assert state["result"]["rooms"][1]["reason"] == "3 viewpoints driven, 70 %"
    refused = cp.result_json(SimpleNamespace(success=False, rooms_done=0, rooms_not_reached=0, rooms_skipped=0,
                                             distance_m=0.0, duration_s=0.0, report=""), None, {})
    assert (refused["rooms"], refused["campaign_id"]) == ([], "")


def test_cancel_cancels_only_a_running_campaign():
    stack = CampaignStack()
    assert stack.campaign_cancel() == "no scan campaign to cancel" and stack.campaign.cancelled == 0
    stack.campaign.on_status()
    stack.campaign_start(cp.CampaignRequest())
    assert stack.campaign_cancel() == "cancel requested: the robot stops and the campaign's report is written"
    assert stack.campaign.cancelled == 1 and stack.status()["campaign"]["cancel_requested"] is True
    stack.campaign.finish(1, "cancelled", "cancelled", None)
    assert stack.campaign_cancel() == "no scan campaign to cancel" and stack.campaign.cancelled == 1


def test_cancel_with_the_campaign_server_gone_ends_the_campaign_here():
    stack = CampaignStack()
    stack.campaign.on_status()
    stack.campaign_start(cp.CampaignRequest())
    CLOCK.t += sb.ACTION_STATUS_STALE_S + 1  # the server died: no status, no result will come
    assert stack.campaign_cancel().startswith("stack not running: /birs/scan_campaign action server unavailable: "
                                              "its end was never heard")
    assert stack.campaign.cancelled == 0
    state = stack.status()["campaign"]
    assert (state["state"], state["outcome"]) == ("finished", "lost")
    stack.campaign.on_status()  # back: a new campaign may start
    assert stack.campaign_start(cp.CampaignRequest()).startswith("scan campaign started")


def test_a_backend_without_campaign_client_answers_503_and_an_idle_status():
    stack = FakeStack()
    with pytest.raises(BackendUnavailable, match="no scan campaign client"):
        stack.campaign_cancel()
    assert "campaign" not in stack.status()  # the server fills an idle one


def test_the_whole_panel_over_http():
    stack = CampaignStack(poses={"": (2.0, 15.0, 0.0)})
    stack.model = (BUILDING, "L0")
    server = start_server(stack)
    try:
        assert request(server, "POST", "/api/campaign/preview", {"older_than_days": 30})[:2] == (200, PREVIEW)
        status, reply, _ = request(server, "POST", "/api/campaign/start", {"older_than_days": 30})
        assert status == 503 and "scan_campaign action server unavailable" in reply["error"]
        stack.campaign.on_status()
        assert request(server, "POST", "/api/campaign/start", {"older_than_days": 30})[0] == 200
        status, reply, _ = request(server, "POST", "/api/campaign/start", {"older_than_days": 30})
        assert status == 409 and "cancel it first" in reply["error"]
        stack.campaign.on_feedback(1, cp.feedback_json(feedback()))
        campaign = request(server, "GET", "/api/status")[1]["campaign"]
        assert (campaign["state"], campaign["room_index"], campaign["room_count"], campaign["coverage"]) == (
            "running", 2, 5, 0.45)
        assert request(server, "POST", "/api/campaign/cancel", {})[1]["message"].startswith("cancel requested")
        assert stack.campaign.cancelled == 1
    finally:
        server.shutdown()


class FakeActionClient:
    """actionlib.SimpleActionClient's calls the campaign client makes."""

    def __init__(self):
        self.goals, self.cancelled = [], 0

    def send_goal(self, goal, done_cb, feedback_cb):
        self.goals.append((goal, done_cb, feedback_cb))

    def cancel_goal(self):
        self.cancelled += 1

    def get_goal_status_text(self):
        return "preempted by the operator"


def test_the_node_side_sends_the_goal_and_turns_its_feedback_and_end_into_the_progress():
    pytest.importorskip("rospy", reason="the ROS side needs rospy (run pytest through tools/with_ros.sh)")
    from actionlib_msgs.msg import GoalStatus
    from birs_msgs.msg import ScanCampaignFeedback, ScanCampaignResult
    from birs_planner.ros import operator_actions
    from birs_planner.ros.convert_campaign import campaign_to_msg

    client = operator_actions.CampaignClient.__new__(operator_actions.CampaignClient)  # no master: no actionlib
    cp.CampaignProgress.__init__(client, "/birs/scan_campaign")
    client.client = actions = FakeActionClient()
    client.send(cp.CampaignRequest(older_than_days=30.0, rooms=("E",), confirm_hazard=True, max_duration=600.0),
                ["jackal1"])
    goal, done, on_feedback = actions.goals[0]
    assert (goal.older_than_days, goal.rooms, goal.confirm_hazard, goal.max_duration, goal.robots,
            goal.coverage_target) == (30.0, ["E"], True, 600.0, ["jackal1"], 0.0)
    on_feedback(ScanCampaignFeedback(campaign_id="c-1", room_index=1, room_count=4, room="CORRIDOR EST",
                                     coverage=-1.0, coverage_target=0.8, eta_s=99.0))
    assert client.snapshot()["coverage"] is None and client.snapshot()["room"] == "CORRIDOR EST"
    result = ScanCampaignResult(success=False, message="cancelled after 1 of 4 room(s)", rooms_done=1,
                                rooms_skipped=1, distance_m=9.96, duration_s=60.0, report="/reports/c-1",
                                campaign=campaign_to_msg(finished_campaign()))
    client.on_status()  # the server is up: the cancel goes to it
    client.cancel()
    assert actions.cancelled == 1
    done(GoalStatus.PREEMPTED, result)
    state = client.snapshot()
    assert (state["state"], state["outcome"], state["message"]) == ("finished", "cancelled",
                                                                  "cancelled after 1 of 4 room(s)")
    assert state["campaign_id"] == "campaign-20261201-120000" and state["result"]["report"] == "/reports/c-1"
    assert [(r["outcome"], r["coverage_after"]) for r in state["result"]["rooms"]][:2] == [(DONE, 0.85),
                                                                                          (NOT_REACHED, 0.7)]
    client.send(cp.CampaignRequest(), [])
    actions.goals[1][1](GoalStatus.ABORTED, ScanCampaignResult())  # refused before planning: no campaign
    state = client.snapshot()
    assert (state["outcome"], state["message"], state["result"]["rooms"]) == (
        "aborted", "preempted by the operator", [])
    assert json.dumps(state)  # the page's JSON


# -- the page in a real browser ----------------------------------------------------------------------------
class PageBackend(CampaignFakeBackend):
    """A preview of CORRIDOR OUEST (S1 skipped); the campaign runs once started, finishes when told."""

    def __init__(self):
        super().__init__()
        self.campaign = dict(cp.idle_state(), available=True)

    def campaign_preview(self, request):
        super().campaign_preview(request)
        return {"storey": "0", "coverage_target": request.coverage_target, "distance_m": 31.0, "duration_s": 95.0,
                "message": "1 room(s) to scan on 0, 1 skipped",
                "rooms": [{"order": 1, "id": "w-id", "label": "CORRIDOR OUEST", "robot": "", "why": "never scanned",
                           "viewpoints": [[2.0, 5.0], [2.0, 20.0]], "predicted": 0.9, "time_s": 95.0}],
                "skipped": [{"id": "s1-id", "label": "CORRIDOR SUD 1", "outcome": SKIPPED_HAZARD,
                             "why": "high-hazard room: start the campaign with confirm_hazard"}]}

    def campaign_start(self, request):
        super().campaign_start(request)
        self.campaign.update(state="running", seq=1, campaign_id="c-1", room_index=1, room_count=1,
                             room="CORRIDOR OUEST", coverage=0.4, coverage_target=0.8, distance_m=3.0, eta_s=90.0)
        return "scan campaign started"

    def status(self):
        return dict(super().status(), campaign=dict(self.campaign))


def test_page_previews_starts_and_shows_the_result():
    from test_operator_gui_api import chromium_driver
    driver = chromium_driver()
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait
    backend = PageBackend()
    server = start_server(backend)
    try:
        driver.get(server.url)
        wait = WebDriverWait(driver, 15)
        wait.until(lambda d: d.find_elements(By.CSS_SELECTOR, "#rooms-layer .room"))
        text = lambda element_id: driver.find_element(By.ID, element_id).text  # noqa: E731
        target = driver.find_element(By.ID, "campaign-target")
        target.clear()
        target.send_keys("150")
        driver.find_element(By.ID, "campaign-preview").click()
        wait.until(lambda d: "coverage target must be a percentage in (0, 100], got 150" in text("message"))
        assert backend.calls == []
        target.clear()
        target.send_keys("90")
        driver.find_element(By.ID, "campaign-preview").click()
        wait.until(lambda d: d.find_elements(By.CSS_SELECTOR, "#campaign-layer .campaign-badge"))
        assert backend.calls == [("campaign_preview", cp.CampaignRequest(older_than_days=30.0, coverage_target=0.9))]
        assert [b.text for b in driver.find_elements(By.CSS_SELECTOR, "#campaign-layer .campaign-badge")] == ["1"]
        assert len(driver.find_elements(By.CSS_SELECTOR, "#campaign-layer .campaign-viewpoint")) == 2
        assert driver.find_element(By.CSS_SELECTOR, "#campaign-layer .campaign-skipped").get_attribute(
            "data-room-id") == "s1-id"
        assert text("campaign-rooms").startswith("1. CORRIDOR OUEST: never scanned; 2 viewpoint(s), predicted 90 %")
        assert "CORRIDOR SUD 1: skipped: hazard" in text("campaign-skipped")
        assert text("campaign-plan-summary") == "1 room(s) to scan in this order, about 31 m and 1.6 min; 1 skipped"

        driver.find_element(By.ID, "campaign-start").click()
        wait.until(lambda d: text("campaign-state") == "room 1 of 1: CORRIDOR OUEST")
        assert backend.calls[-1] == ("campaign_start", cp.CampaignRequest(older_than_days=30.0, coverage_target=0.9))
        assert text("campaign-progress-text") == "coverage 40 % of 80 %, 3 m driven, about 1.5 min left"
        assert "campaign-current" in driver.find_element(By.CSS_SELECTOR, "#campaign-layer .campaign-room") \
            .get_attribute("class")
        wait.until(lambda d: d.find_element(By.ID, "campaign-cancel").is_enabled())
        assert not driver.find_element(By.ID, "campaign-start").is_enabled()

        backend.campaign.update(state="finished", outcome="succeeded", message="1 room done", result={
            "success": True, "campaign_id": "c-1", "campaign_state": "succeeded", "rooms_done": 1,
            "rooms_not_reached": 0, "rooms_skipped": 1, "distance_m": 12.0, "duration_s": 130.0,
            "report": "/reports/c-1", "rooms": [
                {"id": "w-id", "label": "CORRIDOR OUEST", "robot": "", "outcome": DONE, "reason": "85 % >= 80 %",
                 "coverage_before": None, "coverage_after": 0.85, "viewpoints_driven": 2, "viewpoints": 2,
                 "distance_m": 12.0},
                {"id": "s1-id", "label": "CORRIDOR SUD 1", "robot": "", "outcome": SKIPPED_HAZARD,
                 "reason": "high hazard", "coverage_before": 0.1, "coverage_after": 0.1, "viewpoints_driven": 0,
                 "viewpoints": 0, "distance_m": 0.0}]})
        wait.until(lambda d: d.find_element(By.ID, "campaign-results").is_displayed())
        rows = [[td.text for td in tr.find_elements(By.TAG_NAME, "td")]
                for tr in driver.find_elements(By.CSS_SELECTOR, "#campaign-results-body tr")]
        assert rows == [["CORRIDOR OUEST", DONE, "85 % >= 80 %", "– → 85 %"],
                        ["CORRIDOR SUD 1", SKIPPED_HAZARD, "high hazard", "10 % → 10 %"]]
        assert text("campaign-report") == ("1 done, 0 below the target, 1 skipped; 12 m in 2.2 min; "
                                           "report in /reports/c-1")
        assert text("message") == "scan campaign succeeded: 1 room done"
        assert not driver.find_element(By.ID, "campaign-cancel").is_enabled()
        OUT.mkdir(parents=True, exist_ok=True)
        driver.save_screenshot(str(OUT / "fake_campaign.png"))
    finally:
        driver.quit()
        server.shutdown()
