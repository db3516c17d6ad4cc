#!/usr/bin/env python3
"""Stack start-up on a real IFC: cold (nothing cached) and warm (model cache filled), beside one
``birs_import`` of the file and a plain ifcopenshell geometry iteration of it, in one run.

"Ready" is what a user waits for before sending a goal: the planner and map services, the
navigate_to_room action server, the merger and locator services, and the robot localized by
semantic AMCL (tf map -> base_link). Each start is a fresh ``roslaunch launch/birs.launch`` on
its own master; cold uses an empty ROS_HOME, warm the same ROS_HOME again.

Targets (issue 15): cold <= 1.3 x one birs_import; warm <= 3 s. Memory (issue 37): one more warm
start holds still, then is switched (/birs/set_storey, the robot carried) to every other storey
with rooms and back: the stack's RSS with every storey visited against its RSS on one storey
(target <= 1.2x; only the active storey's tables and costmap stay in memory). For scale, the same run also
starts the stack warm on the bundled sample building, whose import is trivial: that is the
cost of starting ROS and the nodes themselves (roslaunch, the master, eight Python processes)
on this machine, which no caching can remove. "Building cost" = cold start minus that floor.
Each start also lists the CPU seconds every node had used by "ready": eight Python nodes
importing rospy, numpy and scipy at once on two cores are most of the floor.

    bash tools/with_ros.sh python3 bench/startup.py [--building FILE] [--x X --y Y] [--repeat N] [--memory-only]
"""
import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))  # scenario.py: start and stop the stack
from proc_tree import children_of, process_table  # noqa: E402
OFFICE_A = os.path.normpath(os.path.join(ROOT, "..", "shared", "data", "ifc", "Office_A_20110811.ifc"))
SAMPLE = os.path.join(ROOT, "src", "birs_planner", "data", "sample_floor.ifc")
READY_SERVICES = ("/birs/plan_semantic_path", "/birs/get_building", "/static_map", "/merger/get_changes",
                  "/locator/start_survey")


def probe(args):
    """One stack start; prints 'ready <seconds>' and the moment each part came up."""
    # the client is loaded before the clock starts: a user's tools are already running
    import rospy
    import actionlib
    import tf2_ros
    from birs_msgs.msg import NavigateToRoomAction, SemanticMap
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from sensor_msgs.msg import LaserScan
    from tf2_msgs.msg import TFMessage
    from birs_planner.ros.wait import wait_for_service
    from scenario import launch_stack, master_online, stop_stack
    log = open(os.path.join(os.environ["ROS_HOME"], "roslaunch.log"), "w")
    t0 = time.monotonic()
    launch = launch_stack([f"building:={args.building}", f"x:={args.x}", f"y:={args.y}", "anchors:=",
                           "now:=2026-12-01"] + (["gui:=true", "gui_port:=0"] if args.gui else []), log)
    rss = RssWatch(launch.pid)

    def alive():
        if launch.poll() is not None:
            raise SystemExit(f"roslaunch ended (exit {launch.returncode}); see {log.name}")
        if time.monotonic() - t0 > args.timeout:
            raise SystemExit(f"not ready after {args.timeout:.0f} s; see {log.name}")
    try:
        while not master_online():
            alive()
            time.sleep(0.05)
        rospy.init_node("startup_probe", disable_signals=True)
        parts = {"master": time.monotonic() - t0}
        tf = tf2_ros.Buffer()
        listener = tf2_ros.TransformListener(tf)  # noqa: F841  (kept alive while waiting)

        def first(_msg, topic):
            parts.setdefault(topic, time.monotonic() - t0)

        def on_tf(msg):
            if any(t.child_frame_id == "odom" for t in msg.transforms):
                first(msg, "/tf map->odom")
        subs = [rospy.Subscriber("/tf", TFMessage, on_tf, queue_size=50)]
        for topic, kind in (("/semantic_map", SemanticMap), ("/scan", LaserScan),
                            ("/amcl_pose", PoseWithCovarianceStamped)):
            subs.append(rospy.Subscriber(topic, kind, first, callback_args=topic, queue_size=1))
        # every wait polls every 20 ms itself: rospy.wait_for_service sleeps 0.3 s between
        # tries, and tf2's own wait polls every 1 % of its timeout
        for name in READY_SERVICES:
            while True:
                alive()
                try:
                    wait_for_service(name, timeout=0.5, period=0.02)
                    break
                except rospy.ROSException:
                    pass
            parts[name] = time.monotonic() - t0
        nav = actionlib.SimpleActionClient("navigate_to_room", NavigateToRoomAction)
        while not nav.wait_for_server(rospy.Duration(0.5)):
            alive()
        parts["navigate_to_room"] = time.monotonic() - t0
        while not tf.can_transform("map", "base_link", rospy.Time(0)):
            alive()
            time.sleep(0.02)
        parts["tf map->base_link"] = time.monotonic() - t0
        ready = time.monotonic() - t0
        print("parts " + " ".join(f"{k}={v:.2f}" for k, v in sorted(parts.items(), key=lambda kv: kv[1])),
              flush=True)
        print("cpu " + " ".join(f"{k}={v:.2f}" for k, v in sorted(cpu_seconds(launch.pid).items(),
                                                               key=lambda kv: -kv[1])), flush=True)
        print(f"rss_start {format_mib(rss.peak)}", flush=True)  # peak MiB until ready
        if args.hold > 0:  # steady state: the stack idle at its spawn pose for a while
            rss.peak = {}
            time.sleep(args.hold)
            print(f"rss_steady {format_mib(rss.latest)}", flush=True)
            print(f"rss_hold_peak {format_mib(rss.peak)}", flush=True)
        if args.storeys:
            print(f"rss_storeys {format_mib(visit_storeys(rospy, rss, args.hold))}", flush=True)
        if args.gui:
            print("first_paint " + first_paint(rospy), flush=True)
        print(f"ready {ready:.3f}", flush=True)
    finally:
        rss.stop()
        stop_stack(launch)


