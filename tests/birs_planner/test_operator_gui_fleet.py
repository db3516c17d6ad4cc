"""Operator GUI with a fleet (birs_planner.gui.operator_gui against a fake fleet backend, no ROS
master): the nearest free robot for plan and navigate (idle, closest by its route, never a busy
one), a named robot validated against the fleet, 409 when no robot is free, cancel naming its
robot, share_room passed through, the robots and reservations in /api/status; the lone robot's
API unchanged; the node's conversion of /birs/fleet entries; and the page in headless Chromium:
the robot selector, every robot drawn in its state's colour and listed."""
import math
import time

import pytest

from birs_planner.planning import fleet

from birs_planner.gui import operator_gui as gui
from birs_planner.gui import api as gui_api
from test_operator_gui_api import OUT, ROOM_S1, ROOM_W, FakeBackend, chromium_driver, request, start_server

ROOM_E = dict(ROOM_W, id="e-id", name="E", long_name="CORRIDOR EST", label="CORRIDOR EST", center=[40.0, 15.0],
              footprint=[[38, 0], [42, 0], [42, 30], [38, 30]], hazard_level="none", construction_activity="")
ROOMS = {r["id"]: r for r in (ROOM_W, ROOM_S1, ROOM_E)}


class FleetBackend(FakeBackend):
    """Robots with fixed states; plans go straight from the start room's centre to the goal's
    (the route length of a robot is then its distance to its room's centre plus that leg).
    Every call is recorded with its fleet arguments."""

    def __init__(self, *states):
        super().__init__()
        self.states = list(states)

    def building(self):
        return {**super().building(), "rooms": [dict(r) for r in ROOMS.values()]}

    def robots(self):
        return [s.robot for s in self.states]

    def robot_states(self):
        return list(self.states)

    def plan(self, start, goal, robot=""):
        self.calls.append(("plan", start, goal, robot))
        if goal not in ROOMS:
            raise gui.RequestError(f"plan_semantic_path: unknown room {goal!r}")
        start = start or next(s.room_id for s in self.states if s.robot == robot)
        points = [ROOMS[start]["center"], ROOMS[goal]["center"]]
        return {"start": start, "goal": goal, "storey": "0", "semantic_path": [], "waypoints": points,
                "total_weight": math.dist(*points), "warning": False, "hazard_rooms": [], "avoided_hazards": [],
                "message": "ok"}

    def navigate(self, room, confirm_hazard, robot="", share_room=False):
        self.calls.append(("navigate", room, confirm_hazard, robot, share_room))
        return f"{robot} driving to {room}"

    def cancel(self, robot=""):
        self.calls.append(("cancel", robot))
        return f"cancel requested: {robot} stops"

    def status(self):
        s = super().status()
        s["pose"], s["pose_error"] = None, "a fleet: each robot's pose is under robots"
        s["robots"] = [{"name": r.robot, "x": r.x, "y": r.y, "yaw": r.yaw, "room": ROOMS[r.room_id]["label"],
                        "room_id": r.room_id, "state": r.state, "detail": r.detail, "goal_room": r.goal_room,
                        "route_rooms": list(r.route_rooms), "holding": r.holding,
                        "navigation": {"state": "active" if r.state == "driving" else "idle", "seq": 0,
                                       "robot": r.robot}} for r in self.states]
        s["reservations"] = [{"link": "D01", "robot": "jackal1"}]
        return s


def robot(name, x, y, state="idle", room_id="w-id", **fields):
    return fleet.RobotState(robot=name, x=x, y=y, room_id=room_id, state=state, **fields)


#: jackal1 drives and is next to S1; jackal2 is idle at the far end of W.
DRIVING_NEAR = robot("jackal1", 5.0, 5.5, state="driving", room_id="s1-id", detail="to E", goal_room="e-id",
                     route_rooms=["s1-id", "e-id"], holding="D01")
IDLE_FAR = robot("jackal2", 2.0, 28.0)


@pytest.fixture
def two_robots():
    backend = FleetBackend(DRIVING_NEAR, IDLE_FAR)
    server = start_server(backend)
    yield backend, server
    server.shutdown()


def test_navigate_without_robot_sends_the_nearest_free_one_not_a_driving_one(two_robots):
    backend, server = two_robots
    status, body, _ = request(server, "POST", "/api/navigate", {"room": "s1-id"})
    assert (status, body) == (200, {"message": "jackal2 driving to s1-id", "robot": "jackal2"})
    # only the free robot was planned for (a preview for it), then sent
    assert backend.calls == [("plan", "w-id", "s1-id", "jackal2"), ("navigate", "s1-id", False, "jackal2", False)]


