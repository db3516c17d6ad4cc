#!/usr/bin/env python3
"""Scan campaign planning (birs_planner.planning.campaign), side by side in one run:

1. tour weight of order_tour against the optimum (brute force, 6-8 rooms; Held-Karp, 10-12 rooms)
   and of the heuristic it uses beyond 12 rooms against the same optimum, on storeys shaped like
   bench/plan_scaling.py's generated buildings (a grid of rooms, random areas, scan dates, doors);
2. tour weight against visiting the rooms in order of scan age (the oldest first), the obvious
   alternative a supervisor picks by hand;
3. planning time (Planner.room_weights for every selected room + order_tour) for 10, 50 and 200
   rooms and, when it exists (tests/run_all.sh makes it), the large floor's rooms. Target: under
   1 s for 200 rooms.

4. the viewpoint plan (birs_planner.planning.viewpoints) against driving to the room's centre
   (what a navigate_to_room goal does today), per room of the sample building and of Office_A
   Level 1 (when ../shared has it): the floor share the lidar is *predicted* to see (the planner's
   own ray casting, not the merger's measurement) and the straight-line metres from the room's
   first door through the spots, as coverage per metre.

    python3 bench/campaign.py [--seeds 5]
"""
import argparse
import math
import os
import statistics
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(ROOT, "bench")] + [os.path.join(ROOT, "src", p, "src")
                                                 for p in sorted(os.listdir(os.path.join(ROOT, "src")))]
from plan_scaling import NOW, generated_building  # noqa: E402
from birs_planner import bim  # noqa: E402
from birs_planner.grid.rasterize import rasterize  # noqa: E402
from birs_planner.planning import campaign  # noqa: E402
from birs_planner.planning.viewpoints import plan_viewpoints, predicted_coverage  # noqa: E402
from birs_planner.planning.planner import Planner  # noqa: E402

LARGE_FLOOR = os.path.join(ROOT, "build", "large_floor", "large_floor.ifc")
SAMPLE = os.path.join(ROOT, "src", "birs_planner", "data", "sample_floor.ifc")
OFFICE_A = os.path.join(os.path.dirname(ROOT), "shared", "data", "ifc", "Office_A_20110811.ifc")


def viewpoints_against_centres(path, storey=""):
    """Per room: (label, area, centre's predicted coverage and metres, the plan's, its spots)."""
    b = bim.read(path, cache_dir=bim.default_cache_dir())
    name = b.storey_name(storey)
    grid = rasterize(b, storey=name)
    rows = []
    for room in b.rooms_on(name):
        doors = [d for d in b.doors if room.id in d.rooms]
        entry = tuple(doors[0].center[:2]) if doors else tuple(room.center)
        plan = plan_viewpoints(grid, room, entry)
        if plan.floor_cells == 0:
            continue
        path = [entry] + plan.viewpoints
        plan_m = sum(math.hypot(q[0] - p[0], q[1] - p[1]) for p, q in zip(path, path[1:]))
        centre_m = math.hypot(room.center[0] - entry[0], room.center[1] - entry[1])
        rows.append((room.label, room.area_m2, predicted_coverage(grid, room, [tuple(room.center)]), centre_m,
                     plan.predicted, plan_m, len(plan.viewpoints)))
    return rows


def tour_problem(building, n, seed):
    """(weights with the start first, rooms by scan age) for n rooms of a generated storey."""
    rng = np.random.default_rng(seed)
    rooms = [r.id for r in building.rooms]
    chosen = [rooms[k] for k in rng.choice(len(rooms), n + 1, replace=False)]
    w = Planner(building).room_weights(chosen, now=NOW)
    age = {r.id: (NOW - r.last_scan).total_seconds() if r.last_scan else float("inf") for r in building.rooms}
    by_age = sorted(range(1, n + 1), key=lambda k: (-age[chosen[k]], k))
    return w, by_age


