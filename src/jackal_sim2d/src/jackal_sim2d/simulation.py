"""One Simulation: the world, the robots and their sensors, stepped together on a fixed clock.

Deterministic: the same building, obstacles, anchors, config (seed included), robots and
command sequence give the same run. Sim time is ``step count * physics_step``; outputs come
every ``config.steps_per(rate)`` steps (rates rounded to whole steps), the first ones one
period in.

    sim = Simulation(building, SimConfig(), anchors, obstacles)
    sim.set_command(0.5, 0.0)
    out = sim.step()          # StepResult: time, and scan / odometry / uwb when due
    sim.close()

A fleet: ``robots=[("jackal1", (x, y, yaw)), ("jackal2", ...)]`` puts several robots in the one
world; each lidar sees the other robots, and a robot is stopped by another as by a wall (its
StepResult names whom it bumped into). ``step_all()`` gives every robot's StepResult; the
single-robot calls (``step``, ``set_command``, ``teleport``...) act on the first robot unless
given ``robot=NAME``. Without ``robots`` there is one robot, named "", at the config's spawn.

Storeys: the world is one storey at a time, shared by the whole fleet (the stack has one active
storey). ``set_storey(name)`` makes it another storey's: its building, the extra obstacles and
UWB anchors of that storey (an obstacle's or anchor's ``storey``, "" = the start storey); the
robots keep their poses. ``hold(robot)`` keeps a robot still (in a lift car: lift.py).
"""
from dataclasses import dataclass, replace
import math
from typing import List, Optional, Tuple

import numpy as np
import pybullet

from .lidar import Lidar
from .odometry import Odometry, compose, inverse
from .robot import DiffDriveRobot
from .uwb import UwbRanger
from .world import MAX_ROBOTS, BuildingTriangles, StoreyTriangles, build_world, lidar_mask, switch_storey


@dataclass
class OdometrySample:
    pose: Tuple[float, float, float]  #: base_link in the odom frame (x, y, yaw), drifting
    velocity: Tuple[float, float]  #: (v m/s, w rad/s) as measured by the encoders
    true_pose: Tuple[float, float, float]  #: base_link in the map frame (ground truth)
    map_to_odom: Tuple[float, float, float]  #: the true odom frame in the map frame


@dataclass
class StepResult:
    time: float  #: s of sim time after the step
    odometry: Optional[OdometrySample] = None
    scan: Optional[np.ndarray] = None  #: float32 ranges (see lidar)
    uwb: Optional[List] = None  #: list of uwb.UwbMeasurement
    bumped: bool = False  #: the robot's motion was stopped by a collision this step
    bumped_into: Tuple[str, ...] = ()  #: names of the robots that stopped it (a fleet)


@dataclass
class SimulatedRobot:
    """One robot of the simulation: its body and its sensors (each with its own random stream)."""

    name: str
    robot: DiffDriveRobot
    odometry: Odometry
    lidar: Lidar
    uwb: UwbRanger
    spawn: Tuple[float, float, float]
    last_command_step: int = 0
    held: bool = False  #: kept still (riding a lift): commands are ignored


def on_storeys(storeys, items, what):
    """``items`` (config.Anchor or config.Obstacle) with their storey resolved to a name of
    ``storeys`` (StoreyTriangles; "" = the start storey); ValueError naming the item otherwise."""
    out = []
    for item in items:
        label = getattr(item, "id", None) or item.name
        try:
            name = storeys.resolve(item.storey) if item.storey else storeys.start
        except ValueError as exc:
            raise ValueError(f"{what} {label}: {exc}") from None
        out.append(replace(item, storey=name))
    return out


def _first_robots(part):
    """A read-only attribute: ``part`` of the simulation's first robot."""
    return property(lambda self: getattr(self.fleet[0], part), doc=f"the first robot's {part}")