def test_the_nearest_of_the_idle_robots_is_the_one_with_the_shortest_route():
    # jackal1 stands in W's far end, jackal2 in W near S1: by name jackal1 would come first
    backend = FleetBackend(robot("jackal1", 2.0, 29.0), robot("jackal2", 2.0, 14.0))
    server = start_server(backend)
    try:
        status, body, _ = request(server, "POST", "/api/navigate", {"room": "s1-id", "robot": ""})
    finally:
        server.shutdown()
    assert (status, body["robot"]) == (200, "jackal2")
    assert backend.calls[-1] == ("navigate", "s1-id", False, "jackal2", False)
    assert fleet.route_length((2.0, 14.0), [ROOM_W["center"], ROOM_S1["center"]]) < \
        fleet.route_length((2.0, 29.0), [ROOM_W["center"], ROOM_S1["center"]])


def test_a_named_robot_is_sent_whatever_its_state_with_share_room(two_robots):
    backend, server = two_robots
    status, body, _ = request(server, "POST", "/api/navigate",
                              {"room": "e-id", "robot": " jackal1 ", "confirm_hazard": True, "share_room": True})
    assert (status, body["robot"]) == (200, "jackal1")
    assert backend.calls == [("navigate", "e-id", True, "jackal1", True)]  # no plan: nothing to choose


@pytest.mark.parametrize("path, body, expected", [
    ("/api/navigate", {"room": "e-id", "robot": "jackal9"}, "robot: no robot 'jackal9' in the fleet (jackal1, jackal2)"),
    ("/api/plan", {"goal": "e-id", "robot": "jackal9"}, "robot: no robot 'jackal9' in the fleet (jackal1, jackal2)"),
    ("/api/cancel", {"robot": "jackal9"}, "robot: no robot 'jackal9' in the fleet (jackal1, jackal2)"),
    ("/api/navigate", {"room": "e-id", "robot": "9lives"}, "robot: '9lives' is not a robot name"),
    ("/api/navigate", {"room": "e-id", "robot": "jackal1/base_link"}, "is not a robot name"),
    ("/api/navigate", {"room": "e-id", "robot": 1}, "robot must be a string, got 1"),
    ("/api/navigate", {"room": "e-id", "robot": None}, "robot must be a string, got null"),
    ("/api/navigate", {"room": "e-id", "share_room": "yes"}, 'share_room must be true or false, got "yes"'),
    ("/api/navigate", {"room": "e-id", "robots": "jackal1"}, "unknown field(s): robots"),
    ("/api/cancel", {}, "missing field(s): robot (the robot whose goal to cancel: jackal1, jackal2)"),
    ("/api/cancel", {"robot": "  "}, "missing field(s): robot"),
])
def test_bad_or_missing_robots_are_rejected_naming_the_field(two_robots, path, body, expected):
    backend, server = two_robots
    status, reply, _ = request(server, "POST", path, body)
    assert status == 400, reply
    assert expected in reply["error"]
    assert backend.calls == []


def test_cancel_names_its_robot(two_robots):
    backend, server = two_robots
    status, body, _ = request(server, "POST", "/api/cancel", {"robot": "jackal1"})
    assert (status, body["message"]) == (200, "cancel requested: jackal1 stops")
    assert backend.calls == [("cancel", "jackal1")]


def test_no_free_robot_is_a_conflict_saying_why_each_was_passed_over():
    backend = FleetBackend(DRIVING_NEAR, robot("jackal2", math.nan, math.nan), robot("jackal3", 20.0, 50.0,
                                                                                      room_id=""))
    server = start_server(backend)
    try:
        status, body, _ = request(server, "POST", "/api/navigate", {"room": "s1-id"})
    finally:
        server.shutdown()
    assert status == 409
    assert body["error"] == ("no free robot for s1-id: jackal1 is driving (to E); jackal2's position is unknown; "
                             "jackal3: in no room (choose a robot, or wait for one to be idle)")
    assert [c[0] for c in backend.calls] == []  # nothing planned (no robot could be), nothing sent


def test_a_goal_the_planner_refuses_for_every_free_robot_is_a_bad_request_not_a_conflict(two_robots):
    backend, server = two_robots
    status, body, _ = request(server, "POST", "/api/navigate", {"room": "Narnia"})
    assert (status, body["error"]) == (400, "plan_semantic_path: unknown room 'Narnia'")
    assert [c[0] for c in backend.calls] == ["plan"]


