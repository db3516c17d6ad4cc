#!/usr/bin/env python3
"""rostest helper node: did the stack keep up with the simulated clock?

A test that runs the simulator faster than real time (``real_time_factor``) only means something
if every node still does its work per simulated second. This node measures, in simulated time,
for each robot:

* the simulator: its scan rate, and the real-time factor it achieved (simulated s per wall s);
* semantic AMCL: the share of scans it processed (one ``amcl_status`` per processed scan; a scan
  it could not take in time is dropped from its queue) and the lag of its updates;
* the waypoint follower: its control rate (``cmd_vel`` per simulated s while it drives) against
  ``~controller_frequency``, and the longest gap between two commands;
* the merger: the share of scans it merged or skipped (its ``/diagnostics`` counts), i.e. did not
  drop for lack of time.

Each over the whole run and over its worst ``~window`` s, from the node's first message on (a
node that is still starting is not behind). It logs a line every ``~log_period``
wall s and the totals at shutdown; with ``$BIRS_RATES_DIR`` set (tests/run_all.sh sets it) it
writes them to ``<dir>/<~suite>.json`` for the run's summary table. It only reports: the tests
assert on what the product did, not on how much CPU the machine gave it.

Parameters: ~suite (name of the .test), ~robots ("" = one robot on the root topics; "jackal1
jackal2" = a fleet's namespaces), ~merger [/merger] (the merger node whose counts are read),
~clock_node [/simulator] (the node publishing /clock: its ~real_time_factor is the one asked),
~controller_frequency [10], ~window [10 s], ~log_period [30 s].
"""
import bisect
import json
import os
import threading
import time

#: two commands further apart than this (simulated s) are a pause of the follower, not its rate
DRIVING_GAP_S = 1.0


def share_in_windows(reference, counted, window):
    """(whole, worst): ``len(counted) / len(reference)`` over the whole run and the lowest such
    share over consecutive windows of ``window`` s (times in s, sorted); None without reference."""
    if not reference:
        return None, None
    whole = min(1.0, len(counted) / len(reference))
    worst = whole
    start = reference[0]
    while start + window <= reference[-1]:
        n_ref = bisect.bisect_left(reference, start + window) - bisect.bisect_left(reference, start)
        n_cnt = bisect.bisect_left(counted, start + window) - bisect.bisect_left(counted, start)
        if n_ref:
            worst = min(worst, min(1.0, n_cnt / n_ref))
        start += window
    return whole, worst


def cumulative_share(reference, samples, window):
    """(whole, worst) share of ``reference`` events (sorted times) that a node's cumulative counter
    covered: ``samples`` are (time, count so far), sorted. None without two samples."""
    if len(samples) < 2:
        return None, None
    samples = monotonic_counts(samples)

    def share(a, b):
        n_ref = bisect.bisect_right(reference, b[0]) - bisect.bisect_right(reference, a[0])
        return min(1.0, (b[1] - a[1]) / n_ref) if n_ref else None
    whole = share(samples[0], samples[-1])
    worst = whole
    i = 0
    for j in range(1, len(samples)):
        if samples[j][0] - samples[i][0] >= window:
            part = share(samples[i], samples[j])
            if part is not None and (worst is None or part < worst):
                worst = part
            i = j
    return whole, worst


def monotonic_counts(samples):
    """(time, count) samples of a counter that starts again from 0 when its node respawns, as one
    count that only grows: after a drop, the new node's count adds to what the old one reached."""
    out, offset, last = [], 0, 0
    for t, count in samples:
        if count < last:
            offset += last
        last = count
        out.append((t, offset + count))
    return out


def driving_rate(stamps, window):
    """(mean rate, worst window rate, longest gap) of commands at ``stamps`` (sorted, s): the rate
    counts only gaps under DRIVING_GAP_S (stops between goals are not a slow loop); the longest
    gap among those is reported. None, None, None with fewer than two commands."""
    gaps = [b - a for a, b in zip(stamps, stamps[1:]) if b - a < DRIVING_GAP_S]
    if not gaps:
        return None, None, None
    mean = len(gaps) / sum(gaps)
    worst, run, run_time = mean, 0, 0.0
    for gap in gaps:
        run, run_time = run + 1, run_time + gap
        if run_time >= window:
            worst = min(worst, run / run_time)
            run, run_time = 0, 0.0
    return mean, worst, max(gaps)


