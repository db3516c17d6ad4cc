"""One Simulation: the world, the robot and its sensors, stepped together on a fixed clock.

Deterministic: the same building, obstacles, anchors, config (seed included) and command
sequence give the same run. Sim time is ``step count * physics_step``; outputs come every
``config.steps_per(rate)`` steps (rates rounded to whole steps), the first ones one period in.

    sim = Simulation(building, SimConfig(), anchors, obstacles)
    sim.set_command(0.5, 0.0)
    out = sim.step()          # StepResult: time, and scan / odometry / uwb when due
    sim.close()
"""
from dataclasses import dataclass
import math
from typing import List, Optional, Tuple

import numpy as np
import pybullet

from .lidar import Lidar
from .odometry import Odometry, compose, inverse
from .robot import DiffDriveRobot
from .uwb import UwbRanger
from .world import BuildingTriangles, build_world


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


class Simulation:
    def __init__(self, building, config, anchors=(), obstacles=()):
        """``building``: the model (bim.Building), or the triangles of its storey already taken
        with this config's storey, closed doors and lidar height (world.read_triangles)."""
        self.config = config
        self.client = pybullet.connect(pybullet.DIRECT)
        try:
            if not isinstance(building, BuildingTriangles):
                building = BuildingTriangles.of(building, config.closed_doors, storey=config.storey,
                                                scan_height=config.lidar.height)
            self.world = build_world(self.client, building, obstacles)
            self.storey = building.storey
            spawn = (config.spawn_x, config.spawn_y, config.spawn_yaw)
            self.robot = DiffDriveRobot(self.world, config.robot, spawn)
        except Exception:
            pybullet.disconnect(self.client)
            raise
        streams = np.random.SeedSequence(config.seed).spawn(3)
        self.odometry = Odometry(config.odometry, np.random.default_rng(streams[0]))
        self.lidar = Lidar(self.world, config.lidar, np.random.default_rng(streams[1]))
        self.uwb = UwbRanger(self.world, config.uwb, anchors, np.random.default_rng(streams[2]))
        self.spawn = self.robot.pose
        self.steps = 0
        self._last_command_step = 0
        self._periods = {"odometry": config.steps_per(config.odom_rate),
                         "scan": config.steps_per(config.lidar.rate),
                         "uwb": config.steps_per(config.uwb.rate)}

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

    def map_to_odom(self):
        """The true pose of the odom frame in the map frame (what a perfect localizer publishes)."""
        return compose(self.robot.pose, inverse(self.odometry.pose))

    def in_collision(self):
        """Is the robot touching or inside the world now (e.g. spawned on an obstacle)?"""
        return self.robot.in_collision()

    # -- control -------------------------------------------------------------------------------------
    def set_command(self, linear, angular):
        """Command (v m/s, w rad/s), held until the next command or cmd_vel_timeout."""
        self.robot.set_command(linear, angular)
        self._last_command_step = self.steps

    def teleport(self, pose):
        """Kidnap the robot: put it at (x, y, yaw) standing still, without odometry noticing.
        Raises ValueError (the robot stays where it was) if it would touch the world there."""
        x, y, yaw = (float(v) for v in pose)
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            raise ValueError(f"teleport pose ({x}, {y}, {yaw}) must be finite")
        if self.robot.in_collision((x, y, yaw)):
            self.robot.in_collision()  # the check moved the collision body: put it back
            raise ValueError(f"teleport pose ({x:.2f}, {y:.2f}, {yaw:.2f}) is inside or touching the building "
                             "or an obstacle")
        self.robot.teleport((x, y, yaw))
        self.robot.set_command(0.0, 0.0)

    def _command_expired(self):
        timeout = self.config.robot.cmd_vel_timeout
        return timeout > 0 and (self.steps - self._last_command_step) * self.config.physics_step > timeout

    def step(self):
        dt = self.config.physics_step
        if self._command_expired():
            self.robot.set_command(0.0, 0.0)
        distance, rotation = self.robot.step(dt)
        self.odometry.update(distance, rotation, dt)
        self.steps += 1
        result = StepResult(time=self.time, bumped=self.robot.bumped)
        if self.steps % self._periods["odometry"] == 0:
            result.odometry = OdometrySample(self.odometry.pose,
                                             (self.odometry.linear_velocity, self.odometry.angular_velocity),
                                             self.robot.pose, self.map_to_odom())
        if self.steps % self._periods["scan"] == 0:
            result.scan = self.lidar.scan(self.robot.pose)
        if self.steps % self._periods["uwb"] == 0:
            result.uwb = self.uwb.measure(self.robot.pose)
        return result

    def drive(self, linear, angular, seconds):
        """Command (v, w) every step for ``seconds`` of sim time; returns the StepResults."""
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
