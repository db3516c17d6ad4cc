"""The campaign server's hooks (planning.campaign_run.CampaignRunner's): each robot's
navigate_to_room and move_base actions, the merger's measured coverage, the planner server's
record_campaign and mark_visited, tf for the robots' poses.

Every wait is on the wall clock and polls ``cancelled()``, so a cancel stops the robot at once
(the running goal is cancelled) and a stopped simulation clock cannot hang the campaign."""
import math
import threading
import time

import actionlib
import rospy
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal

from birs_msgs.msg import NavigateToRoomAction, NavigateToRoomGoal
from birs_msgs.srv import GetRoomCoverage, MarkVisited, RecordCampaign
from birs_planner.navigation.legs import failure_kind
from birs_planner.planning import fleet
from birs_planner.planning.campaign_run import PREEMPTED, RESTARTED, UNREACHABLE, Drive
from birs_planner.ros.action import STATE_NAMES
from birs_planner.ros.convert_campaign import campaign_to_msg
from birs_planner.ros.wait import wait_for_service

SERVICE_ERRORS = (rospy.ServiceException, rospy.ROSException)


class CampaignDrive:
    """Hooks of one campaign run. ``names``: action, service and frame names (the node's
    parameters); ``clock``: the stack's date clock (planning.clock); ``cancelled()``."""

    def __init__(self, names, clock, cancelled, progress, tf_buffer, show=None):
        """``show(campaign, building)``: after every change of state (rviz markers)."""
        self.names, self.clock, self.is_cancelled, self.progress_cb = names, clock, cancelled, progress
        self.show = show
        self.tf = tf_buffer
        self.clients = {}
        self.client_lock = threading.Lock()
        self.started = time.monotonic()
        self.start_rooms = {}  # robot -> room id it started in (return_to_start)
        self.building = None  # labels for the saved campaign
        self.failed_saves = 0

    # -- the runner's hooks ---------------------------------------------------------------------------
    def now(self):
        return self.clock.now()

    def elapsed(self):
        return time.monotonic() - self.started

    def cancelled(self):
        return self.is_cancelled() or rospy.is_shutdown()

    def progress(self, campaign, robot, room, coverage):
        self.progress_cb(campaign, robot, room, coverage)

    def coverage(self, room_id):
        """The merger's measured coverage of the room over this merge (0-1), or None."""
        try:
            wait_for_service(self.names.coverage_service, timeout=5.0)
            r = rospy.ServiceProxy(self.names.coverage_service, GetRoomCoverage)(since=rospy.Time(0))
        except SERVICE_ERRORS as exc:
            rospy.logwarn_throttle(10.0, "campaign_server: no coverage from %s: %s", self.names.coverage_service, exc)
            return None
        if not r.success:
            return None
        return next((c.total for c in r.rooms if c.room_id == room_id), 0.0)

    def save(self, campaign):
        """record_campaign; retried a while (a planner server restarting), then logged. Nothing
        while this node shuts down: the database keeps the state of the last room, which the
        restarted server resumes from (the runner ends the rest "cancelled" on the way out)."""
        if rospy.is_shutdown():
            return False
        if self.show is not None and self.building is not None:
            self.show(campaign, self.building)
        msg = campaign_to_msg(campaign, self.building)
        deadline = time.monotonic() + self.names.save_timeout
        while True:
            try:
                wait_for_service(self.names.record_service, timeout=2.0)
                r = rospy.ServiceProxy(self.names.record_service, RecordCampaign)(campaign=msg)
                if r.success:
                    return True
                rospy.logerr("campaign_server: campaign %s not saved: %s", campaign.id, r.message)
                return False
            except SERVICE_ERRORS as exc:
                if time.monotonic() > deadline or rospy.is_shutdown():
                    self.failed_saves += 1
                    rospy.logerr("campaign_server: campaign %s not saved (%s unavailable: %s)", campaign.id,
                                 self.names.record_service, exc)
                    return False
                time.sleep(1.0)

    def scanned(self, robot, room_id):
        try:
            wait_for_service(self.names.mark_service, timeout=5.0)
            r = rospy.ServiceProxy(self.names.mark_service, MarkVisited)(rooms=[room_id], time="", robot=robot)
            if not r.success:
                rospy.logwarn("campaign_server: mark_visited %s: %s", room_id, r.message)
        except SERVICE_ERRORS as exc:
            rospy.logwarn("campaign_server: mark_visited unavailable: %s", exc)

    def navigate(self, robot, room_id, confirm_hazard):
        goal = NavigateToRoomGoal(room=room_id, confirm_hazard=confirm_hazard)
        state, text, result = self._run(robot, self.names.navigate_action, NavigateToRoomAction, goal,
                                        self.names.navigate_timeout)
        distance = result.distance_m if result is not None else 0.0
        if state == GoalStatus.SUCCEEDED:
            return Drive("", text, distance)
        if state in (GoalStatus.PREEMPTED, GoalStatus.RECALLED) and self.cancelled():
            return Drive(PREEMPTED, text, distance)
        if state == GoalStatus.LOST:
            return Drive(UNREACHABLE, text, distance)
        message = (result.message if result is not None and result.message else text) or STATE_NAMES.get(state, "")
        kind = failure_kind(message)
        if kind == RESTARTED:  # a follower or planner server restarting: give it time before the retry
            try:
                wait_for_service(self.names.ns + "/plan_semantic_path", timeout=self.names.server_timeout)
            except SERVICE_ERRORS:
                pass
        return Drive(kind, message, distance)

    def drive_to(self, robot, x, y):
        goal = MoveBaseGoal(target_pose=PoseStamped())
        goal.target_pose.header.frame_id = self.names.global_frame
        goal.target_pose.pose.position.x, goal.target_pose.pose.position.y = x, y  # no orientation: any heading
        track = {"last": None, "m": 0.0}

        def feedback(f):
            p = f.base_position.pose.position
            if track["last"] is not None:
                track["m"] += math.hypot(p.x - track["last"][0], p.y - track["last"][1])
            track["last"] = (p.x, p.y)
        state, text, _ = self._run(robot, self.names.move_base_action, MoveBaseAction, goal,
                                   self.names.viewpoint_timeout, feedback)
        if state == GoalStatus.SUCCEEDED:
            return Drive("", text, track["m"])
        if self.cancelled():
            return Drive(PREEMPTED, text, track["m"])
        kind = RESTARTED if failure_kind(text or "") == RESTARTED else UNREACHABLE
        return Drive(kind, text or STATE_NAMES.get(state, "failed"), track["m"])

    def return_to_start(self, robot):
        room = self.start_rooms.get(robot)
        if room:
            drive = self.navigate(robot, room, False)
            if drive.failure:
                rospy.logwarn("campaign_server: %s did not return to its start room: %s", robot or "the robot",
                              drive.text)

    # -- ROS plumbing -------------------------------------------------------------------------------
    def pose(self, robot):
        """(x, y) of the robot in the map frame (tf), raising tf2_ros.TransformException."""
        t = self.tf.lookup_transform(self.names.global_frame, fleet.prefixed_frame(robot, self.names.base_frame),
                                     rospy.Time(0), rospy.Duration(2.0))
        return t.transform.translation.x, t.transform.translation.y

    def _client(self, robot, action, spec):
        key = (robot, action)
        with self.client_lock:
            if key not in self.clients:
                self.clients[key] = actionlib.SimpleActionClient(fleet.robot_topic(robot, action), spec)
            return self.clients[key]

    def _run(self, robot, action, spec, goal, timeout, feedback=None):
        """(state, status text, result) of one goal; LOST when the server never came. Cancelled
        when ``cancelled()`` or after ``timeout`` s."""
        client = self._client(robot, action, spec)
        deadline = time.monotonic() + self.names.server_timeout
        while not client.wait_for_server(rospy.Duration(0.2)):
            if self.cancelled():
                return GoalStatus.PREEMPTED, "cancelled", None
            if time.monotonic() > deadline:
                return GoalStatus.LOST, f"no {fleet.robot_topic(robot, action)} action server", None
        client.send_goal(goal, feedback_cb=feedback)
        deadline = time.monotonic() + timeout
        while not client.wait_for_result(rospy.Duration(0.2)):
            if self.cancelled() or time.monotonic() > deadline:
                timed_out = not self.cancelled()
                client.cancel_goal()
                client.wait_for_result(rospy.Duration(5.0))
                if timed_out:
                    return GoalStatus.ABORTED, f"no result within {timeout:.0f} s", client.get_result()
                break
        return client.get_state(), client.get_goal_status_text(), client.get_result()
