"""Reproduce the paper's "UWB-Beacons Localization Validation": 20 detections of each of four
anchors, each from 70 positions of a winding drive, errors beside the paper's table.

Body of the ``uwb_reproduce`` command (see ``--help``); runs without ROS.
"""
import argparse
from dataclasses import fields, replace
import json
import math

import numpy as np

from uwb_equipment.simulation import PAPER_ANCHORS, PAPER_ERRORS, TAG_HEIGHT, PozyxNoise, simulated_survey
from uwb_equipment.trilateration import LOSSES, locate_beacon_with_covariance


def run_experiment(runs=20, seed=0, noise=PozyxNoise(), loss="linear", positions=70, f_scale=0.3):
    """Locate every paper anchor once per run. Returns {anchor_id: (runs, 2) located xy}.

    Run ``k`` draws from ``numpy.random.default_rng([seed, k])``, so a run's result does not
    depend on how many runs there are.
    """
    located = {anchor_id: [] for anchor_id in PAPER_ANCHORS}
    for k in range(runs):
        rng = np.random.default_rng([seed, k])
        for anchor_id, xyz in PAPER_ANCHORS.items():
            tags, ranges = simulated_survey(anchor_id, xyz, noise, rng, count=positions)
            fit = locate_beacon_with_covariance(tags, ranges, xyz[2], loss, f_scale=f_scale)
            located[anchor_id].append(fit.xy)
    return {anchor_id: np.asarray(xy) for anchor_id, xy in located.items()}


def _stats(values):
    return {"mean": float(np.mean(values)), "min": float(np.min(values)), "max": float(np.max(values))}


def error_statistics(located):
    """Per anchor and overall: |x error|, |y error| and distance error statistics (m), plus
    each anchor's mean located position and its standard deviation (the paper's ellipses)."""
    out, all_errors = {"anchors": {}}, []
    for anchor_id, xy in located.items():
        errors = xy - np.asarray(PAPER_ANCHORS[anchor_id][:2])
        all_errors.append(errors)
        out["anchors"][anchor_id] = {
            "truth": list(PAPER_ANCHORS[anchor_id]), "detections": len(xy),
            "mean_position": xy.mean(axis=0).tolist(), "std_position": xy.std(axis=0).tolist(),
            "x": _stats(np.abs(errors[:, 0])), "y": _stats(np.abs(errors[:, 1])),
            "distance": _stats(np.hypot(errors[:, 0], errors[:, 1]))}
    errors = np.concatenate(all_errors)
    out["overall"] = {"detections": len(errors), "x": _stats(np.abs(errors[:, 0])),
                      "y": _stats(np.abs(errors[:, 1])), "distance": _stats(np.hypot(errors[:, 0], errors[:, 1]))}
    return out


def format_table(result):
    lines = [f"UWB beacon localisation: {result['runs']} runs x {len(result['anchors'])} anchors, seed "
             f"{result['seed']}, {result['positions']} positions >= 0.10 m apart per detection, tag at "
             f"{TAG_HEIGHT} m, linear least squares + TRF (loss {result['loss']})",
             f"error model: {result['noise_model']}",
             "",
             f"{'':8s} {'n':>3s} | {'|dx| mean':>9s} {'min':>7s} {'max':>6s} | {'|dy| mean':>9s} {'min':>7s} "
             f"{'max':>6s} | {'dist mean':>9s} {'max':>6s}"]

    def row(label, s, n):
        return (f"{label:8s} {n:3d} | {s['x']['mean']:9.3f} {s['x']['min']:7.4f} {s['x']['max']:6.3f} | "
                f"{s['y']['mean']:9.3f} {s['y']['min']:7.4f} {s['y']['max']:6.3f} | "
                f"{s['distance']['mean']:9.3f} {s['distance']['max']:6.3f}")

    for anchor_id, s in result["anchors"].items():
        lines.append(row(anchor_id, s, s["detections"]))
    lines.append(row("all", result["overall"], result["overall"]["detections"]))
    p = result["paper"]
    lines.append(f"{'paper':8s} {80:3d} | {p['x']['mean']:9.3f} {p['x']['min']:7.4f} {p['x']['max']:6.3f} | "
                 f"{p['y']['mean']:9.3f} {p['y']['min']:7.4f} {p['y']['max']:6.3f} |")
    lines.append("errors in metres; paper: 20 real detections per anchor with a Pozyx tag on a Jackal")
    return "\n".join(lines)


class _Parser(argparse.ArgumentParser):
    """Bad arguments become a ValueError, which birs_planner.cli.run prints as one line."""

    def error(self, message):
        raise ValueError(message)


def _noise_with(overrides):
    noise = PozyxNoise()
    names = {f.name: f.type for f in fields(PozyxNoise)}
    for text in overrides:
        key, sep, value = text.partition("=")
        if not sep or key not in names:
            raise ValueError(f"--noise expects NAME=VALUE with NAME one of {', '.join(names)}; got {text!r}")
        if key == "occluded":
            noise = replace(noise, occluded=tuple(v for v in value.split(",") if v))
            continue
        try:
            number = float(value)
        except ValueError:
            raise ValueError(f"--noise {key}: expected a number, got {value!r}") from None
        if not (math.isfinite(number) and number >= 0):
            raise ValueError(f"--noise {key}: must be a non-negative number, got {value}")
        if key.endswith("fraction") and number > 1:
            raise ValueError(f"--noise {key}: a fraction must be at most 1, got {value}")
        noise = replace(noise, **{key: number})
    return noise


def reproduce_main(argv=None):
    p = _Parser(prog="uwb_reproduce",
                description="Simulate the paper's UWB anchor localisation test (4 anchors, tag at 0.78 m, "
                            "70 positions on a winding path, Pozyx-like errors) and print the "
                            "detection errors beside the paper's.")
    p.add_argument("--runs", type=int, default=20, help="detections per anchor (default 20, as in the paper)")
    p.add_argument("--seed", type=int, default=0, help="random seed; same seed, same output (default 0)")
    p.add_argument("--loss", default="linear", choices=LOSSES,
                   help="loss of the TRF refinement (default linear: plain least squares, as in the paper)")
    p.add_argument("--positions", type=int, default=70, help="positions per detection (default 70)")
    p.add_argument("--noise", action="append", default=[], metavar="NAME=VALUE",
                   help="change one parameter of the error model, e.g. --noise range_sigma=0.05 "
                        "(names: " + ", ".join(f.name for f in fields(PozyxNoise)) + ")")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    args = p.parse_args(argv)
    if args.runs < 1:
        raise ValueError(f"--runs must be at least 1, got {args.runs}")
    if args.positions < 4:
        raise ValueError(f"--positions must be at least 4, got {args.positions}")
    noise = _noise_with(args.noise)
    located = run_experiment(args.runs, args.seed, noise, args.loss, args.positions)
    result = dict(runs=args.runs, seed=args.seed, loss=args.loss, positions=args.positions,
                  tag_height=TAG_HEIGHT, noise=noise.to_dict(), noise_model=noise.describe(),
                  paper=PAPER_ERRORS, **error_statistics(located))
    print(json.dumps(result, sort_keys=True) if args.json else format_table(result))
    return 0
