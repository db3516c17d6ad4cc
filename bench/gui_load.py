#!/usr/bin/env python3
"""Operator page under load: 20 browsers polling /api/status at 5 Hz while the robot drives.

Starts the full stack on the bundled building with the operator GUI (``gui:=true``), sends the
robot on the long W -> E -> W round trip, and alternates phases of ``--phase`` wall seconds:
*idle* (nobody polls) and *load* (``--clients`` threads each GET /api/status every
1/``--rate`` s, like the page does). Per phase it counts semantic AMCL's filter updates
(/amcl_pose messages per wall second, and per simulated second), and in load phases it times
every request. Idle and load phases alternate on the same drive so the two rates are measured
side by side under the same machine noise.

Target (issue 17): p99 latency < 200 ms.

    bash tools/with_ros.sh python3 bench/gui_load.py [--clients 20] [--rate 5] [--phase 15] [--rounds 3]
"""
import argparse
import http.client
import os
import statistics
import sys
import tempfile
import threading
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from scenario import GOAL_ROOM, START_ROOM, bench_stack  # noqa: E402


class Poller:
    """``clients`` threads polling GET /api/status; latencies (s) and failures while ``running``."""

    def __init__(self, port, clients, rate):
        self.port, self.clients, self.period = port, clients, 1.0 / rate
        self.latencies, self.failures = [], []
        self.lock = threading.Lock()
        self.running = threading.Event()
        self.stop = threading.Event()
        self.threads = [threading.Thread(target=self.client, daemon=True) for _ in range(clients)]
        for t in self.threads:
            t.start()

    def client(self):
        conn = None
        while not self.stop.is_set():
            if not self.running.wait(0.1):
                continue
            t0 = time.monotonic()
            try:
                if conn is None:
                    conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=10)
                conn.request("GET", "/api/status", headers={"Host": f"127.0.0.1:{self.port}"})
                response = conn.getresponse()
                response.read()
                ok = response.status == 200
                if response.getheader("Connection", "").lower() == "close":
                    conn.close()
                    conn = None
            except (OSError, http.client.HTTPException) as exc:
                ok = False
                response = exc
                conn = None
            took = time.monotonic() - t0
            with self.lock:
                (self.latencies if ok else self.failures).append(took if ok else repr(response))
            time.sleep(max(0.0, self.period - took))

    def take(self):
        with self.lock:
            lat, fail = self.latencies, self.failures
            self.latencies, self.failures = [], []
        return lat, fail


def percentile(values, q):
    if not values:
        return float("nan")
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(q / 100.0 * (len(ordered) - 1))))]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--clients", type=int, default=20)
    p.add_argument("--rate", type=float, default=5.0, help="requests per second per client")
    p.add_argument("--phase", type=float, default=15.0, help="wall seconds per idle / load phase")
    p.add_argument("--rounds", type=int, default=3, help="idle + load pairs")
    p.add_argument("--port", type=int, default=8097)
    args = p.parse_args()

    with bench_stack("gui_load", ["gui:=true", f"gui_port:={args.port}"], tempfile.mkdtemp(prefix="gui_load_")) as (
            stack, _):
        return run(args, stack)


def run(args, stack):
    import rospy
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from birs_msgs.msg import NavigateToRoomGoal

    updates = []  # (wall, sim) arrival of each /amcl_pose
    rospy.Subscriber("/amcl_pose", PoseWithCovarianceStamped,
                     lambda m: updates.append((time.monotonic(), rospy.get_time())), queue_size=100)
    poller = Poller(args.port, args.clients, args.rate)
    goals = [START_ROOM, GOAL_ROOM]
    driving = threading.Event()
    driving.set()

    def keep_driving():
        """Back and forth W <-> E for as long as the bench runs: AMCL updates only while moving."""
        from actionlib_msgs.msg import GoalStatus
        while driving.is_set():
            if stack.nav.get_state() not in (GoalStatus.PENDING, GoalStatus.ACTIVE):
                goals.reverse()
                stack.nav.send_goal(NavigateToRoomGoal(room=goals[1]))
            time.sleep(0.2)

    threading.Thread(target=keep_driving, daemon=True).start()
    time.sleep(5.0)  # planned and moving
    rows = []
    print(f"gui_load: {args.clients} clients x {args.rate:g} Hz on /api/status, phases of {args.phase:g} s, "
          f"{args.rounds} rounds", flush=True)
    for k in range(2 * args.rounds):
        loaded = k % 2 == 1
        poller.take()
        if loaded:
            poller.running.set()
        n0, t0, s0 = len(updates), time.monotonic(), rospy.get_time()
        time.sleep(args.phase)
        n1, t1, s1 = len(updates), time.monotonic(), rospy.get_time()
        poller.running.clear()
        lat, fail = poller.take()
        rows.append({"load": loaded, "amcl_hz": (n1 - n0) / (t1 - t0),
                     "amcl_per_sim_s": (n1 - n0) / max(s1 - s0, 1e-9), "rtf": (s1 - s0) / (t1 - t0),
                     "latencies": lat, "failures": fail})
        r = rows[-1]
        print(f"  phase {k + 1} {'load' if loaded else 'idle'}: amcl {r['amcl_hz']:.2f} Hz wall "
              f"({r['amcl_per_sim_s']:.2f} per sim s, real-time factor {r['rtf']:.2f})"
              + (f", {len(lat)} requests, p50 {1e3 * percentile(lat, 50):.1f} ms, p99 {1e3 * percentile(lat, 99):.1f} ms, "
                 f"{len(fail)} failed" if loaded else ""), flush=True)
    poller.stop.set()
    driving.clear()
    stack.nav.cancel_all_goals()

    idle = [r for r in rows if not r["load"]]
    load = [r for r in rows if r["load"]]
    lat = [x for r in load for x in r["latencies"]]
    failures = sum(len(r["failures"]) for r in load)
    idle_hz = statistics.mean(r["amcl_hz"] for r in idle)
    load_hz = statistics.mean(r["amcl_hz"] for r in load)
    idle_sim = statistics.mean(r["amcl_per_sim_s"] for r in idle)
    load_sim = statistics.mean(r["amcl_per_sim_s"] for r in load)
    p99 = percentile(lat, 99)
    print()
    print(f"| | idle | {args.clients} clients x {args.rate:g} Hz | load / idle |")
    print("|---|---|---|---|")
    print(f"| AMCL updates per wall s | {idle_hz:.2f} | {load_hz:.2f} | {load_hz / idle_hz:.2f} |")
    print(f"| AMCL updates per sim s | {idle_sim:.2f} | {load_sim:.2f} | {load_sim / idle_sim:.2f} |")
    print(f"| real-time factor | {statistics.mean(r['rtf'] for r in idle):.2f} | "
          f"{statistics.mean(r['rtf'] for r in load):.2f} | |")
    print()
    print(f"/api/status: {len(lat)} requests answered, {failures} failed; latency p50 {1e3 * percentile(lat, 50):.1f} ms, "
          f"p99 {1e3 * p99:.1f} ms, max {1e3 * max(lat, default=float('nan')):.1f} ms "
          f"(target p99 < 200 ms: {'met' if p99 < 0.2 else 'NOT met'})")
    return 0 if lat and not failures else 1


if __name__ == "__main__":
    sys.exit(main())
