"""birs_planner.ros.action.ServerGroup without a ROS master: one goal at a time across a node's
action servers, and a goal its server died with (respawn) aborted for its client."""
from types import SimpleNamespace

import pytest
import rospy
from actionlib_msgs.msg import GoalID, GoalStatus

from birs_planner.ros.action import ServerGroup

TEXT = "the server restarted during this goal"


class Params:
    """The parameter server."""

    def __init__(self, **values):
        self.values = dict(values)

    def get_param(self, key, default=None):
        return self.values.get(key, default)

    def set_param(self, key, value):
        self.values[key] = value

    def has_param(self, key):
        return key in self.values

    def delete_param(self, key):
        del self.values[key]


class FakeServer:
    """What ServerGroup uses of an ArrivalOrderActionServer."""

    def __init__(self, goal_id="g1", active=False, connections=1):
        self.current_goal = SimpleNamespace(get_goal_id=lambda: GoalID(id=goal_id, stamp=rospy.Time(12, 34)))
        self.active, self.preempt_request, self.started, self.results = active, False, False, []
        self.action_server = SimpleNamespace(status_list=[], ActionResultType=lambda: "result",
                                             result_pub=SimpleNamespace(get_num_connections=lambda: connections),
                                             publish_result=lambda status, result: self.results.append((status, result)))

    def is_active(self):
        return self.active

    def start(self):
        self.started = True


@pytest.fixture(autouse=True)
def ros_time(monkeypatch):
    monkeypatch.setattr(rospy.rostime, "_rostime_initialized", True)


def test_a_running_goal_is_remembered_and_claims_the_robot():
    params = Params()
    group = ServerGroup(TEXT, "node", params=params)
    seen = []
    other = FakeServer(active=True)
    group.remembered("b", other, lambda goal: None)
    run = group.remembered("a", FakeServer(goal_id="g7"), lambda goal: seen.append(dict(params.values)))
    run("goal")
    assert seen == [{"~active_goals/a": {"id": "g7", "secs": 12, "nsecs": 34}}]
    assert params.values == {} and other.preempt_request and group.active == "a"

    def fails(goal):
        raise RuntimeError("crash")
    with pytest.raises(RuntimeError):
        group.remembered("c", FakeServer(), fails)("goal")
    assert params.values == {}  # forgotten however the goal ends


def test_a_goal_the_previous_server_died_with_is_aborted_with_a_result():
    params = Params(**{"~active_goals/a": {"id": "g7", "secs": 12, "nsecs": 34}, "~active_goals/b": {"id": ""}})
    group = ServerGroup(TEXT, "node", params=params, status_s=10.0)
    group.sleep = lambda s: None
    a, b = FakeServer(), FakeServer()
    group.remembered("a", a, lambda goal: None)
    group.remembered("b", b, lambda goal: None)
    status = group.abort_orphan("a")
    assert status.goal_id.id == "g7" and status.goal_id.stamp == rospy.Time(12, 34)
    assert status.status == GoalStatus.ABORTED and status.text == TEXT
    tracker, = a.action_server.status_list
    assert tracker.status.status == GoalStatus.ABORTED and tracker.status.text == TEXT
    assert "~active_goals/a" not in params.values
    assert group.abort_orphan("b") is None and b.action_server.status_list == []  # no id: nothing to abort
    group.publish_orphan_result(a, status)
    assert a.results == [(status, "result")]


def test_start_starts_every_server_and_ends_only_the_orphans():
    params = Params(**{"~active_goals/a": {"id": "g7"}})
    group = ServerGroup(TEXT, "node", params=params)
    group.sleep = lambda s: None
    a, b = FakeServer(), FakeServer()
    group.remembered("a", a, lambda goal: None)
    group.remembered("b", b, lambda goal: None)
    group.start()
    assert a.started and b.started
    for _ in range(100):
        if a.results:
            break
        rospy.rostime.wallsleep(0.01)
    assert [s.goal_id.id for s, _ in a.results] == ["g7"] and b.results == []
