#!/usr/bin/env python3
"""Semantic AMCL on the real CARMEN logs (Intel Research Lab, Freiburg building 079): tracking
error and time per update for every laser model and beam combination over several seeds, and
global-localization convergence counts, in one run.

Inputs, as in issue 16's comparison with ROS 1 amcl and Nav2's AMCL core: the map is built from
the log itself (bim_map_merge: CARMEN reader + log-odds mapper, 0.05 m); the log's corrected
poses are the ground truth; the odometry is synthetic (the true increments with 5 % / 1.5 % / 2 %
noise, accumulated: tests/semantic_amcl_helpers.noisy_odometry, seeded by the run's seed); the
filter's motion noise is alpha = 0.01, 30 beams, 1000 particles for tracking (from the first
pose, 0.5 m / 0.3 rad spread) and 5000 for global localization (over the whole map).

Two tracking errors are reported: the *held* estimate (the filter's pose of its last update, as
/amcl_pose gives it) and the estimate *carried forward* with odometry (map -> odom of the last
update composed with the odometry now: what a tf user sees between updates). Global localization
converges when the held estimate is within 0.5 m from some scan on, up to the last of
``--global-scans``.

``--crowds N`` (issue 34) runs every tracking run twice, on the log as it is and with N synthetic
crowds: at N moments where the robot turns or stands (15-30 scans each), people stand 0.4-1.5 m
around it, not in the map, and 40-70 % of the beams return from them
(tests/semantic_amcl_helpers.crowd_moments / crowd_ranges, seeded by the run's seed). Reported:
both means, their ratio, the worst max and the share of beams the crowds took. ``--anchor`` runs
ROS 1 amcl's beam model beside it on the same inputs, as Nav2's AMCL core ships it (the same C
code, ported; the bench-only venv of bench/amcl_anchor.py), 100-``--particles`` particles.

Augmented MCL runs as the launch configuration has it (``--recovery config``: the ``recovery_*``
parameters of config/amcl.yaml) or as amcl (``--recovery amcl``: uniform injection).

    python3 bench/amcl_real.py [--seeds 3] [--logs intel,freiburg] [--models beam:product,...]
                               [--recovery config|amcl] [--set NAME=VALUE ...]
                               [--particles 1000] [--global-particles 5000] [--beams 30]
                               [--alpha 0.01] [--global-scans 600] [--no-global] [--no-tracking]
                               [--first-seed 0] [--crowds 4] [--anchor]
"""
import argparse
import os
import sys

import numpy as np
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(ROOT, "tests")] + [os.path.join(ROOT, "src", p, "src") for p in sorted(os.listdir(os.path.join(ROOT, "src"))) if os.path.isdir(os.path.join(ROOT, "src", p, "src"))]
from semantic_amcl.amcl import Amcl, AmclParams  # noqa: E402
from semantic_amcl.sensors import Scan  # noqa: E402
from semantic_amcl_helpers import REAL_LOG_MAX_RANGE, REAL_LOGS, crowd_moments, crowd_ranges, noisy_odometry, real_logs, replay  # noqa: E402

LOG_DIR = os.path.join(os.path.dirname(ROOT), "shared", "data", "logs")
MODELS = ("beam:cube_sum", "beam:product", "likelihood_field:cube_sum", "likelihood_field:product")
LOST = 0.5  #: m: a tracking run whose error ever reaches this lost the robot
CONFIG = os.path.join(ROOT, "src", "semantic_amcl", "config", "amcl.yaml")


def crowded(log, seed, count):
    """(scans, ranges, moments, shares) of the log with ``count`` synthetic crowds for this seed."""
    rng = np.random.default_rng(10_000 + seed)  # not the odometry's stream
    moments = crowd_moments(log.poses, rng, count)
    ranges, shares = crowd_ranges(log.ranges, log.angles, log.poses, moments, rng)
    scans = [Scan.from_ranges(r, log.angles, 0.0, REAL_LOG_MAX_RANGE) for r in ranges]
    return scans, ranges, moments, shares


def tracking(args, fixed, model, grid, truth, odom, scans, seed):
    """(held errors, carried errors, CPU s per update) of one tracking run from the first pose."""
    amcl = Amcl(params(args, fixed, model, args.particles), grid, seed=seed + 1)
    amcl.initialize(truth[0], np.diag([0.25, 0.25, 0.09]))
    return replay(amcl, truth, odom, scans)


def overrides(args):
    """The AmclParams fields every run gets besides its model: the recovery (from the launch
    configuration, read once, or amcl's) and the --set values."""
    if args.recovery == "config":
        with open(CONFIG) as f:
            values = {k: v for k, v in (yaml.safe_load(f) or {}).items() if k.startswith("recovery_")}
    else:
        values = dict(recovery_candidates=1)
    for item in args.set:
        name, _, value = item.partition("=")
        values[name] = yaml.safe_load(value)
    return values


