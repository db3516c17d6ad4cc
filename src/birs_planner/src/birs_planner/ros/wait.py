"""Waiting for another node: its service, its latched topic (rospy is imported when called, so the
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


def wait_for_clock(timeout, period=0.01):
    """Under sim time, return once this process has its first /clock (its ROS time is 0 until
    then); at once otherwise. rospy.ROSException after ``timeout`` wall s.

    A new process's ROS time jumps from 0 to the simulation's time when that message comes. Every
    ROS-time timeout computed before (actionlib's wait_for_server, wait_for_result,
    send_goal_and_wait) then ends at once, and a goal sent before it is stamped 0 with an id
    another such process may have made too: call this first."""
    import rospy
    if not rospy.get_param("/use_sim_time", False):
        return
    deadline = time.monotonic() + float(timeout)
    while rospy.get_rostime().is_zero():
        if rospy.is_shutdown():
            raise rospy.ROSInterruptException("shutdown while waiting for /clock")
        if time.monotonic() >= deadline:
            raise rospy.ROSException(f"/use_sim_time is set but no /clock came in {timeout:.0f} s "
                                     "(is the simulator running?)")
        time.sleep(period)


#: s between checks that a latched topic's message came (LatchedSubscriber).
LATCHED_RECHECK_PERIOD = 5.0


class LatchedSubscriber:
    """``rospy.Subscriber`` for a latched topic a node cannot work without (the BIM map), which
    subscribes again when the message never comes over a connection that was lost.

    rospy gives up on a publisher for good when a connection to it fails in its handshake (a
    non-socket error: ``conn.done``), and the master announces a publisher once. A node that
    lost that one connection (seen in CI: AMCL waited 240 s for /semantic_map while the merger
    had it) would wait forever. Every ``recheck`` s (wall time: a stopped sim clock must not
    stop the check) until the first message, this looks whether the topic has a publisher at
    the master and this subscriber no connection; then it drops the subscription and makes a
    new one, whose registration connects afresh and gets the latched message.

    ``callback(msg)`` or ``callback(msg, callback_args)`` as rospy. ``name``/``resolved_name``
    as rospy's; ``resubscriptions`` counts the recoveries.
    """

    def __init__(self, topic, data_class, callback, callback_args=None, queue_size=1, recheck=LATCHED_RECHECK_PERIOD):
        import threading

        import rospy
        self._rospy = rospy
        self._topic, self._data_class, self._queue_size = topic, data_class, queue_size
        self._callback, self._callback_args = callback, callback_args
        self.received = threading.Event()
        self.resubscriptions = 0
        self._sub = self._subscribe()
        self.name, self.resolved_name = self._sub.name, self._sub.resolved_name
        threading.Thread(target=self._watch, args=(float(recheck),), daemon=True,
                         name=f"latched {self.resolved_name}").start()

    def _subscribe(self):
        return self._rospy.Subscriber(self._topic, self._data_class, self._on_message, queue_size=self._queue_size)

    def _on_message(self, msg):
        self.received.set()
        if self._callback_args is None:
            self._callback(msg)
        else:
            self._callback(msg, self._callback_args)

    def get_num_connections(self):
        return self._sub.get_num_connections()

    def publishers(self):
        """The nodes the master lists as publishing this topic ([] when it cannot be asked)."""
        import rosgraph
        try:
            publishers, _, _ = rosgraph.Master(self._rospy.get_name()).getSystemState()
        except (rosgraph.MasterException, OSError):
            return []
        return next((nodes for topic, nodes in publishers if topic == self.resolved_name), [])

    def _watch(self, recheck):
        rospy = self._rospy
        while not rospy.is_shutdown() and not self.received.wait(recheck):
            if self._sub.get_num_connections() > 0:
                continue  # connected: the message is on its way (or not published yet)
            publishers = self.publishers()
            if not publishers or self.received.is_set():
                continue
            rospy.logwarn("%s: no message on the latched %s and no connection to its publisher %s: "
                          "subscribing again", rospy.get_name(), self.resolved_name, ", ".join(publishers))
            # rospy shares one subscription per topic among a process's Subscribers: drop ours
            # first, so the new one registers (and connects) afresh
            self._sub.unregister()
            self._sub = self._subscribe()
            self.resubscriptions += 1

    def unregister(self):
        self.received.set()  # ends the watch
        self._sub.unregister()
