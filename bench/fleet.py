#!/usr/bin/env python3
"""How the fleet scales: jackal_sim2d's real-time factor with 1, 2, 4 and 8 robots in one world.

Issue 21 asks for planner-server latency, merge rate and the simulator's real-time factor
against the number of robots. The shared planner and merger for a fleet are not built yet, so
this measures the simulator (core only, no ROS): N robots in the sample building, each driving
its corridor and turning where it bumps (into a wall or another robot), lidar, odometry and UWB
on. Every count runs in this one process, one after the other, and the ratios to one robot are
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

from birs_planner import bim  # noqa: E402
from jackal_sim2d import config  # noqa: E402
from jackal_sim2d.simulation import Simulation  # noqa: E402

SAMPLE_IFC = ROOT / "src/birs_planner/data/sample_floor.ifc"
ANCHORS = ROOT / "src/jackal_sim2d/config/anchors_sample.yaml"
#: Spawn poses in the corridors W (x 0-4) and E (x 56-64), heading north, 4 m apart.
SPAWNS = [(2.0, 3.0 + 4.0 * k, 1.5708) for k in range(6)] + [(60.0, 3.0 + 8.0 * k, 1.5708) for k in range(3)]


def run(building, anchors, count, seconds):
    cfg, _ = config.from_params({"cmd_vel_timeout": 0.0})
    robots = [(f"jackal{k + 1}", SPAWNS[k]) for k in range(count)]
    sim = Simulation(building, cfg, anchors, robots=robots)
    contacts = 0
    turning = {name: 0.0 for name in sim.names}
    started = time.perf_counter()
    while sim.time < seconds:
        for name in sim.names:
            sim.set_command(*((0.0, 2.0) if sim.time < turning[name] else (1.0, 0.0)), robot=name)
        for name, result in sim.step_all().items():
            if result.bumped:  # turn about for 1.6 s, then drive on
                turning[name] = sim.time + 1.6
            contacts += len(result.bumped_into)
    wall = time.perf_counter() - started
    sim.close()
    return sim.time / wall, contacts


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
    rows = [(n, *run(building, anchors, n, args.seconds)) for n in counts]
    base = rows[0][1]
    print(f"{'robots':>6} {'real-time factor':>17} {'vs ' + str(rows[0][0]) + ' robot(s)':>14} "
          f"{'robot-robot contacts':>21}")
    for n, rtf, contacts in rows:
        print(f"{n:>6} {rtf:>16.1f}x {rtf / base:>13.2f}x {contacts:>21}")
    print("(real time needs >= 1x; 100 Hz physics, 720-beam lidar at 10 Hz per robot)")


if __name__ == "__main__":
    main()
