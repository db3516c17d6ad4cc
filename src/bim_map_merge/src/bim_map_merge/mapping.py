"""Occupancy mapping from a log with known poses: the merge core with an unknown prior.

    log = carmen.read("intel-corrected.log.gz")
    merged = map_from_log(log, resolution=0.05)
    gridmap.save_map(merged.to_gridmap(), "out/maps/intel", with_classes=False)

The map covers the laser poses and the end points of every return below the usable range,
plus ``margin``; no-return beams clear up to ``max_clear_range`` and are clipped at the map's edge.
"""
import math

import numpy as np

from birs_planner.grid.gridmap import GridMap

from .inverse_sensor_model import SensorModelParams
from .log_odds import LogOddsParams
from .merged_map import MergedMap

#: Usable range for old SICK logs (m): returns beyond are treated as no-returns. The LMS 200 is
#: specified to 80 m but at 1 deg spacing beams 40 m out are 0.7 m apart; 40 m keeps the whole of
#: both Radish buildings (Intel 30 x 30 m, Freiburg 079 40 x 15 m) in reach.
DEFAULT_MAX_RANGE = 40.0

#: Output thresholds for maps built from nothing: with an unknown prior (p = 0.5) a cell is
#: written occupied when its net evidence is at least one hit (p >= 0.6; one hit gives 0.7,
#: a hit and a miss 0.61) and free with net evidence of at least one miss (p <= 0.45; one miss
#: gives 0.4). The classification then follows the sign of the evidence, so replaying the same
#: log (which roughly doubles every cell's log-odds) leaves the map as it is.
MAPPING_LOG_ODDS = LogOddsParams(occupied_threshold=0.6, free_threshold=0.45)


def map_bounds(poses, angles, ranges, usable_range, margin):
    """(xmin, ymin, xmax, ymax) of the poses and of the end points of returns below ``usable_range``."""
    poses = np.asarray(poses, dtype=np.float64)
    r = np.asarray(ranges, dtype=np.float64)
    ok = np.isfinite(r) & (r < usable_range) & (r > 0)
    a = poses[:, 2:3] + np.asarray(angles)[None, :]
    ex = np.where(ok, poses[:, 0:1] + r * np.cos(a), np.nan)
    ey = np.where(ok, poses[:, 1:2] + r * np.sin(a), np.nan)
    xs = np.concatenate([poses[:, 0], ex[ok]])
    ys = np.concatenate([poses[:, 1], ey[ok]])
    return (float(xs.min()) - margin, float(ys.min()) - margin, float(xs.max()) + margin, float(ys.max()) + margin)


def empty_grid(bounds, resolution):
    """An all-unknown GridMap covering ``bounds`` (origin snapped to the resolution)."""
    xmin, ymin, xmax, ymax = bounds
    ox = math.floor(xmin / resolution) * resolution
    oy = math.floor(ymin / resolution) * resolution
    W = int(math.ceil((xmax - ox) / resolution))
    H = int(math.ceil((ymax - oy) / resolution))
    if W * H > 60_000_000:
        raise ValueError(f"map of {W} x {H} cells at {resolution} m is too large; use a coarser --resolution")
    return GridMap(np.full((H, W), -1, dtype=np.int8), resolution, (ox, oy))


def map_from_log(log, resolution=0.05, max_range=DEFAULT_MAX_RANGE, max_clear_range=None, margin=1.0,
                 log_odds_params=MAPPING_LOG_ODDS, passes=1, progress=None, merged=None, no_return_clears=False):
    """Build a :class:`MergedMap` from a :class:`~bim_map_merge.carmen.CarmenLog` (or anything with
    ``poses``, ``ranges``, ``angles`` and ``no_return_range``). Readings at or above
    ``no_return_range`` are ignored unless ``no_return_clears`` (see SensorModelParams); returns
    between ``max_range`` and it clear up to ``max_clear_range``. ``passes`` > 1 replays the log
    again into the same map; pass ``merged`` to continue an existing map."""
    if not (resolution > 0 and math.isfinite(resolution)):
        raise ValueError(f"resolution must be > 0, got {resolution}")
    if not (max_range > 0 and math.isfinite(max_range)):
        raise ValueError(f"max range must be > 0, got {max_range}")
    usable = min(float(max_range), float(log.no_return_range))
    if merged is None:
        bounds = map_bounds(log.poses, log.angles, log.ranges, usable, margin)
        sensor = SensorModelParams(max_range=usable, max_clear_range=max_clear_range,
                                   no_return_clears=no_return_clears, transparent_classes=())
        merged = MergedMap(empty_grid(bounds, resolution), log_odds_params, sensor)
    n = len(log.poses)
    for p in range(passes):
        for i in range(n):
            merged.integrate_scan(log.poses[i], log.angles, log.ranges[i], log.no_return_range)
            if progress is not None and (i + 1) % 500 == 0:
                progress(f"pass {p + 1}: {i + 1}/{n} scans")
    return merged
