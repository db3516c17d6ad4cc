#!/usr/bin/env python3
"""Class-aware ray casting: rays per second of the reference, fast and class-blind casters.

On the same random poses in free space (2 000 particles x 60 beams over 360 deg, 30 m max range):

* reference  -- exact Amanatides-Woo traversal, one ray at a time in Python (semantic_amcl.map.ReferenceCaster);
* fast       -- the same traversal in C with safe jumps (NativeCaster, AMCL's default);
* march      -- the same traversal for all rays at once in pure numpy, row steps + safe jumps (MarchCaster);
* blind      -- the fast caster on the class-blind map (every occupied cell blocks: ROS amcl's view).

Times are best-of CPU times (time.process_time). Also: the fast caster's table build time and size, its agreement with the reference, how often
ROS amcl's Bresenham slips through the Willow map's one-pixel walls, and the time of a whole
AMCL update (motion + beam model + resampling) with 2 000 particles x 60 beams.

    python3 bench/raycast.py [--particles 2000] [--beams 60] [--ref-rays 3000] [--repeat 5] [--ref-repeat 3]

For scale (brief): a naive Python per-ray loop ~1.1e5 rays/s; C++ range_libc single thread:
Bresenham 4.2e6, ray marching 6.5e6, CDDT 1.1e7, giant lookup table 1.2e8 rays/s.
"""
import argparse
import math
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(ROOT, "tests")] + [os.path.join(ROOT, "src", p, "src") for p in sorted(os.listdir(os.path.join(ROOT, "src"))) if os.path.isdir(os.path.join(ROOT, "src", p, "src"))]
from birs_planner import bim  # noqa: E402
from birs_planner.grid.rasterize import rasterize  # noqa: E402
from birs_planner.grid.gridmap import load_map_yaml  # noqa: E402
from semantic_amcl.amcl import Amcl, AmclParams  # noqa: E402
from semantic_amcl.map import MarchCaster, NativeCaster, ReferenceCaster, SensorMap  # noqa: E402
from semantic_amcl.sensors import Scan  # noqa: E402
from semantic_amcl_helpers import bresenham_ranges, random_free_poses, simulate_scan  # noqa: E402

SHARED = os.path.join(os.path.dirname(ROOT), "shared", "data", "maps")


def best_of(fn, repeat):
    """Best CPU time (process_time: less sensitive to other processes on a shared machine) and result."""
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out


def bench_map(name, grid, args, rng):
    smap = SensorMap.from_grid(grid, ("glass",))
    blind_map = SensorMap.class_blind(grid)
    t0 = time.process_time()
    fast = NativeCaster(smap)
    build = time.process_time() - t0
    march = MarchCaster(smap)
    blind = NativeCaster(blind_map)
    ref = ReferenceCaster(smap)
    poses = random_free_poses(grid, args.particles, rng)
    x = np.repeat(poses[:, 0:1], args.beams, axis=1)
    y = np.repeat(poses[:, 1:2], args.beams, axis=1)
    a = poses[:, 2:3] + np.linspace(-math.pi, math.pi, args.beams, endpoint=False)[None, :]
    n = x.size
    t_fast, r_fast = best_of(lambda: fast.cast(x, y, a, 30.0), args.repeat)
    t_blind, _ = best_of(lambda: blind.cast(x, y, a, 30.0), args.repeat)
    t_march, r_march = best_of(lambda: march.cast(x, y, a, 30.0), args.repeat)
    sub = np.linspace(0, n - 1, min(args.ref_rays, n)).astype(np.int64)  # spread over every particle
    m = sub.size
    t_ref, r_ref = best_of(lambda: ref.cast(x.ravel()[sub], y.ravel()[sub], a.ravel()[sub], 30.0), args.ref_repeat)
    d = np.abs(r_ref - r_fast.ravel()[sub])
    d_march = np.abs(r_ref - r_march.ravel()[sub])
    ref_rate, fast_rate, blind_rate, march_rate = m / t_ref, n / t_fast, n / t_blind, n / t_march
    print(f"{name}: {grid.width} x {grid.height} cells at {grid.resolution:g} m; fast tables {build * 1e3:.0f} ms, "
          f"{(fast.table.nbytes + fast.blocking.nbytes) / 1e6:.1f} MB")
    print(f"  reference  {ref_rate:10.3g} rays/s  ({m} of the same rays)")
    print(f"  fast       {fast_rate:10.3g} rays/s  ({n} rays in {t_fast * 1e3:.1f} ms, {fast.last_fallbacks} "
          f"fallbacks)  = {fast_rate / ref_rate:.0f}x reference")
    print(f"  march      {march_rate:10.3g} rays/s  ({n} rays in {t_march * 1e3:.1f} ms, {march.last_iterations} "
          f"passes)  = {march_rate / ref_rate:.0f}x reference")
    print(f"  blind      {blind_rate:10.3g} rays/s  = {blind_rate / ref_rate:.0f}x reference, {blind_rate / fast_rate:.2f}x fast")
    print(f"  vs reference: fast {np.mean(d <= grid.resolution) * 100:.2f} % within one cell (max |diff| {d.max():.1e} m), "
          f"march {np.mean(d_march <= grid.resolution) * 100:.2f} % ({d_march.max():.1e} m)")
    return ref_rate, fast_rate


