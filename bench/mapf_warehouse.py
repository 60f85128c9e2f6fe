"""The solver alone on warehouse maps: roadmap build, solve and dependency times per layout, robot count
and seed.

Layouts: ``gen`` is ``scenarios.generate.generate("warehouse", N, seed)`` (racks 5.5 x 1 m in rows, aisles
2 m, cross aisles 3 m, sized for N robots; starts and goals on the lower side of the aisles); a number
``w`` is :func:`coordination.instances.warehouse` with aisles ``w`` m wide (40 x 30 m, racks 1 x 6 m,
random starts and goals).  Clearance and separation default to the Coordinator's (0.15 m, 0.8 m).

    .venv/bin/python bench/mapf_warehouse.py [--robots 100,300] [--layouts gen,1.6,1.8,2.0] [--seeds 0,1]
                                             [--time-limit 20] [--separation 0.8] [--clearance 0.15]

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
from coordination.instances import Instance, warehouse  # noqa: E402
from coordination.mapf import solve  # noqa: E402
from coordination.roadmap import build_roadmap  # noqa: E402


def generated(n: int, seed: int) -> tuple[Instance, float]:
    """The ``generate("warehouse", n, seed)`` scenario as an instance, and its robots' radius."""
    from scenarios.generate import generate

    sc, _ = generate("warehouse", n, seed)
    b = sc.bounds
    walls = np.array([(w.x0, w.y0, w.x1, w.y1) for p in sc.polygons for w in p.walls()]
                     + [(w.x0, w.y0, w.x1, w.y1) for w in sc.walls], float).reshape(-1, 4)
    discs = np.array([(d.x, d.y, d.radius) for d in sc.obstacles], float).reshape(-1, 3)
    starts = np.array([(r.start.x, r.start.y) for r in sc.robots], float)
    goals = np.array([(r.goal.x, r.goal.y) for r in sc.robots], float)
    return Instance((b.x_min, b.y_min, b.x_max, b.y_max), discs, walls, starts, goals), sc.robots[0].radius


def run(n: int, layout: str, seed: int, time_limit: float, separation: float, clearance: float,
        deps: bool = True) -> dict:
    if layout == "gen":
        inst, radius = generated(n, seed)
    else:
        inst, radius = warehouse(n, seed=seed, aisle=float(layout), clearance=0.2 + clearance), 0.2
    t0 = time.perf_counter()
    try:
        road, vid = build_roadmap(inst.bounds, inst.discs, inst.walls, radius, clearance=clearance,
                                  separation=separation, terminals=np.concatenate([inst.starts, inst.goals]))
    except ValueError as e:
        return {"robots": n, "layout": layout, "seed": seed, "error": f"roadmap: {e}"}
    built = time.perf_counter() - t0
    try:
        sol = solve(road, vid[:n], vid[n:], time_limit=time_limit, seed=seed)
    except ValueError as e:
        return {"robots": n, "layout": layout, "seed": seed, "roadmap_s": round(built, 3),
                "vertices": road.n_vertices, "error": f"solve: {e}"}
    row = {"robots": n, "layout": layout, "seed": seed, "roadmap_s": round(built, 3), "vertices": road.n_vertices,
           "solved": bool(sol.solved), "solve_s": round(sol.time_s, 3),
           "makespan": sol.makespan if sol.solved else None, "nodes": sol.nodes}
    if sol.solved and deps:
        t0 = time.perf_counter()
        dependencies(road, sol.paths)
        row["deps_s"] = round(time.perf_counter() - t0, 3)
        row["valid"] = not validate(road, sol.paths, vid[n:])
    return row


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--robots", default="100,300")
    ap.add_argument("--layouts", default="gen,1.6,1.8,2.0")
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--time-limit", type=float, default=20.0)
    ap.add_argument("--separation", type=float, default=0.8)
    ap.add_argument("--clearance", type=float, default=0.15)
    ap.add_argument("--no-deps", action="store_true", help="skip the dependency build and validation")
    a = ap.parse_args()
    rows = []
    print("| robots | layout | seed | roadmap (s) | vertices | solved | solve (s) | makespan | nodes | deps (s) "
          "| valid |")
    print("|---:|---|---:|---:|---:|---|---:|---:|---:|---:|---|")
    for n in map(int, a.robots.split(",")):
        for layout in a.layouts.split(","):
            for seed in map(int, a.seeds.split(",")):
                r = run(n, layout, seed, a.time_limit, a.separation, a.clearance, not a.no_deps)
                rows.append(r)
                if "error" in r:
                    print(f"| {n} | {layout} | {seed} | {r.get('roadmap_s', '—')} | {r.get('vertices', '—')} "
                          f"| {r['error']} |||||", flush=True)
                    continue
                print(f"| {n} | {layout} | {seed} | {r['roadmap_s']} | {r['vertices']} | "
                      f"{'yes' if r['solved'] else 'no'} | {r['solve_s']} | {r['makespan'] or '—'} | {r['nodes']} "
                      f"| {r.get('deps_s', '—')} | {r.get('valid', '—')} |", flush=True)
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
