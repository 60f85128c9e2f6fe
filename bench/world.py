"""How fast the world's tick is: ``World.step`` (the world process's own step) with moving obstacles and sensing.

    python bench/world.py --robots 1000 --steps 200 --dt 0.05   # one case; last line is JSON
    python bench/world.py --suite                               # 10 ... 10,000 robots, markdown table

The scene keeps the density fixed as N grows (one robot per 4 m^2, radius
0.2 m, sensor range 2 m), with N / 50 moving discs (half at constant velocity,
half looping through waypoints, at least 4) and four walls around the arena;
every robot gets its own constant (v, omega). A step's cost does not depend on
``dt``: the real-time factor is ``steps_per_s x dt``.

Every case also runs, on the same scene and in the same process, a same-run
baseline (:class:`NaiveTick`): the plain-numpy "naive full tick" -- integrate
every unicycle (exact arc, no clipping, no tracking), move the discs, then each
robot's nearest obstacle (disc or wall, O(N M)) and nearest other robot (O(N^2),
in row chunks so memory stays bounded at 10,000 robots). It does *less* than
``World.step`` (no readings lists); ``ratio`` is our
steps/s over the baseline's, measured back to back on the same machine.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from world.core import DiscBody, WallBody, World  # noqa: E402

SUITE = ((10, 2000), (100, 1000), (1000, 300), (10_000, 40))
#: The naive baseline's O(N^2) block is at most this many robot pairs at once (~16 MB of float64).
CHUNK_PAIRS = 2_000_000


def scene(n: int, seed: int = 0) -> tuple[World, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    side = 2.0 * np.sqrt(n)
    world = World(sensor_range=2.0)
    world.add_robots([f"robot-{i}" for i in range(n)],
                     np.c_[rng.uniform(0, side, (n, 2)), rng.uniform(-np.pi, np.pi, n)], 0.2)
    for k in range(max(4, n // 50)):
        x, y = rng.uniform(0, side, 2)
        if k % 2:
            world.put_disc(DiscBody(f"cart-{k}", x, y, 0.5, *rng.uniform(-0.5, 0.5, 2), known=False))
        else:
            corners = [(x, y), (x + 3.0, y), (x + 3.0, y + 3.0), (x, y + 3.0)]
            world.put_disc(DiscBody(f"loop-{k}", x, y, 0.5, waypoints=corners, speed=0.8))
    world.walls = [WallBody("south", 0, 0, side, 0), WallBody("east", side, 0, side, side),
                   WallBody("north", side, side, 0, side), WallBody("west", 0, side, 0, 0)]
    return world, rng.uniform(0.0, 1.0, n), rng.uniform(-0.5, 0.5, n)


class NaiveTick:
    """The reference: a full tick written the obvious vectorised way, on a copy of a world's scene.

    Discs move at their current velocity (the loops' corners are ignored: same
    cost); the outputs are each robot's distance to its nearest obstacle
    (centre to the disc's or wall's nearest point) and to its nearest other
    robot (centre to centre).
    """

    def __init__(self, world: World, v: np.ndarray, omega: np.ndarray):
        self.pose = world.pose.copy()
        self.v, self.omega = np.asarray(v, float).copy(), np.asarray(omega, float).copy()
        _, rows = world.disc_arrays()
        self.discs = rows.copy()
        self.disc_v = np.asarray([(d.vx, d.vy) for d in world.discs.values()], float).reshape(-1, 2)
        self.walls = np.asarray([(w.x0, w.y0, w.x1, w.y1) for w in world.walls], float).reshape(-1, 4)
        self.nearest_obstacle = np.full(len(self.pose), np.inf)
        self.nearest_robot = np.full(len(self.pose), np.inf)

    def step(self, dt: float) -> None:
        x, y, theta = self.pose.T
        half = 0.5 * self.omega * dt
        chord = self.v * dt * np.sinc(half / np.pi)  # np.sinc(u) = sin(pi u) / (pi u)
        mid = theta + half
        self.pose = np.c_[x + chord * np.cos(mid), y + chord * np.sin(mid),
                          np.pi - np.mod(np.pi - (theta + self.omega * dt), 2.0 * np.pi)]
        self.discs[:, :2] += self.disc_v * dt
        xy = self.pose[:, :2]
        # Nearest obstacle: every robot against every disc, then every wall.
        d = (np.hypot(xy[:, None, 0] - self.discs[None, :, 0], xy[:, None, 1] - self.discs[None, :, 1])
             - self.discs[None, :, 2])
        nearest = d.min(axis=1) if d.shape[1] else np.full(len(xy), np.inf)
        if len(self.walls):
            a, ab = self.walls[None, :, :2], self.walls[None, :, 2:] - self.walls[None, :, :2]
            ap = xy[:, None, :] - a
            u = np.clip((ap * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-18), 0.0, 1.0)
            nearest = np.minimum(nearest, np.linalg.norm(ap - u[..., None] * ab, axis=-1).min(axis=1))
        self.nearest_obstacle = nearest
        # Nearest robot: squared distances, a block of rows at a time.
        n = len(xy)
        rows = max(1, CHUNK_PAIRS // max(n, 1))
        out = self.nearest_robot
        for start in range(0, n, rows):
            stop = min(n, start + rows)
            d2 = (xy[start:stop, None, 0] - xy[None, :, 0]) ** 2 + (xy[start:stop, None, 1] - xy[None, :, 1]) ** 2
            d2[np.arange(stop - start), np.arange(start, stop)] = np.inf
            out[start:stop] = d2.min(axis=1)
        np.sqrt(out, out=out)


def _rate(step, steps: int) -> float:
    step()  # warm-up: first allocations, imports
    start = time.perf_counter()
    for _ in range(steps):
        step()
    return steps / (time.perf_counter() - start)


def run_case(robots: int, steps: int, dt: float, baseline: bool = True) -> dict[str, float]:
    world, v, omega = scene(robots)
    naive = NaiveTick(world, v, omega)
    ours = _rate(lambda: world.step(dt, v, omega), steps)
    result = {"robots": robots, "steps_per_s": round(ours, 1), "real_time_factor": round(ours * dt, 2)}
    if baseline:
        base = _rate(lambda: naive.step(dt), max(2, steps // 4) if robots >= 5000 else steps)
        result.update(baseline_steps_per_s=round(base, 1), ratio=round(ours / base, 2))
    return result


def suite() -> None:
    print("| robots | steps/s | naive baseline steps/s | ratio | real-time factor at 10 ms "
          "| real-time factor at 50 ms |")
    print("|---:|---:|---:|---:|---:|---:|")
    for robots, steps in SUITE:
        fast = run_case(robots, steps, 0.01)
        slow = run_case(robots, steps, 0.05)
        # Same work per step: the better of two runs, for ours and the baseline alike.
        rate = max(fast["steps_per_s"], slow["steps_per_s"])
        base = max(fast["baseline_steps_per_s"], slow["baseline_steps_per_s"])
        base_text = f"{base:,.1f}" if base < 100 else f"{base:,.0f}"
        print(f"| {robots:,} | {rate:,.0f} | {base_text} | {rate / base:,.2f} | {rate * 0.01:,.1f} "
              f"| {rate * 0.05:,.1f} |", flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robots", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--dt", type=float, default=0.05)
    parser.add_argument("--suite", action="store_true", help="10, 100, 1,000 and 10,000 robots, markdown table")
    parser.add_argument("--no-baseline", action="store_true", help="skip the naive same-run baseline")
    args = parser.parse_args(argv)
    if args.suite:
        suite()
        return 0
    if args.robots < 1 or args.steps < 1 or not args.dt > 0:
        parser.error("--robots and --steps must be at least 1, --dt positive")
    print(f"world.step: {args.robots:,} robots, {args.steps} steps, dt {args.dt} s", flush=True)
    result = run_case(args.robots, args.steps, args.dt, baseline=not args.no_baseline)
    if "ratio" in result:
        print(f"ours {result['steps_per_s']:,.1f} steps/s, "
              f"naive baseline {result['baseline_steps_per_s']:,.1f} steps/s, ratio {result['ratio']:.2f}", flush=True)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
