#!/usr/bin/env python3
"""How the fleet scales with 1, 2, 4 and 8 robots: the simulator's real-time factor, the
shared merger's merge rate and the planner server's latency.

Core libraries only (no ROS master), each doing what its node does for a fleet:
- simulator: N robots in the sample building, each driving its corridor and turning where it
  bumps (into a wall or another robot), lidar, odometry and UWB on;
- merger: every scan of every robot merged into one MergedMap, the beams that end on another
  robot dropped first (bim_map_merge.fleet_mask), as the merger node does; the merge rate is
  scans merged per wall second, and "merge load" the share of real time the merger needs for
  N robots' 10 Hz scans (above 1.0 it falls behind and drops scans);
- planner server: one plan request per robot with the other robots' routes active (Fleet
  busy links + BuildingStore.plan with w_busy), the median latency of 200 requests.
Every count runs in this one process, one after the other, and the ratios to one robot are
printed side by side (these machines are noisy: compare the ratios, not the seconds).

    tools/with_ros.sh python3 bench/fleet.py [--seconds 30] [--counts 1,2,4,8]
"""
import argparse
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
for src in sorted((ROOT / "src").glob("*/src")):
    sys.path.insert(0, str(src))

import os  # noqa: E402
import tempfile  # noqa: E402

import numpy as np  # noqa: E402
import random  # noqa: E402
import statistics  # noqa: E402

from birs_planner import bim

from birs_planner.planning import fleet

from birs_planner.grid import rasterize as grid  # noqa: E402
from birs_planner.planning.store import BuildingStore  # noqa: E402
from bim_map_merge.fleet_mask import beams_clear_of_robots  # noqa: E402
from bim_map_merge.merged_map import MergedMap  # noqa: E402
from jackal_sim2d import config  # noqa: E402
from jackal_sim2d.simulation import Simulation  # noqa: E402

SAMPLE_IFC = ROOT / "src/birs_planner/data/sample_floor.ifc"
ANCHORS = ROOT / "src/jackal_sim2d/config/anchors_sample.yaml"
#: Spawn poses in the corridors W (x 0-4) and E (x 56-64), heading north, 4 m apart.
SPAWNS = [(2.0, 3.0 + 4.0 * k, 1.5708) for k in range(6)] + [(60.0, 3.0 + 8.0 * k, 1.5708) for k in range(3)]


MASK_RADIUS = 0.45  #: m, the merger's ~robot_mask_radius


def run(building, anchors, prior, count, seconds):
    """(simulator real-time factor, contacts, scans merged per wall second, merge load)."""
    cfg, _ = config.from_params({"cmd_vel_timeout": 0.0})
    robots = [(f"jackal{k + 1}", SPAWNS[k]) for k in range(count)]
    sim = Simulation(building, cfg, anchors, robots=robots)
    merged = MergedMap(prior)
    contacts, scans, merge_wall, sim_wall = 0, 0, 0.0, 0.0
    turning = {name: 0.0 for name in sim.names}
    while sim.time < seconds:
        t0 = time.perf_counter()
        for name in sim.names:
            sim.set_command(*((0.0, 2.0) if sim.time < turning[name] else (1.0, 0.0)), robot=name)
        results = sim.step_all()
        t1 = time.perf_counter()
        sim_wall += t1 - t0
        poses = {name: sim.member(name).robot.pose for name in sim.names}
        for name, result in results.items():
            if result.bumped:  # turn about for 1.6 s, then drive on
                turning[name] = sim.time + 1.6
            contacts += len(result.bumped_into)
            if result.scan is None:
                continue
            lidar = sim.member(name).lidar
            pose = (*lidar.origin(poses[name])[:2], poses[name][2])
            ranges = result.scan.astype(np.float64)
            others = [p[:2] for other, p in poses.items() if other != name]
            keep = beams_clear_of_robots(pose, lidar.angles, ranges, others, MASK_RADIUS)
            merged.integrate_scan(pose, lidar.angles[keep], ranges[keep], cfg.lidar.range_max, stamp=sim.time)
            scans += 1
        merge_wall += time.perf_counter() - t1
    sim.close()
    return sim.time / sim_wall, contacts, scans / merge_wall, merge_wall / sim.time


def planner_latency(store, count, requests=200, seed=0):
    """Median seconds of one fleet plan request (busy links of the other robots' routes, then the
    plan with w_busy), with ``count`` robots driving routes between random rooms."""
    rng = random.Random(seed)
    rooms = [r.id for r in store.building.rooms_on(store.storey)]  # a fleet drives on the active storey
    f = fleet.Fleet(store.building)
    for k in range(count):
        a, b = rng.sample(rooms, 2)
        f.set_route(f"jackal{k + 1}", store.plan(a, b), now=0.0)
    times = []
    for i in range(requests):
        robot = f"jackal{i % count + 1}"
        a, b = rng.sample(rooms, 2)
        t0 = time.perf_counter()
        route = store.plan(a, b, busy=f.busy_for(robot, now=1.0))
        f.set_route(robot, route, now=1.0)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per robot count (default 30)")
    p.add_argument("--counts", default="1,2,4,8", help="robot counts, comma-separated (default 1,2,4,8; at most 9)")
    args = p.parse_args()
    counts = [int(c) for c in args.counts.split(",")]
    if not counts or min(counts) < 1 or max(counts) > len(SPAWNS):
        p.error(f"--counts: 1 to {len(SPAWNS)} robots each")
    building = bim.read(str(SAMPLE_IFC))
    anchors = config.load_anchors(str(ANCHORS))
    prior = grid.rasterize(building)
    # plans only: nothing is written to the database path
    store = BuildingStore(building, os.path.join(tempfile.gettempdir(), "bench_fleet.birs.xml"), now="2026-12-01")
    run(building, anchors, prior, 1, 2.0)  # warm-up: first calls (imports, caches) are not the fleet's cost
    rows = []
    for n in counts:
        rtf, contacts, merge_rate, load = run(building, anchors, prior, n, args.seconds)
        rows.append((n, rtf, contacts, merge_rate, load, planner_latency(store, n)))
    base = rows[0]
    print(f"{'robots':>6} | {'sim RTF':>8} {'vs ' + str(base[0]):>6} {'contacts':>8} | {'merge scans/s':>13} "
          f"{'vs ' + str(base[0]):>6} {'merge load':>10} | {'plan ms':>7} {'vs ' + str(base[0]):>6}")
    for n, rtf, contacts, merge_rate, load, latency in rows:
        print(f"{n:>6} | {rtf:>7.1f}x {rtf / base[1]:>5.2f}x {contacts:>8} | {merge_rate:>13.0f} "
              f"{merge_rate / base[3]:>5.2f}x {load:>10.2f} | {latency * 1e3:>7.2f} {latency / base[5]:>5.2f}x")
    print("(sim RTF: real time needs >= 1x; 100 Hz physics, 720-beam lidar at 10 Hz per robot. merge load:"
          " wall s per sim s of merging N robots' scans, <= 1 keeps up. plan ms: median fleet plan request)")


if __name__ == "__main__":
    main()
