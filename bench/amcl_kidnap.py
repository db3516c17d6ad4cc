#!/usr/bin/env python3
"""Kidnapped robot: how often, and how fast, semantic AMCL finds a teleported robot.

The rostest tests/integration/amcl_kidnap.test drives one kidnapping in jackal_sim2d in real time; this
bench replays the same kind of drive offline, many times, so a change to the filter can be
judged on a recovery *rate* rather than on one run. Per trial: the robot is localized in corridor N of the
sample building, is teleported to a target (odometry does not see the jump), then drives a route
out of it at 0.8 m/s and circles; scans are simulated like jackal_sim2d's lidar (720 beams,
30 m, sigma 0.01 m, glass transparent) and odometry drifts like its odometry. A trial counts as
recovered at the first moment from which the estimate stays within 0.5 m / 0.15 rad of the
truth for 3 s; the rostest's deadline is 30 s of (simulated) time after the teleport.

    python3 bench/amcl_kidnap.py [--trials 5] [--target m103 | m102 | m104 | m106 | e | all] [--seed 0]
                                 [--config src/semantic_amcl/config/amcl.yaml] [--set name=value ...]
                                 [--no-baseline] [--verbose]

Prints per target the recovery times, how many trials recovered within the deadline, and how the
filter failed otherwise (its final error), for the launch config and, side by side on the same
drives, for the same filter recovering as ROS amcl does (cube_sum beams, uniform injection).
``--set`` overrides one AmclParams field of the config.
"""
import argparse
import dataclasses
import math
import os
import sys
import time

import numpy as np
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(ROOT, "tests")] + [os.path.join(ROOT, "src", p, "src") for p in sorted(os.listdir(os.path.join(ROOT, "src"))) if os.path.isdir(os.path.join(ROOT, "src", p, "src"))]
from birs_planner import bim  # noqa: E402
from birs_planner.grid.rasterize import rasterize  # noqa: E402
from semantic_amcl.amcl import Amcl, AmclParams  # noqa: E402
from semantic_amcl.map import NativeCaster, SensorMap  # noqa: E402
from semantic_amcl.sensors import Scan  # noqa: E402
from semantic_amcl.transforms import compose, map_to_odom  # noqa: E402
from semantic_amcl_helpers import noisy_odometry, polyline_poses, simulate_scan  # noqa: E402

SPEED, TURN_RATE = 0.8, 1.0  # m/s and rad/s, as tests/integration/nodes/truth_driving.drive_through
DEADLINE_S, HOLD_S, TOLERANCE = 30.0, 3.0, (0.5, 0.15)
#: name: (teleport target x, y, yaw; the route driven from there), in the sample building
TARGETS = {
    # tests/integration/amcl_kidnap.test: into the open space, out through D12 and east along corridor N
    "m103": ((24.0, 14.0, math.pi / 2), [(24.0, 22.0), (24.0, 26.0), (24.0, 28.0), (30.0, 28.0), (36.0, 28.0)]),
    "m102": ((9.0, 19.0, math.pi / 2), [(9.0, 24.0), (9.0, 26.0), (9.0, 28.0), (12.0, 28.0)]),
    "m104": ((40.0, 13.0, -math.pi / 2), [(40.0, 9.0), (40.0, 7.0), (40.0, 5.5), (37.0, 5.5)]),
    "e": ((58.0, 15.0, math.pi / 2), [(58.0, 22.0), (58.0, 27.0)]),
    "m106": ((42.0, 20.0, math.pi / 2), [(42.0, 24.0), (45.0, 24.5), (45.0, 26.0), (45.0, 28.0), (39.0, 28.0)]),
}
LASER = (0.12, 0.0)
ANGLES = np.arange(720) * math.radians(0.5) - math.pi


def timed_route(start, waypoints):
    """Poses every 0.1 m / 10 deg along the route from ``start`` (x, y, yaw) and their times (s)."""
    poses = polyline_poses([start[:2]] + list(waypoints), step=0.1)
    poses[0, 2] = start[2]
    steps = np.diff(poses, axis=0)
    dt = np.maximum(np.hypot(steps[:, 0], steps[:, 1]) / SPEED,
                    np.abs((steps[:, 2] + math.pi) % (2 * math.pi) - math.pi) / TURN_RATE)
    return poses, np.concatenate([[0.0], np.cumsum(dt)])


def circle(start, seconds, v=0.3, w=0.6, dt=0.2):
    """Poses of a circle at v m/s, w rad/s from ``start``, every ``dt`` s, for ``seconds``."""
    out, (x, y, yaw) = [], start
    for _ in range(int(seconds / dt)):
        x, y, yaw = x + v * dt * math.cos(yaw + 0.5 * w * dt), y + v * dt * math.sin(yaw + 0.5 * w * dt), yaw + w * dt
        out.append((x, y, (yaw + math.pi) % (2 * math.pi) - math.pi))
    return np.array(out), dt * np.arange(1, len(out) + 1)


