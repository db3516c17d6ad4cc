"""The operator page's storeys and lifts (issue 37; birs_planner.gui.storey_panel, its endpoints in
birs_planner.gui.operator_gui, the stack backend's side in gui.stack_backend, the messages' JSON in
gui.stack_json), no ROS master: the stack's active storey and the room lookups follow /birs/storey;
the robots at a lift, kept per robot; POST /api/lift/confirm reaches <robot namespace>/confirm_lift
only for a robot that waits for the supervisor (409 otherwise); POST /api/storey (robot carried) is
validated and a refusal is the map server's message as is; both under the access policy; and the
page in headless Chromium: it follows the storey (unless the supervisor chose one in the last
30 s), draws lifts and greyed stairs, shows a lift request's banner and confirms it, and sends the
spot picked on the map."""
import math
from types import SimpleNamespace

import pytest

from birs_planner.gui import operator_gui as gui
from birs_planner.gui import stack_json
from birs_planner.gui import storey_panel as sp
from birs_planner.gui.api import BackendUnavailable, Conflict, RequestError
from test_operator_gui_access import TOKEN, call
from test_operator_gui_api import ACTIVE_STOREY, OUT, UPPER_STOREY, FakeBackend, TwoStoreyBackend, request, \
    start_server
from test_operator_gui_backend import BUILDING, FakeStack

TOP_STOREY = "Niveau 2"  # no rooms: a storey the lift serves, to switch to
LIFT = {"id": "lift-a1", "name": "ASCENSEUR A1", "kind": "lift", "position": [17.0, 5.5],
        "storeys": [ACTIVE_STOREY, UPPER_STOREY, TOP_STOREY], "passable": True, "source": "IfcTransportElement"}
STAIR = {"id": "stair-1", "name": "ESCALIER 1", "kind": "stair", "position": [25.0, 5.5],
         "storeys": [ACTIVE_STOREY, UPPER_STOREY], "passable": False, "source": "IfcStair"}
#: What the waypoint follower sends (birs_planner.ros.lift_ride) without a lift interface, and with one.
WAITING = {"robot": "", "lift": "lift-a1", "lift_name": "ASCENSEUR A1", "from_storey": ACTIVE_STOREY,
           "to_storey": UPPER_STOREY, "position": [17.0, 5.5], "active": True,
           "message": f"robot at lift ASCENSEUR A1 on {ACTIVE_STOREY}: take it to {UPPER_STOREY}, then confirm"}
RIDING = dict(WAITING, robot="jackal2", message=f"jackal2 riding lift ASCENSEUR A1 from {ACTIVE_STOREY} to "
                                                f"{UPPER_STOREY}")


# -- storey_panel ---------------------------------------------------------------------------------------------
def test_confirm_lift_is_the_service_in_the_robots_namespace():
    assert sp.confirm_lift_service("") == "/confirm_lift"
    assert sp.confirm_lift_service("jackal1") == "/jackal1/confirm_lift"


def test_lift_requests_are_kept_per_robot_until_they_end():
    requests = sp.LiftRequests()
    requests.update(dict(WAITING))
    requests.update(dict(RIDING))
    assert [(r["robot"], r["needs_confirmation"], r["confirmed"]) for r in requests.active()] == [
        ("", True, False), ("jackal2", False, False)], "asking the supervisor: the message says confirm"
    requests.mark_confirmed("")
    assert requests.active()[0]["confirmed"]
    requests.update(dict(WAITING, to_storey=TOP_STOREY))  # a new request of that robot replaces its last one
    assert [(r["to_storey"], r["confirmed"]) for r in requests.active() if r["robot"] == ""] == [(TOP_STOREY, False)]
    requests.update(dict(WAITING, active=False, message=""))  # out of the lift: only its request ends
    assert [r["robot"] for r in requests.active()] == ["jackal2"]
    requests.update(dict(RIDING, robot="jackal3", active=False))  # never active: nothing to end
    assert [r["robot"] for r in requests.active()] == ["jackal2"]