def test_plan_without_robot_previews_the_route_of_the_nearest_free_robot(two_robots):
    backend, server = two_robots
    status, route, _ = request(server, "POST", "/api/plan", {"goal": "e-id"})
    assert (status, route["robot"], route["start"]) == (200, "jackal2", "w-id")
    assert backend.calls == [("plan", "w-id", "e-id", "jackal2")]  # the choosing plan is the answer
    backend.calls.clear()
    status, route, _ = request(server, "POST", "/api/plan", {"goal": "e-id", "start": "s1-id"})
    assert (status, route["robot"], route["start"]) == (200, "jackal2", "s1-id")
    assert backend.calls == [("plan", "w-id", "e-id", "jackal2"), ("plan", "s1-id", "e-id", "jackal2")]
    backend.calls.clear()
    status, route, _ = request(server, "POST", "/api/plan", {"goal": "e-id", "robot": "jackal1"})
    assert (status, route["robot"]) == (200, "jackal1")
    assert backend.calls == [("plan", "", "e-id", "jackal1")]


def test_status_lists_every_robot_and_the_reservations(two_robots):
    _, server = two_robots
    status, body, _ = request(server, "GET", "/api/status")
    assert status == 200
    assert [(r["name"], r["state"], r["room"]) for r in body["robots"]] == [
        ("jackal1", "driving", "CORRIDOR SUD 1"), ("jackal2", "idle", "CORRIDOR OUEST")]
    first = body["robots"][0]
    assert (first["x"], first["y"], first["goal_room"], first["route_rooms"], first["holding"], first["detail"]) == (
        5.0, 5.5, "e-id", ["s1-id", "e-id"], "D01", "to E")
    assert first["navigation"]["state"] == "active"
    assert body["reservations"] == [{"link": "D01", "robot": "jackal1"}]


# -- a lone robot: the API as before ----------------------------------------------------------------
def test_a_lone_robot_has_no_robots_and_takes_no_robot_name():
    backend = FakeBackend()
    server = start_server(backend)
    try:
        status, body, _ = request(server, "GET", "/api/status")
        assert (status, body["robots"], body["reservations"]) == (200, [], [])
        status, body, _ = request(server, "POST", "/api/navigate", {"room": "W", "robot": "jackal1"})
        assert (status, body["error"]) == (400, "robot: 'jackal1': this operator GUI drives a lone robot "
                                                "(its ~robots is empty)")
        assert backend.calls == []
        status, body, _ = request(server, "POST", "/api/navigate", {"room": "W", "robot": "", "share_room": True})
        assert (status, body) == (200, {"message": "driving to W", "robot": ""})
        assert request(server, "POST", "/api/cancel", {})[0] == 200
        status, route, _ = request(server, "POST", "/api/plan", {"goal": "W"})
        assert (status, route["robot"]) == (200, "")
    finally:
        server.shutdown()
    assert backend.calls == [("navigate", "W", False, "", True), ("cancel",), ("plan", "", "W")]


# -- helpers and parameters ------------------------------------------------------------------------------
def test_reservations_are_split_at_the_last_word():
    assert gui_api.parse_reservations(["D01 jackal1", "Porte est jackal2", "bogus"]) == [
        {"link": "D01", "robot": "jackal1"}, {"link": "Porte est", "robot": "jackal2"}]


def test_robots_parameter_is_validated():
    assert gui.GuiParams().robot_names == []
    assert gui.GuiParams(robots="jackal1, jackal2").robot_names == ["jackal1", "jackal2"]
    assert gui.GuiParams(robots=["jackal1"]).robot_names == ["jackal1"]
    with pytest.raises(ValueError, match="robots: jackal1 listed twice"):
        gui.GuiParams(robots="jackal1 jackal1")
    with pytest.raises(ValueError, match="robots: '/jackal1' is not a robot name"):
        gui.GuiParams(robots="/jackal1")


