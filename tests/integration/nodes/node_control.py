"""Helpers for rostest checks that kill a node of the running stack and wait for its respawn."""
import time
import xmlrpc.client

import rosgraph
import rospy


def node_pid(name):
    """The process id of the running node ``name``, asked through its XML-RPC API."""
    caller = rospy.get_name()
    uri = rosgraph.Master(caller).lookupNode(name)
    code, _, pid = xmlrpc.client.ServerProxy(uri).getPid(caller)
    assert code == 1, f"{name} did not give its pid"
    return pid


def wait_for_new_pid(name, old_pid, timeout=60.0):
    """The pid of ``name`` once roslaunch has respawned it (AssertionError after ``timeout`` s)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            pid = node_pid(name)
            if pid != old_pid:
                return pid
        except Exception:  # not registered yet, or the dead one's URI
            pass
        time.sleep(0.2)
    raise AssertionError(f"{name} was not respawned within {timeout:.0f} s")