def visit_storeys(rospy, rss, hold):
    """Switch the stack to each other storey with rooms (the robot carried to a free room centre)
    and back to the first, ``hold`` s on each; the RSS of each node at the end."""
    from birs_msgs.srv import GetBuilding, SetStorey
    from birs_planner.ros import convert as rc
    building, first = rc.building_from_get_building(rospy.ServiceProxy("/birs/get_building", GetBuilding)())
    set_storey = rospy.ServiceProxy("/birs/set_storey", SetStorey)
    order = [s.name for s in building.storeys if s.name != first and building.rooms_on(s.name)] + [first]
    for storey in order:
        for room in sorted(building.rooms_on(storey), key=lambda r: -r.area_m2):  # the first free centre
            pose = rc.pose_with_covariance_stamped("map", rospy.Time.now(), (*room.center, 0.0), [0.0] * 36)
            r = set_storey(storey=storey, has_pose=True, pose=pose)
            if r.success:
                break
        else:
            raise SystemExit(f"set_storey {storey}: {r.message}")
        time.sleep(hold)
    return rss.latest


def first_paint(rospy, timeout=60.0):
    """'<seconds> <bytes> <rooms>': the operator page opened in headless Chromium, from the
    navigation's start to the first frame after the map picture arrived and every room of the
    storey is drawn, and the bytes transferred by then (page, API answers, pictures)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.support.ui import WebDriverWait
    deadline = time.monotonic() + timeout
    while not rospy.has_param("/operator_gui/url"):
        if time.monotonic() > deadline:
            raise SystemExit("operator_gui never set /operator_gui/url")
        time.sleep(0.1)
    url = rospy.get_param("/operator_gui/url")
    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1280,1000"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
    try:
        driver.get(url)
        WebDriverWait(driver, timeout, poll_frequency=0.02).until(lambda d: d.execute_script("""
            const img = document.getElementById('map-image');  // a resource entry once it has arrived
            return Boolean(img) && performance.getEntriesByName(new URL(img.getAttribute('href'), location.href).href)
              .length > 0 && document.querySelectorAll('#rooms-layer .room').length > 0;"""))
        seconds, size, rooms = driver.execute_async_script("""
            const done = arguments[arguments.length - 1];
            requestAnimationFrame(() => {
              const t = performance.now() / 1000;
              const entries = [...performance.getEntriesByType('navigation'), ...performance.getEntriesByType('resource')];
              done([t, entries.reduce((s, e) => s + (e.transferSize || e.encodedBodySize || 0), 0),
                    document.querySelectorAll('#rooms-layer .room').length]);
            });""")
    finally:
        driver.quit()
    return f"{seconds:.3f} {int(size)} {rooms}"


def node_processes(root_pid):
    """{pid: (name, CPU seconds used)} of every process under ``root_pid``: by ROS node name
    (``__name:=``), else by program name; a child of a node (the IFC import) counts under the
    node's name."""
    table = process_table()
    children = children_of(table)
    names = {}
    for pid, process in table.items():
        argv = process.argv
        node = next((a.split(":=", 1)[1] for a in argv if a.startswith("__name:=")), None)
        names[pid] = node or os.path.basename(argv[1] if len(argv) > 1 and "python" in argv[0] else argv[0])
    found, todo = {}, [(root_pid, "roslaunch")]
    while todo:
        pid, owner = todo.pop()
        name = names.get(pid, owner) if owner in ("roslaunch", "rosmaster") or pid == root_pid else owner
        found[pid] = (name, table[pid].cpu_seconds if pid in table else 0.0)
        todo.extend((c, name) for c in children.get(pid, []))
    return found


