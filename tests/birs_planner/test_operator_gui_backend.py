"""The operator GUI's stack backend without ROS (birs_planner.gui.stack_backend: what the
operator_gui node answers, how it combines a fleet's states, how it checks and sends goals),
with a fake stack in place of tf, services and action clients."""
import math
from types import SimpleNamespace

import pytest

from birs_planner.gui import stack_backend as sb
from birs_planner.gui.api import BackendUnavailable, RequestError
from birs_planner.planning import fleet


class FakeClock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


class FakeBuilding:
    """Rooms as axis-aligned boxes on one storey: what StackBackend asks of a Building."""

    def __init__(self, rooms):
        self.rooms = rooms  # id -> (label, storey, (x0, y0, x1, y1))

    def room(self, room_id):
        label, _, _ = self.rooms[room_id]  # KeyError when unknown, as Building.room
        return SimpleNamespace(id=room_id, label=label)

    def room_at(self, x, y, storey):
        for room_id, (label, s, (x0, y0, x1, y1)) in self.rooms.items():
            if s == storey and x0 <= x < x1 and y0 <= y < y1:
                return SimpleNamespace(id=room_id, label=label)
        return None


BUILDING = FakeBuilding({"w-id": ("West office", "L0", (0, 0, 4, 4)), "s1-id": ("S1", "L0", (4, 0, 8, 4)),
                         "b1-id": ("Upstairs", "L1", (0, 0, 4, 4))})
CLOCK = FakeClock()


class FakeNavigation(sb.NavigationProgress):
    def __init__(self, action, robot, lock, next_seq):
        super().__init__(action, robot, lock, next_seq, clock=CLOCK)
        self.sent, self.cancelled = [], 0

    def send_goal(self, seq, room, confirm_hazard, share_room):
        self.sent.append((seq, room, confirm_hazard, share_room))

    def cancel_goal(self):
        self.cancelled += 1


class FakeStack(sb.StackBackend):
    def __init__(self, robots=(), poses=None):
        self.logged = []
        super().__init__(list(robots), "navigate_to_room", FakeNavigation,
                         loginfo=lambda fmt, *args: self.logged.append(fmt % args))
        self.poses = poses or {}  # robot -> (x, y, yaw) or an exception: the tf lookup's error
        self.fetched = 0

    def building(self):
        self.fetched += 1
        self.model = (BUILDING, "L0")
        return {}

    def pose(self, robot=""):
        pose = self.poses.get(robot, LookupError(f"{robot or 'base_link'} does not exist"))
        if isinstance(pose, Exception):
            raise sb.PoseUnknown(pose)
        return pose


def up(stack):
    for nav in stack.navs.values():
        nav.on_status()
    return stack


def test_action_names_of_a_fleet_and_of_a_lone_robot():
    assert sb.action_names(["jackal1", "jackal2"], "/navigate_to_room") == {
        "jackal1": "/jackal1/navigate_to_room", "jackal2": "/jackal2/navigate_to_room"}
    assert sb.action_names([], "navigate_to_room") == {"": "navigate_to_room"}


def test_action_server_is_up_while_its_status_is_fresh():
    nav = FakeStack().navs[""]
    assert not nav.server_up() and nav.unavailable() == "stack not running: navigate_to_room action server unavailable"
    nav.on_status()
    CLOCK.t += sb.ACTION_STATUS_STALE_S - 0.1
    assert nav.server_up()
    CLOCK.t += 0.2
    assert not nav.server_up()


def test_goals_are_numbered_across_robots_and_old_goals_are_ignored():
    stack = up(FakeStack(["jackal1", "jackal2"]))
    one, two = stack.navs["jackal1"], stack.navs["jackal2"]
    one.send("w-id", True, False, "West office")
    two.send("s1-id", False, True, "S1")
    assert one.sent == [(1, "w-id", True, False)] and two.sent == [(2, "s1-id", False, True)]
    one.send("s1-id", False, False, "S1")
    assert one.snapshot() == {"state": "active", "goal": "s1-id", "goal_label": "S1", "message": "",
                              "feedback": None, "seq": 3, "robot": "jackal1"}
    one.on_feedback(1, {"current_room": "old"})  # the replaced goal's
    assert not one.finish(1, "aborted", "old goal")
    assert one.snapshot()["feedback"] is None and one.active()
    one.on_feedback(3, {"current_room": "w-id"})
    assert one.finish(3, "succeeded", "arrived")
    assert one.snapshot()["state"] == "succeeded" and one.snapshot()["message"] == "arrived"
    assert one.snapshot()["feedback"] == {"current_room": "w-id"} and not one.active()


def test_cancel_only_cancels_an_active_goal():
    lone, fleet_stack = up(FakeStack()), up(FakeStack(["jackal1"]))
    assert lone.cancel() == "no goal to cancel" and fleet_stack.cancel("jackal1") == "jackal1: no goal to cancel"
    lone.navs[""].send("w-id", False, False, "West office")
    fleet_stack.navs["jackal1"].send("w-id", False, False, "West office")
    assert lone.cancel() == "cancel requested: the robot stops"
    assert fleet_stack.cancel("jackal1") == "cancel requested: jackal1 stops"
    assert lone.navs[""].cancelled == 1 and fleet_stack.navs["jackal1"].cancelled == 1


def test_navigate_needs_the_action_server_and_names_the_room():
    stack = FakeStack()
    with pytest.raises(BackendUnavailable, match="navigate_to_room action server unavailable"):
        stack.navigate("w-id", False)
    up(stack)
    assert stack.navigate("w-id", True, share_room=True) == "driving to West office"
    assert stack.fetched == 1  # the label needs the building
    assert stack.navs[""].sent == [(1, "w-id", True, True)]
    assert stack.logged == ["operator_gui: goal West office sent (confirm_hazard=True, share_room=True)"]
    assert stack.navigate("nowhere", False) == "driving to nowhere"  # unknown: the stack names the problem


