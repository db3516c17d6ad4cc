"""The merger node's mission wiring: one robot's goal, result, survey and truth topics, its tf
pose and the planner server's record_mission service, around a MissionWatch (the decisions,
bim_map_merge.mission_watch)."""
import rospy
import tf2_ros
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import String

from birs_msgs.msg import NavigateToRoomActionGoal, NavigateToRoomActionResult
from birs_msgs.srv import RecordMission
from birs_planner.planning import fleet
from birs_planner.planning.mission import robot_survey_status_topic
from birs_planner.ros import convert as rc
from birs_planner.ros.wait import wait_for_service

from bim_map_merge.mission_watch import MissionWatch
from birs_planner.ros.log import ROSPY_LOG as LOG

TF_ERRORS = (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException)


class MissionTopics:
    """One robot's mission topics, pose and records wired to a MissionWatch (bim_map_merge.mission_watch)."""

    def __init__(self, merger, robot=""):
        self.merger = merger
        self.robot = robot  # "" = the lone robot: the topics and frame as given
        self.map_frame = merger.map_frame
        self.base_frame = fleet.prefixed_frame(robot, rospy.get_param("~base_frame", "base_link"))
        self.record_service = merger.planner_ns + "/record_mission"
        self.tf = merger.tf
        grace = float(rospy.get_param("~outcome_grace", 2.0))
        with merger.core.lock:  # told of every storey switch after the one it starts on
            self.core = MissionWatch(merger.core.building, merger.core.storey, merger.clock, rospy.get_time,
                                     merger.core.room_coverage, self.deliver, LOG, robot=robot, outcome_grace=grace)
            merger.core.storey_listeners.append(self.core.change_storey)  # a mission may ride a lift
        action = fleet.robot_topic(robot, rospy.get_param("~navigate_action", "/navigate_to_room").rstrip("/"))
        # the goals the follower started (a client that sent one and exited may be gone before
        # this node connects to it, so not <action>/goal: birs_planner.ros.action)
        rospy.Subscriber(action + "/accepted_goal", NavigateToRoomActionGoal, lambda msg: self.core.on_goal(
            msg.goal.room, msg.goal_id.id, msg.header.stamp.to_sec()), queue_size=5)
        rospy.Subscriber(action + "/result", NavigateToRoomActionResult, lambda msg: self.core.on_result(
            msg.status.status, msg.status.goal_id.id, msg.result.message or msg.status.text, msg.result.rooms_crossed),
            queue_size=5)
        # the locator reports each robot's surveys apart
        survey_topic = robot_survey_status_topic(rospy.get_param("~survey_status_topic", "/locator/survey_status"),
                                                 robot)
        rospy.Subscriber(survey_topic, String, lambda msg: self.core.on_survey_status(msg.data), queue_size=5)
        truth_topic = rospy.get_param("~truth_topic", "/ground_truth/pose")
        if truth_topic:
            rospy.Subscriber(fleet.robot_topic(robot, truth_topic), PoseStamped, lambda msg: self.core.on_truth(
                msg.header.stamp.to_sec(), msg.pose.position.x, msg.pose.position.y), queue_size=10)
        self.timers = [
            rospy.Timer(rospy.Duration(max(0.02, float(rospy.get_param("~pose_period", 0.2)))),
                        lambda _event: self.core.on_pose_timer(self.localized_pose)),
            rospy.Timer(rospy.Duration(max(0.5, float(rospy.get_param("~retry_period", 5.0)))), self.on_retry),
        ]
        rospy.loginfo("merger: recording missions (NavigateToRoom goals on %s, surveys on %s) on storey %s",
                      action, survey_topic, self.core.recorder.storey or "(none)")

    def localized_pose(self):
        """(stamp s, x, y) of tf map_frame -> base_frame now, or None."""
        try:
            t = self.tf.lookup_transform(self.map_frame, self.base_frame, rospy.Time(0), rospy.Duration(0.05))
        except TF_ERRORS:
            return None
        return t.header.stamp.to_sec(), t.transform.translation.x, t.transform.translation.y

    def deliver(self, mission):
        if self.merger.database:  # no planner server owns the file: write it here
            self.merger.core.record_in_database(mission, self.merger.database)
            return
        self.core.queue(mission)
        self.on_retry(None)

    def on_retry(self, _event):
        self.core.retry(self.send)

    def send(self, mission):
        """Hand ``mission`` to the planner server; False when it is unavailable (retried later)."""
        try:
            wait_for_service(self.record_service, timeout=2.0)
            response = rospy.ServiceProxy(self.record_service, RecordMission)(mission=rc.mission_to_msg(mission))
        except (rospy.ROSException, rospy.ServiceException) as exc:
            rospy.logwarn_throttle(30.0, "merger: %s unavailable (%s); retrying", self.record_service, exc)
            return False
        if not response.success:  # refused for its content: retrying would not help
            rospy.logerr("merger: mission %s refused: %s", mission.id, response.message)
        return True


def other_robot_positions(tf, map_frame, robots, robot, stamp):
    """[(x, y)] of the robots other than ``robot`` at ``stamp`` (tf map_frame -> NAME/base_link;
    else their latest pose, when within 1 s of it)."""
    found = []
    for other in robots:
        if other == robot:
            continue
        frame = fleet.prefixed_frame(other, "base_link")
        for when in (stamp, rospy.Time(0)):
            try:
                t = tf.lookup_transform(map_frame, frame, when, rospy.Duration(0.0))
            except TF_ERRORS:
                continue
            if abs((t.header.stamp - stamp).to_sec()) <= 1.0:
                found.append((t.transform.translation.x, t.transform.translation.y))
            break
    return found
