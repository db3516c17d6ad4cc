"""The paper's scenario as a ROS client, shared by `make demo` (tools/demo.py) and the
end-to-end rostest (tests/integration/nodes/e2e_check.py): wait for the stack, plan, drive with
NavigateToRoom while recording AMCL against ground truth, read the map changes, survey for
UWB equipment. rospy must be initialised by the caller.
"""
import contextlib
import math
import os
import signal
import socket
import subprocess
import time

import yaml

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
SCENARIO_DIR = os.path.join(ROOT, "launch", "demo")
NOW = "2026-12-01"  # the date the sample building's scan dates are relative to
START_ROOM, GOAL_ROOM = "CORRIDOR OUEST", "CORRIDOR EST"


def scenario_truth():
    """(obstacles, anchors) of the scenario, as the simulator places them."""
    with open(os.path.join(SCENARIO_DIR, "obstacles.yaml")) as f:
        obstacles = yaml.safe_load(f)["obstacles"]
    with open(os.path.join(SCENARIO_DIR, "anchors.yaml")) as f:
        anchors = {a["id"]: a for a in yaml.safe_load(f)["anchors"]}
    return obstacles, anchors


def launch_stack(launch_args, log, launch_file="birs.launch"):
    """``roslaunch launch/<launch_file>`` with its own master on a free port (ROS_MASTER_URI of
    this process is set to it); returns the Popen. Stop it with :func:`stop_stack`."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    os.environ.update(ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1")
    return subprocess.Popen(["roslaunch", "-p", str(port), os.path.join(ROOT, "launch", launch_file), *launch_args],
                            stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ), start_new_session=True)


def stop_stack(launch):
    """SIGINT the whole launch (as Ctrl-C would), SIGKILL after 30 s."""
    if launch.poll() is None:
        os.killpg(launch.pid, signal.SIGINT)
        try:
            launch.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(launch.pid, signal.SIGKILL)


def wait_for_launch(launch, who, log_path, timeout=120.0):
    """Block until the master of ``launch`` (from :func:`launch_stack`) answers and holds the
    launch file's parameters; SystemExit naming ``log_path`` when roslaunch exits or ``timeout``
    s pass first. roslaunch sets the parameters just after the master is up: a client that
    called init_node in between would read /use_sim_time unset and keep wall time."""
    deadline = time.time() + timeout
    while not launch_parameters_set():
        if launch.poll() is not None or time.time() > deadline:
            raise SystemExit(f"{who}: roslaunch did not start; see {log_path}")
        time.sleep(0.1)


def launch_parameters_set():
    """True once the master answers and has /use_sim_time, which birs.launch always sets."""
    import rosgraph
    try:
        return bool(rosgraph.Master("/scenario").hasParam("/use_sim_time"))
    except Exception:  # no master yet (socket errors of several kinds)
        return False


@contextlib.contextmanager
def bench_stack(who, launch_args, log_dir):
    """For benches: the full stack on its own master with a fresh ROS_HOME and database (a temp
    directory), rospy initialised as node ``who``; yields (StackClient ready to drive, database)."""
    import tempfile
    import rospy
    work = tempfile.mkdtemp(prefix=who + "_")
    os.environ["ROS_HOME"] = work
    database = os.path.join(work, "site.birs.xml")
    log_path = os.path.join(log_dir, "roslaunch.log")
    with open(log_path, "w") as log:
        launch = launch_stack([f"database:={database}", "reset_database:=true", f"now:={NOW}", *launch_args], log)
        try:
            wait_for_launch(launch, who, log_path)
            rospy.init_node(who, disable_signals=True)
            stack = StackClient()
            stack.wait_ready(180)
            yield stack, database
        finally:
            stop_stack(launch)


def master_online():
    import rosgraph
    try:
        return rosgraph.Master("/scenario").is_online()
    except Exception:  # no master yet (socket errors of several kinds)
        return False


#: nodes a rostest runs beside the stack to watch it (tests/integration/nodes/stack_rates.py): not the stack's
TEST_HELPER_NODES = ("/stack_rates",)


def node_rss_mib(caller, exclude=TEST_HELPER_NODES):
    """{node: resident MiB} of every node registered with the master (each asked for its pid
    over its own XML-RPC API; read from /proc), ``caller`` (this client's node name) and the
    nodes in ``exclude`` (a test's own helpers) excepted.
    The master and roslaunch are not nodes: they are not in it."""
    import xmlrpc.client
    import rosgraph
    master = rosgraph.Master(caller)
    publishers, subscribers, services = master.getSystemState()
    nodes = {n for _, names in publishers + subscribers + services for n in names} - {caller} - set(exclude)
    rss = {}
    for node in sorted(nodes):
        try:
            _, _, pid = xmlrpc.client.ServerProxy(master.lookupNode(node)).getPid(caller)
            with open(f"/proc/{pid}/statm") as f:
                rss[node] = int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20
        except (OSError, rosgraph.MasterError, xmlrpc.client.Error, ValueError):
            continue
    return rss


def _xyyaw(transform):
    from birs_planner.ros import convert as rc
    tr = transform.transform
    return tr.translation.x, tr.translation.y, rc.quaternion_to_yaw(tr.rotation)


class StackClient:
    def __init__(self):
        import actionlib
        import rospy
        import tf2_ros
        from birs_msgs.msg import NavigateToRoomAction
        from geometry_msgs.msg import PoseStamped
        self.rospy = rospy
        self.tf = tf2_ros.Buffer(rospy.Duration(30))
        self.listener = tf2_ros.TransformListener(self.tf)
        self.nav = actionlib.SimpleActionClient("navigate_to_room", NavigateToRoomAction)
        self.truth = None
        self.samples = []  # (t, true x, y, yaw, estimated x, y, yaw)
        self.recording = False
        self.clock = scenario_clock()
        #: the scenario's first date: the simulation's start (sim time 0), else now
        self.started = self.clock.date(0.0) if rospy.get_param("/use_sim_time", False) else self.clock.now()
        rospy.Subscriber("/ground_truth/pose", PoseStamped, self._on_truth, queue_size=5)
        rospy.Timer(rospy.Duration(0.2), self._sample)

    # -- readiness ------------------------------------------------------------------------------
    def wait_ready(self, timeout=120.0):
        """Block until every service is up and the robot is localized (tf map -> base_link)."""
        rospy = self.rospy
        for name in ("/birs/plan_semantic_path", "/birs/get_building", "/merger/get_changes",
                     "/locator/start_survey"):
            rospy.wait_for_service(name, timeout=timeout)
        if not self.nav.wait_for_server(rospy.Duration(timeout)):
            raise RuntimeError("navigate_to_room action server did not come up")
        # tf2's own wait polls every 1 % of the timeout (seconds here): poll in short steps instead
        deadline = time.monotonic() + timeout
        while not self.tf.can_transform("map", "base_link", rospy.Time(0)):
            if time.monotonic() > deadline:
                raise RuntimeError(f"no tf map -> base_link after {timeout:.0f} s: the robot is not localized")
            time.sleep(0.02)

    # -- localization recording -------------------------------------------------------------------
    def _on_truth(self, msg):
        self.truth = msg

    def _sample(self, _event):
        """One sample: the true pose and the estimate (tf map -> base_link) *at the truth's stamp*,
        plus the latest estimate. The latest tf against the latest truth message compares two
        moments: whichever of the two subscriptions lags (this client's callbacks share one
        process) adds the distance driven meanwhile, 0.5 m per wall second at rtf 4 with the
        robot at 0.5 m/s; that made up the soak's 1.4 m "worst error"."""
        from birs_planner.ros import convert as rc
        truth = self.truth
        if not self.recording or truth is None:
            return
        try:
            t = self.tf.lookup_transform("map", "base_link", truth.header.stamp, self.rospy.Duration(0.1))
            latest = self.tf.lookup_transform("map", "base_link", self.rospy.Time(0))
        except Exception:  # tf2 raises several types; a missed sample is harmless
            return
        tx, ty, tyaw = rc.pose_to_xyyaw(truth.pose)
        self.samples.append((truth.header.stamp.to_sec(), tx, ty, tyaw) + _xyyaw(t) + _xyyaw(latest))

    @staticmethod
    def localization_stats(samples):
        if not samples:
            return {"samples": 0}
        errs = [math.hypot(s[1] - s[4], s[2] - s[5]) for s in samples]
        yaw = [abs((s[3] - s[6] + math.pi) % (2 * math.pi) - math.pi) for s in samples]
        worst = max(range(len(errs)), key=errs.__getitem__)
        stats = {"samples": len(samples), "mean_error_m": round(sum(errs) / len(errs), 3),
                 "max_error_m": round(errs[worst], 3), "mean_heading_error_deg": round(math.degrees(sum(yaw) / len(yaw)), 2),
                 # when and where (sim time s, true x, y): to find what a worst moment was
                 "max_error_at": [round(v, 2) for v in samples[worst][:3]]}
        latest = [math.hypot(s[1] - s[7], s[2] - s[8]) for s in samples if len(s) >= 10]
        if latest:  # the latest estimate against the latest truth received: two moments, see _sample
            stats["max_error_latest_m"] = round(max(latest), 3)
        return stats

    # -- actions ------------------------------------------------------------------------------------
    def plan(self, start, goal):
        from birs_msgs.srv import PlanSemanticPath
        return self.rospy.ServiceProxy("/birs/plan_semantic_path", PlanSemanticPath)(start=start, goal=goal, now="")

    def drive(self, goal, timeout, feedback=None, confirm_hazard=False):
        """NavigateToRoom; returns (state, result, samples recorded during the drive)."""
        from birs_msgs.msg import NavigateToRoomGoal
        first = len(self.samples)
        self.recording = True
        try:
            self.nav.send_goal(NavigateToRoomGoal(room=goal, confirm_hazard=confirm_hazard), feedback_cb=feedback)
            if not self.nav.wait_for_result(self.rospy.Duration(timeout)):
                self.nav.cancel_goal()
                raise RuntimeError(f"driving to {goal} timed out after {timeout:.0f} s")
        finally:
            self.recording = False
        return self.nav.get_state(), self.nav.get_result(), self.samples[first:]

    def changes(self, commit=True):
        from birs_msgs.srv import GetMapChanges
        from std_srvs.srv import Trigger
        found = self.rospy.ServiceProxy("/merger/get_changes", GetMapChanges)().changes
        if commit:
            r = self.rospy.ServiceProxy("/merger/commit_changes", Trigger)()
            if not r.success:
                raise RuntimeError(f"committing map changes failed: {r.message}")
        return found

    def span(self):
        """(first, last) date of the scenario so far, by the stack's clock."""
        return self.started, self.clock.now()

    def survey(self, room, positions=70):
        from birs_msgs.srv import StartSurvey
        return self.rospy.ServiceProxy("/locator/start_survey", StartSurvey)(room=room, positions=positions)

    def campaign(self, goal, timeout, feedback=None):
        """Run one ScanCampaign goal on /birs/scan_campaign: (state, result)."""
        import actionlib
        from birs_msgs.msg import ScanCampaignAction
        rospy = self.rospy
        client = actionlib.SimpleActionClient("/birs/scan_campaign", ScanCampaignAction)
        if not client.wait_for_server(rospy.Duration(60)):
            raise RuntimeError("no /birs/scan_campaign action server")
        client.send_goal(goal, feedback_cb=feedback)
        deadline = time.monotonic() + timeout
        while not client.wait_for_result(rospy.Duration(0.5)):
            if time.monotonic() > deadline:
                client.cancel_goal()
                client.wait_for_result(rospy.Duration(30))
                break
        return client.get_state(), client.get_result()


# -- the final database against the truth -------------------------------------------------------------
EQUIPMENT_TOLERANCE_M = 0.3
DATE_SLACK_S = 5.0  # stamps are taken a little before they are written


def scenario_clock():
    """The clock the stack dates the database with (same parameters, see birs_planner.planning.clock)."""
    import rospy
    from birs_planner.planning.clock import ros_date_clock
    return ros_date_clock(rospy.get_param, rospy.get_time, rospy.search_param)


def check_database(path, before, anchors, span, surveyed=None, storey=None, crossed=()):
    """Re-read the database file at ``path`` after the scenario and compare it with the truth.

    ``before`` is the Building read at the scenario's start, ``anchors`` the true equipment
    ({id: {x, y, name}}), ``span`` the (start, end) dates of the scenario by the stack's clock,
    ``surveyed`` {id: (x, y)} the survey's estimates, ``storey`` the active one (default: the
    building's), ``crossed`` the rooms of other storeys a drive went through (they may change).
    Returns (items, problems): one dict per
    anchor (the database's position, error, quality, room, whether it is the survey's estimate)
    and a list of sentences, empty when everything is right:

    * each item registered within EQUIPMENT_TOLERANCE_M of the truth, in the room the truth is in;
    * every date written during the scenario inside ``span``;
    * no room of another storey than the active one touched, but those in ``crossed``.
    """
    from birs_planner import bim
    from birs_planner.model import equipment
    after = bim.read(path)
    storey = after.storey_name(storey or "")
    problems, items = [], []
    stored = {q.id: q for q in after.equipment}
    for aid, truth in sorted(anchors.items()):
        q = stored.get(aid)
        expected = after.room_at(truth["x"], truth["y"], storey)
        if q is None:
            problems.append(f"{aid}: not in the database")
            items.append({"id": aid, "name": truth.get("name", ""), "in_database": "missing"})
            continue
        error = math.hypot(q.position[0] - truth["x"], q.position[1] - truth["y"])
        sd = equipment.uncertainty_m(q.covariance_xy) if equipment.has_covariance(q.covariance_xy) else None
        room = next((r for r in after.rooms if r.id == q.room_id), None)
        survey_xy = (surveyed or {}).get(aid)
        same = survey_xy is not None and math.hypot(q.position[0] - survey_xy[0], q.position[1] - survey_xy[1]) < 1e-3
        items.append({"id": aid, "name": q.name, "position": [round(q.position[0], 3), round(q.position[1], 3)],
                      "error_m": round(error, 3), "quality": q.quality, "sd_m": None if sd is None else round(sd, 3),
                      "n_ranges": q.n_ranges, "room": room.label if room else "",
                      "expected_room": expected.label if expected else "", "stamp": bim.format_time(q.stamp),
                      "in_database": "the survey's estimate" if same else "another estimate"})
        if error > EQUIPMENT_TOLERANCE_M:
            problems.append(f"{aid}: registered at ({q.position[0]:.3f}, {q.position[1]:.3f}), {error:.2f} m from "
                            f"the truth (more than {EQUIPMENT_TOLERANCE_M} m)")
        if expected is None or q.room_id != expected.id:
            problems.append(f"{aid}: registered in {room.label if room else 'no room'}, it is in "
                            f"{expected.label if expected else 'no room'}")
    problems += _dates_outside(before, after, span)
    problems += _other_storeys_touched(before, after, storey, set(crossed))
    return items, problems


def _dates_outside(before, after, span):
    import datetime as dt
    start, end = span[0] - dt.timedelta(seconds=DATE_SLACK_S), span[1] + dt.timedelta(seconds=DATE_SLACK_S)
    old_scans = {r.id: r.last_scan for r in before.rooms}
    written = [(f"room {r.label} last_scan", r.last_scan) for r in after.rooms
               if r.last_scan is not None and r.last_scan != old_scans.get(r.id)]
    old_stamps = {q.id: q.stamp for q in before.equipment}
    written += [(f"equipment {q.id} stamp", q.stamp) for q in after.equipment
                if q.stamp is not None and q.stamp != old_stamps.get(q.id)]
    old_changes = {c.id: c for c in before.changes}
    for c in after.changes:
        written += [(f"map change {c.id} {k}", getattr(c, k)) for k in ("first_seen", "last_seen")
                    if getattr(c, k) is not None and getattr(c, k) != getattr(old_changes.get(c.id), k, None)]
    from birs_planner import bim
    return [f"{what} is {bim.format_time(when)}, outside the scenario ({bim.format_time(span[0])} .. "
            f"{bim.format_time(span[1])})" for what, when in written if not start <= when <= end]


def _other_storeys_touched(before, after, storey, crossed=frozenset()):
    def state(r):
        return (r.last_scan, r.hazard_level, r.construction_activity, sorted(r.equipment_ids))
    old = {r.id: state(r) for r in before.rooms}
    return [f"room {r.label} of storey {r.storey} (not the active {storey}) was changed"
            for r in after.rooms if r.storey != storey and r.id not in crossed and state(r) != old.get(r.id)]
