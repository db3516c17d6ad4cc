"""UWB two-way ranging from the robot's tag to fixed anchors, like a Pozyx module.

Measurement model, per anchor and ranging cycle, with d the true 3-D tag-anchor distance:

* anchors with d > max_range are not measured (no message);
* line of sight (LOS): ``r = d + N(0, range_sigma)``;
* non line of sight (NLOS), i.e. the straight segment tag -> anchor crosses a building element
  (any body, glass included: world.LINE_OF_SIGHT_MASK): with probability ``nlos_probability``
  the first path is lost and the range is late, ``r = d + N(0, range_sigma) + b`` with
  ``b ~ Exponential(mean nlos_bias_mean)`` (b >= 0, so NLOS only lengthens ranges);
  otherwise as LOS. Ranges are never negative.

An element closer than LOS_TOLERANCE to the anchor does not block it: anchors are mounted on
walls, so the last centimetres of the segment may graze their own wall.
"""
from dataclasses import dataclass
import math

import numpy as np
import pybullet

from .world import LINE_OF_SIGHT_MASK

#: m: hits this close to the anchor do not make a measurement NLOS.
LOS_TOLERANCE = 0.05


@dataclass(frozen=True)
class UwbMeasurement:
    anchor_id: str
    range: float  #: m, measured
    stddev: float  #: m, the sensor's nominal standard deviation (range_sigma)
    true_range: float  #: m, for tests and diagnostics
    line_of_sight: bool


class UwbRanger:
    def __init__(self, world, config, anchors, rng):
        self.world = world
        self.config = config
        self.rng = rng
        self.set_anchors(anchors)

    def set_anchors(self, anchors):
        """Range to ``anchors`` from now on (those of the storey the robot is on)."""
        self.anchors = list(anchors)
        self._positions = np.array([a.position for a in self.anchors], dtype=np.float64).reshape(-1, 3)

    def tag_position(self, pose):
        """Tag (x, y, z) in the map frame for a base_link pose (x, y, yaw)."""
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        cfg = self.config
        return (x + c * cfg.tag_offset_x - s * cfg.tag_offset_y, y + s * cfg.tag_offset_x + c * cfg.tag_offset_y,
                cfg.tag_height)

    def line_of_sight(self, tag, targets):
        """Boolean per target point: is the segment tag -> target free of building elements?"""
        if not len(targets):
            return np.zeros(0, dtype=bool)
        hits = pybullet.rayTestBatch([tuple(tag)] * len(targets), targets.tolist(),
                                     collisionFilterMask=LINE_OF_SIGHT_MASK, physicsClientId=self.world.client)
        lengths = np.linalg.norm(targets - np.asarray(tag), axis=1)
        clear = np.empty(len(targets), dtype=bool)
        for i, hit in enumerate(hits):
            clear[i] = hit[0] < 0 or hit[2] * lengths[i] >= lengths[i] - LOS_TOLERANCE
        return clear

    def measure(self, pose):
        """One ranging cycle from base_link pose (x, y, yaw): a UwbMeasurement per anchor in range."""
        if not self.anchors:
            return []
        tag = np.asarray(self.tag_position(pose))
        distances = np.linalg.norm(self._positions - tag, axis=1)
        in_range = np.flatnonzero(distances <= self.config.max_range)
        clear = self.line_of_sight(tag, self._positions[in_range])
        cfg = self.config
        out = []
        for k, i in enumerate(in_range):
            # Always draw the same numbers per anchor so one anchor's geometry does not shift
            # the random sequence of the others.
            noise = self.rng.normal(0.0, cfg.range_sigma) if cfg.range_sigma > 0 else 0.0
            late = self.rng.random() < cfg.nlos_probability
            bias = self.rng.exponential(cfg.nlos_bias_mean)
            measured = distances[i] + noise + (bias if (late and not clear[k]) else 0.0)
            out.append(UwbMeasurement(self.anchors[i].id, max(0.0, float(measured)), cfg.range_sigma,
                                      float(distances[i]), bool(clear[k])))
        return out
