"""Where a respawned amcl node starts (semantic_amcl.initial_pose does the arithmetic)."""
import rospy
import tf2_ros

from birs_planner.ros import convert as rc
from semantic_amcl import initial_pose as ip


def pose_after_restart(tf_buffer, odom_frame, base_frame):
    """The robot's pose now, from the map -> odom the node saved before it died and the
    odometry since (which kept running): better than the saved pose, which is up to
    1/save_pose_rate old while the robot kept driving. None on a first start."""
    saved = ip.saved_map_to_odom(rospy.get_param("~saved_map_to_odom", None))
    if saved is None:
        return None
    try:
        t = tf_buffer.lookup_transform(odom_frame, base_frame, rospy.Time(0), rospy.Duration(2.0)).transform
    except tf2_ros.TransformException as exc:
        rospy.logwarn("amcl: restarted, but no odometry (%s): using the saved pose", exc)
        return None
    pose = ip.pose_after_restart(saved, (t.translation.x, t.translation.y, rc.quaternion_to_yaw(t.rotation)))
    rospy.loginfo("amcl: restarted: saved map -> odom (%.2f, %.2f, %.2f) and the odometry put the robot at "
                  "(%.2f, %.2f, %.2f)", *saved, *pose)
    return pose