def test_only_a_robot_that_waits_for_the_supervisor_can_be_confirmed():
    requests = sp.LiftRequests()
    with pytest.raises(Conflict, match=r"^jackal1 is not waiting at a lift: nothing to confirm$"):
        sp.request_to_confirm(requests.active(), "jackal1")
    requests.update(dict(WAITING))
    requests.update(dict(RIDING))
    assert sp.request_to_confirm(requests.active(), "")["to_storey"] == UPPER_STOREY
    with pytest.raises(Conflict, match=r"^jackal1 is not waiting at a lift: nothing to confirm \(at a lift now: "
                                       r"the robot at ASCENSEUR A1, jackal2 at ASCENSEUR A1\)$"):
        sp.request_to_confirm(requests.active(), "jackal1")
    with pytest.raises(Conflict, match=r"^jackal2 rides lift ASCENSEUR A1 with the lift's own interface: nothing"):
        sp.request_to_confirm(requests.active(), "jackal2")


@pytest.mark.parametrize("body, expected", [
    ({"storey": "Niveau 1"}, sp.StoreyRequest("Niveau 1")),
    ({"storey": " Niveau 1 ", "x": 2, "y": 15.5}, sp.StoreyRequest("Niveau 1", (2.0, 15.5, 0.0))),
    ({"storey": "Niveau 1", "x": -1.5, "y": 3.0, "yaw": 1.5}, sp.StoreyRequest("Niveau 1", (-1.5, 3.0, 1.5))),
    ({"storey": "Niveau 1", "x": None, "y": None}, sp.StoreyRequest("Niveau 1")),  # null: not given
])
def test_storey_bodies_with_or_without_the_spot(body, expected):
    assert sp.parse_storey_body(body) == expected


@pytest.mark.parametrize("body, expected", [
    ({}, "missing field(s): storey"),
    ({"storey": " "}, "storey must not be empty"),
    ({"storey": 1}, "storey must be a string, got 1"),
    ({"storey": "Niveau 1", "x": 2.0}, "give both x and y (the robot's spot on the map), or neither"),
    ({"storey": "Niveau 1", "yaw": 1.0}, "yaw needs the spot too: give x and y with it"),
    ({"storey": "Niveau 1", "x": "2", "y": 1}, 'x must be a finite number (metres on the map), got "2"'),
    ({"storey": "Niveau 1", "x": True, "y": 1}, "x must be a finite number (metres on the map), got true"),
    ({"storey": "Niveau 1", "x": 1, "y": math.inf}, "y must be a finite number (metres on the map), got Infinity"),
    ({"storey": "Niveau 1", "x": 1, "y": 1, "yaw": math.nan}, "yaw must be a finite number (the heading in radians)"),
    ({"storey": "Niveau 1", "z": 0}, "unknown field(s): z"),
])
def test_bad_storey_bodies_say_what_is_wrong(body, expected):
    with pytest.raises(RequestError) as err:
        sp.parse_storey_body(body)
    assert str(err.value).startswith(expected)


# -- the stack backend --------------------------------------------------------------------------------------------
class LiftStack(FakeStack):
    """FakeStack with the follower's confirm_lift and the map server's set_storey recorded."""

    def __init__(self, robots=(), poses=None):
        super().__init__(robots, poses)
        self.triggered, self.storey_requests = [], []
        self.trigger_answer = (True, "lift ride confirmed")  # the follower's (success, message)
        self.set_storey_reply = (True, "storey L0 -> L1 (carried): 10 x 10 cells", "L1")  # the map server's

    def trigger(self, service):
        self.triggered.append(service)
        if self.trigger_answer is None:
            raise BackendUnavailable(f"stack not running: {service} unavailable")
        return self.trigger_answer

    def call_set_storey(self, request):
        self.storey_requests.append(request)
        success, message, storey = self.set_storey_reply
        return type("SetStoreyResponse", (), {"success": success, "message": message, "storey": storey})


