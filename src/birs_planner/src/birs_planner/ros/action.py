"""Action plumbing both sides of a NavigateToRoom goal use: a server that says what happens to
every goal and why, and a client that works from a process started a moment ago under sim time.

Why a goal from a new client process went missing (issue 33: the second goal of a shell loop,
one client process per goal, recalled in 3 of 5 runs): under sim time a process's ROS time is
0 until its first /clock arrives. A client that sends its goal before then stamps it 0 and, with
a fixed node name, makes the same goal id as the previous process did (``/send_goal-1-0.0``);
and every ROS-time timeout it computed before then (``wait_for_server(d)``, ``wait_for_result(d)``,
``send_goal_and_wait``) ends at once when the clock jumps to the simulation's time: the script
gives up, publishes a goal before it is connected (lost: the server never hears it) or cancels it
while it is pending (RECALLED, no text, nothing in the server's log). :func:`navigate` waits for
the clock first and times out on the wall clock. :class:`ArrivalOrderActionServer` takes a goal
whose id a finished goal had as the new goal it is, orders goals by arrival (actionlib's
SimpleActionServer cancels a goal stamped before the current one: stamps from different
processes do not compare) and logs every goal, cancel, recall and preemption with who sent it.
:class:`ServerGroup` runs one goal at a time across a node's servers and tells the client of a
goal whose server died (a respawned node) instead of leaving it waiting.
"""
import copy
import threading
import time

import actionlib
from actionlib.status_tracker import StatusTracker
import rospy
from actionlib_msgs.msg import GoalID, GoalStatus

TERMINAL = frozenset((GoalStatus.PREEMPTED, GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.REJECTED,
                      GoalStatus.RECALLED, GoalStatus.LOST))
STATE_NAMES = {v: k for k, v in vars(GoalStatus).items() if k.isupper() and isinstance(v, int)}


def _sender(msg):
    return getattr(msg, "_connection_header", {}).get("callerid", "?")


