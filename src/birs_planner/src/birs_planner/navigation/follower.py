"""Path following for a differential-drive base: pure pursuit with speed and acceleration limits.

The controller chases a point ``lookahead`` metres ahead along the path (never behind the
progress already made), turns in place when the heading error is large, slows down in
curves and near the goal, and limits accelerations. It also watches progress so the node can
re-plan when the robot is blocked.
"""
from dataclasses import dataclass
import math

import numpy as np


def wrap_angle(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class FollowerParams:
    max_vel_x: float = 2.0  #: m/s, Jackal top speed
    max_vel_theta: float = 4.0  #: rad/s
    acc_lim_x: float = 2.0  #: m/s^2
    acc_lim_theta: float = 6.0  #: rad/s^2
    cruise_vel_x: float = 1.0  #: m/s, speed on straight path segments
    lookahead: float = 0.8  #: m, pure pursuit lookahead distance
    rotate_in_place_angle: float = 0.9  #: rad; above this heading error, turn without driving
    heading_gain: float = 2.5  #: 1/s, angular speed per radian of error when turning in place
    xy_goal_tolerance: float = 0.15  #: m, final goal
    yaw_goal_tolerance: float = 0.25  #: rad, final goal (when the goal has a heading)
    waypoint_tolerance: float = 0.6  #: m, intermediate semantic waypoints
    goal_slowdown_distance: float = 1.0  #: m; speed ramps down to 0.2 m/s within this of the goal
    stuck_timeout: float = 6.0  #: s without 0.1 m of progress means blocked
    max_replans: int = 6  #: consecutive failed attempts before aborting
    #: m; a robot that made no progress first backs up this far (when the way behind is clear) before
    #: re-planning: off a door jamb it touched because the pose estimate was off, and the motion
    #: gives the localizer a fresh update (move_base's recovery behaviours do the like)
    recovery_backup_distance: float = 0.3
    recovery_backup_speed: float = 0.2  #: m/s
    #: s; a map -> base pose older than this means the localizer is dead, restarting or starved of
    #: CPU (it refreshes map -> odom at every scan): the robot stops and waits for a fresh one
    max_pose_age: float = 1.0
    pose_timeout: float = 30.0  #: s of stale pose after which the goal is aborted
    #: m; above this position standard deviation of the localizer (its LocalizationStatus) the
    #: robot slows down, in proportion, to 30 % of its speed at stop_pose_std
    slow_pose_std: float = 0.15
    #: m; at or above this the robot stops until the estimate is sure again (the localizer is
    #: asked for updates in place)
    stop_pose_std: float = 0.35
    #: m driven since the localizer's last update after which the robot stops and waits for one:
    #: it updates every 0.2 m, so a metre without one means it is starved of CPU or hung
    max_unlocalized_travel: float = 1.0
    #: fleet: s a robot waits before a narrow passage another robot holds before the goal aborts
    passage_wait_timeout: float = 300.0
    #: fleet: m from a narrow passage's centre at which the robot asks for it and, while another
    #: robot holds it, waits: the robot nearest the passage asks first, so a queue forms in order
    passage_approach_distance: float = 3.0
    #: fleet: m from a narrow passage's centre, once through, at which the robot gives it back
    passage_release_distance: float = 1.5
    #: fleet: m; another robot this close to the path ahead (or in front of the robot) stops it:
    #: the costmap does not hold the other robots (two Jackals side by side touch at 0.43 m)
    robot_clearance: float = 0.6
    #: fleet: m of path ahead checked for other robots (about the distance to stop at cruise speed)
    robot_lookahead: float = 1.5
    #: fleet: s stopped for another robot after which the robot re-plans around it (and every
    #: robot it knows of), each a disc of robot_radius_for_others m
    robot_wait_replan: float = 3.0
    robot_radius_for_others: float = 0.35
    #: fleet: head-on with another robot and no way around (birs_planner.navigation.give_way), the robot due
    #: to give way looks this far (m, by path) for a spot clear of the other's path by
    #: robot_refuge_clearance m; the other one tries too once stopped robot_yield_timeout s
    robot_refuge_distance: float = 10.0
    robot_refuge_clearance: float = 0.8
    robot_yield_timeout: float = 20.0

    def __post_init__(self):
        for name, value in self.__dict__.items():
            if isinstance(value, float) and not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        if self.cruise_vel_x > self.max_vel_x:
            raise ValueError(f"cruise_vel_x ({self.cruise_vel_x}) exceeds max_vel_x ({self.max_vel_x})")
        if self.slow_pose_std >= self.stop_pose_std:
            raise ValueError(f"slow_pose_std ({self.slow_pose_std}) must be below stop_pose_std ({self.stop_pose_std})")


#: Speed share at stop_pose_std, just before stopping.
SLOWEST_SHARE = 0.3


def localization_speed_scale(params, position_std, travelled_since_update):
    """(share of the commanded speed in [0, 1], why it is below 1 or "").

    ``position_std`` is the localizer's latest position standard deviation (m; None when it
    reports none), ``travelled_since_update`` the distance driven since its last update (m)."""
    if travelled_since_update >= params.max_unlocalized_travel:
        return 0.0, (f"driven {travelled_since_update:.1f} m since the localizer's last update "
                     f"(max_unlocalized_travel {params.max_unlocalized_travel:g} m): it is starved or hung")
    if position_std is None or position_std <= params.slow_pose_std:
        return 1.0, ""
    if position_std >= params.stop_pose_std:
        return 0.0, (f"the localization is uncertain: position sd {position_std:.2f} m "
                     f"(stop_pose_std {params.stop_pose_std:g} m)")
    share = 1.0 - (1.0 - SLOWEST_SHARE) * (position_std - params.slow_pose_std) / (
        params.stop_pose_std - params.slow_pose_std)
    return share, f"slowed to {100 * share:.0f} %: position sd {position_std:.2f} m"


class PurePursuit:
    """Follows one path; call :meth:`command` at the control rate."""

    def __init__(self, points, params=FollowerParams(), goal_yaw=None, tolerance=None):
        if len(points) < 1:
            raise ValueError("empty path")
        self.points = np.asarray(points, dtype=float).reshape(-1, 2)
        self.params = params
        self.goal_yaw = goal_yaw
        self.tolerance = params.xy_goal_tolerance if tolerance is None else tolerance
        seg = np.diff(self.points, axis=0)
        self.cumlen = np.concatenate([[0.0], np.cumsum(np.hypot(seg[:, 0], seg[:, 1]))])
        self.progress = 0  # index of the path point reached so far
        self.v = 0.0
        self.w = 0.0

    @property
    def goal(self):
        return self.points[-1]

    def remaining(self, x, y):
        """Distance left along the path from the robot's position."""
        i = self.progress
        return float(math.hypot(*(self.points[min(i, len(self.points) - 1)] - (x, y)))
                     + self.cumlen[-1] - self.cumlen[min(i, len(self.points) - 1)])

    def _advance(self, x, y):
        window = self.points[self.progress:self.progress + 60]
        d = np.hypot(window[:, 0] - x, window[:, 1] - y)
        self.progress += int(np.argmin(d))

    def _target(self, x, y):
        for i in range(self.progress, len(self.points)):
            if math.hypot(self.points[i, 0] - x, self.points[i, 1] - y) >= self.params.lookahead:
                return self.points[i]
        return self.points[-1]

    def _limit(self, v, w, dt):
        p = self.params
        v = float(np.clip(v, self.v - p.acc_lim_x * dt, self.v + p.acc_lim_x * dt))
        w = float(np.clip(w, self.w - p.acc_lim_theta * dt, self.w + p.acc_lim_theta * dt))
        self.v = float(np.clip(v, -p.max_vel_x, p.max_vel_x))
        self.w = float(np.clip(w, -p.max_vel_theta, p.max_vel_theta))
        return self.v, self.w

    def command(self, x, y, yaw, dt):
        """(v, w, done) for the robot at (x, y, yaw); ``done`` when the goal is reached."""
        p = self.params
        dt = max(dt, 1e-3)
        self._advance(x, y)
        gx, gy = self.goal
        dist_goal = math.hypot(gx - x, gy - y)
        if dist_goal <= self.tolerance:
            if self.goal_yaw is None:
                self.v = self.w = 0.0
                return 0.0, 0.0, True
            err = wrap_angle(self.goal_yaw - yaw)
            if abs(err) <= p.yaw_goal_tolerance:
                self.v = self.w = 0.0
                return 0.0, 0.0, True
            v, w = self._limit(0.0, float(np.clip(p.heading_gain * err, -p.max_vel_theta, p.max_vel_theta)), dt)
            return v, w, False
        tx, ty = self._target(x, y)
        heading_err = wrap_angle(math.atan2(ty - y, tx - x) - yaw)
        if abs(heading_err) > p.rotate_in_place_angle:
            w = float(np.clip(p.heading_gain * heading_err, -p.max_vel_theta, p.max_vel_theta))
            v, w = self._limit(0.0, w, dt)
            return v, w, False
        ld = max(math.hypot(tx - x, ty - y), 1e-3)
        curvature = 2.0 * math.sin(heading_err) / ld
        v = p.cruise_vel_x
        v = min(v, 1.2 / (abs(curvature) + 1e-6) ** 0.5)  # slow down in tight curves
        v = min(v, max(0.2, p.cruise_vel_x * dist_goal / p.goal_slowdown_distance))
        w = v * curvature
        if abs(w) > p.max_vel_theta:
            v *= p.max_vel_theta / abs(w)
            w = math.copysign(p.max_vel_theta, w)
        v, w = self._limit(v, w, dt)
        return v, w, False


class ProgressWatch:
    """Reports 'stuck' when the remaining distance has not shrunk by ``min_progress`` for ``timeout``."""

    def __init__(self, timeout, min_progress=0.1):
        self.timeout = timeout
        self.min_progress = min_progress
        self.best = math.inf
        self.since = None

    def update(self, remaining, now):
        if self.since is None or remaining < self.best - self.min_progress:
            self.best = remaining
            self.since = now
            return False
        return (now - self.since) > self.timeout


def backup_is_clear(costmap, pose, distance, half_width):
    """Can the robot at ``pose`` (x, y, yaw) back up ``distance`` metres in a straight line without
    its centre line coming within ``half_width`` of an obstacle of ``costmap``?"""
    x, y, yaw = pose
    s = np.arange(0.05, distance + 1e-9, 0.05)  # the pose itself may already be too close
    px, py = x - s * math.cos(yaw), y - s * math.sin(yaw)
    col, row = costmap.grid.world_to_cell(px, py)
    inside = costmap.grid.inside(col, row)
    if not inside.all():
        return False
    return bool(np.all(costmap.clearance(row, col) >= half_width))


def robot_on_path(pose, path_ahead, others, clearance):
    """The closest of ``others`` ({name: (x, y)}) in front of the robot (``pose`` (x, y, yaw))
    and within ``clearance`` of its path ahead (``path_ahead``: (N, 2) points, the next metres of
    it) or of the robot itself: the robot must stop. None: the way is free (a robot behind or
    beside it is left to stop for this one)."""
    x, y, yaw = pose
    pts = np.asarray(path_ahead, dtype=np.float64).reshape(-1, 2)
    best = (None, math.inf)
    for name, (ox, oy) in others.items():
        if not (math.isfinite(ox) and math.isfinite(oy)):
            continue
        near_path = pts.size and float(np.min(np.hypot(pts[:, 0] - ox, pts[:, 1] - oy))) < clearance
        d = math.hypot(ox - x, oy - y)
        in_front = (ox - x) * math.cos(yaw) + (oy - y) * math.sin(yaw) > 0
        if in_front and (near_path or d < clearance) and d < best[1]:
            best = (name, d)
    return best[0]


def mark_robots(grid, others, radius):
    """A copy of ``grid`` (gridmap.GridMap) with a disc of ``radius`` m occupied at each of
    ``others`` [(x, y)]: the other robots as obstacles, for a path around them."""
    from birs_planner.grid.gridmap import OCCUPIED
    out = grid.copy()
    r = int(math.ceil(radius / grid.resolution))
    dy, dx = np.mgrid[-r:r + 1, -r:r + 1]
    disc = dx * dx + dy * dy <= (radius / grid.resolution) ** 2
    for ox, oy in others:
        col, row = (int(v) for v in grid.world_to_cell(ox, oy))
        rows, cols = row + dy[disc], col + dx[disc]
        inside = grid.inside(cols, rows)
        out.occupancy[rows[inside], cols[inside]] = OCCUPIED
    return out
