#!/usr/bin/env python3
"""How fast does bim_map_merge integrate a laser scan? (core only, no ROS)

One 720-beam scan (360 deg, range_max 30 m, ray-cast in a floor of 5 x 5 m offices with a
door in every wall, 1 cm noise) merged into a 2 000 x 2 000 map (100 x 100 m at 0.05 m),
scan after scan from poses along a walk through the offices, by the vectorised update and by
the plain per-beam Python loop (Amanatides-Woo per beam; the reference of the unit tests, which
check both give identical cells). Prints scans per CPU second of each and the ratio; the target
for the vectorised path is >= 100 scans/s. A second line does the worst case: open space,
every beam 30 m long.

    tools/with_ros.sh python3 bench/merge.py [--scans 200] [--loop-scans 5]
"""
import argparse
import math
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
for src in sorted((ROOT / "src").glob("*/src")):
    sys.path.insert(0, str(src))

from birs_planner.gridmap import GridMap  # noqa: E402
from bim_map_merge import synthetic  # noqa: E402
from bim_map_merge.merged_map import MergedMap  # noqa: E402

BEAMS, RANGE_MAX = 720, 30.0


def rate(merged, scans, method):
    """Scans per CPU second of ``merged.integrate_scan`` over (pose, ranges) pairs (CPU time of
    this process, so other jobs on a shared machine disturb it less); cells updated per scan."""
    angles = np.linspace(-math.pi, math.pi, BEAMS, endpoint=False)
    cells = 0
    started = time.process_time()
    for pose, ranges in scans:
        h, m = merged.integrate_scan(pose, angles, ranges, RANGE_MAX, method=method)
        cells += h + m
    return len(scans) / (time.process_time() - started), cells / len(scans)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scans", type=int, default=200, help="scans for the vectorised path (default 200)")
    p.add_argument("--loop-scans", type=int, default=5, help="scans for the per-beam loop (default 5)")
    args = p.parse_args()

    world = synthetic.offices(size=100.0)
    assert world.occupancy.shape == (2000, 2000)
    rng = np.random.default_rng(0)
    angles = np.linspace(-math.pi, math.pi, BEAMS, endpoint=False)
    # a walk down the middle of a row of offices and through their doors
    poses = [(2.5 + 0.25 * i, 47.5 + 0.8 * math.sin(0.3 * i), 0.05 * i) for i in range(args.scans)]
    scans = [(pose, synthetic.scan(world, pose, angles, RANGE_MAX, 0.01, rng)) for pose in poses]
    mean_range = float(np.mean(np.minimum(np.stack([r for _, r in scans]), RANGE_MAX)))

    fast, fast_cells = rate(MergedMap(world), scans, "fast")
    loop, _ = rate(MergedMap(world), scans[:args.loop_scans], "loop")
    print(f"offices: one {BEAMS}-beam scan (mean range {mean_range:.1f} m, {fast_cells:.0f} cells updated) "
          f"into a 2000 x 2000 map:")
    print(f"  vectorised {fast:7.1f} scans/s   per-beam loop {loop:6.2f} scans/s   ratio {fast / loop:5.0f}x"
          f"   (target >= 100 scans/s: {'ok' if fast >= 100 else 'MISSED'})")

    open_space = GridMap(np.zeros((2000, 2000), dtype=np.int8), 0.05, (0.0, 0.0))
    far = [((50.0, 50.0, 0.01 * i), np.full(BEAMS, RANGE_MAX - 0.5)) for i in range(max(args.scans // 4, 1))]
    fast_o, cells_o = rate(MergedMap(open_space), far, "fast")
    loop_o, _ = rate(MergedMap(open_space), far[:max(args.loop_scans // 2, 1)], "loop")
    print(f"open space, every beam 29.5 m ({cells_o:.0f} cells updated): vectorised {fast_o:6.1f} scans/s, "
          f"loop {loop_o:5.2f} scans/s, ratio {fast_o / loop_o:4.0f}x")


if __name__ == "__main__":
    main()
