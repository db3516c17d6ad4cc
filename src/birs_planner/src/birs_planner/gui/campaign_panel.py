"""The operator page's "Scan campaign" panel without ROS: the request bodies it accepts
(CampaignRequest), the progress of the campaign it started (CampaignProgress: idle, running,
finished) and the JSON it shows (a preview's rooms in visiting order, the feedback, the result's
rooms). The node's side (birs_planner.ros.operator_actions) calls the planner server's
plan_campaign for the preview and is the ScanCampaign action client; it hands over the model
Campaign (birs_planner.model.campaign) and the messages' plain fields, read here by attribute."""
from dataclasses import dataclass
import itertools
import json
import math
import threading
import time

from birs_planner.model.campaign import PENDING
from birs_planner.gui.api import Conflict, RequestError, bool_field, check_keys, text_field
from birs_planner.gui.stack_backend import ActionServerWatch

MAX_OLDER_THAN_DAYS = 36500.0  # a century: anything larger is a typing error
MAX_DURATION_S = 86400.0  # a day: a storey's campaign takes minutes to hours
MAX_ROOMS = 1000
PREVIEW_FIELDS = ("older_than_days", "coverage_target", "rooms", "storey", "confirm_hazard", "return_to_start")
START_FIELDS = PREVIEW_FIELDS + ("max_duration",)
IDLE, RUNNING, FINISHED = "idle", "running", "finished"


@dataclass(frozen=True)
class CampaignRequest:
    """What the page asks for (the fields of PlanCampaign and of the ScanCampaign goal)."""

    older_than_days: float = 0.0  #: rooms last scanned longer ago than this (0 = any age)
    coverage_target: float = 0.0  #: 0-1 of a room's floor; 0 = the campaign server's default
    rooms: tuple = ()  #: only these (Name, LongName or GlobalId); () = every room of the storey
    storey: str = ""  #: "" = the active storey
    confirm_hazard: bool = False
    return_to_start: bool = False
    max_duration: float = 0.0  #: s; 0 = no limit (start only)

    def summary(self):
        """One line for the log and the page's messages."""
        target = f"{round(100 * self.coverage_target)} %" if self.coverage_target else "the server's default"
        parts = [f"rooms older than {self.older_than_days:g} days" if self.older_than_days else "rooms of any age",
                 f"coverage target {target}"]
        if self.rooms:
            parts.append(f"only {', '.join(self.rooms)}")
        if self.storey:
            parts.append(f"storey {self.storey}")
        parts += [f"confirm_hazard={self.confirm_hazard}", f"return_to_start={self.return_to_start}"]
        if self.max_duration:
            parts.append(f"max_duration {self.max_duration:g} s")
        return ", ".join(parts)


def number_field(body, key, low, high, meaning, low_open=False):
    """``body[key]`` (0 when absent) as a float in [low, high] ((low, high] with ``low_open``);
    RequestError saying the range and what the number means otherwise."""
    value = body.get(key, 0.0)
    bounds = f"{'(' if low_open else '['}{low:g}, {high:g}]"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RequestError(f"{key} must be {meaning} in {bounds}, got {json.dumps(value)}")
    try:
        value = float(value)
    except OverflowError:  # a JSON integer of hundreds of digits
        raise RequestError(f"{key} must be {meaning} in {bounds}, got a number too large") from None
    if not math.isfinite(value) or value < low or (low_open and value == low) or value > high:
        raise RequestError(f"{key} must be {meaning} in {bounds}, got {value:g}")
    return value


def rooms_field(body):
    rooms = body.get("rooms", [])
    if not isinstance(rooms, list) or not all(isinstance(r, str) for r in rooms):
        raise RequestError(f"rooms must be a list of room names or ids, got {json.dumps(rooms)[:80]}")
    if len(rooms) > MAX_ROOMS:
        raise RequestError(f"rooms: at most {MAX_ROOMS} rooms, got {len(rooms)}")
    picked = [r.strip() for r in rooms]
    if not all(picked):
        raise RequestError("rooms must not hold an empty name")
    return tuple(dict.fromkeys(picked))  # each once, in the given order


