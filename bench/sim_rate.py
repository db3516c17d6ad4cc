#!/usr/bin/env python3
"""How much faster than real time does jackal_sim2d run? (core only, no ROS, lidar on)

Builds the simulation of the sample building (default: 720 beams at 10 Hz, odometry at
50 Hz, UWB to the sample anchors at 10 Hz, 100 Hz physics), drives a lap of corridor W and
prints simulated seconds per wall-clock second, then the time of one 720-beam scan.

    tools/with_ros.sh python3 bench/sim_rate.py [--seconds 60] [--threads 1]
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


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seconds", type=float, default=60.0, help="simulated seconds to run (default 60)")
    p.add_argument("--threads", type=int, default=1, help="rayTestBatch threads (default 1)")
    args = p.parse_args()

    building = bim.read(str(SAMPLE_IFC))
    cfg, _ = config.from_params({"lidar_threads": args.threads, "cmd_vel_timeout": 0.0})
    started = time.perf_counter()
    sim = Simulation(building, cfg, config.load_anchors(str(ANCHORS)))
    build_s = time.perf_counter() - started

    # Up and down corridor W: 1 m/s north, bump into the north wall, turn, drive back...
    started = time.perf_counter()
    scans = 0
    while sim.time < args.seconds:
        v, w = (0.0, 2.0) if sim.robot.bumped or (sim.time % 20.0) > 18.4 else (1.0, 0.0)
        sim.set_command(v, w)
        scans += sim.step().scan is not None
    wall = time.perf_counter() - started

    pose = sim.true_pose
    n_scans = 200
    started = time.perf_counter()
    for _ in range(n_scans):
        sim.lidar.scan(pose)
    scan_ms = (time.perf_counter() - started) / n_scans * 1e3
    sim.close()

    print(f"world built in {build_s * 1e3:.0f} ms; {args.seconds:.0f} s simulated ({scans} scans of "
          f"{cfg.lidar.beam_count} beams) in {wall:.2f} s wall")
    print(f"one {cfg.lidar.beam_count}-beam scan: {scan_ms:.2f} ms")
    print(f"real-time factor: {sim.time / wall:.1f}x (target >= 10x)")


if __name__ == "__main__":
    main()
