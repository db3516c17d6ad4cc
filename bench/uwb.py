#!/usr/bin/env python3
"""UWB beacon localisation: linear least squares alone vs + TRF vs + robust TRF.

200 seeded runs of the paper's four anchors (70 positions each) under two error models:
the paper-like Pozyx model of ``uwb_equipment.simulation`` and ranges-only errors with 10 %
non-line-of-sight ranges on every anchor (no robot position error, so the solvers' own
differences are not hidden by the robot's localisation bias). Every method solves the same
ranges. Prints error statistics and solve time per beacon, measured in this one run.

    tools/with_ros.sh python3 bench/uwb.py [--runs 200] [--seed 0]
"""
import argparse
import time

import numpy as np

from uwb_equipment.simulation import PAPER_ANCHORS, PozyxNoise, simulated_survey
from uwb_equipment.trilateration import linear_estimate, locate_beacon

METHODS = {
    "linear only": lambda p, r, z: linear_estimate(p, r, z),
    "TRF": lambda p, r, z: locate_beacon(p, r, z, "linear"),
    "TRF soft_l1": lambda p, r, z: locate_beacon(p, r, z, "soft_l1", f_scale=0.3),
    "TRF huber": lambda p, r, z: locate_beacon(p, r, z, "huber", f_scale=0.3),
}
SCENARIOS = {
    "paper error model": PozyxNoise(),
    "ranges only, 10 % NLOS on every anchor": PozyxNoise(nlos_fraction=0.10, occluded_nlos_fraction=0.10,
                                                        robot_offset_sigma=0.0, robot_jitter_sigma=0.0),
}


def bench(noise, runs, seed):
    errors = {name: [] for name in METHODS}
    seconds = {name: 0.0 for name in METHODS}
    for k in range(runs):
        rng = np.random.default_rng([seed, k])
        for anchor_id, xyz in PAPER_ANCHORS.items():
            tags, ranges = simulated_survey(anchor_id, xyz, noise, rng)
            for name, solve in METHODS.items():
                t0 = time.perf_counter()
                xy = solve(tags, ranges, xyz[2])
                seconds[name] += time.perf_counter() - t0
                errors[name].append(xy - np.asarray(xyz[:2]))
    return {name: np.asarray(e) for name, e in errors.items()}, seconds


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    for title, noise in SCENARIOS.items():
        errors, seconds = bench(noise, args.runs, args.seed)
        n = args.runs * len(PAPER_ANCHORS)
        print(f"\n{title}: {args.runs} runs x {len(PAPER_ANCHORS)} anchors\n  {noise.describe()}")
        print(f"  {'method':12s} | {'dist mean':>9s} {'median':>7s} {'p95':>6s} {'max':>6s} | {'|dx|':>6s} "
              f"{'|dy|':>6s} | {'ms/beacon':>9s} {'x linear':>8s}")
        base = seconds["linear only"] / n
        for name, e in errors.items():
            d = np.hypot(e[:, 0], e[:, 1])
            per = seconds[name] / n
            print(f"  {name:12s} | {d.mean():9.3f} {np.median(d):7.3f} {np.percentile(d, 95):6.3f} {d.max():6.3f} | "
                  f"{np.abs(e[:, 0]).mean():6.3f} {np.abs(e[:, 1]).mean():6.3f} | {1e3 * per:9.3f} {per / base:8.1f}")
    print("\nerrors in metres; times from this run on this machine (compare the ratios, not the numbers)")


if __name__ == "__main__":
    main()
