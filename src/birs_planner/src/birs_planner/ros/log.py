"""rospy's log as the ``log`` the ROS-free libraries take (info / warn / error and the throttled
ones): a node hands this in. rospy keys a throttled message by the line that logs it, so each
library call site keeps its own throttle."""
from types import SimpleNamespace

import rospy

ROSPY_LOG = SimpleNamespace(info=rospy.loginfo, warn=rospy.logwarn, error=rospy.logerr,
                            info_throttle=rospy.loginfo_throttle, warn_throttle=rospy.logwarn_throttle)
