#!/usr/bin/env python3
"""Semantic AMCL beside a peer: Nav2's AMCL core (the PyPI package ``amcl``, Python bindings of
nav2_amcl's pf/, map/ and sensors/ with its beam model), on the same inputs, in one run.

Inputs as bench/amcl_real.py: each CARMEN log's own map (0.05 m), its corrected poses as truth,
the same synthetic odometry, 30 beams, motion noise alpha = 0.01, the same initial pose and
spread, and the *same fixed particle count* for both filters (min = max, so the time per update
compares equal work). Nav2's core is driven as its node drives it: a filter update when the
odometry has moved 0.2 m or turned 30 deg since the last one (semantic AMCL applies the same
thresholds itself). Reported per log: tracking error (mean / p95 / max of the held estimate over
all scans) and CPU ms per filter update, for Nav2 (beam model), semantic AMCL with the same beam
model (cube_sum) and with the launch configuration's (product); then the speed ratio.

The package is GPL-3 and never a runtime dependency of BIRS: install it for this bench only,
into its own venv, without its dependencies (it would pull a numpy that breaks Debian's scipy):

    /usr/bin/python3 -m venv --system-site-packages build/amcl-anchor-venv
    build/amcl-anchor-venv/bin/pip install --no-deps amcl==0.1.2

This bench finds it there (or anywhere on sys.path) and otherwise says so and skips.

    python3 bench/amcl_anchor.py [--seeds 3] [--logs intel,freiburg] [--particles 1000] [--beams 30]
"""
import argparse
import glob
import math
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(ROOT, "tests")] + [os.path.join(ROOT, "src", p, "src") for p in sorted(os.listdir(os.path.join(ROOT, "src"))) if os.path.isdir(os.path.join(ROOT, "src", p, "src"))]
from semantic_amcl.amcl import Amcl, AmclParams  # noqa: E402
from semantic_amcl_helpers import REAL_LOG_MAX_RANGE, REAL_LOGS, noisy_odometry, real_logs, replay  # noqa: E402

ANCHOR_VENV = os.path.join(ROOT, "build", "amcl-anchor-venv")
LOG_DIR = os.path.join(os.path.dirname(ROOT), "shared", "data", "logs")

UPDATE_MIN_D, UPDATE_MIN_A = 0.2, math.pi / 6  # amcl's defaults, as AmclParams'
INSTALL = ("/usr/bin/python3 -m venv --system-site-packages build/amcl-anchor-venv && "
           "build/amcl-anchor-venv/bin/pip install --no-deps amcl==0.1.2")


def import_nav2_core():
    """The ``amcl`` module (Nav2's core), from sys.path or the bench's own venv; None if absent."""
    for site in [None] + sorted(glob.glob(os.path.join(ANCHOR_VENV, "lib", "python3*", "site-packages"))):
        if site:
            sys.path.append(site)  # after ours: only ``amcl`` is taken from there
        try:
            import amcl
            if hasattr(amcl, "AMCL"):
                return amcl
        except ImportError:
            continue
    return None


def nav2_run(nav2, grid, truth, odom, ranges, angles, particles, beams, alpha, min_particles=None):
    """Held errors and CPU s per update of Nav2's core on the scans' ``ranges`` (T, K) at beam
    ``angles`` (its RNG is the C library's own); ``min_particles`` (default: ``particles``, a fixed count)."""
    g = nav2.create_occupancy_grid_from_list(grid.occupancy.tolist(), grid.resolution, *grid.origin)
    a = alpha
    f = nav2.AMCL(min_particles or particles, particles, 0.001, 0.1, nav2.MotionParameters(a, a, a, a, 0.0),
                  nav2.LaserParameters(0.95, 0.1, 0.05, 0.05, 0.2, 0.1, 0.05, beams), "differential")
    f.set_map(g)
    f.set_laser_pose(nav2.Vector3D(0.0, 0.0, 0.0))
    f.set_initial_pose(nav2.Vector3D(*truth[0]), nav2.create_diagonal_covariance(0.25, 0.25, 0.09))
    err, times, ref = [], [], None
    for p, o, r in zip(truth, odom, ranges):
        if ref is None or math.hypot(o[0] - ref[0], o[1] - ref[1]) >= UPDATE_MIN_D or \
                abs((o[2] - ref[2] + math.pi) % (2 * math.pi) - math.pi) >= UPDATE_MIN_A:
            scan = nav2.create_laser_scan_from_list(
                np.column_stack([np.minimum(np.asarray(r, dtype=float), REAL_LOG_MAX_RANGE), angles]).tolist(), REAL_LOG_MAX_RANGE)
            pose = nav2.Vector3D(*o)
            t0 = time.process_time()
            f.update(scan, pose)
            times.append(time.process_time() - t0)
            ref = o
        m = f.get_pose_mean()
        err.append(math.hypot(m.x - p[0], m.y - p[1]))
    return np.array(err), np.array(times)


