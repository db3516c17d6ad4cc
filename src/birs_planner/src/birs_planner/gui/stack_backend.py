"""The operator page's Backend (birs_planner.gui.api) for the BIRS stack, without ROS: what it
answers from what the stack last said, how it combines a fleet's states, how it checks and sends
navigation goals. The node (``nodes/operator_gui``) subclasses StackBackend and NavigationProgress
with the ROS side: service calls, tf poses, subscriptions, action clients, message conversion."""
from dataclasses import replace
import itertools
import threading
import time

from birs_planner.planning import fleet
from birs_planner.gui import storey_panel
from birs_planner.gui.api import Backend, BackendUnavailable, Conflict, RequestError, parse_reservations

#: The action server publishes its status at 5 Hz; silence for longer than this means it is gone.
ACTION_STATUS_STALE_S = 3.0


def action_names(robot_names, navigate_action):
    """{robot: its NavigateToRoom action}: /NAME/<navigate_action> for each robot of a fleet,
    {"": navigate_action} for a lone robot."""
    if robot_names:
        return {name: f"/{name}/{navigate_action.lstrip('/')}" for name in robot_names}
    return {"": navigate_action}


class PoseUnknown(Exception):
    """No pose of a robot now; ``reason`` is the lookup's own error (the node's: a tf exception)."""

    def __init__(self, reason):
        super().__init__(str(reason))
        self.reason = reason

    def first_line(self):
        """The reason's first line (its type's name when it has no text): the page's pose_error."""
        text = str(self.reason)
        return text.splitlines()[0] if text else type(self.reason).__name__


class ActionServerWatch:
    """Whether the action server ``action`` is up: it publishes its status at 5 Hz, and the node
    reports each status message (``on_status``)."""

    def __init__(self, action, clock=time.monotonic):
        self.action, self.clock = action, clock
        self.status_at = None  # clock time of the last action status message

    def on_status(self, _msg=None):
        self.status_at = self.clock()

    def server_up(self):
        return self.status_at is not None and self.clock() - self.status_at < ACTION_STATUS_STALE_S

    def unavailable(self):
        return f"stack not running: {self.action} action server unavailable"


class NavigationProgress(ActionServerWatch):
    """One robot's NavigateToRoom action and the progress of the last goal sent to it (the page's
    "navigation" block). ``next_seq`` numbers goals across every robot, so the page sees a new
    goal even when it goes to another robot. A subclass sends and cancels the goals
    (``send_goal``, ``cancel_goal``) and reports the action's status messages (``on_status``),
    feedback (``on_feedback``) and end (``finish``)."""

    def __init__(self, action, robot, lock, next_seq, clock=time.monotonic):
        super().__init__(action, clock)
        self.robot, self.lock, self.next_seq = robot, lock, next_seq
        self.state = {"state": "idle", "goal": "", "goal_label": "", "message": "", "feedback": None, "seq": 0,
                      "robot": robot}

    def send_goal(self, seq, room, confirm_hazard, share_room):
        """Send the goal numbered ``seq`` to the action server."""
        raise NotImplementedError

    def cancel_goal(self):
        raise NotImplementedError

    def snapshot(self):
        with self.lock:
            return dict(self.state)

    def active(self):
        with self.lock:
            return self.state["state"] == "active"

    def send(self, room, confirm_hazard, share_room, label):
        """Send a goal to ``room`` (shown as ``label``)."""
        seq = next(self.next_seq)
        with self.lock:
            self.state = {"state": "active", "goal": room, "goal_label": label, "message": "", "feedback": None,
                          "seq": seq, "robot": self.robot}
        self.send_goal(seq, room, confirm_hazard, share_room)

    def on_feedback(self, seq, feedback):
        """``feedback`` (the page's dict) of goal ``seq``; dropped when a newer goal replaced it."""
        with self.lock:
            if self.state["seq"] == seq:
                self.state["feedback"] = feedback

    def finish(self, seq, state, message):
        """Goal ``seq`` ended in ``state`` (succeeded, aborted, ...) saying ``message``; False (and
        nothing changes) when it is an older goal, replaced by a newer one."""
        with self.lock:
            if self.state["seq"] != seq:
                return False
            self.state["state"] = state
            self.state["message"] = message
        return True

    def cancel(self):
        if not self.active():
            return f"{self.robot}: no goal to cancel" if self.robot else "no goal to cancel"
        self.cancel_goal()
        return f"cancel requested: {self.robot} stops" if self.robot else "cancel requested: the robot stops"


