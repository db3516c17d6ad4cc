"""A 2-D planar lidar: every beam of a scan in one pybullet ``rayTestBatch`` call.

Beams leave the laser origin (base_link + (offset_x, offset_y, height)) horizontally and stop
at the first body in the lidar's collision mask: walls, doors, furniture, obstacles, but not
glass (world.LIDAR_MASK), which real lidars mostly see through. The measured range is the true
range plus N(0, range_sigma), kept inside [range_min, range_max]; REP 117 values mark the
rest: +inf when nothing is hit within range_max, -inf when the true hit is closer than range_min.
"""
import math

import numpy as np
import pybullet

from .world import LIDAR_MASK


def beam_angles(config):
    """Beam angles (rad, laser frame) of a LidarConfig, first to last."""
    return config.angle_min + config.angle_increment * np.arange(config.beam_count)


class Lidar:
    """``mask``: the collision groups its rays stop at (world.lidar_mask in a fleet)."""

    def __init__(self, world, config, rng, mask=LIDAR_MASK):
        self.world = world
        self.config = config
        self.rng = rng
        self.mask = int(mask)
        self.angles = beam_angles(config)

    def origin(self, pose):
        """Laser origin (x, y, z) in the map frame for a base_link pose (x, y, yaw)."""
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        return (x + c * self.config.offset_x - s * self.config.offset_y,
                y + s * self.config.offset_x + c * self.config.offset_y,
                self.config.height)

    def cast(self, pose):
        """(true ranges, hit body ids) of every beam; range +inf and body -1 where nothing is hit."""
        ox, oy, oz = self.origin(pose)
        headings = self.angles + pose[2]
        reach = self.config.range_max
        ends = np.column_stack((ox + reach * np.cos(headings), oy + reach * np.sin(headings),
                                np.full(len(headings), oz)))
        hits = pybullet.rayTestBatch([(ox, oy, oz)] * len(headings), ends.tolist(),
                                     numThreads=self.config.threads, collisionFilterMask=self.mask,
                                     physicsClientId=self.world.client)
        bodies = np.fromiter((h[0] for h in hits), dtype=np.int64, count=len(hits))
        fractions = np.fromiter((h[2] for h in hits), dtype=np.float64, count=len(hits))
        ranges = np.where(bodies >= 0, fractions * reach, np.inf)
        return ranges, bodies

    def true_ranges(self, pose):
        return self.cast(pose)[0]

    def scan(self, pose):
        """Measured ranges (float32 array, one per beam) from base_link pose (x, y, yaw)."""
        true = self.true_ranges(pose)
        c = self.config
        hit = np.isfinite(true)
        noisy = true + self.rng.normal(0.0, c.range_sigma, true.shape) if c.range_sigma > 0 else true.copy()
        measured = np.where(hit, np.clip(noisy, c.range_min, c.range_max), np.inf)
        measured[hit & (true < c.range_min)] = -np.inf
        return measured.astype(np.float32)
