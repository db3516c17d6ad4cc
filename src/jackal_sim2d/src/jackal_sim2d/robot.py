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

Several robots in one world (a fleet) are obstacles to each other the same way: a motion into
another robot is rejected, and ``bumped_into`` names the robots it was stopped by.
"""
import math

import pybullet

from .world import RAY_GROUP, robot_group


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


#: m: half the thickness of the slab other lidars see of a robot (around their scan plane).
SEEN_HALF_HEIGHT = 0.05


def wrap_angle(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class DiffDriveRobot:
    """The robot's collision box in pybullet client ``world.client`` and its planar state."""

    def __init__(self, world, config, pose, index=0, seen_at=None):
        """``index``: its place in the fleet (world.robot_group). ``seen_at``: the height (m) of
        the other robots' scan plane; a slab of the robot's footprint there is what their lidars
        see of it (its collision box ends below a lidar mounted on top)."""
        self.world = world
        self.config = config
        self.index = int(index)
        c = config
        half_height = (c.height - c.ground_clearance) / 2.0
        self._z = c.ground_clearance + half_height
        shape = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[c.length / 2, c.width / 2, half_height],
                                              physicsClientId=world.client)
        self.body = pybullet.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape,
                                             basePosition=[pose[0], pose[1], self._z], physicsClientId=world.client)
        # Its own group: the other robots' lidars see it, its own does not (world.lidar_mask). A ray
        # hits a body only if the body's mask holds the ray's group (1); pair collisions are never
        # computed (no stepSimulation), the robots' queries name their targets.
        pybullet.setCollisionFilterGroupMask(self.body, -1, robot_group(self.index), RAY_GROUP,
                                             physicsClientId=world.client)
        world.robot_bodies.append(self.body)
        self.seen_body = None
        if seen_at is not None:
            slab = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[c.length / 2, c.width / 2, SEEN_HALF_HEIGHT],
                                                 physicsClientId=world.client)
            self._seen_z = float(seen_at)
            self.seen_body = pybullet.createMultiBody(baseMass=0, baseCollisionShapeIndex=slab,
                                                      basePosition=[pose[0], pose[1], self._seen_z],
                                                      physicsClientId=world.client)
            pybullet.setCollisionFilterGroupMask(self.seen_body, -1, robot_group(self.index), RAY_GROUP,
                                                 physicsClientId=world.client)
        self.x, self.y, self.yaw = float(pose[0]), float(pose[1]), wrap_angle(float(pose[2]))
        self.linear_velocity = 0.0  #: m/s, actual
        self.angular_velocity = 0.0  #: rad/s, actual
        self.command = (0.0, 0.0)
        self.bumped = False  #: the last step's motion was rejected
        self.bumped_into = []  #: indices of the robots that stopped it (the last step)
        self._clearance = self.clearance(self.pose)

    @property
    def pose(self):
        return self.x, self.y, self.yaw

    def clearance(self, pose, query_distance=0.0):
        """Smallest signed distance (m) from the box at ``pose`` to the world and the other robots,
        <= query_distance. Returns +inf when nothing is within query_distance; a negative value
        is a penetration."""
        self._place(pose)
        nearest = math.inf
        for body in self.world.body_ids + self._other_robots():
            nearest = min(nearest, self._distance_to(body, query_distance))
        return nearest

    def _other_robots(self):
        return [b for b in self.world.robot_bodies if b != self.body]

    def _distance_to(self, body, query_distance):
        points = pybullet.getClosestPoints(self.body, body, query_distance, physicsClientId=self.world.client)
        return min((p[8] for p in points), default=math.inf)

    def robots_touched(self, pose):
        """Indices of the other robots the box at ``pose`` penetrates."""
        self._place(pose)
        return [self.world.robot_bodies.index(b) for b in self._other_robots() if self._distance_to(b, 0.0) < 0.0]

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
        self.bumped_into = []
        if v == 0.0 and w == 0.0:
            self.linear_velocity = self.angular_velocity = 0.0
            self.bumped = False
            return 0.0, 0.0
        proposed = integrate_unicycle(self.x, self.y, self.yaw, v, w, dt)
        clearance = self.clearance(proposed)
        if clearance < 0.0 and clearance < self._clearance:
            self.bumped_into = self.robots_touched(proposed)
            self._place(self.pose)
            self.linear_velocity = self.angular_velocity = 0.0
            self.bumped = True
            return 0.0, 0.0
        self.x, self.y, self.yaw = proposed[0], proposed[1], wrap_angle(proposed[2])
        self._show()
        self.linear_velocity, self.angular_velocity = v, w
        self._clearance = clearance
        self.bumped = False
        return v * dt, w * dt

    def teleport(self, pose):
        """Put the robot at pose (standing still), whatever the world there."""
        self.x, self.y, self.yaw = float(pose[0]), float(pose[1]), wrap_angle(float(pose[2]))
        self.linear_velocity = self.angular_velocity = 0.0
        self._clearance = self.clearance(self.pose)
        self._show()

    def world_changed(self):
        """The static world was rebuilt (another storey): measure the contact it starts in anew,
        so a robot standing in a wall of the new storey may still back out of it."""
        self._clearance = self.clearance(self.pose)

    def _place(self, pose):
        """Move the collision box to ``pose`` (queries try poses with it)."""
        pybullet.resetBasePositionAndOrientation(self.body, [pose[0], pose[1], self._z], _orientation(pose),
                                                 physicsClientId=self.world.client)

    def _show(self):
        """Move the slab the other lidars see to where the robot now is."""
        if self.seen_body is not None:
            pybullet.resetBasePositionAndOrientation(self.seen_body, [self.x, self.y, self._seen_z],
                                                     _orientation(self.pose), physicsClientId=self.world.client)


def _orientation(pose):
    return [0.0, 0.0, math.sin(pose[2] / 2), math.cos(pose[2] / 2)]
