#!/usr/bin/env python3
"""How fast does bim_map_merge integrate a laser scan? (core only, no ROS)

One 720-beam scan (360 deg, range_max 30 m, ray-cast in a floor of 5 x 5 m offices with a
door in every wall, 1 cm noise) merged into a 2 000 x 2 000 map (100 x 100 m at 0.05 m),
scan after scan from poses along a walk through the offices, by the native update (the C
kernel, the default), the vectorised numpy update and the plain per-beam Python loop
(Amanatides-Woo per beam; the reference of the unit tests, which check all three give identical
cells). Prints scans per CPU second of each, side by side, and their ratios; the target for the
vectorised path is >= 100 scans/s. A second line does the worst case: open space, every beam
30 m long.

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

from birs_planner.grid.gridmap import GridMap  # noqa: E402
from bim_map_merge import synthetic  # noqa: E402
from bim_map_merge.merged_map import MergedMap  # noqa: E402

BEAMS, RANGE_MAX = 720, 30.0


def rate(merged, scans, method, update=True):
    """Scans per CPU second of ``merged.integrate_scan`` (``update=False``: of ``merged.scan_cells``
    alone, finding the cells without updating them) over (pose, ranges) pairs (CPU time of this
    process, so other jobs on a shared machine disturb it less); cells updated per scan."""
    angles = np.linspace(-math.pi, math.pi, BEAMS, endpoint=False)
    cells = 0
    started = time.process_time()
    for pose, ranges in scans:
        if update:
            h, m = merged.integrate_scan(pose, angles, ranges, RANGE_MAX, method=method)
        else:
            h, m = (a.size for a in merged.scan_cells(pose, angles, ranges, RANGE_MAX, method=method))
        cells += h + m
    return len(scans) / (time.process_time() - started), cells / len(scans)


def compare(world, scans, loop_scans):
    """Two lines: scans per CPU second of the three methods side by side, whole update and
    cells alone; returns the whole update's rates (native, vectorised, loop) and cells per scan."""
    native, cells = rate(MergedMap(world), scans, "native")
    fast, _ = rate(MergedMap(world), scans, "fast")
    loop, _ = rate(MergedMap(world), scans[:loop_scans], "loop")
    native_c, _ = rate(MergedMap(world), scans, "native", update=False)
    fast_c, _ = rate(MergedMap(world), scans, "fast", update=False)
    print(f"  integrate_scan: native {native:7.1f}   vectorised {fast:7.1f}   per-beam loop {loop:6.2f}   "
          f"native/vectorised {native / fast:4.1f}x   vectorised/loop {fast / loop:4.0f}x")
    print(f"  scan_cells:     native {native_c:7.1f}   vectorised {fast_c:7.1f}   "
          f"native/vectorised {native_c / fast_c:4.1f}x   (the cells only; the rest is MergedMap.apply)")
    return (native, fast, loop), cells


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scans", type=int, default=200, help="scans for the native and vectorised paths (default 200)")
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
    print(f"offices: one {BEAMS}-beam scan (mean range {mean_range:.1f} m) into a 2000 x 2000 map, "
          f"scans per CPU second:")
    (_, fast, _), cells = compare(world, scans, args.loop_scans)
    print(f"  {cells:.0f} cells updated per scan; vectorised target >= 100 scans/s: "
          f"{'ok' if fast >= 100 else 'MISSED'}")

    open_space = GridMap(np.zeros((2000, 2000), dtype=np.int8), 0.05, (0.0, 0.0))
    far = [((50.0, 50.0, 0.01 * i), np.full(BEAMS, RANGE_MAX - 0.5)) for i in range(max(args.scans // 4, 1))]
    print("open space, every beam 29.5 m, scans per CPU second:")
    _, cells = compare(open_space, far, max(args.loop_scans // 2, 1))
    print(f"  {cells:.0f} cells updated per scan")


if __name__ == "__main__":
    main()