def cpu_seconds(root_pid):
    """CPU seconds (user + system) each node under ``root_pid`` has used (see node_processes)."""
    totals = {}
    for name, cpu in node_processes(root_pid).values():
        totals[name] = totals.get(name, 0.0) + cpu
    return totals


def rss_mib(root_pid):
    """Resident memory (MiB) of each node under ``root_pid``, its children included."""
    totals = {}
    for pid, (name, _) in node_processes(root_pid).items():
        try:
            with open(f"/proc/{pid}/statm") as f:
                pages = int(f.read().split()[1])
        except (OSError, IndexError, ValueError):
            continue
        totals[name] = totals.get(name, 0.0) + pages * os.sysconf("SC_PAGE_SIZE") / 2 ** 20
    return totals


class RssWatch:
    """Samples rss_mib of a launch every ``period`` s in a thread: the peak of each node, and its
    latest sample."""

    def __init__(self, root_pid, period=0.25):
        import threading
        self.root_pid, self.period, self.peak, self.latest = root_pid, period, {}, {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        while not self._stop.is_set():
            self.latest = rss_mib(self.root_pid)
            for name, mib in self.latest.items():
                self.peak[name] = max(self.peak.get(name, 0.0), mib)
            self._stop.wait(self.period)

    def stop(self):
        self._stop.set()
        self._thread.join()


def format_mib(values):
    return " ".join(f"{k}={v:.0f}" for k, v in sorted(values.items(), key=lambda kv: -kv[1]))


def timed(cmd, env=None):
    t0 = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {r.stderr.strip()[-500:]}")
    return time.monotonic() - t0, r.stdout


def probe_run(building, x, y, ros_home, timeout=120.0, hold=0.0, gui=False, storeys=False):
    """One stack start in a probe process: {"ready": s, "parts": text, "cpu": text,
    "rss_start": {node: peak MiB until ready}, and with ``hold`` s more "rss_steady" (MiB at the
    end) and "rss_hold_peak"; with ``gui`` the operator GUI too, and "first_paint": (s, bytes,
    rooms drawn) of its page}; with ``storeys`` "rss_storeys": MiB after every storey was visited."""
    env = dict(os.environ, ROS_HOME=ros_home)
    _, out = timed([sys.executable, os.path.abspath(__file__), "--probe", "--building", building, "--x", str(x),
                    "--y", str(y), "--timeout", str(timeout), "--hold", str(hold)] + (["--gui"] if gui else [])
                   + (["--storeys"] if storeys else []), env)
    lines = {line.split(" ", 1)[0]: line.split(" ", 1)[1] if " " in line else "" for line in out.splitlines()}

    def mib(text):
        return {k: float(v) for k, v in (item.split("=") for item in text.split())}
    result = {"ready": float(lines["ready"]), "parts": lines["parts"], "cpu": lines["cpu"],
              "rss_start": mib(lines.get("rss_start", ""))}
    for key in ("rss_steady", "rss_hold_peak", "rss_storeys"):
        if key in lines:
            result[key] = mib(lines[key])
    if "first_paint" in lines:
        seconds, size, rooms = lines["first_paint"].split()
        result["first_paint"] = (float(seconds), int(size), int(rooms))
    return result


def start(args, ros_home, building=None, x=None, y=None):
    r = probe_run(building or args.building, args.x if x is None else x, args.y if y is None else y, ros_home,
                  args.timeout)
    return r["ready"], f"{r['parts']}\n      CPU s until ready: {r['cpu']}"


GEOMETRY_ITERATION = """
import multiprocessing, sys
import ifcopenshell, ifcopenshell.geom
model = ifcopenshell.open(sys.argv[1])
settings = ifcopenshell.geom.settings()
settings.set("use-world-coords", True)
it = ifcopenshell.geom.iterator(settings, model, max(1, min(4, multiprocessing.cpu_count())))
n = 0
if it.initialize():
    while True:
        n += 1
        if not it.next():
            break
print(n)
"""


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--building", default=OFFICE_A, help="IFC file (default: Office_A from ../shared)")
    p.add_argument("--x", type=float, default=24.37, help="spawn x (default: Office_A corridor 121)")
    p.add_argument("--y", type=float, default=-13.46, help="spawn y")
    p.add_argument("--repeat", type=int, default=3, help="cold/warm pairs to run (each reported, then the median)")
    p.add_argument("--timeout", type=float, default=120.0)
    p.add_argument("--hold", type=float, default=0.0, help=argparse.SUPPRESS)  # probe: s to stay up after ready
    p.add_argument("--probe", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--gui", action="store_true", help=argparse.SUPPRESS)  # probe: operator GUI first paint
    p.add_argument("--storeys", action="store_true", help=argparse.SUPPRESS)  # probe: visit every storey
    p.add_argument("--memory-only", action="store_true", help="only the memory with every storey visited")
    args = p.parse_args()
    args.building = os.path.abspath(args.building)  # the nodes run in ROS_HOME
    if not os.path.exists(args.building):
        print(f"startup: {args.building} not found (the default needs ../shared beside the repo); "
              "give --building", file=sys.stderr)
        return 2
    if args.probe:
        probe(args)
        return 0
    if args.memory_only:
        memory(args)
        return 0
    name = os.path.basename(args.building)
    plain, products = timed([sys.executable, "-c", GEOMETRY_ITERATION, args.building])
    print(f"{name}: plain ifcopenshell geometry iteration {plain:.2f} s ({products.strip()} shapes)")
    floor_home = tempfile.mkdtemp(prefix="birs_startup_floor_")
    try:
        start(args, floor_home, SAMPLE, 2.0, 15.0)  # fills the caches
        floor, _ = start(args, floor_home, SAMPLE, 2.0, 15.0)
    finally:
        shutil.rmtree(floor_home, ignore_errors=True)
    print(f"floor: the stack on the bundled sample building, warm: {floor:.2f} s")
    # each run times its own birs_import right before its cold start: this machine's speed
    # drifts, and the target is a ratio of the two
    ratios, costs, colds, warms, imports = [], [], [], [], []
    for k in range(args.repeat):
        importer, _ = timed(["rosrun", "birs_planner", "birs_import", "-q", args.building])
        ros_home = tempfile.mkdtemp(prefix="birs_startup_")
        try:
            cold, cold_parts = start(args, ros_home)
            warm, warm_parts = start(args, ros_home)
        finally:
            shutil.rmtree(ros_home, ignore_errors=True)
        print(f"run {k + 1}: one birs_import {importer:.2f} s ({importer / plain:.2f}x the iteration); "
              f"cold start {cold:.2f} s = {cold / importer:.2f}x it (target <= 1.3x); "
              f"building cost {cold - floor:.2f} s = {(cold - floor) / importer:.2f}x; "
              f"warm start {warm:.2f} s (target <= 3 s)")
        print(f"   cold: {cold_parts}")
        print(f"   warm: {warm_parts}")
        ratios.append(cold / importer)
        costs.append((cold - floor) / importer)
        colds.append(cold)
        warms.append(warm)
        imports.append(importer)
    med = statistics.median
    print(f"median of {args.repeat}: birs_import {med(imports):.2f} s; cold start {med(colds):.2f} s, "
          f"{med(ratios):.2f}x its run's birs_import (target <= 1.3x), building cost {med(costs):.2f}x; "
          f"warm start {med(warms):.2f} s (target <= 3 s; floor {floor:.2f} s)")
    memory(args)
    return 0


def memory(args, hold=10.0):
    """Issue 37: the stack's RSS on one storey, then with every storey visited, in one warm start."""
    ros_home = tempfile.mkdtemp(prefix="birs_startup_storeys_")
    try:
        probe_run(args.building, args.x, args.y, ros_home, args.timeout)  # fills the caches
        r = probe_run(args.building, args.x, args.y, ros_home, args.timeout, hold=hold, storeys=True)
    finally:
        shutil.rmtree(ros_home, ignore_errors=True)
    one, every = sum(r["rss_steady"].values()), sum(r["rss_storeys"].values())
    print(f"memory: the stack holds {one:.0f} MiB on one storey, {every:.0f} MiB once every storey was visited "
          f"= {every / one:.2f}x (target <= 1.2x)")
    for node in sorted(r["rss_steady"]):
        print(f"   {node}: {r['rss_steady'][node]:.0f} -> {r['rss_storeys'].get(node, 0.0):.0f} MiB")


if __name__ == "__main__":
    sys.exit(main())
