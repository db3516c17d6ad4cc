#!/usr/bin/env python3
"""Semantic vs class-blind AMCL along the glass curtain wall of the sample building.

The robot drives corridor N (x 4..56, y 26..30) east and back, weaving a little. Its scans are
made by the exact reference ray caster with glass *transparent* (the truth: a lidar sees
through glass; beyond the curtain wall there is nothing to hit), its odometry drifts (5 % of the
distance, 2 % of the rotation). The same scans and odometry feed two filters that differ only
in the map their beam model casts in: the semantic one knows the lidar sees through glass, the
class-blind one (ROS amcl's view) expects returns from the glass.

    python3 bench/amcl_glass.py [--building sample|synthetic] [--particles 2000] [--min-particles 500] [--beams 60] [--laps 1]
                                [--seed 0] [--combination both|cube_sum|product] [--plot out.png]

Prints both filters' position / heading error statistics, their ratio, and the time per update,
for each beam combination (cube_sum: ROS amcl; product: the paper). Beyond this curtain wall there
is nothing to hit, so where the semantic model expects no return the class-blind one expects the
glass: the lidar's max readings then fit no particle of the class-blind filter, which simply
loses those beams. With ``--building synthetic`` there is a wall 2 m beyond the glass that the
lidar does see: the class-blind model then expects the glass where the lidar measures that wall.

Read the ratio with the particle count in mind: KLD sizes the cloud by how spread it is, and
the sharper semantic likelihood lets it shrink further (to --min-particles), so with few
particles the semantic filter can come out *less* accurate than the more uncertain class-blind
one (measured, product, synthetic building: 0.032 vs 0.017 m at min 100; with a fixed 2 000
particles, --min-particles 2000, semantic 0.013 vs class-blind 0.015 m).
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
from semantic_amcl.amcl import Amcl, AmclParams  # noqa: E402
from semantic_amcl.map import ReferenceCaster, SensorMap  # noqa: E402
from semantic_amcl.sensors import Scan  # noqa: E402
from semantic_amcl_helpers import noisy_odometry, polyline_poses, simulate_scan, synthetic_building  # noqa: E402


def corridor_drive(laps, building="sample"):
    if building == "sample":  # corridor N, y 26..30, curtain wall at y = 30
        east = [(6.0, 28.0), (15.0, 27.2), (25.0, 28.8), (35.0, 27.3), (45.0, 28.6), (53.0, 28.0)]
    else:  # the tests' synthetic building: corridor y 10.2..12.8, curtain wall at y = 13, garden wall at 15
        east = [(2.0, 11.5), (6.0, 11.0), (10.0, 12.0), (14.0, 11.1), (18.0, 11.9), (22.0, 11.5)]
    path = east + east[::-1][1:]
    return polyline_poses(path * laps, step=0.1)


def run(amcl, truth, odom, scans):
    err, yaw_err, times = [], [], []
    for p, o, s in zip(truth, odom, scans):
        t0 = time.process_time()
        r = amcl.update(o, s)
        if r.updated:
            times.append(time.process_time() - t0)
            m = r.estimate.mean
            err.append(math.hypot(m[0] - p[0], m[1] - p[1]))
            yaw_err.append(abs((m[2] - p[2] + math.pi) % (2 * math.pi) - math.pi))
    return np.array(err), np.array(yaw_err), np.array(times)


def stats(name, err, yaw_err, times):
    print(f"  {name:12s} position error mean {err.mean():.3f}  median {np.median(err):.3f}  p95 {np.percentile(err, 95):.3f}"
          f"  max {err.max():.3f} m | heading mean {np.degrees(yaw_err.mean()):.2f} deg | "
          f"{times.mean() * 1e3:.0f} ms per update ({len(err)} updates)")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=int, default=2000)
    ap.add_argument("--beams", type=int, default=60)
    ap.add_argument("--min-particles", type=int, default=500,
                    help="KLD lower bound (launch config: 500; = --particles: a fixed count)")
    ap.add_argument("--laps", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--alpha", type=float, default=0.02, help="odom_alpha1..4 of both filters (launch config: 0.02)")
    ap.add_argument("--combination", default="both", choices=("cube_sum", "product", "both"))
    ap.add_argument("--building", default="sample", choices=("sample", "synthetic"),
                    help="sample: the BIM sample building (nothing beyond the glass); synthetic: the tests' "
                         "24 x 16 m building with a garden wall 2 m beyond its curtain wall")
    ap.add_argument("--plot", default="", help="write a PNG of both error curves")
    args = ap.parse_args()

    t0 = time.perf_counter()
    if args.building == "sample":
        grid = rasterize(bim.read(os.path.join(ROOT, "src/birs_planner/data/sample_floor.ifc")), resolution=0.05)
    else:
        grid = synthetic_building()
    print(f"{args.building} building: {grid.width} x {grid.height} cells at {grid.resolution} m ({time.perf_counter() - t0:.1f} s)")
    rng = np.random.default_rng(args.seed)
    truth = corridor_drive(args.laps, args.building)
    odom = noisy_odometry(truth, rng)
    angles = np.linspace(-math.pi, math.pi, 360, endpoint=False)
    real_lidar = ReferenceCaster(SensorMap.from_grid(grid, ("glass",)))
    t0 = time.perf_counter()
    scans = [Scan.from_ranges(simulate_scan(real_lidar, p, angles, 30.0, rng, laser=(0.12, 0.0)), angles, 0.1, 30.0,
                              laser_pose=(0.12, 0.0, 0.0)) for p in truth]
    print(f"{len(truth)} poses along the glass corridor ({len(truth) * 0.1:.0f} m), 360-beam scans through glass "
          f"({time.perf_counter() - t0:.1f} s with the reference caster)")
    a = args.alpha
    combinations = ("cube_sum", "product") if args.combination == "both" else (args.combination,)
    results = {}
    for combination in combinations:
        params = AmclParams(min_particles=args.min_particles, max_particles=args.particles, laser_max_beams=args.beams, laser_beam_combination=combination,
                            odom_alpha1=a, odom_alpha2=a, odom_alpha3=a, odom_alpha4=a)
        print(f"AMCL, {args.particles} particles max, {args.beams} beams, {combination}, odom alphas {a}:")
        for name, class_aware in (("semantic", True), ("class-blind", False)):
            amcl = Amcl(params, seed=args.seed)
            amcl.set_map(grid, class_aware=class_aware)
            amcl.initialize(truth[0], np.diag([0.01, 0.01, 0.003]))
            results[combination, name] = r = run(amcl, truth, odom, scans)
            stats(name, *r)
        sem, blind = results[combination, "semantic"][0], results[combination, "class-blind"][0]
        lost = np.flatnonzero(blind > 1.0)
        print(f"  ratio class-blind / semantic: mean error {blind.mean() / sem.mean():.2f}x, "
              f"p95 {np.percentile(blind, 95) / np.percentile(sem, 95):.2f}x, max {blind.max() / sem.max():.2f}x"
              + (f"; class-blind lost (> 1 m) from update {lost[0]}" if lost.size else ""))
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(9, 3.5))
        for (combination, name), r in results.items():
            ax.plot(r[0], label=f"{name} ({combination})")
        ax.set_yscale("log")
        ax.set_xlabel("filter update")
        ax.set_ylabel("position error (m)")
        ax.set_title("AMCL along the glass corridor N of the sample building")
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"plot: {args.plot}")


if __name__ == "__main__":
    main()
