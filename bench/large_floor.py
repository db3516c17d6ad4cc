#!/usr/bin/env python3
"""The stack on a large floor against Office_A, in one run (issue 19).

The large floor is made by ``src/birs_planner/data/generate_large_floor.py`` (200 x 150 m, 469
rooms; written once under build/large_floor/). For each building the bench reports:

* the whole stack (``launch/birs.launch`` with semantic AMCL and the simulator), started cold
  (empty ROS_HOME) and warm (the same ROS_HOME again): seconds to "stack ready" as
  bench/startup.py defines it, each node's peak RSS until then, and its RSS after ``--hold`` s
  standing still (steady); then one more warm start with the operator GUI, whose page is opened
  in headless Chromium: seconds to its first paint (map overview and every room drawn) and the
  bytes transferred by then;
* in one process, without ROS: the grid's size, A*'s costmap and landmarks, built (cold) and
  loaded from the disk cache (warm), a query across the floor with and without the landmarks
  and the slowest of 10 random queries, the room planner's time, semantic AMCL's time per
  update at a fixed particle count (the launch configuration's models, scans simulated along
  the A* path), and the size of the operator page's map overview.

Ratios are large floor / Office_A, measured side by side (this machine is noisy).

    bash tools/with_ros.sh python3 bench/large_floor.py [--hold 10] [--particles 1000] [--no-stack]
"""
import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(ROOT, "bench"), os.path.join(ROOT, "tools"), os.path.join(ROOT, "tests")]
from birs_planner import bim  # noqa: E402
from birs_planner.navigation.astar import AStar, CostParams, Costmap, PathError  # noqa: E402
from birs_planner.grid.rasterize import rasterize  # noqa: E402
from birs_planner.gui.map_pictures import MapPictures  # noqa: E402
from birs_planner.planning.planner import Planner  # noqa: E402
from semantic_amcl.amcl import Amcl, AmclParams  # noqa: E402
from semantic_amcl_helpers import simulate_scan  # noqa: E402
from semantic_amcl.sensors import Scan  # noqa: E402
import startup  # noqa: E402  (bench/startup.py: one stack start in a probe process)

LANDMARKS = 2  #: the waypoint follower's default ~astar_landmarks
GENERATOR = os.path.join(ROOT, "src", "birs_planner", "data", "generate_large_floor.py")
LARGE = os.path.join(ROOT, "build", "large_floor", "large_floor.ifc")
AMCL_CONFIG = os.path.join(ROOT, "src", "semantic_amcl", "config", "amcl.yaml")
#: building -> (spawn x, y, room to start A* and the planner from, room to go to)
SETUPS = {
    "Office_A": (24.37, -13.46, "101", "157"),
    "large floor": (100.0, 60.3, "B00-S1", "B44-N8"),
}


def make_large_floor(path):
    if os.path.exists(path):
        return
    os.makedirs(os.path.dirname(path), exist_ok=True)
    print(f"generating {path} ...", flush=True)
    tmp = path + ".tmp.ifc"
    subprocess.run([sys.executable, GENERATOR, "-o", tmp], check=True, stdout=subprocess.DEVNULL)
    os.replace(tmp, path)


def timed(fn, repeat=1):
    """(result of the last call, median seconds)."""
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return result, statistics.median(times)


