#!/usr/bin/env python3
"""Soak: a long simulated patrol over 10 rooms of the sample building, watching for leaks.

Starts the full stack (with the operator GUI, polled once a second as a supervisor's tablet
would) on the bundled building with the simulator at ``--rtf`` times real time, then sends the
robot from room to room of PATROL, round and round, until ``--sim-hours`` of simulated time
have passed. Every ``--sample`` wall seconds it records each node's resident memory (VmRSS of
its process, found through the node's XML-RPC getPid), the real-time factor reached, AMCL's
error against the simulator's ground truth and the database size; it counts failed goals,
ERROR messages on /rosout and node restarts (a changed pid).

Target (issue 17): each node's memory grows < 10 % after warm-up (the first ``--warmup``
fraction of the run), no node restarts, no failed goal; (issue 33) AMCL's error against the
ground truth, both as tf gives it and as the filter's own /amcl_pose at its stamp, stays < 0.5 m.
A Python node's RSS swings by tens of MiB with its transient numpy arrays, so growth compares the
median of the first fifth of the samples after warm-up with the median of the last fifth (one
sample against another measures that swing, not a leak); the table also gives the range seen
after warm-up.

    bash tools/with_ros.sh python3 bench/soak.py [--sim-hours 2] [--rtf 4] [--sample 30] [--out out/soak]
"""
import argparse
import json
import math
import os
import sys
import threading
import time
import urllib.request

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path[:0] = [os.path.join(ROOT, "tools"), os.path.join(ROOT, "tests", "integration", "nodes")]
from scenario import StackClient, bench_stack  # noqa: E402

#: ten rooms in an order that crosses the whole floor (W, N, the offices, E, S2, the stores)
PATROL = ("CORRIDOR OUEST", "SALLE DE REUNION", "BUREAU", "CORRIDOR NORD", "SALLE POLYVALENTE",
          "CORRIDOR EST", "ATELIER", "CORRIDOR SUD 2", "ENTREPOT 2", "LABORATOIRE")
NODES = ("/map_server", "/planner_server", "/waypoint_follower", "/amcl", "/merger", "/locator", "/simulator",
         "/operator_gui")


class FilterWatch:
    """AMCL's own estimate (/amcl_pose, one per filter update) against the ground truth at the
    same stamp, with the filter's health (/amcl_status) at that update: where the tf samples say
    *that* the robot was off, this says whether the filter itself was, and what it was doing
    (beams and particles the time budget left it, how late it ran, how sure it was)."""

    def __init__(self, threshold=0.3):
        import collections
        import rospy
        from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
        from birs_msgs.msg import LocalizationStatus
        self.threshold = threshold
        self.truth = collections.deque(maxlen=400)  # (stamp, x, y)
        self.status = collections.deque(maxlen=50)
        self.errors = []  # (stamp, error) per update
        self.episodes = []  # updates off by > threshold: dicts
        self.lock = threading.Lock()
        rospy.Subscriber("/ground_truth/pose", PoseStamped, self.on_truth, queue_size=20)
        rospy.Subscriber("/amcl_status", LocalizationStatus, self.status.append, queue_size=20)
        rospy.Subscriber("/amcl_pose", PoseWithCovarianceStamped, self.on_estimate, queue_size=20)

    def on_truth(self, msg):
        with self.lock:
            self.truth.append((msg.header.stamp.to_sec(), msg.pose.position.x, msg.pose.position.y))

    def on_estimate(self, msg):
        t = msg.header.stamp.to_sec()
        with self.lock:
            if not self.truth:
                return
            stamp, x, y = min(self.truth, key=lambda s: abs(s[0] - t))
        if abs(stamp - t) > 0.1:
            return  # no truth near enough this stamp (the watch just started)
        e = math.hypot(msg.pose.pose.position.x - x, msg.pose.pose.position.y - y)
        self.errors.append((t, e))
        if e > self.threshold:
            st = min(self.status, key=lambda m: abs(m.header.stamp.to_sec() - t), default=None)
            self.episodes.append({"t": round(t, 2), "error_m": round(e, 3), "truth": [round(x, 2), round(y, 2)],
                                  "estimate": [round(msg.pose.pose.position.x, 2), round(msg.pose.pose.position.y, 2)],
                                  "status": None if st is None else {
                                      "beams": st.beams, "particles": st.particles, "particle_cap": st.particle_cap,
                                      "lag_s": round(st.lag, 3), "position_std_m": round(st.position_std, 3),
                                      "late_updates": st.late_updates}})

    def summary(self):
        if not self.errors:
            return {"updates": 0}
        worst = max(self.errors, key=lambda s: s[1])
        return {"updates": len(self.errors), "mean_error_m": round(sum(e for _, e in self.errors) / len(self.errors), 3),
                "max_error_m": round(worst[1], 3), "max_error_at_t": round(worst[0], 2),
                f"updates_over_{self.threshold:g}_m": len(self.episodes)}


