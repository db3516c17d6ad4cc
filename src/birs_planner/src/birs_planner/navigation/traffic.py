"""The other robots of the fleet as this follower sees them (their poses, states and plans, from
/birs/fleet, /birs/robot_status and their followers' ~plan), what this robot tells them
(:class:`Status`), and the decisions taken from that:
which robot stands in the way, whether this robot is in another's way, who gives way.

No ROS: the waypoint follower feeds it from the messages.
"""
import math

import numpy as np

from birs_planner.navigation import give_way
from birs_planner.planning.fleet import ROBOT_NAME
from birs_planner.navigation.follower import robot_on_path

GIVING_WAY = "giving way to "  #: RobotStatus.detail of a robot giving way, then the other's name


class Status(dict):
    """What this robot tells the fleet (RobotStatus): state, detail, goal_room, route, holding."""

    def __init__(self):
        super().__init__(state="idle", detail="", goal_room="", route=[], holding="")

    def set(self, state=None, **fields):
        if state is not None:
            self["state"] = state
        self.update(fields)

    def message_fields(self, robot):
        """The RobotStatus fields of this status, for robot ``robot`` (route split into links and rooms)."""
        route = self["route"]
        return dict(robot=robot, state=self["state"], detail=self["detail"], goal_room=self["goal_room"],
                    holding=self["holding"], route_links=[s.id for s in route if s.kind != s.ROOM],
                    route_rooms=[s.id for s in route if s.kind == s.ROOM])


class Traffic:
    def __init__(self, robot, params, contact_distance):
        self.robot = robot  # this robot's name ("" for a lone robot)
        self.params = params  # FollowerParams
        # centre distance below which two such robots may touch, whichever way they face
        self.contact_distance = contact_distance
        self.others = {}  # name -> (x, y) of the other robots, from /birs/fleet
        self.other_states = {}  # name -> (state, detail) it reports ("idle", "driving", ...), from the same
        self.other_plans = {}  # name -> (N, 2) its follower's last plan (~plan), to give way
        self.followed = set()  # names whose plans follow_plan was asked for

    def update(self, name, xy, state, detail):
        """Another robot's status; returns False (ignored) for this robot or a pose that is not finite."""
        if not name or name == self.robot or not (math.isfinite(xy[0]) and math.isfinite(xy[1])):
            return False
        self.others[name] = (xy[0], xy[1])
        self.other_states[name] = (state, detail)
        return True

    def on_status(self, msg, follow_plan):
        """Another robot's RobotStatus-like ``msg`` (robot, pose.x/y, state, detail); ``follow_plan(name)``
        is called once for each fleet robot seen, to subscribe to its follower's plan."""
        if self.update(msg.robot, (msg.pose.x, msg.pose.y), msg.state, msg.detail):
            if msg.robot not in self.followed and ROBOT_NAME.match(msg.robot):
                self.followed.add(msg.robot)
                follow_plan(msg.robot)

    def on_fleet(self, robots, follow_plan):
        """The planner server's fleet (/birs/fleet: RobotStatus-like ``robots``): the robots it forgot are dropped."""
        for r in robots:
            self.on_status(r, follow_plan)
        self.keep_only({r.robot for r in robots})

    def keep_only(self, known):
        for name in [n for n in self.others if n not in known]:
            self.others.pop(name, None)  # the planner server forgot it (silent too long)

    def set_plan(self, name, points):
        self.other_plans[name] = np.asarray(points, dtype=float).reshape(-1, 2)

    def robot_in_the_way(self, follower, pose, res, close_to=None):
        """The other robot standing on the path ahead (robot_lookahead m) or right in front, or
        None. ``close_to``: a robot this one is giving way to, which holds still meanwhile and which
        the path already goes around: it stops this robot only where the path would bring the two
        closer than they are, and close enough to touch. ``res``: m per cell of the path."""
        ahead = follower.points[follower.progress:][: max(1, int(self.params.robot_lookahead / max(res, 1e-3)))]
        others = {name: xy for name, xy in self.others.items() if name != close_to}
        blocker = robot_on_path(pose, ahead, others, self.params.robot_clearance) if others else None
        if blocker is None and close_to in self.others and len(ahead):
            # stop only if the path ahead would bring it closer, to where they could touch: already
            # that close, moving away must stay possible
            ox, oy = self.others[close_to]
            now = math.hypot(ox - pose[0], oy - pose[1])
            if give_way.distance_to_path(ahead, (ox, oy)) < min(self.contact_distance, now - 0.05):
                blocker = close_to
        return blocker

    def in_the_way_of(self, other, xy):
        """Is ``xy`` on what is left of ``other``'s published plan (within robot_clearance), ``other``
        being on a mission (an idle robot's last plan says nothing of where it goes)?"""
        other_xy, other_plan = self.others.get(other), self.other_plans.get(other)
        if other_xy is None or other_plan is None or not len(other_plan) or \
                self.other_states.get(other, ("idle",))[0] == "idle":
            return False
        return give_way.blocks_path(give_way.remaining_path(other_plan, other_xy), xy, self.params.robot_clearance)

    def giving_way(self, other):
        """Does ``other`` say it is giving way to this robot?"""
        return self.other_states.get(other, ("", ""))[1] == f"{GIVING_WAY}{self.robot}"

    def other_gives_way(self, other, stopped_s):
        """Head-on with ``other``: is it the other's turn to give way (the later name; this one
        only after robot_yield_timeout s stopped, and not while the other already does)?"""
        return not give_way.gives_way(self.robot, other) and (
            stopped_s < self.params.robot_yield_timeout or self.giving_way(other))

    def has_passed(self, other, my_path, xy):
        """Has ``other`` passed this robot (at ``xy`` on ``my_path``): its path no longer crosses
        this one's, or it stopped driving, or it left the fleet?"""
        other_xy, other_plan = self.others.get(other), self.other_plans.get(other)
        return other_xy is None or self.other_states.get(other, ("",))[0] == "idle" or other_plan is None or \
            not give_way.paths_conflict(give_way.remaining_path(my_path, xy),
                                        give_way.remaining_path(other_plan, other_xy), self.params.robot_clearance)