def test_a_fleet_entry_converts_to_a_robot_state_and_back():
    pytest.importorskip("genpy", reason="the messages need genpy (run pytest through tools/with_ros.sh)")
    from birs_msgs.msg import RobotStatus
    from birs_planner.ros import convert as ros_convert
    msg = RobotStatus(robot="jackal1", room_id="w-id", state="waiting", detail="waiting for D01 (held by jackal2)",
                      goal_room="e-id", route_links=["D01"], route_rooms=["s1-id", "e-id"], holding="")
    msg.pose.x, msg.pose.y, msg.pose.theta = 1.0, 2.0, 0.5
    msg.header.stamp.secs = 12
    state = ros_convert.robot_state_from_msg(msg)
    assert state == fleet.RobotState(robot="jackal1", x=1.0, y=2.0, yaw=0.5, room_id="w-id", state="waiting",
                                     detail="waiting for D01 (held by jackal2)", goal_room="e-id",
                                     route_links=["D01"], route_rooms=["s1-id", "e-id"], stamp=12.0)
    assert not state.free and state.has_pose
    back = ros_convert.robot_state_to_msg(state, "map")
    assert ros_convert.robot_state_from_msg(back) == state and back.header.frame_id == "map"


# -- the page in a real browser ----------------------------------------------------------------------------
def read_fresh(read, tries=10):
    """``read()`` again when the page redrew the elements it was reading (the status poll
    replaces lists and markers): a stale element is a reading too early, not a wrong page."""
    from selenium.common.exceptions import StaleElementReferenceException
    for attempt in range(tries):
        try:
            return read()
        except StaleElementReferenceException:
            if attempt == tries - 1:
                raise
            time.sleep(0.2)


def test_page_draws_and_lists_every_robot_and_sends_the_nearest_free_one():
    driver = chromium_driver()
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select, WebDriverWait
    backend = FleetBackend(DRIVING_NEAR, IDLE_FAR)
    server = start_server(backend)
    try:
        driver.get(server.url)
        wait = WebDriverWait(driver, 15)
        wait.until(lambda d: len(d.find_elements(By.CSS_SELECTOR, "#fleet-layer .fleet-robot")) == 2
                   and Select(d.find_element(By.ID, "destination")).options)
        marker = read_fresh(lambda: {e.get_attribute("data-robot"): e.get_attribute("class")
                                     for e in driver.find_elements(By.CSS_SELECTOR, "#fleet-layer .fleet-robot")})
        assert marker == {"jackal1": "fleet-robot robot-driving", "jackal2": "fleet-robot robot-idle"}
        labels = read_fresh(lambda: [t.text for t in driver.find_elements(By.CSS_SELECTOR, "#fleet-layer .fleet-label")])
        assert labels == ["jackal1", "jackal2"]
        points = read_fresh(lambda: driver.find_element(
            By.CSS_SELECTOR, "#fleet-layer .fleet-route[data-robot='jackal1']").get_attribute("points"))
        assert points.count(",") == 3  # the robot, then S1's and E's centres
        assert not driver.find_elements(By.CSS_SELECTOR, "#fleet-layer .fleet-route[data-robot='jackal2']")
        assert not driver.find_elements(By.ID, "robot-marker"), "no lone-robot marker in a fleet"
        robots = Select(driver.find_element(By.ID, "robot"))
        assert [o.text for o in robots.options] == ["nearest free robot", "jackal1", "jackal2"]
        assert robots.first_selected_option.text == "nearest free robot"
        items = read_fresh(lambda: [li.text for li in driver.find_elements(By.CSS_SELECTOR, "#fleet-list li")])
        assert items == ["jackal1: driving (to E), in CORRIDOR SUD 1, to CORRIDOR EST, holds D01",
                         "jackal2: idle, in CORRIDOR OUEST"]
        assert read_fresh(lambda: driver.find_element(By.ID, "reservations").text) == \
            "Narrow passages held: D01 by jackal1"
        assert not driver.find_element(By.ID, "pose").is_displayed()

        Select(driver.find_element(By.ID, "destination")).select_by_visible_text("CORRIDOR SUD 1 (S1)")
        driver.find_element(By.ID, "move").click()
        wait.until(lambda d: "moving to" in d.find_element(By.ID, "message").text)
        assert driver.find_element(By.ID, "message").text == "jackal2 moving to CORRIDOR SUD 1"
        assert backend.calls[-1] == ("navigate", "s1-id", False, "jackal2", False)

        robots.select_by_visible_text("jackal1")  # driving: its goal can be cancelled
        assert driver.find_element(By.ID, "cancel").is_enabled()
        driver.find_element(By.ID, "cancel").click()
        wait.until(lambda d: "cancel requested" in d.find_element(By.ID, "message").text)
        assert backend.calls[-1] == ("cancel", "jackal1")
        robots.select_by_visible_text("jackal2")
        assert not driver.find_element(By.ID, "cancel").is_enabled()
        OUT.mkdir(parents=True, exist_ok=True)
        driver.save_screenshot(str(OUT / "fake_fleet.png"))
    finally:
        driver.quit()
        server.shutdown()