def parse_campaign_body(body, start=False):
    """The CampaignRequest of a preview (or, ``start``, a start) request body; RequestError
    naming the field and the problem."""
    check_keys(body, optional=START_FIELDS if start else PREVIEW_FIELDS)
    target = body.get("coverage_target")
    return CampaignRequest(
        older_than_days=number_field(body, "older_than_days", 0.0, MAX_OLDER_THAN_DAYS, "a number of days "
                                     "(0 = any age)"),
        coverage_target=0.0 if target is None else number_field(
            body, "coverage_target", 0.0, 1.0, "a fraction of the room's floor (0.8 = 80 %)", low_open=True),
        rooms=rooms_field(body), storey=text_field(body, "storey", required=False),
        confirm_hazard=bool_field(body, "confirm_hazard"), return_to_start=bool_field(body, "return_to_start"),
        max_duration=number_field(body, "max_duration", 0.0, MAX_DURATION_S, "a number of seconds (0 = no limit)")
        if start else 0.0)


# -- what the page shows --------------------------------------------------------------------------------
def measured(value):
    """A coverage the stack sent, None for its "not measured" (-1) or a non-finite one."""
    return float(value) if value is not None and math.isfinite(value) and value >= 0 else None


def preview_json(campaign, labels, room_time_s, distance_m, duration_s, message):
    """The page's preview of a planned ``campaign`` (model Campaign: its pending rooms in visiting
    order, the skipped ones already ended): ``labels`` {room id: label}, ``room_time_s`` the
    estimated time of each of campaign.rooms, the totals and the planner's ``message``. A fleet's
    rooms are numbered per robot (each robot's tour)."""
    rooms, skipped, visits = [], [], {}
    for i, r in enumerate(campaign.rooms):
        label = labels.get(r.room_id) or r.room_id
        if r.outcome != PENDING:
            skipped.append({"id": r.room_id, "label": label, "outcome": r.outcome, "why": r.reason})
            continue
        visits[r.robot] = visits.get(r.robot, 0) + 1
        rooms.append({"order": visits[r.robot], "id": r.room_id, "label": label, "robot": r.robot, "why": r.reason,
                      "viewpoints": [[round(x, 3), round(y, 3)] for x, y in r.viewpoints],
                      "predicted": measured(r.predicted),
                      "time_s": round(room_time_s[i], 1) if i < len(room_time_s) else None})
    return {"storey": campaign.storey, "coverage_target": campaign.coverage_target, "rooms": rooms,
            "skipped": skipped, "distance_m": round(distance_m, 1), "duration_s": round(duration_s, 1),
            "message": message}


def feedback_json(fb):
    """The running campaign's fields of a ScanCampaign feedback (read by attribute)."""
    return {"campaign_id": fb.campaign_id, "room_index": int(fb.room_index), "room_count": int(fb.room_count),
            "room": fb.room, "robot": fb.robot, "coverage": measured(fb.coverage),
            "coverage_target": measured(fb.coverage_target), "distance_m": float(fb.distance_m),
            "eta_s": float(fb.eta_s) if math.isfinite(fb.eta_s) and fb.eta_s >= 0 else None}


def result_json(result, campaign, labels):
    """The page's result of a ScanCampaign result (read by attribute) and its model ``campaign``
    (None when the campaign server refused the goal before planning one): each room's outcome,
    why, coverage before and after, and where the report is."""
    rooms = [] if campaign is None else [
        {"id": r.room_id, "label": labels.get(r.room_id) or r.room_id, "robot": r.robot, "outcome": r.outcome,
         "reason": r.reason, "coverage_before": r.coverage_before, "coverage_after": r.coverage_after,
         "viewpoints_driven": r.viewpoints_driven, "viewpoints": len(r.viewpoints),
         "distance_m": round(r.distance_m, 1)}
        for r in campaign.rooms]
    return {"success": bool(result.success), "campaign_id": campaign.id if campaign else "",
            "campaign_state": campaign.state if campaign else "", "rooms": rooms,
            "rooms_done": int(result.rooms_done), "rooms_not_reached": int(result.rooms_not_reached),
            "rooms_skipped": int(result.rooms_skipped), "distance_m": round(result.distance_m, 1),
            "duration_s": round(result.duration_s, 1), "report": result.report}


