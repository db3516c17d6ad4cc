#!/usr/bin/env python3
"""rostest (latched_subscriber.test): a lost connection to a latched topic is recovered."""
import threading
import time
import unittest

import rospy
import rostest
from rospy.exceptions import TransportInitError
from rospy.impl import tcpros_base
from std_msgs.msg import String

from birs_planner.ros.wait import LatchedSubscriber

_connect = tcpros_base.TCPROSTransport.connect
_failed_once = set()
_lock = threading.Lock()


def connect_failing_once_per_topic(self, *args, **kwargs):
    """The first connection to each topic fails in its handshake, as rospy's own connect does on
    a non-socket error (it closes the transport, so robust_connect_subscriber stops trying)."""
    with _lock:
        first = self.name not in _failed_once
        _failed_once.add(self.name)
    if first:
        self.close()
        raise TransportInitError("injected: connection from sender terminated before handshake header received")
    return _connect(self, *args, **kwargs)


class LatchedSubscriberRecovers(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("latched_subscriber_check")
        tcpros_base.TCPROSTransport.connect = connect_failing_once_per_topic
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:  # both publishers registered
            topics = {t for t, _ in rospy.get_published_topics()}
            if {"/latched_a", "/latched_b"} <= topics:
                return
            time.sleep(0.1)
        raise RuntimeError("the latched publishers did not come up")

    def test_1_a_plain_subscriber_never_gets_the_message(self):
        got = threading.Event()
        sub = rospy.Subscriber("/latched_b", String, lambda _m: got.set(), queue_size=1)
        self.assertFalse(got.wait(4.0), "the injected failure did not reproduce rospy giving up")
        self.assertEqual(sub.get_num_connections(), 0)
        sub.unregister()

    def test_2_latched_subscriber_subscribes_again_and_gets_it(self):
        got = []
        sub = LatchedSubscriber("/latched_a", String, lambda m, tag: got.append((m.data, tag)), "args", recheck=0.5)
        self.assertTrue(sub.received.wait(15.0), "no message after the lost connection")
        self.assertEqual(got, [("the map", "args")])
        self.assertEqual(sub.resubscriptions, 1)
        self.assertEqual(sub.publishers(), ["/latched_a"])


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "latched_subscriber", LatchedSubscriberRecovers)
