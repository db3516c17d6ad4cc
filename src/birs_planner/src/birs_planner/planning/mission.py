"""What one mission did: the rooms the robot was in and when, how far it drove, how well it
was localized. The merger feeds it (it has the scans, so the coverage); the result is a
bim.Mission for the database and the mission report (birs_planner.reporting.report).

    recorder = MissionRecorder(building, storey)
    recorder.start("navigate", "S4", "goal-1", when)
    recorder.add_pose(when, x, y)              # the localized pose, a few times a second
    recorder.add_localization(position_std)    # AMCL's, per update
    recorder.add_error(error_m)                # in simulation: localized vs true pose
    mission = recorder.finish(when, "succeeded", "reached S4", coverage, rooms_crossed)

A mission is a NavigateToRoom goal or a survey (bim.MISSION_KINDS); one runs at a time, so a
mission started while another runs ends that one as aborted ("superseded").

Its own outcome may still come after that: the merger hears of a survey's end and of the next
goal on two topics, in either order. So ``start(..., hold_for=s)`` keeps the superseded mission
back for ``s`` seconds instead of returning it; ``finish(..., mission_id=...)`` names the mission
an outcome is for, and gives a held one its real outcome (an outcome for a mission that is
neither running nor held is ignored: it can never end another one); ``release(when)`` returns the
held missions whose time is up, as aborted.

A goal's result can also be heard before the goal itself (a goal refused at once, a busy merger
whose two subscriptions run out of order): ``finish(..., mission_id=..., keep_early_for=s)``
keeps an outcome for a mission not begun yet for ``s`` seconds, and ``finish_early(when)``, right
after ``start``, ends the new mission with it.
"""
import datetime
import math
import re

from birs_planner import bim

#: The UWB locator's ~survey_status (std_msgs/String) is "STATE: text": SURVEY_RUNNING and the
#: room when a survey starts, then its outcome (one of bim.MISSION_OUTCOMES) and a summary.
SURVEY_RUNNING = "running"


def survey_status(state, text):
    return f"{state}: {text}"


def robot_survey_status_topic(topic, robot):
    """Where ``robot``'s surveys are reported beside the locator's status ``topic``:
    /locator/survey_status -> /locator/jackal1/survey_status; a lone robot ("") uses ``topic``."""
    if not robot:
        return topic
    parent, _, name = topic.rpartition("/")
    return f"{parent}/{robot}/{name}"


def parse_survey_status(data):
    """(state, text) of a survey status string."""
    state, _, text = str(data).partition(":")
    return state.strip(), text.strip()


#: Movements shorter than this (metres) between pose samples are not driven distance: a robot
#: standing still has a localized pose that jitters by a few millimetres.
MIN_STEP = 0.05


def mission_id(text):
    """A database id (one word of letters, digits, . _ -) from an action goal id or similar."""
    word = re.sub(r"[^A-Za-z0-9._-]+", "-", str(text)).strip("-")
    return word or "mission"


class _Series:
    """Mean and largest of a stream of non-negative values."""

    def __init__(self):
        self.n, self.sum, self.max = 0, 0.0, 0.0

    def add(self, value):
        value = float(value)
        if math.isfinite(value) and value >= 0:
            self.n += 1
            self.sum += value
            self.max = max(self.max, value)

    def mean_and_max(self):
        return (self.sum / self.n, self.max) if self.n else (None, None)