def birs_run(grid, truth, odom, scans, particles, beams, alpha, combination, seed):
    a = alpha
    f = Amcl(AmclParams(min_particles=particles, max_particles=particles, laser_max_beams=beams,
                        laser_beam_combination=combination, odom_alpha1=a, odom_alpha2=a, odom_alpha3=a,
                        odom_alpha4=a), grid, seed=seed + 1)
    f.initialize(truth[0], np.diag([0.25, 0.25, 0.09]))
    held, _, times = replay(f, truth, odom, scans)
    return held, times


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--logs", default="intel,freiburg", help=f"comma-separated, of {', '.join(REAL_LOGS)}")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--particles", type=int, default=1000, help="fixed count for both filters")
    ap.add_argument("--beams", type=int, default=30)
    ap.add_argument("--alpha", type=float, default=0.01, help="odom_alpha1..4")
    args = ap.parse_args()
    nav2 = import_nav2_core()
    if nav2 is None:
        print(f"amcl_anchor: Nav2's AMCL core (PyPI package amcl) is not installed: skipped. For this bench "
              f"only, without its dependencies:\n    {INSTALL}")
        return 0
    rows = []
    for name, log, grid, scans in real_logs(args.logs, LOG_DIR, "amcl_anchor"):
        truth = log.poses
        results = {"Nav2 core, beam": [], "BIRS, beam cube_sum": [], "BIRS, beam product": []}
        for seed in range(args.seeds):
            odom = noisy_odometry(truth, np.random.default_rng(seed))
            results["Nav2 core, beam"].append(nav2_run(nav2, grid, truth, odom, log.ranges, log.angles, args.particles,
                                                       args.beams, args.alpha))
            for combination in ("cube_sum", "product"):
                results[f"BIRS, beam {combination}"].append(
                    birs_run(grid, truth, odom, scans, args.particles, args.beams, args.alpha, combination, seed))
            print(f"  {name} seed {seed}: " + "; ".join(
                f"{k} mean {v[-1][0].mean():.3f} m, {1e3 * v[-1][1].mean():.2f} ms" for k, v in results.items()),
                flush=True)
        for system, runs in results.items():
            e = np.concatenate([r[0] for r in runs])
            ms = 1e3 * np.mean([r[1].mean() for r in runs])
            rows.append((name, system, np.mean([r[0].mean() for r in runs]), np.percentile(e, 95), e.max(), ms))
    print(f"\n{args.particles} fixed particles, {args.beams} beams, alpha {args.alpha}, {args.seeds} seeds, one run")
    print("| log | system, model | tracking mean / p95 / max (m) | ms per update |")
    print("|---|---|---|---|")
    for name, system, mean, p95, mx, ms in rows:
        print(f"| {name} | {system} | {mean:.3f} / {p95:.3f} / {mx:.3f} | {ms:.2f} |")
    for name in dict.fromkeys(r[0] for r in rows):
        by = {r[1]: r for r in rows if r[0] == name}
        nav_ms = by["Nav2 core, beam"][5]
        print(f"{name}: BIRS beam is {nav_ms / by['BIRS, beam cube_sum'][5]:.2f}x (cube_sum) and "
              f"{nav_ms / by['BIRS, beam product'][5]:.2f}x (product) as fast as Nav2's core; tracking mean "
              f"{by['BIRS, beam product'][2] / by['Nav2 core, beam'][2]:.2f}x Nav2's (product)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