class ArrivalOrderActionServer(actionlib.SimpleActionServer):
    """SimpleActionServer (execute callback, one goal at a time): the goal that arrived last wins,
    and the log says what happened to each goal and why."""

    def __init__(self, name, action_spec, execute_cb, log_name, announce=False, group=None):
        """``announce``: publish each goal as it starts executing on ``<name>/accepted_goal`` (the
        action's goal message, with the id its status and result carry). Watchers (the merger's
        missions) follow that, not ``<name>/goal``: a client process that sends its goal right
        after connecting to the server, and exits, may be gone before their connection to it is
        made. ``group`` (:class:`ServerGroup`): one goal at a time across its servers, the running
        goal's id kept across a restart (then start the servers with ``group.start()``)."""
        self.accepted_pub = None
        if group is not None:
            execute_cb = group.remembered(name, self, execute_cb)
        super().__init__(name, action_spec, execute_cb, auto_start=False)
        self.log_name = log_name
        if announce:
            self.accepted_pub = rospy.Publisher(rospy.remap_name(name) + "/accepted_goal",
                                                self.action_server.ActionGoal, queue_size=10)
        # the ActionServer subscribes to <name>/goal and <name>/cancel with these in start()
        self._actionlib_goal_callback = self.action_server.internal_goal_callback
        self._actionlib_cancel_callback = self.action_server.internal_cancel_callback
        self.action_server.internal_goal_callback = self._on_goal_message
        self.action_server.internal_cancel_callback = self._on_cancel_message

    def _on_goal_message(self, action_goal):
        goal_id = action_goal.goal_id
        name = goal_id.id or "without id (e.g. rostopic pub)"
        rospy.loginfo("%s: goal %s from %s", self.log_name, name, _sender(action_goal))
        with self.action_server.lock:
            for tracker in self.action_server.status_list[:]:
                if not goal_id.id or tracker.status.goal_id.id != goal_id.id:
                    continue
                if tracker.status.status == GoalStatus.RECALLING:
                    rospy.logwarn("%s: goal %s is recalled: a cancel for it came before the goal (a client that "
                                  "gave up at once, e.g. a ROS-time timeout computed before its first /clock)",
                                  self.log_name, name)
                elif tracker.status.status in TERMINAL:
                    # a new process with the same node name sent its goal before its first /clock:
                    # the same id as the finished goal, which would make actionlib ignore this one
                    rospy.logwarn("%s: goal %s has the id of a finished goal (sent before the client's first "
                                  "/clock?); it is taken as the new goal it is", self.log_name, name)
                    self.action_server.status_list.remove(tracker)
                else:
                    rospy.logwarn("%s: goal %s is ignored: a goal with this id is pending or running",
                                  self.log_name, name)
            if goal_id.stamp != rospy.Time() and goal_id.stamp <= self.action_server.last_cancel:
                rospy.logwarn("%s: goal %s is recalled: stamped %.3f, at or before a cancel of every goal up to "
                              "%.3f", self.log_name, name, goal_id.stamp.to_sec(),
                              self.action_server.last_cancel.to_sec())
        self._actionlib_goal_callback(action_goal)

    def _on_cancel_message(self, goal_id):
        what = f"goal {goal_id.id}" if goal_id.id else (
            "every goal" if goal_id.stamp.is_zero() else f"every goal stamped up to {goal_id.stamp.to_sec():.3f}")
        rospy.loginfo("%s: cancel of %s requested by %s", self.log_name, what, _sender(goal_id))
        self._actionlib_cancel_callback(goal_id)

    def accept_new_goal(self):
        goal = super().accept_new_goal()
        if self.accepted_pub is not None and self.current_goal.goal is not None:
            announced = copy.copy(self.current_goal.goal)
            announced.goal_id = self.current_goal.get_goal_id()  # an id-less goal gets one from actionlib
            self.accepted_pub.publish(announced)
        return goal

    def finish(self, outcome, result, text):
        """End the current goal: ``outcome`` "succeeded", "preempted" or "aborted"."""
        {"succeeded": self.set_succeeded, "preempted": self.set_preempted, "aborted": self.set_aborted}[outcome](
            result, text)

    def internal_goal_callback(self, goal):
        """The goal that arrived last preempts the current one and replaces a pending one."""
        with self.execute_condition:
            pending = self.next_goal
            if pending.get_goal() and pending != self.current_goal:
                rospy.logwarn("%s: goal %s is recalled before it started: goal %s arrived after it",
                              self.log_name, pending.get_goal_id().id, goal.get_goal_id().id)
                pending.set_canceled(None, f"replaced before it started by goal {goal.get_goal_id().id}")
            self.next_goal = goal
            self.new_goal = True
            self.new_goal_preempt_request = False
            if self.is_active():
                rospy.loginfo("%s: goal %s preempts goal %s", self.log_name, goal.get_goal_id().id,
                              self.current_goal.get_goal_id().id)
                self.preempt_request = True
            self.execute_condition.notify()