def params(args, fixed, model, n):
    laser_model, colon, combination = model.partition(":")
    if not colon:
        raise ValueError(f"expected laser_model:combination (e.g. beam:product), got {model!r}")
    a = args.alpha
    return AmclParams.from_dict(dict(max_particles=n, laser_max_beams=args.beams, laser_model_type=laser_model,
                                     laser_beam_combination=combination, odom_alpha1=a, odom_alpha2=a,
                                     odom_alpha3=a, odom_alpha4=a, **fixed))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--logs", default="intel,freiburg", help=f"comma-separated, of {', '.join(REAL_LOGS)}")
    ap.add_argument("--models", default=",".join(MODELS), help="comma-separated laser_model:combination")
    ap.add_argument("--seeds", type=int, default=3, help="how many seeds (odometry noise and filter)")
    ap.add_argument("--first-seed", type=int, default=0,
                    help="seeds FIRST..FIRST+N-1 (default 0: the seeds the defaults were tuned on; "
                         "pick others to check that a setting generalises)")
    ap.add_argument("--particles", type=int, default=1000)
    ap.add_argument("--global-particles", type=int, default=5000)
    ap.add_argument("--global-scans", type=int, default=600)
    ap.add_argument("--beams", type=int, default=30)
    ap.add_argument("--alpha", type=float, default=0.01, help="odom_alpha1..4")
    ap.add_argument("--no-global", action="store_true", help="tracking only")
    ap.add_argument("--no-tracking", action="store_true", help="global localization only")
    ap.add_argument("--crowds", type=int, default=0, metavar="N",
                    help="also run each tracking run with N synthetic crowds around the robot (issue 34; 0: off)")
    ap.add_argument("--anchor", action="store_true",
                    help="run ROS 1 amcl's beam model (Nav2's core, bench-only venv, see bench/amcl_anchor.py) beside it")
    ap.add_argument("--recovery", choices=("config", "amcl"), default="config",
                    help="augmented MCL as the launch configuration has it (config/amcl.yaml's recovery_*: "
                         "likelihood-picked, refined candidates) or as amcl (uniform injection)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="override an AmclParams field, e.g. recovery_candidates=10 (the launch configuration's)")
    args = ap.parse_args()
    if args.no_global and args.no_tracking:
        raise SystemExit("amcl_real: --no-global and --no-tracking leave nothing to run")
    if args.crowds < 0:
        raise SystemExit("amcl_real: --crowds must be >= 0")
    nav2 = None
    if args.anchor:
        from amcl_anchor import INSTALL, import_nav2_core, nav2_run
        nav2 = import_nav2_core()
        if nav2 is None:
            raise SystemExit(f"amcl_real: --anchor needs Nav2's AMCL core (PyPI amcl), for benches only:\n    {INSTALL}")
    models = [m.strip() for m in args.models.split(",") if m.strip()]
    fixed = overrides(args)
    for m in models:  # a bad name fails here, before minutes of work
        try:
            params(args, fixed, m, args.particles)
        except (ValueError, TypeError) as exc:
            given = f"--models {m}" + (f" --set {' '.join(args.set)}" if args.set else "")
            raise SystemExit(f"amcl_real: {given}: {exc}") from None
    rows, convergence = [], []
    for name, log, grid, scans in real_logs(args.logs, LOG_DIR, "amcl_real"):
        truth = log.poses
        print(f"{name}: {log.summary()}; map {grid.width} x {grid.height} cells at 0.05 m", flush=True)
        crowds = {}
        if args.crowds and not args.no_tracking:
            for seed in range(args.first_seed, args.first_seed + args.seeds):
                crowds[seed] = crowded(log, seed, args.crowds)
                print(f"  {name} seed {seed}: crowds at scans "
                      + ", ".join(f"{a}-{b - 1} ({100 * sh:.0f} % of beams)" for (a, b), sh in zip(crowds[seed][2], crowds[seed][3])),
                      flush=True)
        if nav2 is not None and not args.no_tracking:
            anchor = {"clean": [], "crowds": []}
            for seed in range(args.first_seed, args.first_seed + args.seeds):
                odom = noisy_odometry(truth, np.random.default_rng(seed))
                e, _ = nav2_run(nav2, grid, truth, odom, log.ranges, log.angles, args.particles, args.beams, args.alpha,
                                min_particles=AmclParams().min_particles)
                anchor["clean"].append(e)
                line = f"  {name} ROS 1 amcl beam (Nav2 core) seed {seed}: mean {e.mean():.3f} max {e.max():.3f} m"
                if seed in crowds:
                    e, _ = nav2_run(nav2, grid, truth, odom, crowds[seed][1], log.angles, args.particles, args.beams,
                                    args.alpha, min_particles=AmclParams().min_particles)
                    anchor["crowds"].append(e)
                    line += f"; with crowds mean {e.mean():.3f} max {e.max():.3f} m"
                print(line, flush=True)
            rows.append((name, "ROS 1 amcl beam (Nav2 core)", anchor))
        for model in models:
            held_means, carried_means, p95s, maxes, ms, lost = [], [], [], [], [], 0
            converged, crowd_runs = [], []
            for seed in range(args.first_seed, args.first_seed + args.seeds):
                odom = noisy_odometry(truth, np.random.default_rng(seed))
                line = f"  {name} {model} seed {seed}:"
                if not args.no_tracking:
                    held, carried, t = tracking(args, fixed, model, grid, truth, odom, scans, seed)
                    held_means.append(held.mean())
                    carried_means.append(carried.mean())
                    p95s.append(np.percentile(held, 95))
                    maxes.append(held.max())
                    ms.append(1e3 * t.mean())
                    lost += bool(held.max() >= LOST)
                    line += (f" held mean {held.mean():.3f} max {held.max():.3f} m, "
                             f"carried mean {carried.mean():.3f} m, {ms[-1]:.2f} ms per update;")
                    if seed in crowds:
                        e, _, _ = tracking(args, fixed, model, grid, truth, odom, crowds[seed][0], seed)
                        crowd_runs.append(e)
                        line += f" with crowds held mean {e.mean():.3f} max {e.max():.3f} m;"
                if not args.no_global:
                    k = min(args.global_scans, len(truth))
                    amcl = Amcl(params(args, fixed, model, args.global_particles), grid, seed=seed + 1)
                    amcl.global_localization()
                    e, _, _ = replay(amcl, truth[:k], odom[:k], scans[:k])
                    bad = np.flatnonzero(e >= LOST)
                    converged.append(not bad.size or bad[-1] < k - 1)
                    line += (f" global {'converged' if converged[-1] else 'NOT converged'}"
                             f" (within {LOST} m from scan {bad[-1] + 1 if bad.size else 0}, error at scan {k} {e[-1]:.2f} m)")
                print(line, flush=True)
            if not args.no_tracking:
                rows.append((name, model, dict(mean=np.mean(held_means), p95=np.mean(p95s), max=max(maxes),
                                               carried=np.mean(carried_means), ms=np.mean(ms), lost=lost,
                                               crowds=crowd_runs)))
            if converged:
                convergence.append((name, model, sum(converged), len(converged)))
    seeds = f"seeds {args.first_seed}-{args.first_seed + args.seeds - 1}"
    if rows:
        print(f"\ntracking, {args.particles} particles, {args.beams} beams, alpha {args.alpha}"
              f", recovery as {args.recovery}{', ' + ' '.join(args.set) if args.set else ''}, mean over {seeds} (max: over all seeds)")
        crowd_cols = f" with {args.crowds} crowds: mean / worst max (m) | crowds / clean mean | runs lost with crowds |" if crowds else ""
        print(f"| log | model | held mean / p95 / max (m) | carried forward mean (m) | ms per update | runs lost (>= {LOST} m) |"
              + crowd_cols)
        print("|---|---|---|---|---|---|" + ("---|---|---|" if crowds else ""))
    for name, model, r in rows:
        if "clean" in r:  # the anchor
            clean = r["clean"]
            line = (f"| {name} | {model} | {np.mean([e.mean() for e in clean]):.3f} / "
                    f"{np.mean([np.percentile(e, 95) for e in clean]):.3f} / {max(e.max() for e in clean):.3f} | | | "
                    f"{sum(e.max() >= LOST for e in clean)} of {len(clean)} |")
            runs, clean_mean = r["crowds"], np.mean([e.mean() for e in clean])
        else:
            line = (f"| {name} | {model} | {r['mean']:.3f} / {r['p95']:.3f} / {r['max']:.3f} | {r['carried']:.3f} | "
                    f"{r['ms']:.2f} | {r['lost']} of {args.seeds} |")
            runs, clean_mean = r["crowds"], r["mean"]
        if runs:
            crowd_mean = np.mean([e.mean() for e in runs])
            line += (f" {crowd_mean:.3f} / {max(e.max() for e in runs):.3f} | {crowd_mean / clean_mean:.2f} | "
                     f"{sum(e.max() >= LOST for e in runs)} of {len(runs)} |")
        print(line)
    if convergence:
        print(f"\nglobal localization, {args.global_particles} particles, within {LOST} m by scan {args.global_scans}, {seeds}")
        for name, model, ok, n in convergence:
            print(f"  {name} {model}: converged on {ok} of {n} seeds")
    return 0


if __name__ == "__main__":
    sys.exit(main())
