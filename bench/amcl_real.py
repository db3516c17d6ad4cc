#!/usr/bin/env python3
"""AMCL on the real Intel Research Lab laser log: error statistics and time per update.

The map is built from the log itself (bim_map_merge: CARMEN reader + log-odds mapper, 0.05 m);
the log's corrected poses are the ground truth; the odometry is synthetic (the true increments
with 5 % / 1.5 % / 2 % noise, accumulated: tests/semantic_amcl_helpers.noisy_odometry).
Two runs per beam combination: tracking from the first pose with a 0.5 m / 0.3 rad spread over
the whole log, and global localisation (particles over the whole map) on its first 150 scans.

    python3 bench/amcl_real.py [--particles 1000] [--beams 30] [--alpha 0.01] [--log PATH]
"""
import argparse
import math
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(ROOT, "tests")] + [os.path.join(ROOT, "src", p, "src") for p in sorted(os.listdir(os.path.join(ROOT, "src"))) if os.path.isdir(os.path.join(ROOT, "src", p, "src"))]
from bim_map_merge import carmen, mapping  # noqa: E402
from semantic_amcl.amcl import Amcl, AmclParams  # noqa: E402
from semantic_amcl.sensors import Scan  # noqa: E402
from semantic_amcl_helpers import noisy_odometry  # noqa: E402

DEFAULT_LOG = os.path.join(os.path.dirname(ROOT), "shared", "data", "logs", "intel-corrected.log.gz")


def run(amcl, truth, odom, scans):
    err, times, counts = [], [], []
    for p, o, s in zip(truth, odom, scans):
        t0 = time.process_time()
        r = amcl.update(o, s)
        if r.updated:
            times.append(time.process_time() - t0)
            counts.append(r.n_particles)
        m = amcl.estimate.mean
        err.append(math.hypot(m[0] - p[0], m[1] - p[1]))
    return np.array(err), np.array(times), np.array(counts)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--log", default=DEFAULT_LOG)
    ap.add_argument("--particles", type=int, default=1000)
    ap.add_argument("--global-particles", type=int, default=5000)
    ap.add_argument("--beams", type=int, default=30)
    ap.add_argument("--alpha", type=float, default=0.01, help="odom_alpha1..4")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    t0 = time.perf_counter()
    log = carmen.read(args.log)
    grid = mapping.map_from_log(log, resolution=0.05).to_gridmap()
    print(f"{log.summary()}\nmap from the log: {grid.width} x {grid.height} cells at 0.05 m ({time.perf_counter() - t0:.1f} s)")
    truth = log.poses
    odom = noisy_odometry(truth, np.random.default_rng(args.seed))
    drift = np.hypot(*(odom[:, :2] - truth[:, :2]).T)
    print(f"synthetic odometry: drifts {drift.max():.1f} m from the truth over {np.hypot(*np.diff(truth[:, :2], axis=0).T).sum():.0f} m")
    scans = [Scan.from_ranges(r, log.angles, 0.0, 40.0) for r in log.ranges]
    a = args.alpha
    for combination in ("cube_sum", "product"):
        for label, n, init in (("tracking", args.particles, "pose"), ("global", args.global_particles, "global")):
            params = AmclParams(max_particles=n, laser_max_beams=args.beams, laser_beam_combination=combination,
                                odom_alpha1=a, odom_alpha2=a, odom_alpha3=a, odom_alpha4=a)
            amcl = Amcl(params, grid, seed=args.seed + 1)
            if init == "pose":
                amcl.initialize(truth[0], np.diag([0.25, 0.25, 0.09]))
                e, t, c = run(amcl, truth, odom, scans)
                print(f"{combination:8s} {label:8s} {len(e)} scans: position error mean {e.mean():.3f} median {np.median(e):.3f} "
                      f"p95 {np.percentile(e, 95):.3f} max {e.max():.3f} m | {t.mean() * 1e3:.1f} ms per update, "
                      f"{np.median(c):.0f} particles (median)")
            else:
                amcl.global_localization()
                e, t, c = run(amcl, truth[:150], odom[:150], scans[:150])
                bad = np.flatnonzero(e >= 0.5)
                settled = int(bad[-1]) + 1 if bad.size else 0  # from here on always within 0.5 m
                verdict = f"converged: within 0.5 m from scan {settled} on" if settled < len(e) else "NOT converged"
                print(f"{combination:8s} {label:8s} from {n} particles over the whole map, {len(e)} scans: {verdict}; "
                      f"last 50 scans mean {e[-50:].mean():.3f} m | {t.mean() * 1e3:.1f} ms per update")


if __name__ == "__main__":
    main()
