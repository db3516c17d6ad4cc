"""What the planner server knows of a fleet of robots, and the rules that keep them apart.

Pure Python (no ROS): the planner server feeds it the robots' statuses and asks it, per plan,
which narrow links are busy; the waypoint followers reserve those links through it.

- **Narrow link**: a door or door-less passage whose free width is below two robot widths
  (``robot_width``: the width a robot sweeps, by default a Jackal's inflated footprint, 2 x 0.34 m).
  Two robots cannot pass each other there.
- **Busy**: a narrow link another live robot's active route still has to cross, or holds.
  The planner weighs it ``w_busy`` more (birs_planner.model.weights): the robot waits there for its
  turn, unless a detour weighs less.
- **Reservation**: one robot at a time drives a narrow link. A follower asks before it drives
  into one and gives it back once through; others wait before it.
- **Room claims**: the goal room of a mission (a NavigateToRoom goal, a survey) is that robot's
  until it gives it back (``release``) or falls silent; a second robot is not sent into it for a
  mission unless the supervisor asks (``share_room``).
- **Live**: a robot that has not reported for ``stale_s`` loses its route, claims and reservations,
  so a robot that died or left the network cannot block a door for ever.

Times are seconds on one clock (ROS time in the node).
"""
from dataclasses import dataclass, field, replace
import math
import re
from typing import Dict, List

from birs_planner.common.params import read_yaml_list
from birs_planner.model.elements import polyline_length

#: A robot's name is a ROS name: it is the namespace of its nodes and the prefix of its frames.
ROBOT_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")

#: Robot states a follower reports.
STATES = ("idle", "driving", "waiting", "stopped")

DEFAULT_ROBOT_WIDTH = 0.68  #: m: a Jackal (0.43 m wide) with the follower's 0.34 m robot radius
DEFAULT_STALE_S = 10.0


def check_robot_name(name, what="robot", empty_ok=False):
    """``name`` stripped, or ValueError saying what a robot name must be."""
    name = str(name).strip()
    if not name and empty_ok:
        return ""
    if not ROBOT_NAME.match(name):
        raise ValueError(f"{what}: {name!r} is not a robot name (a letter, then letters, digits or _)")
    return name


def robot_of_namespace(namespace):
    """The robot name a node's namespace gives (``/jackal1/`` -> ``jackal1``; ``/`` -> "")."""
    parts = [p for p in str(namespace).split("/") if p]
    return parts[-1] if parts and ROBOT_NAME.match(parts[-1]) else ""


def robot_topic(robot, topic):
    """``topic`` of ``robot``: /scan -> /jackal1/scan; a lone robot's ("") as given."""
    return f"/{robot}/{topic.lstrip('/')}" if robot else topic


def prefixed_frame(robot, frame):
    """tf frame of ``robot``: ``jackal1/base_link``; a lone robot's frames have no prefix."""
    return f"{robot}/{frame}" if robot else frame


@dataclass
class RobotState:
    robot: str
    x: float = math.nan
    y: float = math.nan
    yaw: float = 0.0
    room_id: str = ""
    state: str = "idle"
    detail: str = ""
    goal_room: str = ""
    route_links: List[str] = field(default_factory=list)  #: still to cross, in order
    route_rooms: List[str] = field(default_factory=list)
    holding: str = ""
    stamp: float = 0.0  #: when it last reported

    @property
    def has_pose(self):
        return math.isfinite(self.x) and math.isfinite(self.y)

    @property
    def free(self):
        return self.state == "idle"


def narrow_links(building, robot_width=DEFAULT_ROBOT_WIDTH):
    """Ids of the doors and passages narrower than two robot widths (a passage of unknown width,
    0, is taken as wide: nothing says two robots cannot pass there)."""
    limit = 2.0 * robot_width
    doors = {d.id for d in building.doors if d.opening_width < limit}
    passages = {p.id for p in building.passages if 0.0 < p.width < limit}
    return doors | passages