def test_the_active_storey_follows_birs_storey_and_the_robots_room_with_it():
    stack = LiftStack(poses={"": (1.0, 1.0, 0.0)})
    assert (stack.active_storey(), stack.status()["active_storey"], stack.status()["storey_change"]) == ("", "", None)
    stack.set_grid("L0 grid", "L0")
    assert stack.active_storey() == "L0" and stack.map_storey() == "L0", "before get_building: the grid's storey"
    stack.building()  # the planner says L0
    assert stack.status()["room"] == "West office" and stack.robot_room().id == "w-id"
    stack.set_storey_change("L0")  # the latched one at start-up
    stack.live_route = [[1.0, 1.0], [5.0, 1.0]]
    stack.set_storey_change("L1", previous="L0", transition="lift-a1")
    assert stack.status()["route"] == [], "the route drawn was of the storey left"
    stack.set_grid("L1 grid", "L1")
    status = stack.status()
    assert (status["active_storey"], status["map_storey"]) == ("L1", "L1")
    assert status["storey_change"] == {"storey": "L1", "previous": "L0", "transition": "lift-a1", "robot": ""}
    assert status["room"] == "Upstairs", "the same (x, y) is the room above now"
    assert stack.robot_room().id == "b1-id" and stack.semantic_map() == "L1 grid"
    stack.model = (BUILDING, "L0")  # a get_building answered before the planner heard the switch
    assert stack.active_storey() == "L1" and stack.room_label_at(1.0, 1.0) == "Upstairs"


def test_a_fleets_robots_are_looked_up_on_the_new_storey():
    stack = LiftStack(["jackal1"], poses={"jackal1": (5.0, 1.0, 0.0)})
    stack.building()
    assert [s.room_id for s in stack.robot_states()] == ["s1-id"]
    stack.set_storey_change("L1")
    assert [s.room_id for s in stack.robot_states()] == [""], "no room of L1 at (5, 1)"


def test_status_lists_the_robots_at_a_lift():
    stack = LiftStack()
    stack.lift_requests_heard.update(dict(WAITING))
    assert stack.status()["lift_requests"] == [{**WAITING, "needs_confirmation": True, "confirmed": False}]


def test_confirm_calls_the_followers_confirm_lift_and_marks_the_request():
    stack = LiftStack(["jackal1", "jackal2"])
    stack.lift_requests_heard.update(dict(WAITING, robot="jackal1"))
    assert stack.confirm_lift("jackal1") == "lift ride confirmed"
    assert stack.triggered == ["/jackal1/confirm_lift"] and stack.logged == ["operator_gui: lift ride confirmed"]
    assert stack.lift_requests()[0]["confirmed"]
    stack.trigger_answer = (False, "jackal1 is not waiting at a lift")
    with pytest.raises(Conflict, match="^jackal1 is not waiting at a lift$"):
        stack.confirm_lift("jackal1")
    lone = LiftStack()
    lone.confirm_lift()
    assert lone.triggered == ["/confirm_lift"]


def test_set_storey_sends_the_request_and_a_refusal_is_the_map_servers_message():
    stack = LiftStack()
    request = sp.StoreyRequest("L1", (2.0, 3.0, 0.5))
    assert stack.set_storey(request) == ("storey L0 -> L1 (carried): 10 x 10 cells", "L1")
    assert stack.storey_requests == [request]
    assert stack.logged == ["operator_gui: the robot carried to storey L1 at (2.00, 3.00): storey L0 -> L1 (carried): "
                            "10 x 10 cells"]
    refusal = "set_storey 'L1': the pose on storey L1: (2.00, 3.00) is in an occupied cell (concrete)"
    stack.set_storey_reply = (False, refusal, "L0")
    with pytest.raises(RequestError) as err:
        stack.set_storey(request)
    assert str(err.value) == refusal


# -- the messages' JSON ---------------------------------------------------------------------------------------------
def test_transitions_and_lift_requests_from_their_messages():
    pytest.importorskip("birs_msgs.msg", reason="the messages need the catkin devel space (tools/with_ros.sh)")
    from geometry_msgs.msg import Point
    from birs_msgs.msg import LiftRequest, Transition
    from birs_msgs.srv import GetBuildingResponse
    lift = Transition(id="lift-a1", name="ASCENSEUR A1", kind="lift", position=Point(17.0, 5.5, 0.0),
                      storeys=list(LIFT["storeys"]), passable=True, source="IfcTransportElement")
    stair = Transition(id="stair-1", name="ESCALIER 1", kind="stair", position=Point(25.0, 5.5, 0.0),
                       storeys=list(STAIR["storeys"]), passable=False, source="IfcStair")
    building = stack_json.building_to_json(GetBuildingResponse(name="b", transitions=[lift, stair]))
    assert building["transitions"] == [LIFT, STAIR]
    msg = LiftRequest(robot="", lift="lift-a1", lift_name="ASCENSEUR A1", from_storey=ACTIVE_STOREY,
                      to_storey=UPPER_STOREY, position=Point(17.0, 5.5, 0.0), active=True, message=WAITING["message"])
    assert stack_json.lift_request_to_json(msg) == WAITING
    assert stack_json.lift_request_to_json(LiftRequest(lift="site:hoist"))["lift_name"] == "site:hoist"


