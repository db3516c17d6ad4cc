"""Wheel odometry: the robot's true motion increments, read with drift (config.OdometryNoise).

The odom frame starts where the robot spawns, so the odometry pose starts at (0, 0, 0).
Each step's increment is integrated as a circular arc, like a diff-drive controller
integrating its wheel encoders; with zero noise this reproduces the true motion exactly.
"""
import math

from .robot import integrate_unicycle, wrap_angle


class Odometry:
    def __init__(self, noise, rng):
        self.noise = noise
        self.rng = rng
        self.x = self.y = self.yaw = 0.0
        self.linear_velocity = 0.0  #: m/s, as measured (what /odom's twist reports)
        self.angular_velocity = 0.0  #: rad/s

    @property
    def pose(self):
        return self.x, self.y, self.yaw

    def read(self, distance, rotation):
        """The increment (distance m, rotation rad) as the encoders report it."""
        n = self.noise
        if n.is_exact:
            return distance, rotation
        d, r = abs(distance), abs(rotation)
        trans_sigma = math.sqrt(n.trans_from_trans * d + n.trans_from_rot * r)
        rot_sigma = math.sqrt(n.rot_from_rot * r + n.rot_from_trans * d)
        # Draw both numbers every step, moving or not, so runs stay aligned step for step.
        trans_noise, rot_noise = self.rng.normal(0.0, 1.0, 2)
        return (distance * (1.0 + n.trans_scale_error) + trans_sigma * trans_noise,
                rotation * (1.0 + n.rot_scale_error) + rot_sigma * rot_noise)

    def update(self, distance, rotation, dt):
        """Integrate one physics step's true motion; returns the new odometry pose."""
        d, r = self.read(distance, rotation)
        self.x, self.y, yaw = integrate_unicycle(self.x, self.y, self.yaw, d, r, 1.0)
        self.yaw = wrap_angle(yaw)
        self.linear_velocity, self.angular_velocity = d / dt, r / dt
        return self.pose


def compose(a, b):
    """Pose a (+) b of planar poses (x, y, yaw)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], wrap_angle(a[2] + b[2])


def inverse(a):
    c, s = math.cos(a[2]), math.sin(a[2])
    return -c * a[0] - s * a[1], s * a[0] - c * a[1], wrap_angle(-a[2])