class Fleet:
    """Robots, their routes, claims and reservations. Not thread-safe: the caller locks."""

    def __init__(self, building, robot_width=DEFAULT_ROBOT_WIDTH, stale_s=DEFAULT_STALE_S):
        if not (robot_width > 0 and math.isfinite(robot_width)):
            raise ValueError(f"robot_width must be a positive number of metres, got {robot_width!r}")
        if not (stale_s > 0 and math.isfinite(stale_s)):
            raise ValueError(f"stale_s must be a positive number of seconds, got {stale_s!r}")
        self.building = building
        self.robot_width = float(robot_width)
        self.stale_s = float(stale_s)
        self.narrow = narrow_links(building, robot_width)
        self._links = {}
        for link in building.links():
            self._links.setdefault(link.id, link.id)
            if link.name:
                self._links.setdefault(link.name, link.id)
        self.robots: Dict[str, RobotState] = {}
        self.holders: Dict[str, str] = {}  #: narrow link id -> robot holding it
        self.granted_at: Dict[str, float] = {}  #: narrow link id -> when its holder got it
        self.claims: Dict[str, str] = {}  #: robot -> the room id of its running mission

    # -- lookups ----------------------------------------------------------------------------
    def link_id(self, key):
        """Door / passage id from its id or name; KeyError naming it when unknown."""
        try:
            return self._links[str(key).strip()]
        except KeyError:
            raise KeyError(f"no door or passage {key!r} in {self.building.name}") from None

    def link_name(self, link_id):
        return self.building.link_names([link_id])[0]

    def live(self, now):
        """Robots heard from within stale_s; the others are forgotten (routes, claims, holds)."""
        for name in [n for n, r in self.robots.items() if now - r.stamp > self.stale_s]:
            self.forget(name)
        return dict(self.robots)

    def forget(self, robot):
        self.robots.pop(robot, None)
        self.release(robot)

    # -- what the robots say ----------------------------------------------------------------
    def update(self, status, now):
        """Take a robot's status (a RobotState whose stamp is when it was sent, 0 = unknown; it is
        then set to ``now``)."""
        check_robot_name(status.robot)
        if status.state not in STATES:
            raise ValueError(f"robot {status.robot}: state {status.state!r} is not one of {', '.join(STATES)}")
        sent = status.stamp if status.stamp > 0 else now
        state = replace(status, stamp=now, route_links=list(status.route_links), route_rooms=list(status.route_rooms))
        if state.free:
            state.route_links, state.route_rooms, state.goal_room = [], [], ""
        self.robots[state.robot] = state
        # a robot only holds what it says it holds: a hold it no longer reports was given up (a
        # status sent before the hold was granted says nothing about it)
        for link, holder in list(self.holders.items()):
            if holder == state.robot and link != state.holding and sent > self.granted_at.get(link, 0.0):
                del self.holders[link]
        if state.holding:
            try:
                self.holders.setdefault(self.link_id(state.holding), state.robot)
            except KeyError:
                pass
        return state

    def set_route(self, robot, route, now):
        """``robot`` starts a mission on ``route`` (a planner Route): its links and rooms are busy
        for the others from now, before its follower's next status, and its goal room is claimed."""
        check_robot_name(robot)
        self.claims[robot] = route.goal
        state = self.robots.get(robot) or RobotState(robot=robot)
        state = replace(state, state="driving", goal_room=route.goal, stamp=now,
                        route_links=[s.id for s in route.steps if s.kind in ("door", "passage")],
                        route_rooms=list(route.room_ids))
        self.robots[robot] = state

    # -- the planner's questions ------------------------------------------------------------
    def busy_for(self, robot, now):
        """Narrow links that other live robots' routes still cross or that they hold."""
        busy = set()
        for name, state in self.live(now).items():
            if name != robot:
                busy.update(link for link in state.route_links if link in self.narrow)
        busy.update(link for link, holder in self.holders.items() if holder != robot)
        return busy

    def room_claimed_by(self, robot, room_id, now):
        """The other live robot whose mission is in ``room_id`` (None: the room is free)."""
        live = self.live(now)
        for name, room in sorted(self.claims.items()):
            if name != robot and room == room_id and name in live:
                return name
        return None

    # -- reservations -----------------------------------------------------------------------
    def reserve(self, robot, link, now):
        """(granted, holder, narrow) for ``robot`` asking to drive ``link`` (id or name)."""
        check_robot_name(robot)
        link_id = self.link_id(link)
        if link_id not in self.narrow:
            return True, "", False
        self.live(now)  # a stale holder loses it
        holder = self.holders.get(link_id)
        if holder is not None and holder != robot:
            return False, holder, True
        if holder is None:
            self.granted_at[link_id] = now
        self.holders[link_id] = robot
        if robot in self.robots:
            self.robots[robot].holding = link_id
        return True, robot, True

    def release(self, robot, link=None):
        """Give back ``link`` (id or name), or every link ``robot`` holds and its room claim (the
        end of its mission); returns the link ids released."""
        wanted = None if link in (None, "") else self.link_id(link)
        if wanted is None:
            self.claims.pop(robot, None)
        released = [k for k, holder in self.holders.items() if holder == robot and wanted in (None, k)]
        for k in released:
            del self.holders[k]
        state = self.robots.get(robot)
        if state is not None and state.holding in released:
            state.holding = ""
        return released

    def reservations(self):
        return sorted(self.holders.items())


