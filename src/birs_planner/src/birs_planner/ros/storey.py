"""The active storey at run time (issue 37): ``/birs/set_storey`` switches it (the map server
serves it) and ``/birs/storey`` (birs_msgs/StoreyChange, latched) tells every node, just after the
new storey's /semantic_map. The whole stack is on one storey at a time (a fleet shares it)."""
import math

import rospy

from birs_msgs.msg import StoreyChange
from birs_msgs.srv import SetStoreyResponse

STOREY_TOPIC = "/birs/storey"
SET_STOREY_SERVICE = "/birs/set_storey"
#: A pose given without its covariance (all zeros) gets this spread: a person's placement.
DEFAULT_POSE_STD_XY = 0.3
DEFAULT_POSE_STD_YAW = math.radians(15)


class StoreyFollower:
    """Calls ``on_change(msg)`` when /birs/storey names another storey than the one this node is
    on (the latched message at start-up included); ``storey`` is the current one (None until the
    first message). An error in the callback is logged, never kills the node."""

    def __init__(self, node, on_change, storey=None):
        self.node, self.storey, self._on_change = node, storey, on_change
        self.subscriber = rospy.Subscriber(STOREY_TOPIC, StoreyChange, self._on_message, queue_size=5)

    def _on_message(self, msg):
        if msg.storey == self.storey:
            return
        previous, self.storey = self.storey, msg.storey
        try:
            self._on_change(msg)
        except Exception as exc:  # noqa: BLE001 - a node keeps running on a bad switch, and says why
            rospy.logerr("%s: switching from storey %s to %s failed: %s", self.node, previous, msg.storey, exc)


def pose_with_default_covariance(pose):
    """``pose`` (geometry_msgs/PoseWithCovariance) with DEFAULT_POSE_STD_* where its covariance is
    all zero (a person giving the spot does not give a covariance)."""
    if not any(pose.covariance):
        cov = [0.0] * 36
        cov[0] = cov[7] = DEFAULT_POSE_STD_XY ** 2
        cov[35] = DEFAULT_POSE_STD_YAW ** 2
        pose.covariance = cov
    return pose


class StoreySwitch:
    """The map server's side: ``load(storey)`` -> (GridMap, storey name) raises ValueError (or a
    BuildingError) for an unknown storey; ``publish(grid, name)`` sends the grids. Nothing is
    published before the request is checked, so a bad request changes nothing."""

    def __init__(self, load, publish, frame_id, storey, errors):
        self.load, self.publish, self.frame_id, self.storey = load, publish, frame_id, storey
        self.errors = errors
        self.pub = rospy.Publisher(STOREY_TOPIC, StoreyChange, queue_size=2, latch=True)
        self.announce(StoreyChange(storey=storey))

    def announce(self, msg):
        msg.header.stamp = rospy.Time.now()
        msg.header.frame_id = self.frame_id
        self.pub.publish(msg)

    def on_set_storey(self, req):
        try:
            if req.has_pose and req.pose.header.frame_id not in ("", self.frame_id, "/" + self.frame_id):
                raise ValueError(f"the pose is in frame {req.pose.header.frame_id!r}, expected {self.frame_id!r}")
            if not req.storey.strip():
                raise ValueError("name the storey to switch to")
            grid, name = self.load(req.storey.strip())
            if req.has_pose:
                p = req.pose.pose.pose.position
                problem = grid.position_problem(p.x, p.y)
                if problem:
                    raise ValueError(f"the pose on storey {name}: {problem}")
        except self.errors as exc:
            text = f"set_storey {req.storey!r}: {exc.args[0] if isinstance(exc, KeyError) and exc.args else exc}"
            rospy.logwarn("map_server: %s", text)
            return SetStoreyResponse(success=False, message=text, storey=self.storey)
        previous, self.storey = self.storey, name
        self.publish(grid, name)
        msg = StoreyChange(robot=req.robot, storey=name, previous=previous, transition=req.transition,
                           has_pose=req.has_pose)
        if req.has_pose:
            msg.pose = pose_with_default_covariance(req.pose.pose)
        self.announce(msg)
        rospy.set_param("storey", name)  # a node respawned from now on starts on this storey
        if rospy.has_param("~storey"):
            rospy.set_param("~storey", name)
        how = f" by {req.transition}" if req.transition else " (carried)" if req.has_pose else ""
        text = f"storey {previous} -> {name}{how}: {grid.width} x {grid.height} cells"
        rospy.loginfo("map_server: %s", text)
        return SetStoreyResponse(success=True, message=text, storey=name)
