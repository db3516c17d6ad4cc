"""The paper's scenario as a ROS client, shared by `make demo` (tools/demo.py) and the
end-to-end rostest (tests/nodes/e2e_check.py): wait for the stack, plan, drive with
NavigateToRoom while recording AMCL against ground truth, read the map changes, survey for
UWB equipment. rospy must be initialised by the caller.
"""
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


def launch_stack(launch_args, log):
    """``roslaunch launch/birs.launch`` with its own master on a free port (ROS_MASTER_URI of
    this process is set to it); returns the Popen. Stop it with :func:`stop_stack`."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    os.environ.update(ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1")
    return subprocess.Popen(["roslaunch", "-p", str(port), os.path.join(ROOT, "launch", "birs.launch"), *launch_args],
                            stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ), start_new_session=True)


def stop_stack(launch):
    """SIGINT the whole launch (as Ctrl-C would), SIGKILL after 30 s."""
    if launch.poll() is None:
        os.killpg(launch.pid, signal.SIGINT)
        try:
            launch.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(launch.pid, signal.SIGKILL)


def master_online():
    import rosgraph
    try:
        return rosgraph.Master("/scenario").is_online()
    except Exception:  # no master yet (socket errors of several kinds)
        return False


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
        from birs_planner import ros_convert as rc
        if not self.recording or self.truth is None:
            return
        try:
            t = self.tf.lookup_transform("map", "base_link", self.rospy.Time(0), self.rospy.Duration(0.1))
        except Exception:  # tf2 raises several types; a missed sample is harmless
            return
        tx, ty, tyaw = rc.pose_to_xyyaw(self.truth.pose)
        self.samples.append((self.rospy.Time.now().to_sec(), tx, ty, tyaw, t.transform.translation.x,
                             t.transform.translation.y, rc.quaternion_to_yaw(t.transform.rotation)))

    @staticmethod
    def localization_stats(samples):
        if not samples:
            return {"samples": 0}
        errs = [math.hypot(s[1] - s[4], s[2] - s[5]) for s in samples]
        yaw = [abs((s[3] - s[6] + math.pi) % (2 * math.pi) - math.pi) for s in samples]
        return {"samples": len(samples), "mean_error_m": round(sum(errs) / len(errs), 3),
                "max_error_m": round(max(errs), 3), "mean_heading_error_deg": round(math.degrees(sum(yaw) / len(yaw)), 2)}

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

    def survey(self, room, positions=70):
        from birs_msgs.srv import StartSurvey
        return self.rospy.ServiceProxy("/locator/start_survey", StartSurvey)(room=room, positions=positions)
