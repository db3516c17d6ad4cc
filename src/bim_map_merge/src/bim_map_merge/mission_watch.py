"""The merger's mission watch: which mission of one robot runs, what it recorded, when it ends.

Each NavigateToRoom goal the follower started and each survey the locator reports is a mission
(birs_planner.planning.mission). While it runs, the localized pose (a few times a second) gives the
rooms visited with entry and exit times and the distance; the localization status its position
std and the simulator's true pose the localization error. At its end the record, with the laser
coverage per room since its start, is delivered (to the planner server or a database: the
caller's ``deliver``). A mission that a new one supersedes waits ``outcome_grace`` s for its own
outcome (a survey's end and the next goal arrive on two topics, in either order) before it is
recorded as aborted.

A mission that rides a lift spans storeys (:meth:`MissionWatch.change_storey`): its coverage of
the storey it left is measured at the switch (that storey's map takes no more scans) and joins the
coverage of the storey it ends on; its visits are rooms of the storey the robot was on then.

No ROS here: the node hands in the messages' fields, a pose lookup, the clocks and a ``log``
with info / warn / error (rospy's).
"""
import math
import threading

from birs_planner import bim
from birs_planner.planning.mission import SURVEY_RUNNING, MissionRecorder, mission_id, parse_survey_status

# actionlib_msgs/GoalStatus codes
PREEMPTED, SUCCEEDED, ABORTED, REJECTED, RECALLED, LOST = 2, 3, 4, 5, 8, 9
#: actionlib terminal states -> mission outcomes
OUTCOMES = {SUCCEEDED: "succeeded", ABORTED: "failed", REJECTED: "failed",
            PREEMPTED: "aborted", RECALLED: "aborted", LOST: "aborted"}
#: A true pose older than this (s) than the localized one is not compared with it.
TRUTH_MAX_AGE = 0.5