class ServerGroup:
    """A node's action servers driving one robot: a goal that starts on one preempts the goal
    running on another. And goals that outlive the process of their server (a respawned node):
    while a goal runs, its id is kept in the parameter ``<key>/<action>``; a server that starts
    and finds one aborts it (status ABORTED with ``text``, listed ``status_s`` s, and a result once
    the client has reconnected), so the client is told instead of waiting, and a re-sent goal runs
    normally. ``params``: get_param, set_param, has_param, delete_param (rospy's)."""

    def __init__(self, text, log_name, key="~active_goals", status_s=10.0, params=rospy):
        self.text = text
        self.log_name = log_name
        self.key = key
        self.status_s = status_s
        self.params = params
        self.servers = {}  # action name -> server, in the order they were made
        self.active = None  # name of the server whose goal started last
        self.sleep = time.sleep

    def remembered(self, name, server, execute):
        """``execute`` claiming the robot (:meth:`claim`), with the goal's id kept in ``<key>/<name>``
        while it runs, so a respawned server can abort a goal its predecessor died with."""
        self.servers[name] = server

        def run(goal):
            goal_id = server.current_goal.get_goal_id()
            key = f"{self.key}/{name}"
            self.params.set_param(key, {"id": goal_id.id, "secs": goal_id.stamp.secs, "nsecs": goal_id.stamp.nsecs})
            try:
                self.claim(name)
                execute(goal)
            finally:
                if self.params.has_param(key):
                    self.params.delete_param(key)
        return run

    def claim(self, name):
        """A new goal on server ``name`` preempts the other servers' goals."""
        for other_name, other in self.servers.items():
            if other_name != name and other.is_active():
                rospy.loginfo("%s: a %s goal preempts the running %s goal", self.log_name, name, self.active)
                other.preempt_request = True
        self.active = name

    def abort_orphan(self, name):
        """The GoalStatus (ABORTED) of a goal the previous server died with, listed in the new
        server's status so its client learns what happened instead of waiting forever; else None."""
        key = f"{self.key}/{name}"
        saved = self.params.get_param(key, None)
        if not isinstance(saved, dict) or not saved.get("id"):
            return None
        self.params.delete_param(key)
        status = GoalStatus(goal_id=GoalID(id=str(saved["id"]), stamp=rospy.Time(int(saved.get("secs", 0)),
                                                                               int(saved.get("nsecs", 0)))),
                            status=GoalStatus.ABORTED, text=self.text)
        tracker = StatusTracker(status.goal_id, GoalStatus.ABORTED)
        tracker.status.text = self.text
        tracker.handle_destruction_time = rospy.Time.now() + rospy.Duration(self.status_s)  # listed a while
        self.servers[name].action_server.status_list.append(tracker)
        rospy.logwarn("%s: restarted while %s goal %s was running: aborted", self.log_name, name, saved["id"])
        return status

    def publish_orphan_result(self, server, status):
        """The result that ends the orphan goal for its client, once the client has reconnected."""
        deadline = time.monotonic() + self.status_s
        while time.monotonic() < deadline and server.action_server.result_pub.get_num_connections() == 0:
            self.sleep(0.1)
        self.sleep(0.5)  # let the status with ABORTED reach the client first
        server.action_server.publish_result(status, server.action_server.ActionResultType())

    def start(self):
        """Abort the orphan goals, start the servers, then end the orphans for their clients."""
        orphans = {name: self.abort_orphan(name) for name in self.servers}
        for server in self.servers.values():
            server.start()
        for name, status in orphans.items():
            if status is not None:
                threading.Thread(target=self.publish_orphan_result, daemon=True,
                                 args=(self.servers[name], status)).start()


def navigate(goal, action="navigate_to_room", server_timeout=60.0, result_timeout=600.0, feedback=None):
    """Send one NavigateToRoom ``goal`` from this process and wait for its end, on the wall clock.
    Returns (state, status text, result or None); the state is LOST when the server never came
    (rospy.ROSException names what was missing), PREEMPTED/RECALLED when ``result_timeout``
    passed (the goal is cancelled then). rospy must be initialised."""
    from birs_msgs.msg import NavigateToRoomAction
    from birs_planner.ros.wait import wait_for_clock
    started = time.monotonic()
    wait_for_clock(server_timeout)  # before any ROS-time stamp or timeout (see the module docstring)
    client = actionlib.SimpleActionClient(action, NavigateToRoomAction)
    while not client.wait_for_server(rospy.Duration(0.2)):
        if rospy.is_shutdown() or time.monotonic() - started > server_timeout:
            raise rospy.ROSException(f"no {rospy.resolve_name(action)} action server within {server_timeout:.0f} s")
    client.send_goal(goal, feedback_cb=feedback)
    deadline = time.monotonic() + result_timeout
    try:
        while not client.wait_for_result(rospy.Duration(0.2)):
            if rospy.is_shutdown() or time.monotonic() > deadline:
                client.cancel_goal()
                client.wait_for_result(rospy.Duration(5.0))
                break
    except KeyboardInterrupt:  # Ctrl-C: the robot stops rather than drive on without its client
        client.cancel_goal()
        raise
    return client.get_state(), client.get_goal_status_text(), client.get_result()