def room_point(astar, building, name):
    room = building.room(name)
    xs, ys = zip(*room.footprint)
    point = astar.free_point_near(((min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2), 3.0)
    if point is None:
        raise SystemExit(f"large_floor: no free cell near the centre of room {name}")
    return point


def core_figures(path, start_room, goal_room, particles, cache_dir):
    """Figures of the core libraries on one building (see the module docstring)."""
    b = bim.read(path, cache_dir=cache_dir)
    storey = b.storey_name("")
    grid = rasterize(b, storey=storey, cache_dir=cache_dir)
    costmap, build_s = timed(lambda: Costmap(grid, CostParams(), cache_dir=cache_dir))
    _, warm_build_s = timed(lambda: Costmap(grid, CostParams(), cache_dir=cache_dir))
    octile = AStar(costmap)
    alt = AStar(costmap)
    _, landmarks_s = timed(lambda: alt.compute_landmarks(LANDMARKS, cache_dir))
    _, warm_landmarks_s = timed(lambda: AStar(costmap).compute_landmarks(LANDMARKS, cache_dir))
    start, goal = room_point(alt, b, start_room), room_point(alt, b, goal_room)
    path_, query_s = timed(lambda: alt.plan(start, goal), repeat=3)
    _, octile_s = timed(lambda: octile.plan(start, goal))
    # queries between random free points: the landmarks sit at the floor's far ends, so a query
    # in its middle gains less
    rng = np.random.default_rng(7)
    free = np.argwhere(~costmap.lethal)
    pairs = [grid.cell_to_world(*free[k][::-1]) for k in rng.choice(len(free), 20)]
    random_s = []
    for p0, p1 in zip(pairs[::2], pairs[1::2]):
        try:
            random_s.append(timed(lambda: alt.plan(p0, p1))[1])
        except PathError:
            pass
    planner = Planner(b)
    _, plan_s = timed(lambda: planner.plan(b.room(start_room).id, b.room(goal_room).id, now="2026-12-01"), repeat=20)
    with open(AMCL_CONFIG) as f:
        config = yaml.safe_load(f) or {}
    config.update(min_particles=particles, max_particles=particles)
    amcl_params = AmclParams.from_dict(config)
    amcl, amcl_build_s = timed(lambda: Amcl(amcl_params, grid, seed=1))
    # a drive along the A* path: poses 0.25 m apart, heading along the path
    pts = np.asarray(path_.points)
    seg = np.hypot(*np.diff(pts, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    along = np.arange(0.0, min(s[-1], 60.0), 0.25)
    xy = np.column_stack([np.interp(along, s, pts[:, 0]), np.interp(along, s, pts[:, 1])])
    step = np.diff(xy, axis=0)
    step = np.vstack([step, step[-1:]])
    yaw = np.arctan2(step[:, 1], step[:, 0])
    poses = np.column_stack([xy, yaw])
    angles = np.linspace(-math.pi * 0.75, math.pi * 0.75, 720)
    rng = np.random.default_rng(0)
    amcl.initialize(poses[0], np.diag([0.01, 0.01, 0.001]))
    times = []
    for pose in poses:
        scan = Scan.from_ranges(simulate_scan(amcl.caster, pose, angles, 30.0, rng), angles, 0.1, 30.0)
        t0 = time.process_time()
        r = amcl.update(pose, scan)
        if r.updated:
            times.append(time.process_time() - t0)
    png = MapPictures(grid).overview_png()
    return {
        "cells": grid.width * grid.height,
        "size": f"{grid.width * grid.resolution:.0f} x {grid.height * grid.resolution:.0f} m",
        "rooms": len(b.rooms_on(storey)),
        "costmap build, cold (s)": build_s,
        "costmap load, warm (s)": warm_build_s,
        f"A* landmarks ({LANDMARKS}) build, cold (s)": landmarks_s,
        "A* landmarks load, warm (s)": warm_landmarks_s,
        "A* across the floor, octile only (s)": octile_s,
        "A* across the floor (s)": query_s,
        "A* path (m)": path_.length,
        "A* random queries, slowest of 10 (s)": max(random_s) if random_s else float("nan"),
        "planner (ms)": plan_s * 1e3,
        "AMCL build (s)": amcl_build_s,
        "AMCL update (ms)": 1e3 * statistics.median(times[1:] or times),
        "map overview PNG (MB)": len(png) / 1e6,
    }


def stack_figures(path, x, y, hold, timeout):
    """Cold and warm starts (RSS without the GUI, as the issue's table), then a warm start with
    the operator GUI whose page first paint is timed in headless Chromium."""
    home = tempfile.mkdtemp(prefix="birs_large_floor_")
    cold = startup.probe_run(path, x, y, home, timeout, hold)
    warm = startup.probe_run(path, x, y, home, timeout, hold)
    gui = startup.probe_run(path, x, y, home, timeout, 0.0, gui=True)
    return cold, warm, gui


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--floor", default=LARGE, help="large floor IFC (default: generated under build/large_floor/)")
    p.add_argument("--baseline", default=startup.OFFICE_A, help="baseline IFC (default: Office_A from ../shared)")
    p.add_argument("--particles", type=int, default=1000, help="fixed AMCL particle count for the update time")
    p.add_argument("--hold", type=float, default=10.0, help="s the stack stands after ready before steady RSS")
    p.add_argument("--timeout", type=float, default=600.0, help="s to wait for a stack to be ready")
    p.add_argument("--no-stack", action="store_true", help="only the core figures (no ROS stack)")
    args = p.parse_args()
    if not os.path.exists(args.baseline):
        print(f"large_floor: {args.baseline} not found (the default needs ../shared beside the repo)", file=sys.stderr)
        return 2
    if args.floor == LARGE:
        make_large_floor(LARGE)
    buildings = {"Office_A": os.path.abspath(args.baseline), "large floor": os.path.abspath(args.floor)}
    cache = tempfile.mkdtemp(prefix="birs_large_floor_cache_")
    core, stack = {}, {}
    for name, path in buildings.items():
        x, y, start_room, goal_room = SETUPS[name]
        print(f"{name}: core figures ...", flush=True)
        core[name] = core_figures(path, start_room, goal_room, args.particles, cache)
        if not args.no_stack:
            print(f"{name}: stack cold and warm ...", flush=True)
            stack[name] = stack_figures(path, x, y, args.hold, args.timeout)
    base, large = core["Office_A"], core["large floor"]
    print(f"\n| figure | Office_A | large floor | ratio |\n|---|---|---|---|")
    for key in base:
        a, b = base[key], large[key]
        if isinstance(a, str):
            print(f"| {key} | {a} | {b} | |")
        else:
            print(f"| {key} | {a:.4g} | {b:.4g} | {b / a:.2f}x |" if a else f"| {key} | {a} | {b} | |")
    if stack:
        print(f"\n| stack | Office_A | large floor | target (large floor) |\n|---|---|---|---|")
        for i, label in enumerate(("cold", "warm")):
            target = "< 30 s" if label == "cold" else "< 8 s"
            print(f"| ready {label} (s) | {stack['Office_A'][i]['ready']:.1f} | {stack['large floor'][i]['ready']:.1f} "
                  f"| {target} |")
        for key, label, target in (("rss_start", "peak RSS until ready, warm", "no node > 1024"),
                                   ("rss_steady", f"RSS after {args.hold:g} s, warm", "total < 2048")):
            print(f"\n{label} (MiB):\n| node | Office_A | large floor |\n|---|---|---|")
            a, b = stack["Office_A"][1].get(key, {}), stack["large floor"][1].get(key, {})
            for node in sorted(set(a) | set(b), key=lambda n: -b.get(n, 0.0)):
                if node in ("rosversion", ""):
                    continue
                print(f"| {node} | {a.get(node, 0):.0f} | {b.get(node, 0):.0f} |")
            print(f"| total | {sum(a.values()):.0f} | {sum(b.values()):.0f} | (target: {target})")
        print("\noperator page, warm stack, headless Chromium (target on the large floor: < 3 s, < 5 MB):")
        print("| building | first paint (s) | transferred (MB) | rooms drawn |\n|---|---|---|---|")
        for name in stack:
            seconds, size, rooms = stack[name][2]["first_paint"]
            print(f"| {name} | {seconds:.2f} | {size / 1e6:.2f} | {rooms} |")
        cold_peak = stack["large floor"][0]["rss_start"]
        print(f"\ncold start, large floor, peak RSS until ready (MiB): {startup.format_mib(cold_peak)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
