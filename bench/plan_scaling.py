#!/usr/bin/env python3
"""Semantic planning time vs building size, against networkx.dijkstra_path on the same graph.

Buildings are generated grids of rooms (random areas, scan dates, hazards, door swings).
For each size: median time of Planner.plan (full call: weights, search, exact tie-breaks,
hazard-blind comparison) over random room pairs, and median networkx.dijkstra_path time on
the same expanded graph (edge u->v costs W_E + W_V(v)), measured side by side.
Target: 10 000 rooms in under 50 ms.
"""
import argparse
import datetime as dt
import math
import random
import statistics
import sys
import time

import networkx as nx

sys.path[:0] = [p for p in __import__("glob").glob(__file__.rsplit("/bench/", 1)[0] + "/src/*/src")]
from birs_planner import bim  # noqa: E402
from birs_planner.planning.planner import Planner  # noqa: E402

NOW = bim.parse_time("2026-12-01")


def generated_building(n_rooms, seed=0):
    rng = random.Random(seed)
    side = int(math.ceil(math.sqrt(n_rooms)))
    b = bim.Building(name=f"generated-{n_rooms}")
    for k in range(n_rooms):
        i, j = divmod(k, side)
        x, y = 6.0 * i, 6.0 * j
        scan = None if rng.random() < 0.3 else NOW - dt.timedelta(days=rng.uniform(0, 30))
        b.rooms.append(bim.Room(id=f"R{k:06d}", name=f"R{k}", footprint=[(x, y), (x + 6, y), (x + 6, y + 6), (x, y + 6)],
                                center=(x + 3, y + 3), area_m2=rng.choice([30.0, 75.0, 140.0]), last_scan=scan,
                                hazard_level="high" if rng.random() < 0.03 else "none"))
    d = 0
    for k in range(n_rooms):
        i, j = divmod(k, side)
        for nb in ((k + side) if i + 1 < side else None, (k + 1) if j + 1 < side else None):
            if nb is not None and nb < n_rooms and rng.random() < 0.9:
                a, c = (k, nb) if rng.random() < 0.5 else (nb, k)
                b.doors.append(bim.Door(id=f"D{d:07d}", name=f"D{d}", operation_type="SINGLE_SWING_LEFT",
                                        back_room=f"R{a:06d}", swing_room=f"R{c:06d}"))
                d += 1
    return b


def expanded_graph(planner, building):
    g = planner.graph.to_networkx(building.weights, NOW)
    out = nx.DiGraph()
    for u, v, data in g.edges(data=True):
        cost = data["weight"] + g.nodes[v]["weight"]
        if not out.has_edge(u, v) or out[u][v]["weight"] > cost:
            out.add_edge(u, v, weight=cost)
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sizes", default="100,1000,10000,100000")
    p.add_argument("--queries", type=int, default=7)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    print(f"{'rooms':>8} {'doors':>8} {'build s':>8} {'plan ms':>9} {'networkx ms':>12} {'ratio':>7}")
    for n in [int(s) for s in args.sizes.split(",")]:
        b = generated_building(n, args.seed)
        t0 = time.perf_counter()
        planner = Planner(b)
        build = time.perf_counter() - t0
        g = expanded_graph(planner, b)
        rng = random.Random(args.seed + n)
        ours, theirs = [], []
        pairs = []
        while len(pairs) < args.queries:
            s, t = rng.sample(b.rooms, 2)
            if nx.has_path(g, s.id, t.id):
                pairs.append((s.id, t.id))
        for s, t in pairs:
            t0 = time.perf_counter()
            route = planner.plan(s, t, now=NOW)
            ours.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            path = nx.dijkstra_path(g, s, t)
            theirs.append(time.perf_counter() - t0)
            w_nx = sum(g[u][v]["weight"] for u, v in zip(path, path[1:])) + planner.graph.node_weights(
                b.weights, NOW)[planner.graph.index[s]]
            assert abs(w_nx - route.total_weight) < 1e-6, "planner and networkx disagree on the weight"
        mo, mt = statistics.median(ours) * 1e3, statistics.median(theirs) * 1e3
        print(f"{n:>8} {len(b.doors):>8} {build:>8.2f} {mo:>9.2f} {mt:>12.2f} {mt / mo:>6.1f}x", flush=True)
    print("plan = full Planner.plan (two searches: with and without hazards, exact tie-breaks); "
          "networkx = one dijkstra_path on the same expanded graph; same routes' weights checked equal")


if __name__ == "__main__":
    main()
