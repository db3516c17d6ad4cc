"""The merger's calls to the planner server, which owns the database when ~database is not set."""
import rospy
from birs_msgs.srv import GetBuilding, SetMapChanges
from birs_planner import bim
from birs_planner.ros import convert as rc
from birs_planner.ros.wait import wait_for_service


def building_from_planner(namespace, timeout):
    """(Building, active storey) from the planner server (None when it does not answer)."""
    name = namespace + "/get_building"
    try:
        wait_for_service(name, timeout=timeout)
        r = rospy.ServiceProxy(name, GetBuilding)()
    except (rospy.ROSException, rospy.ServiceException) as exc:
        rospy.logwarn("merger: no planner server at %s (%s): changes start empty and get no room", name, exc)
        return None
    return rc.building_from_get_building(r)


def commit_to_planner(namespace, merge_changes_into):
    """Send the database's changes with ``merge_changes_into(holder)``'s merge of the tracked ones
    to the planner server: (success, message). Raises rospy's errors when it is unavailable."""
    get_name, set_name = namespace + "/get_building", namespace + "/set_map_changes"
    wait_for_service(set_name, timeout=2.0)
    current = rospy.ServiceProxy(get_name, GetBuilding)()
    holder = bim.Building(name=current.name, changes=[rc.change_from_msg(c) for c in current.changes])
    merge_changes_into(holder)
    resp = rospy.ServiceProxy(set_name, SetMapChanges)(changes=[rc.change_to_msg(c) for c in holder.changes])
    return resp.success, resp.message
