"""Joint coordination without processes: the real :class:`~coordination.coordinator.Coordinator` and
:class:`~robot.route.RouteDriver` on exact unicycles, for quick what-ifs on generated instances.

Each robot asks as the robot agent does (standing: every ``poll`` s; driving: on its last leg, and every
poll while held at a limit); its answers drive a route driver; the unicycles are integrated exactly;
the Supervisor observes every step. There is no messaging, no collision guard and no lock-step, so it
runs in about a second per instance, and its makespans come within a few seconds of ``robotopia run``'s
(the end-to-end figures are ``bench/coordination.py``'s).

    .venv/bin/python bench/coordination_model.py --kinds circle,swap --sizes 8,16
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from coordination.coordinator import Coordinator, Task  # noqa: E402
from robot.route import RouteDriver  # noqa: E402
from scenarios.generate import KINDS, generate  # noqa: E402
from scenarios.robots import robot_map  # noqa: E402


def run(kind: str, n: int, seed: int = 0, dt: float = 0.05, poll: float = 0.1, t_max: float = 900.0) -> dict:
    s, _ = generate(kind, n, seed)
    m = robot_map(s)
    discs = np.array([(d.x, d.y, d.radius) for d in m.discs], float).reshape(-1, 3)
    walls = np.array([(w.x0, w.y0, w.x1, w.y1) for w in m.walls], float).reshape(-1, 4)
    c = Coordinator(tuple(m.bounds), discs, walls, separation=0.8)  # type: ignore[arg-type]
    for r in s.robots:
        c.add(Task(r.name, r.start.x, r.start.y, (r.goal.x, r.goal.y), r.radius))
    started = time.perf_counter()
    c.plan()
    names = [r.name for r in s.robots]
    pose = {r.name: [r.start.x, r.start.y, r.start.theta] for r in s.robots}
    drivers = {r.name: RouteDriver(r.v_max or s.v_max, s.omega_max) for r in s.robots}
    next_ask = dict.fromkeys(names, 0.0)
    asked = dict.fromkeys(names, -1)
    arrived: dict[str, float] = {}
    t, closest = 0.0, math.inf
    while t < t_max and len(arrived) < len(names):
        c.observe(t, {nm: (pose[nm][0], pose[nm][1]) for nm in names})
        for nm in names:
            d = drivers[nm]
            if (d.at_end and t >= next_ask[nm]) or (not d.at_end and d.last_leg and (
                    asked[nm] != d.released or (d.limited and t >= next_ask[nm]))):
                asked[nm], next_ask[nm] = d.released, t + poll
                r = c.release(nm)
                if r.plan != d.plan:
                    d.start(r.plan, (pose[nm][0], pose[nm][1]))
                if r.status == "go" or r.points:
                    d.extend(r.plan, r.first, list(r.points), r.limit)
                if r.status == "done":
                    arrived.setdefault(nm, t)
        for nm in names:
            x, y, th = pose[nm]
            v, w = drivers[nm].command((x, y, th), dt)
            if abs(w) < 1e-9:
                x, y = x + v * dt * math.cos(th), y + v * dt * math.sin(th)
            else:
                x += v / w * (math.sin(th + w * dt) - math.sin(th))
                y -= v / w * (math.cos(th + w * dt) - math.cos(th))
            pose[nm] = [x, y, th + w * dt]
        xy = np.array([pose[nm][:2] for nm in names])
        gaps = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
        np.fill_diagonal(gaps, np.inf)
        closest = min(closest, float(gaps.min()))
        t += dt
    done = len(arrived) == len(names)
    return {"kind": kind, "robots": n, "seed": seed, "arrived": len(arrived),
            "makespan": round(max(arrived.values()), 2) if done else None,
            "sum_of_times": round(sum(arrived.values()), 1) if done else None,
            "min_centre_distance": round(closest, 3), "plan_steps": c.solves[-1].makespan,
            "wall_s": round(time.perf_counter() - started, 2)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--kinds", default=",".join(KINDS))
    parser.add_argument("--sizes", default="8,16,32")
    parser.add_argument("--seeds", type=int, default=1)
    args = parser.parse_args(argv)
    print("| kind | N | seed | arrived | makespan (s) | sum of times (s) | min centre (m) | plan steps | wall (s) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for kind in args.kinds.split(","):
        for n in map(int, args.sizes.split(",")):
            for seed in range(args.seeds):
                r = run(kind, n, seed)
                print(f"| {kind} | {n} | {seed} | {r['arrived']}/{n} | {r['makespan'] or '—'} | "
                      f"{r['sum_of_times'] or '—'} | {r['min_centre_distance']} | {r['plan_steps']} | {r['wall_s']} |",
                      flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