def nearest_free_robot(robots, route_length):
    """(name, metres) of the free robot with a pose whose route is shortest; ``robots``:
    RobotState objects, ``route_length(state) -> metres`` (None: no route from it).
    (None, None) when no free robot can get there."""
    best = (None, None)
    for state in sorted(robots, key=lambda r: r.robot):
        if not state.free or not state.has_pose:
            continue
        length = route_length(state)
        if length is not None and (best[1] is None or length < best[1]):
            best = (state.robot, length)
    return best


def route_length(start_xy, waypoints):
    """Metres from ``start_xy`` along the route's room and door centres (the follower drives
    between them, so this orders robots like their drives, without an A* per robot)."""
    return polyline_length([tuple(start_xy)] + [tuple(p) for p in waypoints[1:]])


# -- the fleet file ----------------------------------------------------------------------------
class FleetFileError(ValueError):
    """A fleet YAML that cannot be used; the message names the file and the robot."""


def load_fleet(path):
    """The robots of a fleet YAML: a list (or ``robots:``) of {name, x, y, yaw?, machine?} ->
    [(name, (x, y, yaw))], in file order. The simulator spawns them there and each robot's AMCL
    starts there. FleetFileError names the file, the entry and what was expected."""
    data = read_yaml_list(path, "robots", FleetFileError)
    if not data:
        raise FleetFileError(f"{path}: no robot listed")
    robots = []
    for i, entry in enumerate(data):
        label = f"{path}: robot {i + 1}"
        if not isinstance(entry, dict):
            raise FleetFileError(f"{label}: expected a mapping {{name, x, y, yaw}}, got {type(entry).__name__}")
        unknown = sorted(set(map(str, entry)) - {"name", "x", "y", "yaw", "machine"})
        missing = [k for k in ("name", "x", "y") if k not in entry]
        if unknown or missing:
            problems = ([f"missing {', '.join(missing)}"] if missing else []) + \
                ([f"unknown key(s) {', '.join(unknown)}"] if unknown else [])
            raise FleetFileError(f"{label}: " + "; ".join(problems))
        name = str(entry["name"]).strip()
        if not ROBOT_NAME.match(name):
            raise FleetFileError(f"{label}: name must be a ROS name (a letter, then letters, digits or _), "
                                 f"got {name!r}")
        label = f"{path}: robot {name}"
        if any(n == name for n, _ in robots):
            raise FleetFileError(f"{label}: duplicate robot name {name!r}")
        pose = []
        for key in ("x", "y", "yaw"):
            value = entry.get(key, 0.0)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise FleetFileError(f"{label}: {key} must be a number (finite), got {value!r}")
            pose.append(float(value))
        robots.append((name, tuple(pose)))
    return robots


def select_robots(path, robots, names):
    """The entries of ``robots`` (load_fleet of ``path``) named ``names``, in that order;
    FleetFileError naming those the file does not list."""
    listed = dict(robots)
    missing = [n for n in names if n not in listed]
    if missing:
        raise FleetFileError(f"{path}: no robot {', '.join(map(repr, missing))} (listed: {', '.join(listed)})")
    return [(n, listed[n]) for n in names]


def fleet_spawn(path, robot):
    """(x, y, yaw) of ``robot`` in the fleet file; FleetFileError when it is not listed."""
    return select_robots(path, load_fleet(path), [robot])[0][1]


def robot_names(value, what="robots"):
    """Robot names from a parameter: a list, or one string of names separated by spaces or commas
    (roslaunch passes that); [] for none. ValueError naming a bad or repeated one."""
    items = value.replace(",", " ").split() if isinstance(value, str) else list(value or [])
    names = [check_robot_name(n, what) for n in items]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"{what}: {', '.join(repeated)} listed twice")
    return names
