"""The solver alone on the warehouse of :func:`coordination.instances.warehouse` (40 x 30 m, racks 1 x 6 m):
roadmap build, solve and dependency times per aisle width, robot count and seed.

    .venv/bin/python bench/mapf_warehouse.py [--robots 100,300] [--aisles 1.6,1.8,2.0] [--seeds 0,1]
                                             [--time-limit 30] [--separation 0.8]

stdout: a markdown table; the last line is a JSON list of the rows.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from coordination.dependencies import dependencies  # noqa: E402
from coordination.execution import validate  # noqa: E402
from coordination.instances import warehouse  # noqa: E402
from coordination.mapf import solve  # noqa: E402
from coordination.roadmap import build_roadmap  # noqa: E402


def run(n: int, aisle: float, seed: int, time_limit: float, separation: float, radius: float = 0.2) -> dict:
    inst = warehouse(n, seed=seed, aisle=aisle)
    t0 = time.perf_counter()
    road, vid = build_roadmap(inst.bounds, inst.discs, inst.walls, radius, separation=separation,
                              terminals=np.concatenate([inst.starts, inst.goals]))
    built = time.perf_counter() - t0
    sol = solve(road, vid[:n], vid[n:], time_limit=time_limit, seed=seed)
    row = {"robots": n, "aisle": aisle, "seed": seed, "roadmap_s": round(built, 3), "vertices": road.n_vertices,
           "solved": bool(sol.solved), "solve_s": round(sol.time_s, 3), "makespan": sol.makespan if sol.solved else None,
           "nodes": sol.nodes}
    if sol.solved:
        t0 = time.perf_counter()
        dependencies(road, sol.paths)
        row["deps_s"] = round(time.perf_counter() - t0, 3)
        row["valid"] = not validate(road, sol.paths, vid[n:])
    return row


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--robots", default="100,300")
    ap.add_argument("--aisles", default="1.6,1.8,2.0")
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--separation", type=float, default=0.8)
    a = ap.parse_args()
    rows = []
    print("| robots | aisle (m) | seed | roadmap (s) | solved | solve (s) | makespan | nodes | deps (s) | valid |")
    print("|---:|---:|---:|---:|---|---:|---:|---:|---:|---|")
    for n in map(int, a.robots.split(",")):
        for aisle in map(float, a.aisles.split(",")):
            for seed in map(int, a.seeds.split(",")):
                r = run(n, aisle, seed, a.time_limit, a.separation)
                rows.append(r)
                print(f"| {n} | {aisle} | {seed} | {r['roadmap_s']} | {'yes' if r['solved'] else 'no'} | {r['solve_s']} "
                      f"| {r['makespan'] or '—'} | {r['nodes']} | {r.get('deps_s', '—')} | {r.get('valid', '—')} |",
                      flush=True)
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