def idle_state():
    """The page's "campaign" block before any campaign was started here."""
    return {"state": IDLE, "seq": 0, "available": False, "campaign_id": "", "message": "", "room_index": 0,
            "room_count": 0, "room": "", "robot": "", "coverage": None, "coverage_target": None, "distance_m": 0.0,
            "eta_s": None, "outcome": "", "cancel_requested": False, "result": None}


class CampaignProgress(ActionServerWatch):
    """The ScanCampaign action and the progress of the last campaign this page started (the
    page's "campaign" block): idle, running (from the goal sent until its end; room_index 0 while
    the campaign server plans), finished (``outcome``: succeeded, aborted, cancelled, ...; the
    ``result``). A subclass sends and cancels the goals (``send_goal``, ``cancel_goal``) and
    reports the action's status messages (``on_status``), feedback (``on_feedback``) and end
    (``finish``)."""

    def __init__(self, action, clock=time.monotonic):
        super().__init__(action, clock)
        self.lock = threading.Lock()
        self.next_seq = itertools.count(1)
        self.state = idle_state()

    def send_goal(self, seq, request, robots):
        """Send the ScanCampaign goal numbered ``seq`` of ``request`` for ``robots``."""
        raise NotImplementedError

    def cancel_goal(self):
        raise NotImplementedError

    def snapshot(self):
        with self.lock:
            state = dict(self.state)
        state["available"] = self.server_up()
        return state

    def running(self):
        with self.lock:
            return self.state["state"] == RUNNING

    def send(self, request, robots):
        """Start the campaign of ``request`` (a CampaignRequest); Conflict while one this page
        started runs (a new goal would preempt it)."""
        with self.lock:
            if self.state["state"] == RUNNING:
                s = self.state
                where = f"room {s['room_index']} of {s['room_count']}" if s["room_index"] else "being planned"
                raise Conflict(f"a scan campaign is running ({s['campaign_id'] or 'new'}, {where}): cancel it first")
            seq = next(self.next_seq)
            self.state = dict(idle_state(), state=RUNNING, seq=seq, message="the campaign server plans the campaign",
                              coverage_target=request.coverage_target or None)
        self.send_goal(seq, request, list(robots))
        return f"scan campaign started: {request.summary()}"

    def on_feedback(self, seq, feedback):
        """``feedback`` (feedback_json) of goal ``seq``; dropped when it is not the running one."""
        with self.lock:
            if self.state["seq"] == seq and self.state["state"] == RUNNING:
                self.state.update(feedback, message="")

    def finish(self, seq, outcome, message, result):
        """Goal ``seq`` ended in ``outcome`` (succeeded, aborted, cancelled, ...) saying ``message``,
        with ``result`` (result_json, or None); False (and nothing changes) for an older goal."""
        with self.lock:
            if self.state["seq"] != seq:
                return False
            self.state.update(state=FINISHED, outcome=outcome, message=message, result=result, eta_s=None)
            if result is not None:
                self.state.update(distance_m=result["distance_m"],
                                  campaign_id=result["campaign_id"] or self.state["campaign_id"])
        return True

    def cancel(self):
        up = self.server_up()
        with self.lock:
            if self.state["state"] != RUNNING:
                return "no scan campaign to cancel"
            if not up:  # its end will never be heard: let the page start another once the server is back
                self.state.update(state=FINISHED, outcome="lost", eta_s=None,
                                  message=f"{self.unavailable()}: its end was never heard (a restarted campaign "
                                          "server resumes it)")
                return self.state["message"]
            self.state["cancel_requested"] = True
        self.cancel_goal()
        return "cancel requested: the robot stops and the campaign's report is written"