def trial(grid, lidar, params, target, seed, verbose=False):
    """Seconds from the teleport until the estimate is found (None: not within the drive) and the final error."""
    rng = np.random.default_rng(seed)
    amcl = Amcl(params, seed=seed)
    amcl.set_map(grid)
    before, _ = timed_route((8.0, 28.0, 0.0), [(12.0, 28.0)])
    kidnap_to, route = TARGETS[target]
    after, t_after = timed_route(kidnap_to, route)
    loop, t_loop = circle(tuple(after[-1]), DEADLINE_S + HOLD_S - t_after[-1] if t_after[-1] < DEADLINE_S else HOLD_S)
    after, t_after = np.vstack([after, loop]), np.concatenate([t_after, t_after[-1] + t_loop])
    # odometry drifts like jackal_sim2d's; after the jump it goes on from where it stood
    odom_before = noisy_odometry(before, rng, 0.02, 0.05)
    odom_after = noisy_odometry(after, rng, 0.02, 0.05, start=tuple(odom_before[-1]))
    amcl.initialize(before[0], np.diag([0.04, 0.04, 0.07]))

    def scan_at(p):
        return Scan.from_ranges(simulate_scan(lidar, p, ANGLES, 30.0, rng, laser=LASER), ANGLES, 0.1, 30.0,
                                laser_pose=(LASER[0], LASER[1], 0.0))

    for p, o in zip(before, odom_before):
        amcl.update(o, scan_at(p))
    errors = []
    map_odom = None
    for p, o, t in zip(after, odom_after, t_after):
        r = amcl.update(o, scan_at(p))
        if r.updated or map_odom is None:
            map_odom = map_to_odom(amcl.estimate.mean, o)  # what the node broadcasts
        m = compose(map_odom, o)  # the estimate as tf gives it: map -> odom -> base_link now
        if verbose and r.updated:
            rec = amcl.recovery
            print(f"    t {t:5.1f} s  error {math.hypot(m[0] - p[0], m[1] - p[1]):6.2f} m  particles {r.n_particles:5d}  "
                  f"injected {r.injection_probability:4.2f}  fit fast-slow {rec.log_w_fast - rec.log_w_slow:7.3f}  "
                  f"estimate ({m[0]:.1f}, {m[1]:.1f})")
        errors.append((t, math.hypot(m[0] - p[0], m[1] - p[1]), abs((m[2] - p[2] + math.pi) % (2 * math.pi) - math.pi)))
    t, d, a = (np.array(c) for c in zip(*errors))
    good = (d < TOLERANCE[0]) & (a < TOLERANCE[1])
    found = next((t[k] for k in range(len(t)) if good[k] and good[(t >= t[k]) & (t <= t[k] + HOLD_S)].all()
                  and t[-1] >= t[k] + HOLD_S), None)
    return found, d[-1], a[-1]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=5)
    ap.add_argument("--target", default="m103", choices=sorted(TARGETS) + ["all"])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--config", default=os.path.join(ROOT, "src/semantic_amcl/config/amcl.yaml"))
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="override an AmclParams field")
    ap.add_argument("--no-baseline", action="store_true", help="skip the amcl-like run (cube_sum, uniform injection)")
    ap.add_argument("--verbose", action="store_true", help="print every filter update after the teleport")
    args = ap.parse_args()
    with open(args.config) as f:
        config = yaml.safe_load(f) or {}
    for item in args.set:
        name, _, value = item.partition("=")
        config[name] = yaml.safe_load(value)
    params = AmclParams.from_dict(config)
    runs = [("config", params)]
    if not args.no_baseline:  # the same filter, recovering as ROS amcl does
        runs.append(("amcl-like", dataclasses.replace(params, laser_beam_combination="cube_sum", recovery_candidates=1)))
    grid = rasterize(bim.read(os.path.join(ROOT, "src/birs_planner/data/sample_floor.ifc")), resolution=0.05)
    lidar = NativeCaster(SensorMap.from_grid(grid, ("glass",)))
    print(f"config: {args.config}{' with ' + ' '.join(args.set) if args.set else ''}: laser_beam_combination "
          f"{params.laser_beam_combination}, recovery_candidates {params.recovery_candidates}; amcl-like: cube_sum, 1")
    for target in sorted(TARGETS) if args.target == "all" else [args.target]:
        summary = []
        for name, run_params in runs:
            results, t0 = [], time.perf_counter()
            for k in range(args.trials):
                results.append(trial(grid, lidar, run_params, target, args.seed + k, args.verbose))
                found, d, a = results[-1]
                print(f"  {target} {name} trial {k}: " + (f"found after {found:.1f} s" if found is not None else "not found")
                      + f", final error {d:.2f} m / {math.degrees(a):.0f} deg", flush=True)
            times = [f for f, _, _ in results if f is not None and f <= DEADLINE_S]
            summary.append(f"{name} {len(times)} of {len(results)}" + (f" (median {np.median(times):.1f} s)" if times else "")
                           + f" [{time.perf_counter() - t0:.0f} s]")
        print(f"{target}: recovered within {DEADLINE_S:.0f} s: " + "; ".join(summary), flush=True)


if __name__ == "__main__":
    main()