class MissionRecorder:
    def __init__(self, building, storey, min_step=MIN_STEP):
        self.building = building
        self.storey = storey
        self.min_step = float(min_step)
        self.current = None
        self.held = []  # [(mission, until)]: superseded, waiting for their own outcome
        self.early = {}  # mission id -> (outcome, message, rooms_crossed, until): heard before its start

    @property
    def active(self):
        return self.current is not None

    def start(self, kind, goal, identifier, when, coverage=(), robot="", hold_for=0.0):
        """Begin a mission of ``robot`` ("" = the lone robot); returns the one it ended (as
        aborted, with ``coverage``: see finish) when another was running, or None: none was, or
        ``hold_for`` > 0 s and it is held back for its own outcome (see the module docstring)."""
        if kind not in bim.MISSION_KINDS:
            raise ValueError(f"mission kind {kind!r} is not one of {', '.join(bim.MISSION_KINDS)}")
        ended = None
        if self.current is not None:
            ended = self.finish(when, "aborted", f"superseded by the {kind} mission to {goal}", coverage)
            if hold_for > 0:
                self.held.append((ended, when + datetime.timedelta(seconds=float(hold_for))))
                ended = None
        self.current = bim.Mission(id=mission_id(identifier), kind=kind, goal=str(goal), outcome="aborted",
                                   started=when, robot=robot)
        self._last_xy = None  # the last pose counted into the distance
        self._std, self._error = _Series(), _Series()
        return ended

    def release(self, when):
        """The held missions whose time is up at ``when``, as they ended (aborted: superseded);
        early outcomes whose mission never began are forgotten."""
        due = [m for m, until in self.held if until <= when]
        self.held = [(m, until) for m, until in self.held if until > when]
        self.early = {k: v for k, v in self.early.items() if v[3] > when}
        return due

    def finish_early(self, when, coverage=()):
        """The mission just started, ended with the outcome heard before it began (see the module
        docstring), or None when none was."""
        m = self.current
        early = self.early.pop(m.id, None) if m is not None else None
        if early is None or early[3] <= when:
            return None
        outcome, message, rooms_crossed, _ = early
        return self.finish(when, outcome, message, coverage, rooms_crossed)

    def add_pose(self, when, x, y):
        m = self.current
        if m is None or not (math.isfinite(x) and math.isfinite(y)):
            return
        if self._last_xy is None:
            self._last_xy = (x, y)
        else:
            step = math.hypot(x - self._last_xy[0], y - self._last_xy[1])
            if step >= self.min_step:
                m.distance_m += step
                self._last_xy = (x, y)
        room = self.building.room_at(x, y, self.storey)
        room_id = room.id if room is not None else ""
        last = m.visits[-1] if m.visits and m.visits[-1].exited is None else None
        if last is not None and last.room_id == room_id:
            return
        if last is not None:
            last.exited = when
        if room_id:
            m.visits.append(bim.RoomVisit(room_id, entered=when))

    def add_localization(self, position_std):
        if self.current is not None:
            self._std.add(position_std)

    def add_error(self, error_m):
        if self.current is not None:
            self._error.add(error_m)

    def finish(self, when, outcome, message="", coverage=(), rooms_crossed=(), mission_id=None, keep_early_for=0.0):
        """End the mission: a bim.Mission. ``coverage``: [(room_id, mission, total)] from the
        merger (rooms the lidar saw during the mission are kept); ``rooms_crossed``: the rooms the
        follower reports, any the pose samples missed (a quick pass through a door) are added
        as visits without times. ``mission_id``: the mission this outcome is for (None: the running
        one); a held one gets the outcome and message and is returned as it ended, with the
        coverage of then. None when that mission is neither running nor held; with
        ``keep_early_for`` > 0 s such an outcome is kept that long for a mission of that id to
        begin (finish_early)."""
        if outcome not in bim.MISSION_OUTCOMES:
            raise ValueError(f"mission outcome {outcome!r} is not one of {', '.join(bim.MISSION_OUTCOMES)}")
        m = self.current
        if mission_id is not None and (m is None or m.id != mission_id):
            for k, (held, _) in enumerate(self.held):
                if held.id == mission_id:
                    del self.held[k]
                    held.outcome, held.message = outcome, str(message)
                    return held
            if keep_early_for > 0:
                self.early[mission_id] = (outcome, str(message), tuple(rooms_crossed),
                                          when + datetime.timedelta(seconds=float(keep_early_for)))
            return None
        if m is None:
            return None
        self.current = None
        m.outcome, m.message, m.ended = outcome, str(message), when
        if m.visits and m.visits[-1].exited is None:
            m.visits[-1].exited = when
        visited = {v.room_id for v in m.visits}
        for room_id in rooms_crossed:
            if room_id not in visited:
                m.visits.append(bim.RoomVisit(room_id))
                visited.add(room_id)
        m.coverage = [bim.RoomCoverage(room_id, min(1.0, max(0.0, mission)), min(1.0, max(0.0, total)))
                      for room_id, mission, total in coverage if mission > 0 or room_id in visited]
        m.position_std_mean, m.position_std_max = self._std.mean_and_max()
        m.error_mean, m.error_max = self._error.mean_and_max()
        return m
