"""The waypoint follower's control loop: plan to a goal, follow the path with pure pursuit, stop
for the localization, other robots and reserved passages, re-plan when blocked, give way.

No ROS: the node injects what the loop needs as callables (:class:`Robot`): the pose (raising
``pose_errors`` while there is none), the velocity command, the clock (``now()`` s, ``sleep(s)``,
``rate(hz)`` with ``sleep()``, ``is_shutdown()``), the plan and status publishers, the log
(rospy's functions: each call site here throttles alone), so the loop runs in tests on a fake robot.
"""
from dataclasses import dataclass
import math
from typing import Any, Callable

import numpy as np

from birs_planner.navigation import give_way
from birs_planner.navigation.astar import PathError
from birs_planner.navigation.follower import ProgressWatch, PurePursuit, localization_speed_scale
from birs_planner.navigation.traffic import GIVING_WAY


class Cancelled(Exception):
    pass


@dataclass
class NodeParams:
    """The waypoint follower node's own parameters (~name; the follower's are FollowerParams)."""
    global_frame: str = "map"
    controller_frequency: float = 10.0  #: Hz of the drive loop
    use_merged_map: bool = True  #: fold /merged_map (scans) into the costmap
    merged_map_period: float = 3.0  #: s between costmap rebuilds from it
    map_wait_timeout: float = 30.0  #: s a goal waits for the first map
    astar_landmarks: int = 2  #: ALT landmarks (0: octile heuristic only)
    room_goal_search_radius: float = 3.0  #: m; an occupied room centre: its nearest free point within this
    footprint_width: float = 0.43  #: m (a Jackal)
    footprint_length: float = 0.51  #: m
    localization_status_topic: str = "amcl_status"  #: LocalizationStatus ("": none)
    nomotion_update_service: str = "request_nomotion_update"

    def __post_init__(self):
        self.use_merged_map = bool(self.use_merged_map)
        self.astar_landmarks = max(0, self.astar_landmarks)


@dataclass
class Robot:
    """What the drive loop reads and commands."""
    pose: Callable  #: pose(timeout=s) -> (x, y, yaw); raises one of pose_errors
    send: Callable  #: send(v, w): velocity command (m/s, rad/s)
    clock: Any  #: now(), sleep(s), rate(hz).sleep(), is_shutdown()
    log: Any  #: info, warn, info_throttle, warn_throttle (rospy's signatures)
    pose_errors: Any = Exception  #: exception type(s) pose() raises when there is no fresh pose
    publish_path: Callable = lambda points: None  #: the A* path, (N, 2)
    publish_status: Callable = lambda: None  #: the fleet status, now
    request_nomotion_update: Callable = lambda: None  #: ask the localizer for an update in place


class LocalizationGate:
    """The localizer's last report (LocalizationStatus) and what it allows: full speed, slower or stopped."""

    def __init__(self, params, now, request_update):
        self.params = params
        self.now = now
        self.request_update = request_update
        self.std = None  # the localizer's latest position sd (m); None: it reports none
        self.travelled_since_update = 0.0  # m driven since its last update (counted once it reports)
        self.reports = False
        self.last_request = 0.0
        self.updated_at = None  # the stamp (s) of the scan of its latest update

    def on_status(self, msg):
        """The localizer's LocalizationStatus-like ``msg`` (updated, position_std, header.stamp)."""
        if msg.updated:
            self.updated(msg.position_std, msg.header.stamp.to_sec() if hasattr(msg, "header") else None)

    def updated(self, position_std, stamp=None):
        self.updated_at = stamp
        self.std = float(position_std)
        self.travelled_since_update = 0.0
        self.reports = True

    def __call__(self):
        """(speed share, why) from the localizer's last report. Stopped, the robot asks for updates
        in place: the localizer only updates after motion, so waiting alone would wait forever."""
        if not self.reports:
            return 1.0, ""
        share, why = localization_speed_scale(self.params, self.std, self.travelled_since_update)
        if share == 0.0:
            now = self.now()
            if now - self.last_request >= 0.5:
                self.last_request = now
                self.request_update()
        return share, why


