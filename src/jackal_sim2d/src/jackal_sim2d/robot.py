"""The Jackal base: a kinematic differential-drive box that cannot enter the static world.

Each physics step the commanded (v, w) is clamped to the velocity limits and approached within
the acceleration limits; the pose that motion leads to (an exact circular arc) is tried on the
robot's collision box with ``getClosestPoints`` against every static body. A pose in contact is
rejected: the robot stays where it was and its velocity drops to zero, like a bumper stop. So
the robot never passes through or into a wall, and the outcome is deterministic (no dynamics
are integrated; pybullet is only asked geometric questions).

A robot that starts in contact (spawned on an obstacle) may still make any motion that does not
deepen the contact, so it can back out. pybullet's trimeshes have a collision margin of about
1 mm, so the robot stops about 1 mm short of a surface.
"""
import math

import pybullet

from .world import GROUP_ROBOT


def limit_velocity(current, target, max_velocity, max_acceleration, dt):
    """The velocity after dt when heading for ``target`` within |v| <= max and |dv/dt| <= max."""
    target = max(-max_velocity, min(max_velocity, target))
    step = max_acceleration * dt
    return max(current - step, min(current + step, target))


def integrate_unicycle(x, y, yaw, v, w, dt):
    """Pose after driving at constant (v, w) for dt: the exact arc (a line when w == 0)."""
    dyaw = w * dt
    if abs(dyaw) < 1e-9:
        mid = yaw + dyaw / 2.0
        return x + v * dt * math.cos(mid), y + v * dt * math.sin(mid), yaw + dyaw
    radius = v / w
    return (x + radius * (math.sin(yaw + dyaw) - math.sin(yaw)),
            y - radius * (math.cos(yaw + dyaw) - math.cos(yaw)),
            yaw + dyaw)


def wrap_angle(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class DiffDriveRobot:
    """The robot's collision box in pybullet client ``world.client`` and its planar state."""

    def __init__(self, world, config, pose):
        self.world = world
        self.config = config
        c = config
        half_height = (c.height - c.ground_clearance) / 2.0
        self._z = c.ground_clearance + half_height
        shape = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[c.length / 2, c.width / 2, half_height],
                                              physicsClientId=world.client)
        self.body = pybullet.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape,
                                             basePosition=[pose[0], pose[1], self._z], physicsClientId=world.client)
        # No other body needs to see the robot: rays and the robot's own queries name their targets.
        pybullet.setCollisionFilterGroupMask(self.body, -1, GROUP_ROBOT, 0, physicsClientId=world.client)
        self.x, self.y, self.yaw = float(pose[0]), float(pose[1]), wrap_angle(float(pose[2]))
        self.linear_velocity = 0.0  #: m/s, actual
        self.angular_velocity = 0.0  #: rad/s, actual
        self.command = (0.0, 0.0)
        self.bumped = False  #: the last step's motion was rejected
        self._clearance = self.clearance(self.pose)

    @property
    def pose(self):
        return self.x, self.y, self.yaw

    def clearance(self, pose, query_distance=0.0):
        """Smallest signed distance (m) from the box at ``pose`` to the world, <= query_distance.

        Returns +inf when nothing is within query_distance; a negative value is a penetration.
        """
        self._place(pose)
        nearest = math.inf
        for body in self.world.body_ids:
            for point in pybullet.getClosestPoints(self.body, body, query_distance, physicsClientId=self.world.client):
                nearest = min(nearest, point[8])
        return nearest

    def in_collision(self, pose=None):
        return self.clearance(self.pose if pose is None else pose) < 0.0

    def set_command(self, v, w):
        self.command = (float(v), float(w))

    def step(self, dt):
        """Advance dt seconds. Returns (distance, rotation) actually travelled (0, 0 when bumped)."""
        c = self.config
        v = limit_velocity(self.linear_velocity, self.command[0], c.max_linear_velocity, c.max_linear_acceleration, dt)
        w = limit_velocity(self.angular_velocity, self.command[1], c.max_angular_velocity,
                           c.max_angular_acceleration, dt)
        if v == 0.0 and w == 0.0:
            self.linear_velocity = self.angular_velocity = 0.0
            self.bumped = False
            return 0.0, 0.0
        proposed = integrate_unicycle(self.x, self.y, self.yaw, v, w, dt)
        clearance = self.clearance(proposed)
        if clearance < 0.0 and clearance < self._clearance:
            self._place(self.pose)
            self.linear_velocity = self.angular_velocity = 0.0
            self.bumped = True
            return 0.0, 0.0
        self.x, self.y, self.yaw = proposed[0], proposed[1], wrap_angle(proposed[2])
        self.linear_velocity, self.angular_velocity = v, w
        self._clearance = clearance
        self.bumped = False
        return v * dt, w * dt

    def teleport(self, pose):
        """Put the robot at pose (standing still), whatever the world there."""
        self.x, self.y, self.yaw = float(pose[0]), float(pose[1]), wrap_angle(float(pose[2]))
        self.linear_velocity = self.angular_velocity = 0.0
        self._clearance = self.clearance(self.pose)

    def _place(self, pose):
        pybullet.resetBasePositionAndOrientation(
            self.body, [pose[0], pose[1], self._z], [0.0, 0.0, math.sin(pose[2] / 2), math.cos(pose[2] / 2)],
            physicsClientId=self.world.client)
