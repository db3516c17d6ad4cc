"""Waiting for another node's service, for the nodes (rospy is imported when called, so the
core stays importable without ROS).

``rospy.wait_for_service`` sleeps 0.3 s between tries: a node that waits for another at start-up
comes up to 0.3 s after it. This asks the master every ``period`` s instead (one cheap XML-RPC
lookup), which at start-up is where the time goes.
"""
import time

POLL_PERIOD = 0.05  #: s between two lookups (a lookup costs the master ~1 ms)


def wait_for_service(name, timeout, period=POLL_PERIOD):
    """Return once service ``name`` is registered with the master; rospy.ROSException after
    ``timeout`` s, rospy.ROSInterruptException on shutdown (as rospy.wait_for_service)."""
    import rosgraph
    import rospy
    resolved = rospy.resolve_name(name)
    master = rosgraph.Master(rospy.get_name())
    deadline = time.monotonic() + float(timeout)
    while not rospy.is_shutdown():
        try:
            master.lookupService(resolved)
            return
        except (rosgraph.MasterException, OSError):  # not registered yet, or the master is busy
            pass
        if time.monotonic() >= deadline:
            raise rospy.ROSException(f"timeout exceeded while waiting for service {resolved}")
        time.sleep(period)
    raise rospy.ROSInterruptException(f"shutdown while waiting for service {resolved}")
