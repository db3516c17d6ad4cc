#!/usr/bin/env python3
"""A* on a 2 000 x 2 000 grid: BIRS's A* (the C kernel libbirs_astar.so behind
birs_planner.navigation.astar) vs networkx.astar_path on the very same graph (same edges, same costs, same
octile heuristic; --landmarks N additionally gives BIRS the ALT heuristic, which networkx lacks).

The grid is a generated floor plan: a 100 x 100 m building at 0.05 m with corridors, rooms,
door gaps and glass walls. Target: >= 20x faster than networkx. Graph construction is timed
separately from the searches.
"""
import argparse
import math
import sys
import time

import numpy as np

sys.path[:0] = [p for p in __import__("glob").glob(__file__.rsplit("/bench/", 1)[0] + "/src/*/src")]
from birs_planner.navigation.astar import SQRT2, AStar, Costmap  # noqa: E402
from birs_planner.grid.gridmap import GridMap  # noqa: E402


def floor_plan(size, seed=0, res=0.05):
    rng = np.random.default_rng(seed)
    occ = np.zeros((size, size), dtype=np.int8)
    cls = np.zeros((size, size), dtype=np.uint8)
    occ[[0, -1], :] = occ[:, [0, -1]] = 100
    cls[occ == 100] = 1
    step = int(8 / res)  # rooms every 8 m
    for k in range(step, size - 1, step):
        for axis in (0, 1):
            wall = np.zeros(size, dtype=bool)
            wall[:] = True
            for d in range(step // 2, size, step):  # a 1.2 m door in every room side
                wall[max(0, d - 12):d + 12] = False
            if rng.random() < 0.15:  # and some long openings
                a = rng.integers(0, size - 200)
                wall[a:a + 200] = False
            if axis == 0:
                occ[k:k + 4, wall] = 100
                cls[k:k + 4, wall] = 3 if rng.random() < 0.2 else 2
            else:
                occ[wall, k:k + 4] = 100
                cls[wall, k:k + 4] = 1
    return GridMap(occ, res, (0.0, 0.0), cls)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--size", type=int, default=2000, help="grid side in cells (default 2000)")
    p.add_argument("--queries", type=int, default=3)
    p.add_argument("--skip-networkx", action="store_true", help="only time BIRS's A*")
    p.add_argument("--landmarks", type=int, default=0,
                   help="ALT landmarks for BIRS (default 0: the octile heuristic, like networkx)")
    args = p.parse_args()
    grid = floor_plan(args.size)
    t0 = time.perf_counter()
    planner = AStar(Costmap(grid), landmarks=args.landmarks)
    build = time.perf_counter() - t0
    print(f"grid {args.size} x {args.size} ({args.size * grid.resolution:.0f} m square), "
          f"costmap + {args.landmarks} landmarks built in {build:.2f} s")
    rng = np.random.default_rng(1)
    free = np.argwhere(~planner.costmap.lethal)
    queries = []
    while len(queries) < args.queries:
        a, b = free[rng.integers(len(free))], free[rng.integers(len(free))]
        if math.dist(a, b) > 0.6 * args.size:
            queries.append((tuple(grid.cell_to_world(a[1], a[0])), tuple(grid.cell_to_world(b[1], b[0]))))
    ours = []
    paths = []
    for s, g in queries:
        t0 = time.perf_counter()
        path = planner.plan(s, g)
        ours.append(time.perf_counter() - t0)
        paths.append(path)
        print(f"  BIRS A*: {ours[-1]:.2f} s, path {path.length:.1f} m, cost {path.cost:.2f}, "
              f"{path.expanded} nodes reached", flush=True)
    if args.skip_networkx:
        return
    import networkx as nx
    t0 = time.perf_counter()
    g = nx.DiGraph()
    rows, cols, costs = planner.edges()
    g.add_weighted_edges_from(zip(rows.tolist(), cols.tolist(), costs.tolist()))
    nx_build = time.perf_counter() - t0
    w = args.size

    def octile(u, v):
        dx, dy = abs(u % w - v % w), abs(u // w - v // w)
        return max(dx, dy) + (SQRT2 - 1.0) * min(dx, dy)
    theirs = []
    for (s, goal), path in zip(queries, paths):
        si = path.cells[0][1] * w + path.cells[0][0]
        gi = path.cells[-1][1] * w + path.cells[-1][0]
        t0 = time.perf_counter()
        nodes = nx.astar_path(g, si, gi, heuristic=octile, weight="weight")
        theirs.append(time.perf_counter() - t0)
        cost = sum(g[a][b]["weight"] for a, b in zip(nodes, nodes[1:])) * grid.resolution
        print(f"  networkx.astar_path: {theirs[-1]:.2f} s, cost {cost:.2f} (BIRS {path.cost:.2f})", flush=True)
    print(f"networkx graph ({g.number_of_edges()} edges) built in {nx_build:.1f} s")
    ratios = [t / o for t, o in zip(theirs, ours)]
    print("per-query ratio networkx / BIRS: " + ", ".join(f"{r:.1f}x" for r in ratios))
    print(f"median BIRS A* {np.median(ours):.2f} s vs networkx {np.median(theirs):.2f} s: "
          f"{np.median(theirs) / np.median(ours):.1f}x faster (target >= 20x)")


if __name__ == "__main__":
    main()
