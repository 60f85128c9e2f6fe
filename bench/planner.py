"""Path-planning benchmark: navigation function (+ smoothing) and plain potential field against grid A*.

    bench/planner.py [--maps N] [--size S] [--seed K] [--resolution H] [--quick]

Maps (a third of each, ``S × S`` metres): random discs, a U-shaped trap
between the start and the goal, and a random maze (recursive backtracker).
For each map: planning time and path length of the navigation-function
planner, of grid A* (the optimum on the same grid) and whether the plain
potential field reaches the goal.  ``length_ratio`` = navigation-function
path length / A* path length (≤ 1.1 is the target; below 1 because the
smoothed path is not confined to the 8 grid directions).  Success is counted
over maps where A* finds a path; a planner that answers on a map without one
is an error.

The last line printed is a JSON object.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from control.geometry import Circle, Obstacle, path_clearance, signed_distance, wall
from control.planning import plan_astar, plan_navigation_function, plan_potential_field

ROBOT_RADIUS, CLEARANCE = 0.2, 0.1
Map = tuple[
    str, list[Obstacle], np.ndarray, np.ndarray, tuple[float, float, float, float]
]


def random_discs(
    rng: np.random.Generator, size: float, count: int | None = None
) -> Map:
    """Discs of radius 0.3–1.2 m; start and goal near opposite corners (kept clear)."""
    start, goal = np.array([1.0, 1.0, 0.0]), np.array([size - 1.0, size - 1.0, 0.0])
    obstacles: list[Obstacle] = []
    for _ in range(count if count is not None else int(size * size / 8)):
        x, y, r = rng.uniform(0, size), rng.uniform(0, size), rng.uniform(0.3, 1.2)
        d = Circle(float(x), float(y), float(r))
        if (
            signed_distance(np.stack([start[:2], goal[:2]]), [d]).min()
            > ROBOT_RADIUS + CLEARANCE + 0.3
        ):
            obstacles.append(d)
    return "discs", obstacles, start, goal, (0.0, 0.0, size, size)


def u_trap(rng: np.random.Generator, size: float) -> Map:
    """A U open towards the start, the goal behind its bottom: the plain potential field's classic trap."""
    c = size / 2 + rng.uniform(-0.5, 0.5)
    h = size * rng.uniform(0.25, 0.35)
    depth = size * 0.2
    obstacles: list[Obstacle] = [
        wall(c - depth, c - h, c, c - h, 0.2),
        wall(c, c - h, c, c + h, 0.2),
        wall(c - depth, c + h, c, c + h, 0.2),
    ]
    start = np.array([c - depth / 2, c + rng.uniform(-h / 3, h / 3), 0.0])
    goal = np.array([size - 1.0, c, 0.0])
    return "u_trap", obstacles, start, goal, (0.0, 0.0, size, size)