def planning_time(building, rooms):
    """(s to weigh and order a campaign over ``rooms`` of ``building``, the first the start; how
    many rooms the start reaches)."""
    t0 = time.perf_counter()
    w = Planner(building).room_weights(rooms, now=NOW)
    reachable = [0] + [k for k in range(1, len(rooms)) if np.isfinite(w[0, k])]
    campaign.order_tour(w[np.ix_(reachable, reachable)])
    return time.perf_counter() - t0, len(reachable) - 1


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=5, help="random instances per size")
    args = ap.parse_args()
    building = generated_building(400, seed=1)
    print("tour weight / optimum (mean, worst over seeds); by scan age: the oldest scan first")
    print("| rooms | order_tour | heuristic | by scan age |")
    print("|---|---|---|---|")
    for n in (6, 8, 10, 12):
        ours, heur, age = [], [], []
        for seed in range(args.seeds):
            w, by_age = tour_problem(building, n, seed)
            exact = campaign.brute_force_tour(w)[0] if n <= 8 else campaign._held_karp(w, False)
            optimum = campaign.tour_weight(w, exact)
            ours.append(campaign.order_tour(w)[1] / optimum)
            heur.append(campaign.tour_weight(w, campaign.heuristic_tour(w)) / optimum)
            age.append(campaign.tour_weight(w, by_age) / optimum)
        print(f"| {n} | " + " | ".join(f"{statistics.mean(v):.3f} / {max(v):.3f}" for v in (ours, heur, age)) + " |")
    print("\nlarger campaigns: heuristic tour weight / by scan age (mean over seeds)")
    for n in (50, 200):
        ratios = []
        for seed in range(args.seeds):
            w, by_age = tour_problem(building, n, seed)
            ratios.append(campaign.order_tour(w)[1] / campaign.tour_weight(w, by_age))
        print(f"  {n} rooms: {statistics.mean(ratios):.3f}")
    print("\nplanning time (room weights + order), median of 3")
    sizes = []
    for n in (10, 50, 200):
        b = generated_building(n + 1, seed=2)
        sizes.append((b, [r.id for r in b.rooms], "generated"))
    if os.path.exists(LARGE_FLOOR):
        large = bim.read(LARGE_FLOOR, cache_dir=bim.default_cache_dir())
        sizes.append((large, [r.id for r in large.rooms_on(large.storey_name(""))], "large floor"))
    else:
        print(f"  (no {LARGE_FLOOR}: tests/run_all.sh generates it)")
    for b, rooms, what in sizes:
        times = [planning_time(b, rooms) for _ in range(3)]
        print(f"  {what}, {times[0][1]} rooms: {statistics.median(t for t, _ in times):.3f} s")
    print("\nviewpoints against the room's centre: predicted coverage, straight-line metres from the first door")
    for path, storey in ((SAMPLE, ""), (OFFICE_A, "Level 1")):
        if not os.path.exists(path):
            print(f"  (no {path}: skipped)")
            continue
        rows = viewpoints_against_centres(path, storey)
        print(f"{os.path.basename(path)}: {len(rows)} rooms")
        print("| room | m2 | centre: coverage / m | viewpoints: coverage / m (spots) |")
        print("|---|---|---|---|")
        for label, area, c_cov, c_m, p_cov, p_m, k in rows:
            print(f"| {label} | {area:.0f} | {c_cov:.0%} / {c_m:.1f} | {p_cov:.0%} / {p_m:.1f} ({k}) |")
        per_metre = [(c / max(cm, 1.0), p / max(pm, 1.0)) for _, _, c, cm, p, pm, _ in rows]
        print(f"  mean coverage: centre {statistics.mean(r[2] for r in rows):.0%}, viewpoints "
              f"{statistics.mean(r[4] for r in rows):.0%}; coverage per metre (metres floored at 1): centre "
              f"{statistics.mean(a for a, _ in per_metre):.3f}, viewpoints {statistics.mean(b for _, b in per_metre):.3f}")


if __name__ == "__main__":
    main()