def test_the_node_asks_set_storey_in_the_map_frame_and_confirm_lift_with_a_trigger():
    pytest.importorskip("rospy", reason="the node needs rospy (run pytest through tools/with_ros.sh)")
    import rospy
    from birs_planner.ros import convert as rc
    from test_operator_gui_api import load_node
    node = load_node()
    rospy.rostime.set_rostime_initialized(True)  # rospy.Time.now() without a node: wall time
    sent = []
    fake = SimpleNamespace(p=SimpleNamespace(global_frame="map"), call_service=lambda service, srv_class, **request: (
        sent.append((service, srv_class.__name__, request)) or SimpleNamespace(success=False, message="not waiting")))
    node.RosBackend.call_set_storey(fake, sp.StoreyRequest(UPPER_STOREY, (60.0, 22.0, math.pi / 2), "jackal1"))
    service, srv, request = sent[-1]
    assert (service, srv) == ("/birs/set_storey", "SetStorey")
    assert (request["storey"], request["has_pose"], request["transition"], request["robot"]) == (
        UPPER_STOREY, True, "", "jackal1")
    pose = request["pose"]
    assert pose.header.frame_id == "map" and (pose.pose.pose.position.x, pose.pose.pose.position.y) == (60.0, 22.0)
    assert rc.quaternion_to_yaw(pose.pose.pose.orientation) == pytest.approx(math.pi / 2)
    assert not any(pose.pose.covariance), "none given: the map server's for a person's placement"
    node.RosBackend.call_set_storey(fake, sp.StoreyRequest(UPPER_STOREY))
    assert sent[-1][2]["has_pose"] is False
    assert node.RosBackend.trigger(fake, "/jackal1/confirm_lift") == (False, "not waiting")
    assert sent[-1] == ("/jackal1/confirm_lift", "Trigger", {})


# -- the endpoints ----------------------------------------------------------------------------------------------------
class StoreyBackend(TwoStoreyBackend):
    """Two storeys with rooms and a third one, a lift and a stair, the stack's storey switched by
    the test (``switch``), the robots at a lift (``requests``), confirm_lift and set_storey recorded."""

    def __init__(self):
        super().__init__()
        self.active, self.change, self.refusal = ACTIVE_STOREY, None, ""
        self.requests = sp.LiftRequests()

    def building(self):
        b = super().building()
        b["storeys"].append(TOP_STOREY)
        b["transitions"] = [dict(LIFT), dict(STAIR)]
        return b  # active_storey: the planner's, still the first storey

    def switch(self, storey, transition=""):
        self.change = {"storey": storey, "previous": self.active, "transition": transition, "robot": ""}
        self.active = storey

    def map_storey(self):
        return self.active

    def status(self):
        return {**super().status(), "active_storey": self.active, "map_storey": self.active,
                "storey_change": self.change, "lift_requests": self.requests.active()}

    def lift_requests(self):
        return self.requests.active()

    def confirm_lift(self, robot=""):
        self.calls.append(("confirm_lift", robot))
        self.requests.mark_confirmed(robot)
        return f"{robot or 'the robot'}: lift ride confirmed"

    def set_storey(self, request):
        self.calls.append(("set_storey", request))
        if self.refusal:
            raise RequestError(self.refusal)
        return f"storey {self.active} -> {request.storey} (carried)", request.storey


@pytest.fixture
def served():
    backend = StoreyBackend()
    server = start_server(backend)
    yield backend, server
    server.shutdown()