def rss_mib(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sim-hours", type=float, default=2.0)
    p.add_argument("--rtf", type=float, default=4.0, help="simulator real-time factor asked for")
    p.add_argument("--sample", type=float, default=30.0, help="wall seconds between samples")
    p.add_argument("--warmup", type=float, default=0.1, help="fraction of the run before the memory baseline")
    p.add_argument("--port", type=int, default=8098)
    p.add_argument("--out", default=os.path.join(ROOT, "out", "soak"))
    p.add_argument("--report", metavar="SOAK_JSON", help="only print the memory table of an earlier run's soak.json")
    args = p.parse_args()
    if args.report:
        with open(args.report) as f:
            saved = json.load(f)
        return 0 if print_memory_table(saved["samples"], args.warmup, saved["restarts"]) < 0.10 else 1
    os.makedirs(args.out, exist_ok=True)
    with bench_stack("soak", ["gui:=true", f"gui_port:={args.port}", f"real_time_factor:={args.rtf}"], args.out) as (
            stack, database):
        return run(args, stack, database)


def run(args, stack, database):
    import rospy
    from actionlib_msgs.msg import GoalStatus
    from rosgraph_msgs.msg import Log
    from birs_msgs.msg import NavigateToRoomGoal
    from node_control import node_pid

    errors = []
    me = rospy.get_name()  # the bench's own actionlib client complains of late transitions: not the stack's

    def on_log(m):
        if m.level >= Log.ERROR and m.name != me:
            errors.append((m.name, m.msg[:200]))
    rospy.Subscriber("/rosout_agg", Log, on_log, queue_size=100)
    watch = FilterWatch()
    pids = {n: node_pid(n) for n in NODES}
    restarts = {n: 0 for n in NODES}
    goals = {"sent": 0, "succeeded": 0, "failed": []}
    stop = threading.Event()
    status_failures = []

    def poll_gui():
        while not stop.is_set():
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{args.port}/api/status", timeout=5) as r:
                    r.read()
            except OSError as exc:
                status_failures.append(repr(exc))
            time.sleep(1.0)

    def patrol():
        k = 0
        stack.recording = True
        while not stop.is_set():
            room = PATROL[k % len(PATROL)]
            k += 1
            goals["sent"] += 1
            stack.nav.send_goal(NavigateToRoomGoal(room=room, confirm_hazard=True))
            while not stop.is_set() and not stack.nav.wait_for_result(rospy.Duration(1.0)):
                pass
            if stop.is_set():
                stack.nav.cancel_all_goals()
                break
            if stack.nav.get_state() == GoalStatus.SUCCEEDED:
                goals["succeeded"] += 1
            else:
                goals["failed"].append((room, stack.nav.get_goal_status_text()))

    threading.Thread(target=poll_gui, daemon=True).start()
    threading.Thread(target=patrol, daemon=True).start()
    end_sim = rospy.get_time() + 3600.0 * args.sim_hours
    samples = []
    t_wall0, t_sim0 = time.monotonic(), rospy.get_time()
    print(f"soak: {args.sim_hours:g} h of simulated patrol over {len(PATROL)} rooms at rtf {args.rtf:g}", flush=True)

    def sample_once():
        row = {"wall_s": round(time.monotonic() - t_wall0, 1), "sim_s": round(rospy.get_time() - t_sim0, 1),
               "rss_mib": {}, "db_bytes": os.path.getsize(database) if os.path.exists(database) else 0}
        for n in NODES:
            try:
                pid = node_pid(n)
            except Exception:  # dead at this instant: a restart is counted once it is back
                row["rss_mib"][n] = None
                continue
            if pid != pids[n]:
                restarts[n] += 1
                pids[n] = pid
            row["rss_mib"][n] = rss_mib(pid)
        recent = [s for s in stack.samples if s[0] > rospy.get_time() - 60.0]
        row["amcl_error_m"] = StackClient.localization_stats(recent).get("mean_error_m")
        samples.append(row)
        print(f"  sim {row['sim_s'] / 60:6.1f} min (wall {row['wall_s'] / 60:5.1f}): goals {goals['succeeded']}/"
              f"{goals['sent']}, amcl {row['amcl_error_m']} m, db {row['db_bytes'] / 1024:.0f} KiB, rss "
              + " ".join(f"{n.strip('/')} {v:.0f}" for n, v in row["rss_mib"].items() if v is not None), flush=True)

    try:
        while rospy.get_time() < end_sim:
            time.sleep(args.sample)
            sample_once()
    except KeyboardInterrupt:  # Ctrl-C: report what ran so far
        print(f"soak: interrupted after {(rospy.get_time() - t_sim0) / 60:.1f} simulated minutes", flush=True)
    if not samples:
        raise SystemExit("soak: no sample taken")
    stop.set()
    time.sleep(1.5)
    wall, sim = time.monotonic() - t_wall0, rospy.get_time() - t_sim0
    stats = StackClient.localization_stats(stack.samples)
    print()
    print(f"soak: {sim / 3600:.2f} h simulated in {wall / 60:.1f} min wall (real-time factor {sim / wall:.2f}); "
          f"goals {goals['succeeded']} succeeded of {goals['sent']} sent, {len(goals['failed'])} failed; "
          f"{len(errors)} ERROR log messages; GUI polls failed {len(status_failures)}")
    print(f"AMCL vs ground truth over the run: mean {stats.get('mean_error_m')} m, max {stats.get('max_error_m')} m "
          f"(at sim t, x, y = {stats.get('max_error_at')}) "
          f"({stats.get('samples')} samples); database {samples[0]['db_bytes'] / 1024:.0f} KiB -> "
          f"{samples[-1]['db_bytes'] / 1024:.0f} KiB")
    filter_stats = watch.summary()
    print(f"AMCL's own estimate (/amcl_pose) vs ground truth at its stamp: {filter_stats}")
    for ep in watch.episodes[:10]:
        print(f"  off by {ep['error_m']} m at sim t {ep['t']}: truth {ep['truth']}, estimate {ep['estimate']}, "
              f"filter {ep['status']}")
    print()
    worst = print_memory_table(samples, args.warmup, restarts)
    for name, text in errors[:10]:
        print(f"ERROR from {name}: {text}")
    for room, text in goals["failed"][:10]:
        print(f"goal {room} failed: {text}")
    with open(os.path.join(args.out, "soak.json"), "w") as f:
        json.dump({"samples": samples, "goals": goals, "errors": errors, "restarts": restarts,
                   "localization": stats, "filter": filter_stats,
                   "filter_episodes": watch.episodes, "real_time_factor": sim / wall}, f, indent=1)
    ok = worst < 0.10 and not goals["failed"] and not any(restarts.values()) \
        and stats.get("max_error_m", 0) < 0.5 and filter_stats.get("max_error_m", 0) < 0.5
    print(f"\ntarget (< 10 % growth after warm-up, no restart, no failed goal, AMCL max error < 0.5 m): "
          f"{'met' if ok else 'NOT met'}; "
          f"samples in {args.out}/soak.json")
    return 0 if ok else 1


def print_memory_table(samples, warmup, restarts):
    """Print each node's memory growth as a markdown table; returns the worst growth (a fraction)."""
    after = samples[min(len(samples) - 1, int(math.ceil(warmup * len(samples)))):]
    window = max(1, len(after) // 5)
    first, last = after[:window], after[-window:]
    print(f"| node | RSS after warm-up (MiB, median of sim {first[0]['sim_s'] / 60:.0f}-{first[-1]['sim_s'] / 60:.0f} min) "
          f"| RSS at the end (MiB, median of sim {last[0]['sim_s'] / 60:.0f}-{last[-1]['sim_s'] / 60:.0f} min) "
          f"| growth | range after warm-up (MiB) | restarts |")
    print("|---|---|---|---|---|---|")
    worst = 0.0
    for n in NODES:
        a, b = median_rss(first, n), median_rss(last, n)
        seen = [s["rss_mib"][n] for s in after if s["rss_mib"].get(n)]
        growth = (b - a) / a if a and b else float("nan")
        worst = max(worst, growth) if math.isfinite(growth) else worst
        print(f"| {n.strip('/')} | {a if a is None else round(a)} | {b if b is None else round(b)} | "
              f"{100 * growth:+.1f} % | {round(min(seen)) if seen else '-'}-{round(max(seen)) if seen else '-'} | "
              f"{restarts[n]} |")
    return worst


def median_rss(samples, node):
    values = sorted(s["rss_mib"][node] for s in samples if s["rss_mib"].get(node))
    return values[len(values) // 2] if values else None


if __name__ == "__main__":
    sys.exit(main())