class Simulation:
    def __init__(self, building, config, anchors=(), obstacles=(), robots=None):
        """``building``: the model (bim.Building), or its triangles already taken with this
        config's storey, closed doors and lidar height: those of every storey
        (world.StoreyTriangles, world.read_storeys) or of the one storey (world.read_triangles).
        ``robots``: [(name, (x, y, yaw))] of a fleet (names unique); None = one robot, "", at
        the config's spawn pose. An anchor or obstacle on a storey the building has not is a
        ValueError."""
        self.config = config
        robots = [("", (config.spawn_x, config.spawn_y, config.spawn_yaw))] if robots is None else list(robots)
        names = [str(name) for name, _ in robots]
        if not names or len(set(names)) != len(names):
            raise ValueError(f"robot names must be unique and at least one, got {names}")
        if len(names) > MAX_ROBOTS:
            raise ValueError(f"{len(names)} robots: a simulation holds at most {MAX_ROBOTS}")
        self.client = pybullet.connect(pybullet.DIRECT)
        try:
            if isinstance(building, BuildingTriangles):
                building = StoreyTriangles.single(building)
            elif not isinstance(building, StoreyTriangles):
                building = StoreyTriangles.of(building, config.closed_doors, storey=config.storey,
                                              scan_height=config.lidar.height)
            self.storeys = building
            self.storey = building.start  #: the storey the world is of
            self._anchors = on_storeys(building, anchors, "anchor")
            self._obstacles = on_storeys(building, obstacles, "obstacle")
            self.world = build_world(self.client, building.storeys[self.storey], self.here(self._obstacles))
            seen_at = config.lidar.height if len(robots) > 1 else None  # alone, no other lidar looks
            bodies = [DiffDriveRobot(self.world, config.robot, pose, index, seen_at)
                      for index, (_, pose) in enumerate(robots)]
            for name, body in zip(names, bodies):
                touching = [names[i] for i in body.robots_touched(body.pose)]
                if touching:
                    raise ValueError(f"robot {name!r} spawns at {tuple(round(v, 2) for v in body.pose)}, "
                                     f"touching robot(s) {', '.join(touching)}")
                body.teleport(body.pose)  # its clearance now counts the robots made after it
        except Exception:
            pybullet.disconnect(self.client)
            raise
        # three random streams per robot; the first robot's are those of a one-robot simulation
        streams = np.random.SeedSequence(config.seed).spawn(3 * len(bodies))
        self.fleet = []
        for index, (name, body) in enumerate(zip(names, bodies)):
            rng = [np.random.default_rng(streams[3 * index + k]) for k in range(3)]
            self.fleet.append(SimulatedRobot(
                name, body, Odometry(config.odometry, rng[0]),
                Lidar(self.world, config.lidar, rng[1], lidar_mask(index, len(bodies))),
                UwbRanger(self.world, config.uwb, self.here(self._anchors), rng[2]), body.pose))
        self._by_name = {r.name: r for r in self.fleet}
        self.steps = 0
        self._periods = {"odometry": config.steps_per(config.odom_rate),
                         "scan": config.steps_per(config.lidar.rate),
                         "uwb": config.steps_per(config.uwb.rate)}

    def member(self, robot=None):
        """The SimulatedRobot named ``robot`` (None: the first); KeyError naming the fleet."""
        if robot is None:
            return self.fleet[0]
        try:
            return self._by_name[str(robot)]
        except KeyError:
            raise KeyError(f"no robot {robot!r} in the simulation (robots: {', '.join(self._by_name)})") from None

    @property
    def names(self):
        return [r.name for r in self.fleet]

    # the first robot's parts (a one-robot simulation's)
    robot = _first_robots("robot")
    odometry = _first_robots("odometry")
    lidar = _first_robots("lidar")
    uwb = _first_robots("uwb")
    spawn = _first_robots("spawn")

    # -- state -------------------------------------------------------------------------------------
    @property
    def time(self):
        return self.steps * self.config.physics_step

    @property
    def true_pose(self):
        return self.robot.pose

    @property
    def odom_pose(self):
        return self.odometry.pose

    def map_to_odom(self, robot=None):
        """The true pose of the odom frame in the map frame (what a perfect localizer publishes)."""
        r = self.member(robot)
        return compose(r.robot.pose, inverse(r.odometry.pose))

    def here(self, items):
        """Those of ``items`` (anchors, obstacles with resolved storeys) on the world's storey."""
        return [item for item in items if item.storey == self.storey]

    @property
    def anchors(self):
        """The UWB anchors of the world's storey (the only ones ranged)."""
        return self.here(self._anchors)

    @property
    def obstacles(self):
        """The extra obstacles of the world's storey (the only ones there)."""
        return self.here(self._obstacles)

    def in_collision(self, robot=None):
        """Is the robot touching or inside the world (or another robot) now (e.g. spawned on an obstacle)?"""
        return self.member(robot).robot.in_collision()

    # -- control -------------------------------------------------------------------------------------
    def set_command(self, linear, angular, robot=None):
        """Command (v m/s, w rad/s), held until the next command or cmd_vel_timeout; ignored
        while the robot is held (see hold)."""
        r = self.member(robot)
        if r.held:
            return
        r.robot.set_command(linear, angular)
        r.last_command_step = self.steps

    def hold(self, robot=None, held=True):
        """Keep the robot still (it brakes within its acceleration limit and ignores commands)
        or, ``held=False``, let it go again."""
        r = self.member(robot)
        r.held = bool(held)
        r.robot.set_command(0.0, 0.0)

    def set_storey(self, storey):
        """Make the world storey ``storey``'s (name or GlobalId): its building, extra obstacles and
        UWB anchors. Every robot keeps its pose (the fleet shares the storey) and may drive out of
        a wall it now stands in (robot.world_changed). True if the world changed, False if it was of that storey
        already; ValueError naming the known storeys (the world kept) for an unknown one."""
        name = self.storeys.resolve(storey)
        if name == self.storey:
            return False
        switch_storey(self.world, self.storeys.storeys[name], [o for o in self._obstacles if o.storey == name])
        self.storey = name
        for r in self.fleet:
            r.robot.world_changed()
            r.uwb.set_anchors(self.anchors)
        return True

    def teleport(self, pose, robot=None):
        """Kidnap the robot: put it at (x, y, yaw) standing still, without odometry noticing.
        Raises ValueError (the robot stays where it was) if it would touch the world there."""
        body = self.member(robot).robot
        x, y, yaw = (float(v) for v in pose)
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            raise ValueError(f"teleport pose ({x}, {y}, {yaw}) must be finite")
        if body.in_collision((x, y, yaw)):
            body.in_collision()  # the check moved the collision body: put it back
            raise ValueError(f"teleport pose ({x:.2f}, {y:.2f}, {yaw:.2f}) is inside or touching the building, "
                             "an obstacle or another robot")
        body.teleport((x, y, yaw))
        body.set_command(0.0, 0.0)

    def _command_expired(self, r):
        timeout = self.config.robot.cmd_vel_timeout
        return timeout > 0 and (self.steps - r.last_command_step) * self.config.physics_step > timeout

    def step_all(self):
        """Advance every robot one physics step (in fleet order); {name: StepResult}."""
        dt = self.config.physics_step
        moved = []
        for r in self.fleet:
            if self._command_expired(r):
                r.robot.set_command(0.0, 0.0)
            moved.append(r.robot.step(dt))
        self.steps += 1
        results = {}
        for r, (distance, rotation) in zip(self.fleet, moved):
            r.odometry.update(distance, rotation, dt)
            result = StepResult(time=self.time, bumped=r.robot.bumped,
                                bumped_into=tuple(self.fleet[i].name for i in r.robot.bumped_into))
            if self.steps % self._periods["odometry"] == 0:
                result.odometry = OdometrySample(r.odometry.pose,
                                                 (r.odometry.linear_velocity, r.odometry.angular_velocity),
                                                 r.robot.pose, self.map_to_odom(r.name))
            if self.steps % self._periods["scan"] == 0:
                result.scan = r.lidar.scan(r.robot.pose)
            if self.steps % self._periods["uwb"] == 0:
                result.uwb = r.uwb.measure(r.robot.pose)
            results[r.name] = result
        return results

    def step(self):
        """Advance one physics step; the first robot's StepResult (see step_all for all)."""
        return self.step_all()[self.fleet[0].name]

    def drive(self, linear, angular, seconds):
        """Command (v, w) to the first robot every step for ``seconds`` of sim time; its StepResults."""
        results = []
        for _ in range(int(round(seconds / self.config.physics_step))):
            self.set_command(linear, angular)
            results.append(self.step())
        return results

    # -- lifetime ------------------------------------------------------------------------------------
    def close(self):
        if self.client is not None:
            pybullet.disconnect(self.client)
            self.client = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
