"""Beams that end on another robot of the fleet are not site changes.

Every robot's lidar sees the others; merged as they are, a robot parked in a corridor would be
found as a new obstacle (and a moving one would leave a trail). The merger drops the beams whose
end point lies within ``radius`` of another robot's centre before it merges a scan. Pure numpy.
"""
import numpy as np


def beams_clear_of_robots(laser_pose, angles, ranges, robots_xy, radius):
    """Boolean mask of the beams to merge: False where the beam ends within ``radius`` (m) of one
    of ``robots_xy`` ([(x, y)] in the map frame). ``laser_pose`` (x, y, yaw) in the map frame,
    ``angles`` in the laser frame; NaN and infinite ranges (no return) are kept: the sensor model
    decides what they mean."""
    angles = np.asarray(angles, dtype=np.float64)
    ranges = np.asarray(ranges, dtype=np.float64)
    keep = np.ones(ranges.shape, dtype=bool)
    if not len(robots_xy):
        return keep
    x, y, yaw = laser_pose
    finite = np.isfinite(ranges)
    ex = x + np.where(finite, ranges, 0.0) * np.cos(yaw + angles)
    ey = y + np.where(finite, ranges, 0.0) * np.sin(yaw + angles)
    for rx, ry in robots_xy:
        keep &= ~(finite & ((ex - rx) ** 2 + (ey - ry) ** 2 <= radius * radius))
    return keep
