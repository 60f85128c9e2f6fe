"""How fast the world's tick is: ``World.step`` (the world process's own step) with moving obstacles and sensing.

    python bench/world.py --robots 1000 --steps 200 --dt 0.05   # one case; last line is JSON
    python bench/world.py --suite                               # 10 ... 10,000 robots, markdown table

The scene keeps the density fixed as N grows (one robot per 4 m^2, radius
0.2 m, sensor range 2 m), with N / 50 moving discs (half at constant velocity,
half looping through waypoints, at least 4) and four walls around the arena;
every robot gets its own constant (v, omega). A step's cost does not depend on
``dt``: the real-time factor is ``steps_per_s x dt``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from world.core import Disc, Wall, World  # noqa: E402

SUITE = ((10, 2000), (100, 1000), (1000, 300), (10_000, 40))


def scene(n: int, seed: int = 0) -> tuple[World, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    side = 2.0 * np.sqrt(n)
    world = World(sensor_range=2.0)
    world.add_robots([f"robot-{i}" for i in range(n)],
                     np.c_[rng.uniform(0, side, (n, 2)), rng.uniform(-np.pi, np.pi, n)], 0.2)
    for k in range(max(4, n // 50)):
        x, y = rng.uniform(0, side, 2)
        if k % 2:
            world.put_disc(Disc(f"cart-{k}", x, y, 0.5, *rng.uniform(-0.5, 0.5, 2), known=False))
        else:
            corners = [(x, y), (x + 3.0, y), (x + 3.0, y + 3.0), (x, y + 3.0)]
            world.put_disc(Disc(f"loop-{k}", x, y, 0.5, waypoints=corners, speed=0.8))
    world.walls = [Wall("south", 0, 0, side, 0), Wall("east", side, 0, side, side),
                   Wall("north", side, side, 0, side), Wall("west", 0, side, 0, 0)]
    return world, rng.uniform(0.0, 1.0, n), rng.uniform(-0.5, 0.5, n)


def run_case(robots: int, steps: int, dt: float) -> dict[str, float]:
    world, v, omega = scene(robots)
    world.step(dt, v, omega)  # warm-up: first allocations, imports
    start = time.perf_counter()
    for _ in range(steps):
        world.step(dt, v, omega)
    elapsed = time.perf_counter() - start
    steps_per_s = steps / elapsed
    return {"robots": robots, "steps_per_s": round(steps_per_s, 1), "real_time_factor": round(steps_per_s * dt, 2)}


def suite() -> None:
    print("| robots | steps/s | real-time factor at 10 ms | real-time factor at 50 ms |")
    print("|---:|---:|---:|---:|")
    for robots, steps in SUITE:
        fast = run_case(robots, steps, 0.01)
        slow = run_case(robots, steps, 0.05)
        rate = max(fast["steps_per_s"], slow["steps_per_s"])  # same work per step: the better of two runs
        print(f"| {robots:,} | {rate:,.0f} | {rate * 0.01:,.1f} | {rate * 0.05:,.1f} |", flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robots", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--dt", type=float, default=0.05)
    parser.add_argument("--suite", action="store_true", help="10, 100, 1,000 and 10,000 robots, markdown table")
    args = parser.parse_args(argv)
    if args.suite:
        suite()
        return 0
    if args.robots < 1 or args.steps < 1 or not args.dt > 0:
        parser.error("--robots and --steps must be at least 1, --dt positive")
    print(json.dumps(run_case(args.robots, args.steps, args.dt)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