def test_confirm_reaches_the_waiting_robot_only(served):
    backend, server = served
    status, reply, _ = request(server, "POST", "/api/lift/confirm", {"robot": ""})
    assert status == 409 and reply["error"] == "the robot is not waiting at a lift: nothing to confirm"
    backend.requests.update(dict(WAITING))
    backend.requests.update(dict(RIDING))
    status, reply, _ = request(server, "POST", "/api/lift/confirm", {})
    assert (status, reply) == (200, {"success": True, "message": "the robot: lift ride confirmed", "robot": ""})
    status, reply, _ = request(server, "POST", "/api/lift/confirm", {"robot": "jackal2"})
    assert status == 409 and "with the lift's own interface: nothing to confirm" in reply["error"]
    status, reply, _ = request(server, "POST", "/api/lift/confirm", {"robot": "jackal9"})
    assert status == 409 and reply["error"].startswith("jackal9 is not waiting at a lift")
    status, reply, _ = request(server, "POST", "/api/lift/confirm", {"robot": "../x"})
    assert status == 400 and reply["error"] == "robot: '../x' is not a robot name (a letter, then letters, digits or _)"
    status, reply, _ = request(server, "POST", "/api/lift/confirm", {"robot": "", "storey": "x"})
    assert status == 400 and reply["error"] == "unknown field(s): storey"
    assert backend.calls == [("confirm_lift", "")]
    status, reply, _ = request(server, "GET", "/api/status")
    assert [(r["robot"], r["confirmed"]) for r in reply["lift_requests"]] == [("", True), ("jackal2", False)]


def test_carried_to_a_storey_reaches_set_storey_and_a_refusal_is_shown_as_is(served):
    backend, server = served
    status, reply, _ = request(server, "POST", "/api/storey", {"storey": UPPER_STOREY, "x": 2.0, "y": 15.0, "yaw": 0.5})
    assert (status, reply) == (200, {"success": True, "message": f"storey {ACTIVE_STOREY} -> {UPPER_STOREY} (carried)",
                                     "storey": UPPER_STOREY})
    backend.refusal = "set_storey 'Niveau 9': unknown storey 'Niveau 9' (storeys: Niveau 0, Niveau 1, Niveau 2)"
    status, reply, _ = request(server, "POST", "/api/storey", {"storey": "Niveau 9"})
    assert (status, reply) == (400, {"error": backend.refusal})
    status, reply, _ = request(server, "POST", "/api/storey", {"storey": UPPER_STOREY, "robot": "jackal1"})
    assert status == 400 and "this operator GUI drives a lone robot" in reply["error"]
    status, reply, _ = request(server, "POST", "/api/storey", {"storey": UPPER_STOREY, "y": 1.0})
    assert status == 400 and reply["error"].startswith("give both x and y")
    assert backend.calls == [("set_storey", sp.StoreyRequest(UPPER_STOREY, (2.0, 15.0, 0.5))),
                             ("set_storey", sp.StoreyRequest("Niveau 9"))]


def test_storey_endpoints_are_post_only_and_answer_503_with_the_stack_down(served):
    _, server = served
    for path in ("/api/lift/confirm", "/api/storey"):
        status, reply, _ = request(server, "GET", path)
        assert status == 405 and reply["error"] == f"no such API endpoint: GET {path}"

    class Down(FakeBackend):
        def set_storey(self, request):
            raise BackendUnavailable("stack not running: /birs/set_storey unavailable")

    server = start_server(Down())
    try:
        status, reply, _ = request(server, "POST", "/api/storey", {"storey": UPPER_STOREY})
        assert (status, reply) == (503, {"error": "stack not running: /birs/set_storey unavailable"})
    finally:
        server.shutdown()


def test_status_and_map_say_the_storeys(served):
    backend, server = served
    backend.switch(UPPER_STOREY, "lift-a1")
    status = request(server, "GET", "/api/status")[1]
    assert (status["active_storey"], status["map_storey"]) == (UPPER_STOREY, UPPER_STOREY)
    assert status["storey_change"] == {"storey": UPPER_STOREY, "previous": ACTIVE_STOREY, "transition": "lift-a1",
                                       "robot": ""}
    assert request(server, "GET", "/api/map")[1]["storey"] == UPPER_STOREY
    assert request(server, "GET", "/api/building")[1]["transitions"] == [LIFT, STAIR]
    lone = start_server(FakeBackend())  # a backend that says nothing of storeys: the server fills them
    try:
        status = request(lone, "GET", "/api/status")[1]
        assert (status["active_storey"], status["map_storey"], status["storey_change"], status["lift_requests"]) == (
            "", "", None, [])
        assert request(lone, "GET", "/api/map")[1]["storey"] == ""
    finally:
        lone.shutdown()


