"""The stamps of the map -> odom transforms the node publishes (no ROS in here: nanoseconds).

tf2 drops a transform whose stamp repeats the last one, with a warning in every listener, so
each published stamp must be later than the one before; the node publishes from two threads
(after each scan, and on a timer between scans)."""

#: A new correction in the same clock tick as the last transform is published this much later (ns).
FRESH_STEP_NS = 1000
#: A stamp this much before the last one is a clock that jumped back (a restarted simulation):
#: publish it as it is (ns).
JUMP_BACK_NS = 5_000_000_000


class TfStamps:
    """The last published stamp, and what the next one is (not thread-safe: the node holds a lock)."""

    def __init__(self):
        self.last_ns = None

    def next(self, stamp_ns, fresh=False):
        """The stamp (ns) to publish a transform stamped ``stamp_ns`` at, or None to skip it:
        one not after the last is skipped, unless ``fresh`` (a new correction), which is published
        FRESH_STEP_NS after the last."""
        last = self.last_ns
        jumped_back = last is not None and stamp_ns < last - JUMP_BACK_NS
        if last is not None and stamp_ns <= last and not jumped_back:
            if not fresh:
                return None
            stamp_ns = last + FRESH_STEP_NS
        self.last_ns = stamp_ns
        return stamp_ns