def bresenham_leaks(grid, rng, n=1500):
    smap = SensorMap.from_grid(grid)
    poses = random_free_poses(grid, n, rng)
    exact = ReferenceCaster(smap).cast(poses[:, 0], poses[:, 1], poses[:, 2], 30.0)
    bres = np.array([bresenham_ranges(smap, p[0], p[1], [p[2]], 30.0)[0] for p in poses])
    return np.mean(bres > exact + 1.0), np.mean(np.abs(bres - exact) > grid.resolution)


def amcl_update_time(grid, args, rng):
    """ms per update of a 2000-particle cloud (KLD off: min = max) spread 1 m around the truth."""
    truth = np.array([20.0, 28.0, 0.1])
    angles = np.linspace(-math.pi, math.pi, 720, endpoint=False)
    lidar = NativeCaster(SensorMap.from_grid(grid, ("glass",)))
    params = AmclParams(min_particles=args.particles, max_particles=args.particles, laser_max_beams=args.beams)
    out = {}
    for label, cov in (("tracking (0.1 m cloud)", np.diag([0.01, 0.01, 0.003])), ("spread (1 m cloud)", np.diag([1.0, 1.0, 0.3]))):
        amcl = Amcl(params, grid, seed=0)
        amcl.initialize(truth, cov)
        times = []
        for k in range(args.repeat + 1):
            pose = truth + [0.25 * k, 0.0, 0.0]
            scan = Scan.from_ranges(simulate_scan(lidar, pose, angles, 30.0, rng), angles, 0.1, 30.0)
            t0 = time.process_time()
            amcl.update(pose, scan)
            times.append(time.process_time() - t0)
        out[label] = min(times[1:]) * 1e3
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=int, default=2000)
    ap.add_argument("--beams", type=int, default=60)
    ap.add_argument("--ref-rays", type=int, default=3000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--ref-repeat", type=int, default=3, help="best-of count for the (slow) reference")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    sample = rasterize(bim.read(os.path.join(ROOT, "src/birs_planner/data/sample_floor.ifc")), resolution=0.05)
    maps = [("sample building", sample)]
    for f in ("willow-full.yaml", "map.yaml"):
        if os.path.exists(os.path.join(SHARED, f)):
            maps.append((f, load_map_yaml(os.path.join(SHARED, f))))
    rates = {name: bench_map(name, grid, args, rng) for name, grid in maps}
    if len(maps) > 1:
        leak, differ = bresenham_leaks(maps[1][1], rng)
        print(f"willow-full: ROS amcl's Bresenham passes > 1 m beyond the exact hit on {leak * 100:.1f} % of beams "
              f"(differs by more than a cell on {differ * 100:.1f} %)")
    upd = amcl_update_time(sample, args, rng)
    for label, ms in upd.items():
        print(f"AMCL update, {args.particles} particles x {args.beams} beams, sample building, {label}: {ms:.1f} ms"
              f" (target < 50 ms)")
    worst = min(f / r for r, f in rates.values())
    print(f"fast / reference, worst map: {worst:.0f}x (target >= 50x)")


if __name__ == "__main__":
    main()