def test_storey_endpoints_from_the_network_need_the_token():
    backend = StoreyBackend()
    backend.requests.update(dict(WAITING))
    server = gui.OperatorGuiServer(backend, "0.0.0.0", 0, log=lambda _t: None, token=TOKEN).start()
    try:
        for path, body in (("/api/lift/confirm", {"robot": ""}), ("/api/storey", {"storey": UPPER_STOREY})):
            status, reply, _ = call(server, "POST", path, body)
            assert status == 401 and "token" in reply["error"], path
            status, _, _ = call(server, "POST", path, body, {"Authorization": f"Bearer {TOKEN}",
                                                             "Origin": "http://evil.example"})
            assert status == 403, path
            status, _, _ = call(server, "POST", path, body, {"Authorization": f"Bearer {TOKEN}"},
                                content_type="text/plain")
            assert status == 415, path
        assert backend.calls == []
        status, reply, _ = call(server, "POST", "/api/lift/confirm", {"robot": ""},
                                {"Authorization": f"Bearer {TOKEN}"})
        assert status == 200 and backend.calls == [("confirm_lift", "")]
    finally:
        server.shutdown()


# -- the page -------------------------------------------------------------------------------------------------------
def test_page_follows_the_storey_draws_lifts_confirms_a_ride_and_sends_a_carried_robot():
    from test_operator_gui_api import chromium_driver
    driver = chromium_driver()
    from selenium.webdriver.common.actions.action_builder import ActionBuilder
    from selenium.webdriver.common.by import By
    from selenium.common.exceptions import StaleElementReferenceException
    from selenium.webdriver.support.ui import Select, WebDriverWait
    backend = StoreyBackend()
    server = start_server(backend)
    el = lambda element_id: driver.find_element(By.ID, element_id)  # noqa: E731
    # read in one script: the status poll redraws the layers (and the selector) while the test looks
    shown = lambda: driver.execute_script("return document.getElementById('storey').value")  # noqa: E731

    def rooms():
        return set(driver.execute_script(
            "return [...document.querySelectorAll('#rooms-layer .room')].map((e) => e.dataset.roomId)"))

    def transitions():
        return dict(driver.execute_script("return [...document.querySelectorAll('#transitions-layer .transition')]"
                                          ".map((e) => [e.dataset.transitionId, e.getAttribute('class')])"))

    def storey_options():
        return driver.execute_script("return [...document.getElementById('storey').options].map((o) => o.text)")

    try:
        driver.get(server.url)
        wait = WebDriverWait(driver, 15, ignored_exceptions=[StaleElementReferenceException])
        wait.until(lambda d: rooms() and d.find_elements(By.ID, "map-image") and d.find_elements(By.ID, "robot-marker"))
        assert shown() == ACTIVE_STOREY and rooms() == {"w-id", "s1-id"}
        marks = transitions()
        assert set(marks) == {"lift-a1", "stair-1"}
        assert "impassable" in marks["stair-1"] and "impassable" not in marks["lift-a1"], "stairs greyed"
        labels = driver.execute_script(
            "return [...document.querySelectorAll('#transitions-layer .transition-label')].map((t) => t.textContent)")
        assert labels == ["ASCENSEUR A1", "ESCALIER 1"]
        assert el("lift-requests").text == ""

        # a robot at the lift without a lift interface: a banner, and the supervisor confirms
        backend.requests.update(dict(WAITING))
        wait.until(lambda d: d.find_elements(By.CSS_SELECTOR, "#lift-requests .lift-confirm"))
        banner = driver.find_element(By.CSS_SELECTOR, "#lift-requests .lift-request")
        assert WAITING["message"] in banner.text
        button = banner.find_element(By.CSS_SELECTOR, ".lift-confirm")
        assert button.text == f"Done: the robot is on {UPPER_STOREY}"
        assert "lift-busy" in transitions()["lift-a1"]
        OUT.mkdir(parents=True, exist_ok=True)
        driver.save_screenshot(str(OUT / "fake_lift_request.png"))
        button.click()
        wait.until(lambda d: "confirmed: switching the stack to Niveau 1" in el("lift-requests").text)
        assert backend.calls == [("confirm_lift", "")] and el("message").text == "the robot: lift ride confirmed"
        backend.requests.update(dict(RIDING))  # with a lift interface: said, nothing to confirm
        wait.until(lambda d: "jackal2 riding lift" in el("lift-requests").text)
        assert len(driver.find_elements(By.CSS_SELECTOR, "#lift-requests .lift-confirm")) == 0

        # the ride ends: the stack is on the storey above, and the page follows it with the new map
        backend.requests.update(dict(WAITING, active=False, message=""))
        backend.requests.update(dict(RIDING, active=False, message=""))
        backend.switch(UPPER_STOREY, "lift-a1")
        wait.until(lambda d: shown() == UPPER_STOREY and rooms() == {"b1-id", "b2-id"})
        wait.until(lambda d: d.find_elements(By.ID, "map-image") and d.find_elements(By.ID, "robot-marker"))
        assert driver.execute_script("return state.mapMeta.storey") == UPPER_STOREY, "the new storey's grid"
        assert el("message").text == f"the robot is on storey {UPPER_STOREY} now (lift ASCENSEUR A1)"
        assert not el("storey-note").is_displayed() and el("lift-requests").text == ""
        assert f"{UPPER_STOREY} (robot)" in storey_options()
        assert set(transitions()) == {"lift-a1", "stair-1"}

        # the supervisor looks at the ground floor: a switch now does not take the view away from it
        Select(el("storey")).select_by_value(ACTIVE_STOREY)
        backend.switch(TOP_STOREY)
        wait.until(lambda d: f"{TOP_STOREY} (robot)" in storey_options())
        assert shown() == ACTIVE_STOREY and rooms() == {"w-id", "s1-id"}
        assert el("message").text == (f"the robot is on storey {TOP_STOREY} now (carried); still showing "
                                      f"{ACTIVE_STOREY}, as you chose")
        assert el("storey-note").is_displayed() and not driver.find_elements(By.ID, "map-image")
        driver.execute_script("state.storeyPickedAt = Date.now() - 31000;")  # the choice is older than 30 s
        backend.switch(UPPER_STOREY, "lift-a1")
        wait.until(lambda d: shown() == UPPER_STOREY and d.find_elements(By.ID, "map-image"))

        # carried to the ground floor: the spot picked on the map (W's middle, (2, 15)), not a room selected
        Select(el("storey")).select_by_value(ACTIVE_STOREY)
        el("carried-open").click()
        assert el("carried-title").text == f"Robot carried to storey {ACTIVE_STOREY}"
        el("carried-pick").click()
        # the screen point of (2, 15), in view (the page's own transform: SVG y = maxy - y)
        px, py = driver.execute_script("""
            const svgY = state.bounds.maxy - 15, map = document.getElementById('map');
            map.scrollIntoView({block: 'center'});
            const ctm = map.getScreenCTM(), p = new DOMPoint(2, svgY).matrixTransform(ctm);
            return [Math.round(p.x), Math.round(p.y)];""")
        click = ActionBuilder(driver)
        click.pointer_action.move_to_location(px, py)
        click.pointer_action.click()
        click.perform()
        x, y = float(el("carried-x").get_attribute("value")), float(el("carried-y").get_attribute("value"))
        assert math.hypot(x - 2.0, y - 15.0) < 0.3, (x, y)
        assert el("attr-name").text == "–", "picking a spot selected the room under it"
        assert driver.find_elements(By.ID, "picked-spot")
        el("carried-yaw").send_keys("90")
        backend.refusal = (f"set_storey '{ACTIVE_STOREY}': the pose on storey {ACTIVE_STOREY}: ({x:.2f}, {y:.2f}) "
                           "is in an occupied cell (concrete)")
        el("carried-submit").click()
        wait.until(lambda d: "occupied cell" in el("message").text)
        assert el("message").text == backend.refusal and el("carried-form").is_displayed()
        backend.refusal = ""
        el("carried-submit").click()
        wait.until(lambda d: not el("carried-form").is_displayed())
        assert el("message").text == f"storey {UPPER_STOREY} -> {ACTIVE_STOREY} (carried)"
        sent = [c[1] for c in backend.calls if c[0] == "set_storey"]
        assert len(sent) == 2 and sent[0] == sent[1]
        assert sent[1].storey == ACTIVE_STOREY and sent[1].pose[:2] == (x, y)
        assert sent[1].pose[2] == pytest.approx(math.pi / 2)
        driver.save_screenshot(str(OUT / "fake_storey_followed.png"))
    finally:
        driver.quit()
        server.shutdown()