class MissionWatch:
    """Records each mission of one robot (birs_planner.planning.mission; see the module docstring).

    ``clock``: the date clock of the records (.now()); ``ros_time()``: ROS time in s (the
    coverage's "since"); ``coverage_since(since)``: [(room_id, mission, total)] since ``since`` (s;
    None: the start) or why there is none (text); ``deliver(mission)``: takes a finished record.
    """

    def __init__(self, building, storey, clock, ros_time, coverage_since, deliver, log, robot="",
                 outcome_grace=2.0):
        self.robot = robot  # "" = the lone robot
        self.clock = clock
        self.ros_time = ros_time
        self._coverage_since = coverage_since
        self._deliver = deliver
        self.log = log
        self.recorder = MissionRecorder(building, storey)
        self.lock = threading.Lock()
        self.started_at = None  # ROS time (s) of the running mission's start (the coverage's "since")
        self.survey_id = ""  # the mission id of the last survey begun: its outcome is for it
        #: s a superseded mission waits for its own outcome (a survey's end and the next goal come
        #: on two topics, in either order) before it is recorded as aborted
        self.outcome_grace = max(0.0, float(outcome_grace))
        self.truth = None  # (stamp s, x, y) of the latest true pose
        self.pending = []  # records the planner server has not taken yet
        self.carried = ()  # the running mission's coverage of the storeys it left: [(room_id, mission, total)]

    # -- mission start and end --------------------------------------------------------------------
    def begin(self, kind, goal, identifier):
        """Start a mission; the one it supersedes is held back ~outcome_grace s for its own outcome."""
        coverage = self.mission_coverage()  # of the one it ends
        with self.lock:
            ended = self.recorder.start(kind, goal, identifier, self.clock.now(), coverage, robot=self.robot,
                                        hold_for=self.outcome_grace)
            self.started_at = self.ros_time()
            self.carried = ()
            if kind == "survey":
                self.survey_id = self.recorder.current.id
            already = self.recorder.finish_early(self.clock.now())  # its result came first
        self.log.info("merger: %s mission to %s started", kind, goal)
        for mission in (ended, already):
            if mission is not None:
                self.deliver(mission)

    def end(self, outcome, message, rooms_crossed=(), mission_id=None):
        """End mission ``mission_id`` (None: the running one), running or held; an outcome for a
        mission that is neither (not heard to start yet) is kept ~outcome_grace s for it."""
        coverage = self.mission_coverage()
        with self.lock:
            mission = self.recorder.finish(self.clock.now(), outcome, message, coverage, rooms_crossed,
                                           mission_id=mission_id, keep_early_for=self.outcome_grace)
            if not self.recorder.active:
                self.carried = ()
        if mission is not None:
            self.deliver(mission)

    def mission_coverage(self):
        """The running mission's coverage (() when none runs): of the storeys it left and this one."""
        if not self.recorder.active:
            return ()
        return merge_coverage(self.carried, self.coverage_since(self.started_at))

    def change_storey(self, storey, had_map=True):
        """The merger is about to switch to ``storey`` (``had_map``: it has a map of the storey it
        leaves): the running mission keeps its coverage there, its visit there ends, and its
        rooms are those of ``storey`` from now."""
        left = self.coverage_since(self.started_at) if had_map and self.recorder.active else ()
        with self.lock:
            self.carried = merge_coverage(self.carried, left)
            mission = self.recorder.current
            if mission is not None and mission.visits and mission.visits[-1].exited is None:
                mission.visits[-1].exited = self.clock.now()
            self.recorder.storey = storey

    def coverage_since(self, since):
        """[(room_id, mission, total)] since ``since`` (ROS time in s); () without a map yet."""
        result = self._coverage_since(since or None)
        if isinstance(result, str):
            self.log.warn("merger: no coverage for the mission: %s", result)
            return ()
        return result

    def deliver(self, mission):
        self.log.info("merger: mission %s (%s to %s) %s: %.1f m, %d room visit(s), coverage in %d room(s)",
                      mission.id, mission.kind, mission.goal, mission.outcome, mission.distance_m,
                      len(mission.visits), len(mission.coverage))
        self._deliver(mission)

    def queue(self, mission):
        """Keep ``mission`` for retry(): the planner server takes it."""
        with self.lock:
            self.pending.append(mission)

    def retry(self, send):
        """Hand each pending record to ``send(mission)``; those it returns False for (the planner
        server unavailable) are kept for the next retry, in order."""
        with self.lock:
            waiting, self.pending = self.pending, []
        kept = [mission for mission in waiting if not send(mission)]
        with self.lock:
            self.pending = kept + self.pending

    # -- inputs ----------------------------------------------------------------------------------
    def on_goal(self, room, goal_id, stamp):
        """A NavigateToRoom goal the follower accepted (``stamp``: its header's, s)."""
        self.begin("navigate", room, goal_id or f"navigate-{stamp:.3f}")

    def on_result(self, status, goal_id, message, rooms_crossed):
        """A NavigateToRoom result: ``status`` an actionlib GoalStatus code."""
        outcome = OUTCOMES.get(status, "aborted")
        self.end(outcome, message, list(rooms_crossed), mission_id=mission_id(goal_id) if goal_id else None)

    def on_survey_status(self, data):
        """The locator's survey status text ("running: ROOM", then the outcome)."""
        state, text = parse_survey_status(data)
        if state == SURVEY_RUNNING:
            by = f"{self.robot}-" if self.robot else ""
            self.begin("survey", text, f"survey-{by}{self.ros_time():.3f}")
        elif state in bim.MISSION_OUTCOMES and self.survey_id:
            self.end(state, text, mission_id=self.survey_id)

    def on_localization(self, position_std):
        with self.lock:
            self.recorder.add_localization(position_std)

    def on_truth(self, stamp, x, y):
        self.truth = (stamp, x, y)

    def on_pose_timer(self, lookup_pose):
        """Deliver the superseded missions whose grace is over; while a mission runs, add the
        localized pose ``lookup_pose()`` gives ((stamp s, x, y), or None when there is none)."""
        with self.lock:
            overdue = self.recorder.release(self.clock.now())  # superseded, and no outcome of their own came
        for mission in overdue:
            self.deliver(mission)
        if not self.recorder.active:
            return
        pose = lookup_pose()
        if pose is None:
            return
        stamp, x, y = pose
        truth = self.truth
        with self.lock:
            self.recorder.add_pose(self.clock.now(), x, y)
            if truth is not None and abs(truth[0] - stamp) <= TRUTH_MAX_AGE:
                self.recorder.add_error(math.hypot(truth[1] - x, truth[2] - y))


def merge_coverage(*parts):
    """[(room_id, mission, total)] of every room in ``parts`` (lists of them), each with the largest
    of its values (a room seen on two visits to its storey), in the order first given."""
    best = {}
    for part in parts:
        for room_id, mission, total in part:
            old = best.get(room_id, (0.0, 0.0))
            best[room_id] = (max(old[0], mission), max(old[1], total))
    return [(room_id, mission, total) for room_id, (mission, total) in best.items()]