class StackBackend(Backend):
    """What the page is answered from the stack's last messages (the ``live_*`` fields, the grid
    and its storey (``set_grid``), the fleet's states, the last /birs/storey (``set_storey_change``),
    the robots at a lift (``lift_requests_heard``)) and the building model of the last get_building
    (``model``: (Building, active storey); the room lookups are on the storey /birs/storey names
    once heard). A subclass sets them, and provides ``building()`` (which sets ``model``),
    ``pose(robot)``, ``trigger(service)``, ``call_set_storey(request)`` and the service-backed
    methods of Backend.

    ``robot_names``: the fleet ([] = a lone robot); ``navigation(action, robot, lock, next_seq)``
    makes each robot's NavigationProgress; ``loginfo(fmt, *args)`` logs the goals sent;
    ``campaign``: the scan campaign client (a birs_planner.gui.campaign_panel.CampaignProgress;
    None: the campaign requests answer 503)."""

    def __init__(self, robot_names, navigate_action, navigation=NavigationProgress, loginfo=None, campaign=None):
        self.lock = threading.Lock()
        self.campaign = campaign
        self.loginfo = loginfo or (lambda fmt, *args: None)
        self.model = None  # (Building, active storey) of the last get_building: the room lookups
        self.grid = None
        self.grid_storey = ""  # the storey self.grid is of (its /semantic_map's)
        self.storey_heard = None  # {storey, previous, transition, robot} of the last /birs/storey
        self.lift_requests_heard = storey_panel.LiftRequests()
        self.live_route = []
        self.live_equipment = {}
        self.live_changes = []
        self.fleet_names = list(robot_names)
        self.fleet_heard = {}  # robot -> its fleet.RobotState in the last /birs/fleet
        self.fleet_reservations = []
        seq = itertools.count(1)
        self.navs = {robot: navigation(action, robot, self.lock, seq)
                     for robot, action in action_names(self.fleet_names, navigate_action).items()}
        self.last_nav = next(iter(self.navs.values()))  # the robot of the last goal sent: the page's progress bar

    # -- what the stack said ----------------------------------------------------------------------
    def set_fleet(self, states, reservations):
        """The fleet's last message: each robot's fleet.RobotState (robots not of this page's fleet
        are ignored) and its reservations ("LINK ROBOT" texts)."""
        heard = {s.robot: s for s in states if s.robot in self.navs}
        with self.lock:
            self.fleet_heard = heard
            self.fleet_reservations = parse_reservations(reservations)

    def set_equipment(self, item):
        """One equipment item (the page's dict), replacing the last one of its id."""
        with self.lock:
            self.live_equipment[item["id"]] = item

    def set_grid(self, grid, storey):
        """The last /semantic_map: ``grid`` of ``storey``."""
        with self.lock:
            self.grid, self.grid_storey = grid, storey

    def set_storey_change(self, storey, previous="", transition="", robot=""):
        """The last /birs/storey: the stack is on ``storey`` now (the robots' rooms are looked up there;
        the live route drawn was of the storey left)."""
        with self.lock:
            if self.storey_heard is not None and self.storey_heard["storey"] != storey:
                self.live_route = []
            self.storey_heard = {"storey": storey, "previous": previous, "transition": transition, "robot": robot}

    def active_storey(self):
        """The storey the stack is on: the last /birs/storey's, else get_building's, else the
        grid's ("" when none was heard yet)."""
        with self.lock:
            heard, grid_storey = self.storey_heard, self.grid_storey
        if heard is not None:
            return heard["storey"]
        return self.model[1] if self.model is not None else grid_storey

    def known_model(self):
        """(Building, active storey) without fetching it (None before the first get_building)."""
        return None if self.model is None else (self.model[0], self.active_storey())

    # -- looked up here -----------------------------------------------------------------------------
    def pose(self, robot=""):
        """(x, y, yaw) of ``robot`` ("" = the lone robot) or raises PoseUnknown; never waits."""
        raise NotImplementedError

    def room_label(self, room_id):
        """The label of a room id for the page's texts (the id itself when unknown)."""
        try:
            return self.building_model()[0].room(room_id).label
        except KeyError:
            return room_id  # the stack names the problem

    def building_model(self):
        """(Building, active storey), fetched from get_building when not yet known."""
        if self.model is None:
            self.building()
        return self.known_model()

    def robot_room(self, robot=""):
        """The Room ``robot`` is in (a plan's start when none is given); RequestError when its
        position is unknown or in no room of the active storey."""
        building, storey = self.building_model()
        who = robot or "the robot"
        try:
            x, y, _ = self.pose(robot)
        except PoseUnknown as exc:
            raise RequestError(f"{who}'s position is unknown ({exc}): choose a start room") from None
        room = building.room_at(x, y, storey)
        if room is None:
            raise RequestError(f"{who} at ({x:.2f}, {y:.2f}) is in no room of storey {storey or '(none)'}: "
                               "choose a start room")
        return room

    def room_label_at(self, x, y):
        """Label of the room at (x, y) on the active storey, "" when none or the building is not yet
        fetched (not fetched here: status is polled at 4 Hz, even with the stack down)."""
        model = self.known_model()
        if model is None:
            return ""
        building, storey = model
        hit = building.room_at(x, y, storey)
        return hit.label if hit else ""

    def robot_to_json(self, state):
        room = self.room_label(state.room_id) if state.room_id and self.model is not None else ""
        return {"name": state.robot, "x": state.x, "y": state.y, "yaw": state.yaw, "room": room,
                "room_id": state.room_id, "state": state.state, "detail": state.detail, "goal_room": state.goal_room,
                "route_rooms": list(state.route_rooms), "holding": state.holding,
                "navigation": self.navs[state.robot].snapshot()}

    # -- Backend ----------------------------------------------------------------------------------
    def semantic_map(self):
        if self.grid is None:
            raise BackendUnavailable("stack not running: no /semantic_map received yet")
        return self.grid

    def map_storey(self):
        with self.lock:
            return self.grid_storey

    def robots(self):
        return list(self.fleet_names)

    def robot_states(self):
        with self.lock:
            heard = dict(self.fleet_heard)
        states = []
        for name in self.fleet_names:
            state = heard.get(name)
            if state is None:
                state = fleet.RobotState(robot=name, state="unknown", detail="not in /birs/fleet: no status from its "
                                         "waypoint follower")
            try:
                x, y, yaw = self.pose(name)  # tf is fresher than the 1 Hz fleet message
                state = replace(state, x=x, y=y, yaw=yaw)
            except PoseUnknown:
                pass
            model = self.known_model()
            if not state.room_id and state.has_pose and model is not None:
                building, storey = model
                hit = building.room_at(state.x, state.y, storey)
                state = replace(state, room_id=hit.id if hit else "")
            if state.free and self.navs[name].active():
                # sent a goal by this page, not yet reported driving: not free for the next goal
                state = replace(state, state="driving", detail="goal sent, not yet reported by its follower")
            states.append(state)
        return states

    def navigate(self, room, confirm_hazard, robot="", share_room=False):
        nav = self.navs[robot]
        if not nav.server_up():
            raise BackendUnavailable(nav.unavailable())
        label = self.room_label(room)
        nav.send(room, confirm_hazard, share_room, label)
        self.last_nav = nav
        self.loginfo("operator_gui: %sgoal %s sent (confirm_hazard=%s, share_room=%s)",
                     f"{robot}: " if robot else "", label, confirm_hazard, share_room)
        return f"{robot} driving to {label}" if robot else f"driving to {label}"

    def cancel(self, robot=""):
        return self.navs[robot].cancel()

    # -- scan campaigns ---------------------------------------------------------------------------
    def plan_campaign(self, request, robots, starts):
        """The page's preview (campaign_panel.preview_json) of the campaign the planner plans for
        ``request`` (a campaign_panel.CampaignRequest), ``robots`` (the fleet, [] = the lone robot)
        and ``starts`` ([(x, y)] of the lone robot; [] = the fleet's own status)."""
        raise NotImplementedError

    def campaign_client(self):
        if self.campaign is None:
            raise BackendUnavailable("stack not running: no scan campaign client")
        return self.campaign

    def campaign_preview(self, request):
        starts = []
        if not self.fleet_names:  # a fleet's robots are where /birs/fleet says; the lone robot is where tf says
            try:
                x, y, _ = self.pose()
            except PoseUnknown as exc:
                raise RequestError(f"the robot's position is unknown ({exc}): a campaign is planned from where "
                                   "it is") from None
            starts = [(x, y)]
        return self.plan_campaign(request, list(self.fleet_names), starts)

    def campaign_start(self, request):
        client = self.campaign_client()
        if not client.server_up():
            raise BackendUnavailable(client.unavailable())
        message = client.send(request, list(self.fleet_names))
        self.loginfo("operator_gui: scan campaign sent (%s)", request.summary())
        return message

    def campaign_cancel(self):
        return self.campaign_client().cancel()

    # -- storeys and lifts ----------------------------------------------------------------------
    def trigger(self, service):
        """Call the std_srvs/Trigger ``service``: (success, message); BackendUnavailable when it is not up."""
        raise NotImplementedError

    def call_set_storey(self, request):
        """Call /birs/set_storey for ``request`` (a storey_panel.StoreyRequest): its response
        (success, message, storey); BackendUnavailable when the map server is not up."""
        raise NotImplementedError

    def lift_requests(self):
        return self.lift_requests_heard.active()

    def confirm_lift(self, robot=""):
        success, message = self.trigger(storey_panel.confirm_lift_service(robot))
        if not success:
            raise Conflict(message or f"{storey_panel.robot_text(robot)}'s waypoint follower refused the confirmation")
        self.lift_requests_heard.mark_confirmed(robot)
        self.loginfo("operator_gui: %s", message)
        return message

    def set_storey(self, request):
        r = self.call_set_storey(request)
        if not r.success:
            raise RequestError(r.message)
        self.loginfo("operator_gui: %s: %s", request.summary(), r.message)
        return r.message, r.storey or request.storey

    def status(self):
        pose, pose_error, room = None, "", ""
        if self.fleet_names:
            pose_error = "a fleet: each robot's pose is under robots"
        else:
            try:
                x, y, yaw = self.pose()
                pose = {"x": x, "y": y, "yaw": yaw}
                room = self.room_label_at(x, y)
            except PoseUnknown as exc:
                pose_error = exc.first_line()
        robots = [self.robot_to_json(state) for state in self.robot_states()]
        with self.lock:
            equipment = list(self.live_equipment.values())
            reservations = list(self.fleet_reservations)
        down = [nav.action for nav in self.navs.values() if not nav.server_up()]
        stack_message = (f"stack not running: {', '.join(down)} action server{'s' if len(down) > 1 else ''} "
                         "unavailable" if down else "")
        with self.lock:
            storey_change = dict(self.storey_heard) if self.storey_heard else None
        status = {"pose": pose, "pose_error": pose_error, "room": room, "navigation": self.last_nav.snapshot(),
                  "route": self.live_route, "equipment": equipment, "changes": self.live_changes, "robots": robots,
                  "reservations": reservations, "active_storey": self.active_storey(),
                  "map_storey": self.map_storey(), "storey_change": storey_change,
                  "lift_requests": self.lift_requests(), "stack": {"ok": not down, "message": stack_message}}
        if self.campaign is not None:  # the campaign server is not part of the "stack running" light
            status["campaign"] = self.campaign.snapshot()
        return status