def test_navigate_in_a_fleet_sends_to_that_robot_and_shows_its_progress():
    stack = up(FakeStack(["jackal1", "jackal2"]))
    assert stack.navigate("s1-id", False, "jackal2") == "jackal2 driving to S1"
    assert stack.navs["jackal2"].sent and not stack.navs["jackal1"].sent
    assert stack.logged == ["operator_gui: jackal2: goal S1 sent (confirm_hazard=False, share_room=False)"]
    assert stack.status()["navigation"]["robot"] == "jackal2"


def test_robot_states_combine_the_fleet_message_tf_and_the_page_goals():
    stack = up(FakeStack(["jackal1", "jackal2", "jackal3"], poses={"jackal1": (5.0, 1.0, 0.5)}))
    stack.model = (BUILDING, "L0")
    stack.set_fleet([fleet.RobotState(robot="jackal1", x=1.0, y=1.0, state="idle"),
                     fleet.RobotState(robot="jackal2", x=2.0, y=2.0, room_id="w-id", state="idle"),
                     fleet.RobotState(robot="stranger", state="idle")],
                    ["D01 jackal1", "Opening 2 jackal2", "bad"])
    one, two, three = stack.robot_states()
    # tf's pose is fresher than the fleet's; the room is looked up at it on the active storey
    assert (one.x, one.y, one.yaw, one.room_id, one.state) == (5.0, 1.0, 0.5, "s1-id", "idle")
    assert (two.x, two.y, two.room_id) == (2.0, 2.0, "w-id")
    assert three.state == "unknown" and math.isnan(three.x)
    assert three.detail == "not in /birs/fleet: no status from its waypoint follower"
    assert stack.status()["reservations"] == [{"link": "D01", "robot": "jackal1"},
                                              {"link": "Opening 2", "robot": "jackal2"}]
    stack.navigate("w-id", False, "jackal2")  # sent by the page, not yet driving: not free
    two = stack.robot_states()[1]
    assert (two.state, two.detail) == ("driving", "goal sent, not yet reported by its follower")


def test_fleet_status_lists_the_robots_not_one_pose():
    stack = up(FakeStack(["jackal1"], poses={"jackal1": (1.0, 1.0, 0.0)}))
    status = stack.status()
    assert status["pose"] is None and status["pose_error"] == "a fleet: each robot's pose is under robots"
    robot = status["robots"][0]
    assert robot["room"] == "" and robot["room_id"] == ""  # the building is not fetched by status
    stack.model = (BUILDING, "L0")
    robot = stack.status()["robots"][0]
    assert (robot["name"], robot["room"], robot["room_id"], robot["state"]) == ("jackal1", "West office", "w-id",
                                                                                 "unknown")
    assert robot["navigation"]["state"] == "idle" and robot["navigation"]["robot"] == "jackal1"


def test_lone_status_has_the_pose_its_room_and_the_stack_state():
    stack = FakeStack(poses={"": (5.0, 1.0, 0.25)})
    stack.set_equipment({"id": "q1", "name": "old"})
    stack.set_equipment({"id": "q1", "name": "new"})
    status = stack.status()
    assert status["pose"] == {"x": 5.0, "y": 1.0, "yaw": 0.25} and status["room"] == ""  # no building yet
    assert status["equipment"] == [{"id": "q1", "name": "new"}] and status["robots"] == []
    assert status["stack"] == {"ok": False,
                               "message": "stack not running: navigate_to_room action server unavailable"}
    stack.model = (BUILDING, "L0")
    up(stack)
    status = stack.status()
    assert status["room"] == "S1" and status["stack"] == {"ok": True, "message": ""}


def test_pose_error_is_the_first_line_or_the_error_type():
    stack = FakeStack(poses={"": LookupError("frame base_link\ndoes not exist")})
    assert stack.status()["pose_error"] == "frame base_link"
    stack.poses[""] = LookupError()
    assert stack.status()["pose_error"] == "LookupError"


def test_every_action_server_down_is_named():
    stack = FakeStack(["jackal1", "jackal2"])
    assert stack.status()["stack"]["message"] == ("stack not running: /jackal1/navigate_to_room, "
                                                  "/jackal2/navigate_to_room action servers unavailable")


def test_robot_room_says_why_there_is_no_start_room():
    stack = FakeStack(["jackal1"], poses={"": (1.0, 1.0, 0.0), "jackal1": (40.0, 40.0, 0.0)})
    assert stack.robot_room().id == "w-id" and stack.fetched == 1
    with pytest.raises(RequestError, match=r"^jackal1 at \(40.00, 40.00\) is in no room of storey L0: choose a start"):
        stack.robot_room("jackal1")
    stack.poses[""] = LookupError("no map frame")
    with pytest.raises(RequestError, match=r"^the robot's position is unknown \(no map frame\): choose a start room$"):
        stack.robot_room()


def test_semantic_map_until_received_and_labels():
    stack = FakeStack()
    with pytest.raises(BackendUnavailable, match="no /semantic_map received yet"):
        stack.semantic_map()
    stack.grid = object()
    assert stack.semantic_map() is stack.grid
    assert stack.room_label("b1-id") == "Upstairs" and stack.room_label("gone") == "gone"
    assert stack.room_label_at(5.0, 1.0) == "S1" and stack.room_label_at(50.0, 1.0) == ""
    assert stack.robots() == [] and FakeStack(["a", "b"]).robots() == ["a", "b"]