def maze(
    rng: np.random.Generator, size: float, cell: float = 2.0, thickness: float = 0.1
) -> Map:
    """A perfect maze of ``cell``-metre corridors (randomised depth-first carving), start and goal at opposite
    corners."""
    n = max(2, int(size // cell))
    # open_[i, j, d]: the wall of cell (i, j) towards d = 0 east, 1 north is removed.
    open_e = np.zeros((n, n), dtype=bool)
    open_n = np.zeros((n, n), dtype=bool)
    seen = np.zeros((n, n), dtype=bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    while stack:
        i, j = stack[-1]
        nxt = [
            (i + di, j + dj)
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
            if 0 <= i + di < n and 0 <= j + dj < n and not seen[i + di, j + dj]
        ]
        if not nxt:
            stack.pop()
            continue
        a, b = nxt[rng.integers(len(nxt))]
        if a != i:
            open_e[min(a, i), j] = True
        else:
            open_n[i, min(b, j)] = True
        seen[a, b] = True
        stack.append((a, b))
    obstacles: list[Obstacle] = []
    L = n * cell
    for i in range(n):
        for j in range(n):
            x, y = i * cell, j * cell
            if i < n - 1 and not open_e[i, j]:
                obstacles.append(wall(x + cell, y, x + cell, y + cell, thickness))
            if j < n - 1 and not open_n[i, j]:
                obstacles.append(wall(x, y + cell, x + cell, y + cell, thickness))
    # The outer wall, so nothing can go round the maze.
    obstacles += [
        wall(0, 0, L, 0, thickness),
        wall(L, 0, L, L, thickness),
        wall(L, L, 0, L, thickness),
        wall(0, L, 0, 0, thickness),
    ]
    start = np.array([cell / 2, cell / 2, 0.0])
    goal = np.array([L - cell / 2, L - cell / 2, 0.0])
    return "maze", obstacles, start, goal, (0.0, 0.0, L, L)


def run(maps: int, size: float, seed: int, resolution: float) -> dict[str, float]:
    rng = np.random.default_rng(seed)
    makers = (random_discs, u_trap, maze)
    rows = []
    for m in range(maps):
        kind, obstacles, start, goal, bounds = makers[m % 3](rng, size)
        kw = {"resolution": resolution, "bounds": bounds}
        t0 = time.perf_counter()
        nf = plan_navigation_function(
            start, goal, obstacles, ROBOT_RADIUS, CLEARANCE, **kw
        )
        t1 = time.perf_counter()
        a = plan_astar(start, goal, obstacles, ROBOT_RADIUS, CLEARANCE, **kw)
        t2 = time.perf_counter()
        pf = plan_potential_field(
            start, goal, obstacles, ROBOT_RADIUS, CLEARANCE, max_iterations=3000
        )
        row = {
            "kind": kind,
            "exists": a.ok,
            "nf_ok": nf.ok,
            "pf_ok": pf.ok,
            "nf_ms": (t1 - t0) * 1e3,
            "astar_ms": (t2 - t1) * 1e3,
            "ratio": nf.length / a.length if nf.ok and a.ok else float("nan"),
            "clear": path_clearance(nf.path, obstacles)
            >= ROBOT_RADIUS + CLEARANCE - 1e-9
            if nf.ok
            else True,
        }
        rows.append(row)
        print(
            f"map {m:3d} {kind:6s} path={'yes' if a.ok else 'no ':3s} nf={'ok' if nf.ok else 'FAIL':4s} "
            f"pf={'ok' if pf.ok else 'trapped' if 'local minimum' in pf.reason else 'fail':7s} "
            f"len nf/A*={row['ratio']:.3f} nf={row['nf_ms']:7.1f} ms A*={row['astar_ms']:7.1f} ms"
        )
    exists = [r for r in rows if r["exists"]]
    ratios = np.array([r["ratio"] for r in exists if r["nf_ok"]])
    return {
        "maps": maps,
        "maps_with_path": len(exists),
        "success_rate": float(np.mean([r["nf_ok"] for r in exists])) if exists else 1.0,
        "false_success": int(sum(r["nf_ok"] and not r["exists"] for r in rows)),
        "clearance_violations": int(sum(not r["clear"] for r in rows)),
        "potential_field_success_rate": float(np.mean([r["pf_ok"] for r in exists]))
        if exists
        else 1.0,
        "length_ratio_median": float(np.median(ratios))
        if len(ratios)
        else float("nan"),
        "length_ratio_max": float(np.max(ratios)) if len(ratios) else float("nan"),
        "plan_ms_median": float(np.median([r["nf_ms"] for r in rows])),
        "astar_ms_median": float(np.median([r["astar_ms"] for r in rows])),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--maps", type=int, default=30)
    ap.add_argument("--size", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--resolution", type=float, default=0.1)
    ap.add_argument("--quick", action="store_true", help="6 maps of 12 m (< 10 s)")
    args = ap.parse_args(argv)
    maps, size = (6, 12.0) if args.quick else (args.maps, args.size)
    t0 = time.perf_counter()
    summary = run(maps, size, args.seed, args.resolution)
    summary["total_s"] = round(time.perf_counter() - t0, 2)
    print(json.dumps(summary))
    return 0 if summary["success_rate"] == 1.0 and summary["false_success"] == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