def percentile(values, q):
    if not values:
        return None
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(q / 100.0 * (len(ordered) - 1))))]


class RobotRates:
    """What one robot's nodes did, in simulated time (appended to by ROS callbacks)."""

    def __init__(self):
        self.scans, self.amcl, self.amcl_lag, self.commands, self.merger = [], [], [], [], []

    def summary(self, window, controller_frequency):
        out = {"scans": len(self.scans)}
        if len(self.scans) > 1:
            out["scan_hz"] = (len(self.scans) - 1) / (self.scans[-1] - self.scans[0])
        if self.amcl:
            # from AMCL's first status on: before it, the node was still starting, not behind
            amcl = sorted(self.amcl)
            scans = self.scans[bisect.bisect_left(self.scans, amcl[0]):]
            out["amcl_processed"], out["amcl_worst"] = share_in_windows(scans, amcl, window)
            out["amcl_lag_p99_s"] = percentile(self.amcl_lag, 99)
        if self.commands:
            rate, worst, gap = driving_rate(self.commands, window)
            if rate is not None:
                out["follower_hz"], out["follower_worst_hz"], out["follower_max_gap_s"] = rate, worst, gap
                out["follower_share"] = min(1.0, worst / controller_frequency)
        if self.merger:
            out["merger_handled"], out["merger_worst"] = cumulative_share(self.scans, self.merger, window)
        out["timeline"] = self.timeline(window)
        return out

    def timeline(self, window):
        """[(window start, scans, AMCL's share, the merger's share, commands)] per window of simulated
        time: where a whole-run figure hides a bad moment, this says when it was."""
        rows = []
        if not self.scans:
            return rows
        amcl = sorted(self.amcl)
        merger = monotonic_counts(self.merger)
        merger_times = [t for t, _ in merger]

        def handled_at(t):  # the merger's count at its last report before t
            i = bisect.bisect_right(merger_times, t)
            return merger[i - 1][1] if i else None
        start = self.scans[0]
        while start < self.scans[-1]:
            def count(times):
                return bisect.bisect_left(times, start + window) - bisect.bisect_left(times, start)
            n = count(self.scans)
            a, b = handled_at(start), handled_at(start + window)
            merged = round((b - a) / n, 3) if n and a is not None and b is not None else None
            rows.append((round(start, 1), n, round(count(amcl) / n, 3) if n and amcl else None, merged,
                         count(self.commands)))
            start += window
        return rows


def describe(summary):
    """One line per robot, e.g. 'scans 10.0 Hz; amcl 99 % (worst 10 s 96 %), lag p99 0.08 s; ...'."""
    parts = []
    if "scan_hz" in summary:
        parts.append(f"scans {summary['scan_hz']:.1f} Hz")
    if summary.get("amcl_processed") is not None:
        lag = summary.get("amcl_lag_p99_s")
        parts.append(f"amcl {100 * summary['amcl_processed']:.0f} % of scans (worst window "
                     f"{100 * summary['amcl_worst']:.0f} %)" + (f", lag p99 {lag:.2f} s" if lag is not None else ""))
    if summary.get("follower_hz") is not None:
        parts.append(f"follower {summary['follower_hz']:.1f} Hz (worst window {summary['follower_worst_hz']:.1f} Hz, "
                     f"longest gap {summary['follower_max_gap_s']:.2f} s)")
    if summary.get("merger_handled") is not None:
        parts.append(f"merger {100 * summary['merger_handled']:.0f} % of scans "
                     f"(worst window {100 * (summary['merger_worst'] or 0):.0f} %)")
    return "; ".join(parts) or "no scans seen"