class Driver:
    def __init__(self, robot, params, rate_hz, planners, traffic, status, map_wait, robot_radius,
                 footprint_half_width):
        self.robot = robot  # Robot
        self.follow = params  # FollowerParams
        self.rate_hz = rate_hz
        self.planners = planners  # planners.Planners
        self.traffic = traffic  # traffic.Traffic
        self.status = status  # traffic.Status
        self.map_wait = map_wait
        self.robot_radius = robot_radius  # this robot's (CostParams.robot_radius)
        self.footprint_half_width = footprint_half_width
        self.localization = LocalizationGate(params, robot.clock.now, robot.request_nomotion_update)

    def stop(self):
        self.robot.send(0.0, 0.0)

    def plan_path(self, start, goal, tolerance, avoid=None, no_way_around=None):
        return self.planners.plan_path(start, goal, tolerance, self.robot.clock, self.map_wait,
                                       self.follow.robot_radius_for_others, avoid, no_way_around)

    def wait_for_pose(self, cancelled, since=None):
        """A fresh pose, waiting (robot stopped) up to pose_timeout; PathError after that."""
        clock, log = self.robot.clock, self.robot.log
        since = since or clock.now()
        while not clock.is_shutdown():
            try:
                return self.robot.pose(timeout=0.2)
            except self.robot.pose_errors as exc:
                self.stop()
                if cancelled():
                    raise Cancelled() from None
                waited = clock.now() - since
                if waited > self.follow.pose_timeout:
                    raise PathError(f"no fresh robot pose for {waited:.0f} s: {exc}") from None
                log.warn_throttle(5.0, f"waypoint_follower: stopped, waiting for the localization: {exc}")
                clock.sleep(0.1)
        raise Cancelled()

    def back_up(self, pose, cancelled):
        """Recovery: reverse recovery_backup_distance in a straight line if the way behind is clear."""
        clock = self.robot.clock
        distance, speed = self.follow.recovery_backup_distance, self.follow.recovery_backup_speed
        if not self.planners.backup_is_clear(pose, distance, self.footprint_half_width):
            return
        self.robot.log.info("waypoint_follower: backing up %.2f m before re-planning", distance)
        rate = clock.rate(self.rate_hz)
        end = clock.now() + distance / speed
        while clock.now() < end and not clock.is_shutdown() and not cancelled():
            self.robot.send(-speed, 0.0)
            rate.sleep()
        self.stop()

    def drive_to(self, goal, goal_yaw, tolerance, cancelled, feedback=None, gate=None, may_give_way=True,
                 making_way_for=None):
        """Plan and follow to ``goal``; re-plans when blocked. Returns travelled distance.
        ``gate(x, y)``: False stops the robot where it is until it says True (waiting is not
        being stuck). ``may_give_way``: head-on with another robot and no way around, drive
        aside for it when the fleet's rule says so (False while already giving way).
        ``making_way_for``: the robot this drive gives way to (it holds still, waiting for this one
        to get out of its way): planned around it, and it stops this robot only where the path
        would bring the two closer than they are and close enough to touch (robot_in_the_way).

        Raises PathError (no path, gave up) or Cancelled.
        """
        clock, log, traffic = self.robot.clock, self.robot.log, self.traffic
        rate = clock.rate(self.rate_hz)
        attempts, travelled, travelled_at_last_attempt = 0, 0.0, 0.0
        avoid = None  # other robots to plan around ({name: (x, y)}), once one stood in the way
        if making_way_for is not None and making_way_for in traffic.others:
            avoid = {making_way_for: traffic.others[making_way_for]}
        waited_for_robots = 0.0  # s stopped for other robots, over the re-plans around them
        no_way_around = {}  # the robots the last plan could not go around
        stopped_for = {}  # s stopped for each robot, over the re-plans (who gives way: give_way)
        rounds = {}  # times each robot was still in the way robot_wait_replan after a (re-)plan
        while True:
            x, y, yaw = self.wait_for_pose(cancelled)
            no_way_around.clear()
            path = self.plan_path((x, y), goal, tolerance, avoid, no_way_around)
            robot_stop_since = None
            around_robot = False
            self.robot.publish_path(path.points)
            follower = PurePursuit(path.points, self.follow, goal_yaw=goal_yaw, tolerance=tolerance)
            watch = ProgressWatch(self.follow.stuck_timeout)
            last = clock.now()
            prev = (x, y)
            replan = False
            gated_since = None
            while not clock.is_shutdown():
                if cancelled():
                    self.stop()
                    raise Cancelled()
                now = clock.now()
                dt = now - last
                last = now
                try:
                    x, y, yaw = self.robot.pose(timeout=0.2)
                except self.robot.pose_errors:
                    x, y, yaw = self.wait_for_pose(cancelled)  # stopped meanwhile
                    last = clock.now()
                    watch = ProgressWatch(self.follow.stuck_timeout)  # waiting is not being stuck
                    prev = (x, y)  # a restarted localizer's correction is not distance driven
                step = math.hypot(x - prev[0], y - prev[1])
                travelled += step
                self.localization.travelled_since_update += step
                prev = (x, y)
                share, why = self.localization()
                if share == 0.0:  # stopped until the localizer is sure (or caught up) again
                    self.stop()
                    follower.v = follower.w = 0.0
                    gated_since = gated_since or clock.now()
                    waited = clock.now() - gated_since
                    if waited > self.follow.pose_timeout:
                        raise PathError(f"stopped {waited:.0f} s for the localization: {why}")
                    log.warn_throttle(5.0, f"waypoint_follower: stopped: {why}")
                    watch = ProgressWatch(self.follow.stuck_timeout)  # waiting is not being stuck
                    rate.sleep()
                    continue
                gated_since = None
                if why:
                    log.warn_throttle(5.0, f"waypoint_follower: {why}")
                blocker = traffic.robot_in_the_way(follower, (x, y, yaw), self.planners.resolution(),
                                                   close_to=making_way_for)
                if blocker is not None:
                    robot_stop_since = robot_stop_since or clock.now()
                    stopped = clock.now() - robot_stop_since
                    if traffic.giving_way(blocker):
                        robot_stop_since = clock.now()  # it is moving aside: hold still, no re-plan
                    elif stopped > self.follow.robot_wait_replan:
                        waited_for_robots += stopped
                        stopped_for[blocker] = stopped_for.get(blocker, 0.0) + stopped
                        if waited_for_robots > self.follow.passage_wait_timeout:
                            raise PathError(f"{blocker} stood in the way for {waited_for_robots:.0f} s")
                        rounds[blocker] = rounds.get(blocker, 0) + 1
                        # no way around it, or the way around did not get past it either
                        stuck = blocker in no_way_around or rounds[blocker] >= 2
                        if may_give_way and stuck and \
                                self.give_way_if_due(blocker, (x, y), path.points, stopped_for[blocker], cancelled):
                            rounds.pop(blocker, None)
                            stopped_for.pop(blocker, None)
                            avoid, around_robot = None, True  # back on the way, once the other passed
                            break
                        log.info("waypoint_follower: %s still in the way: re-planning around it", blocker)
                        avoid, around_robot = dict(traffic.others), True
                        break
                else:
                    robot_stop_since = None
                if blocker is None and gate is not None and not gate(x, y):
                    blocker = "a reserved passage"
                    # waiting for a passage where its holder will come out: wait out of its way
                    if may_give_way and gate.holder and traffic.in_the_way_of(gate.holder, (x, y)) and \
                            self.give_way_to(gate.holder, (x, y), path.points, cancelled):
                        avoid, around_robot = None, True
                        break
                if blocker is not None:  # another robot in the way (or its passage): let it move on first
                    self.stop()
                    follower.v = follower.w = 0.0
                    log.info_throttle(10.0, f"waypoint_follower: stopped: {blocker} ahead")
                    watch = ProgressWatch(self.follow.stuck_timeout)  # waiting is not being stuck
                    rate.sleep()
                    continue
                v, w, done = follower.command(x, y, yaw, dt if dt > 0 else 1.0 / self.rate_hz)
                v, w = v * share, w * share
                if done:
                    self.stop()
                    return travelled
                remaining = follower.remaining(x, y)
                if feedback is not None:
                    feedback(x, y, yaw, remaining)
                if watch.update(remaining, now):
                    log.warn("waypoint_follower: no progress for %.0f s, re-planning", self.follow.stuck_timeout)
                    self.back_up((x, y, yaw), cancelled)
                    replan = True
                if not replan and self.planners.path_blocked(follower):
                    log.info("waypoint_follower: path blocked by a new obstacle, re-planning")
                    replan = True
                if replan:
                    break
                self.robot.send(v, w)
                rate.sleep()
            self.stop()
            if around_robot:  # waiting for another robot is no failed attempt (passage_wait_timeout bounds it)
                clock.sleep(0.5)
                continue
            # only attempts that made no headway count: re-planning around new obstacles (or map
            # noise) while the robot keeps moving is normal
            attempts = 1 if travelled - travelled_at_last_attempt > 1.0 else attempts + 1
            travelled_at_last_attempt = travelled
            if attempts > self.follow.max_replans:
                raise PathError(f"gave up after {attempts} attempts: blocked")
            clock.sleep(0.5)

    def drive_goal(self, goal, goal_yaw, tolerance, cancelled, feedback=None):
        """:meth:`drive_to` as an outcome: ("succeeded", "goal reached"), ("preempted", "preempted")
        or ("aborted", why)."""
        try:
            self.drive_to(goal, goal_yaw, tolerance, cancelled, feedback)
        except Cancelled:
            return "preempted", "preempted"
        except PathError as exc:
            return "aborted", str(exc)
        return "succeeded", "goal reached"

    def give_way_if_due(self, other, xy, my_path, stopped_s, cancelled):
        """Head-on with ``other`` and no way around: give way when the rule says so
        (birs_planner.navigation.give_way). Returns True once the robot gave way and the other passed, False
        when it is not this robot's turn, the other is not heading through here, or there is no
        spot to give way at (then it waits where it is, as before)."""
        if not self.traffic.in_the_way_of(other, xy):
            return False  # it is not heading through this robot's spot: it will move on
        if self.traffic.other_gives_way(other, stopped_s):
            self.robot.log.info_throttle(10.0, f"waypoint_follower: head-on with {other}: it gives way (the later name)")
            return False
        return self.give_way_to(other, xy, my_path, cancelled)

    def refuge(self, other, xy):
        """The spot to give way to ``other`` at (give_way.find_refuge), None when there is none
        (or nothing known of it), and where the other is."""
        f = self.follow
        other_xy, other_plan = self.traffic.others.get(other), self.traffic.other_plans.get(other)
        if other_xy is None or other_plan is None:
            return None, other_xy
        other_path = give_way.remaining_path(other_plan, other_xy)
        costmap = self.planners.costmap()
        if costmap is None:
            return None, other_xy
        # its plan may go around this robot now; once this robot is out of the way it takes the
        # usual path again: keep clear of both
        keep_clear = other_path
        if len(other_path):
            try:
                usual = self.plan_path(tuple(other_xy), tuple(other_path[-1]), f.xy_goal_tolerance)
                keep_clear = np.vstack([other_path, np.asarray(usual.points, dtype=float).reshape(-1, 2)])
            except PathError:
                pass
        grid = costmap.grid
        spot = give_way.find_refuge(~costmap.lethal, grid.origin, grid.resolution, xy, keep_clear,
                                    f.robot_refuge_clearance, avoid=[other_xy],
                                    avoid_radius=f.robot_radius_for_others + self.robot_radius,
                                    max_distance=f.robot_refuge_distance)
        if spot is None:
            self.robot.log.warn_throttle(10.0, f"waypoint_follower: at ({xy[0]:.2f}, {xy[1]:.2f}) in the way of {other} "
                                         f"(at ({other_xy[0]:.2f}, {other_xy[1]:.2f})) and no spot within "
                                         f"{f.robot_refuge_distance:g} m to give way at: waiting")
        return spot, other_xy

    def give_way_to(self, other, xy, my_path, cancelled):
        """Drive to a spot clear of ``other``'s path (give_way.find_refuge), wait there until its
        path no longer crosses ``my_path`` (from ``xy`` on), and return True; False when there is
        no such spot or the robot could not get there."""
        f, clock, log = self.follow, self.robot.clock, self.robot.log
        spot, _ = self.refuge(other, xy)
        if spot is None:
            return False
        log.info("waypoint_follower: in the way of %s, which cannot pass: giving way at (%.2f, %.2f)",
                 other, spot[0], spot[1])
        self.status.set(detail=f"{GIVING_WAY}{other}")
        self.robot.publish_status()
        try:
            clock.sleep(1.0)  # two of its status periods: it holds still before this robot moves
            try:  # around the other robot, which holds still meanwhile
                self.drive_to(spot, None, f.xy_goal_tolerance * 2, cancelled, may_give_way=False,
                              making_way_for=other)
            except PathError as exc:
                log.warn("waypoint_follower: could not give way to %s (%s): waiting", other, exc)
                return False
            self.status.set(detail=f"waiting for {other} to pass")
            self.robot.publish_status()
            since = clock.now()
            rate = clock.rate(5.0)
            while not clock.is_shutdown():
                if cancelled():
                    raise Cancelled()
                if self.traffic.has_passed(other, my_path, xy):
                    break  # it passed (or stopped driving, or left the fleet)
                if clock.now() - since > f.passage_wait_timeout:
                    raise PathError(f"gave way to {other}, which did not pass in {f.passage_wait_timeout:.0f} s")
                rate.sleep()
            log.info("waypoint_follower: %s passed: on my way again", other)
            return True
        finally:
            self.status.set(detail="")