def main():
    import rospy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Twist
    from sensor_msgs.msg import LaserScan

    from birs_msgs.msg import LocalizationStatus

    rospy.init_node("stack_rates")
    suite = rospy.get_param("~suite", "stack")
    names = rospy.get_param("~robots", "").split()
    frequency = float(rospy.get_param("~controller_frequency", 10.0))
    window = float(rospy.get_param("~window", 10.0))
    log_period = float(rospy.get_param("~log_period", 30.0))
    merger_status = rospy.get_param("~merger", "/merger") + ": scans"
    robots = {name: RobotRates() for name in names or [""]}
    by_hardware = {name: robots[name] for name in robots}
    lock = threading.Lock()
    clock_pairs = []  # (wall s, simulated s), sampled by the main loop
    clock_node = rospy.get_param("~clock_node", "/simulator")
    asked = {}  # the clock node's ~real_time_factor, read once it is up (not at shutdown: the master may be gone)

    def topic(robot, name):
        return f"/{robot}/{name}" if robot else f"/{name}"

    def on_scan(msg, rates):
        with lock:
            rates.scans.append(msg.header.stamp.to_sec())

    def on_status(msg, rates):
        with lock:
            rates.amcl.append(msg.header.stamp.to_sec())
            rates.amcl_lag.append(msg.lag)

    def on_cmd(_msg, rates):
        with lock:
            rates.commands.append(rospy.get_time())

    def on_diagnostics(msg):
        for status in msg.status:
            if not status.name.startswith(merger_status) or status.hardware_id not in by_hardware:
                continue
            values = {kv.key: kv.value for kv in status.values}
            try:
                handled = int(values["merged"]) + int(values["skipped"])
            except (KeyError, ValueError):
                continue
            with lock:
                by_hardware[status.hardware_id].merger.append((msg.header.stamp.to_sec(), handled))

    for name, rates in robots.items():
        rospy.Subscriber(topic(name, "scan"), LaserScan, on_scan, rates, queue_size=50)
        rospy.Subscriber(topic(name, "amcl_status"), LocalizationStatus, on_status, rates, queue_size=50)
        rospy.Subscriber(topic(name, "cmd_vel"), Twist, on_cmd, rates, queue_size=50)
    rospy.Subscriber("/diagnostics", DiagnosticArray, on_diagnostics, queue_size=20)

    def report():
        with lock:
            summaries = {name: rates.summary(window, frequency) for name, rates in robots.items()}
            pairs = list(clock_pairs)
        achieved = None
        if len(pairs) > 1 and pairs[-1][0] > pairs[0][0]:
            achieved = (pairs[-1][1] - pairs[0][1]) / (pairs[-1][0] - pairs[0][0])
        return {"suite": suite, "asked_factor": asked.get("factor"),
                "achieved_factor": achieved, "window_s": window, "controller_frequency": frequency,
                "robots": summaries}

    def log(result, final=False):
        asked, achieved = result["asked_factor"], result["achieved_factor"]
        head = (f"stack rates{' (whole run)' if final else ''}: simulator asked {asked}x"
                + (f", achieved {achieved:.2f}x" if achieved else ""))
        lines = [head] + [f"  {name or 'robot'}: {describe(s)}" for name, s in result["robots"].items()]
        rospy.loginfo("\n".join(lines))

    def on_shutdown():
        result = report()
        log(result, final=True)
        directory = os.environ.get("BIRS_RATES_DIR", "")
        if directory:
            os.makedirs(directory, exist_ok=True)
            path = os.path.join(directory, f"{suite}.json")
            with open(path + ".tmp", "w", encoding="utf-8") as f:
                json.dump(result, f, indent=1)
            os.replace(path + ".tmp", path)

    rospy.on_shutdown(on_shutdown)
    while not rospy.is_shutdown():
        deadline = time.monotonic() + log_period
        while time.monotonic() < deadline and not rospy.is_shutdown():
            sim = rospy.get_time()
            if sim > 0:  # the clock has started
                with lock:
                    clock_pairs.append((time.monotonic(), sim))
                if "factor" not in asked:
                    asked["factor"] = rospy.get_param(clock_node + "/real_time_factor", None)
            time.sleep(0.5)
        if not rospy.is_shutdown():
            log(report())


if __name__ == "__main__":
    main()
