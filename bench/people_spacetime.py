"""How fast a scenario with people could go if their walks were known: prioritised planning in space-time.

    .venv/bin/python bench/people_spacetime.py --kinds swap --sizes 6,8 --seeds 10 --people 2 --no-give-way

A yardstick for the coordination with people (docs/coordination.md, "What it does not do yet"), not a
planner of the product. Each generated instance (``scenarios.generate.generate``) is put on a grid of
``h`` = 0.1 m and time steps of ``h / v_max``; each robot in turn (by name) gets the earliest space-time
path to its goal (a breadth-first search over the 8-neighbour moves and waiting, one cell per step) in
which it stays

* ``r + r_p + walk_margin`` (0.85 m) from every person at every step, people walking exactly as the world
  moves them (:func:`world.core._loop_position`: known to the planner from the start),
* ``separation`` (0.7 m) from the robots planned before it, which stay at their goals once there, and
* its radius plus 0.05 m from walls (the guard's gap),

and can stay at its goal from its arrival on. It is optimistic: no turns in place, diagonal moves at
``sqrt(2) v_max``, and a robot's start counts as free once it is planned (robots still standing there are
not avoided), so its makespan is not a plan the robots could drive. It is no bound either: the order is
fixed. What it says is the scale: where it finds 10-16 s, the people do not make the instance slow; the
robots' way of dealing with them does.

Beside it, what the product's own plan timed round people gets on the same instance (``roadmap, timed``):
the Supervisor's :class:`coordination.coordinator.Coordinator` is shown the people walking exactly as the
world moves them, with the robots at their starts, until both ends of every walk are known (at most 12 s);
then the prioritised plan timed round them on the roadmap (``Coordinator._hazard``,
:func:`coordination.prioritised.plan`) is solved, and its steps times the step the hazard assumes are
given, or ``none`` when it is not found. It is what the plan could be once the walks are known: on a 0.9 m
roadmap with whole-step waits, against the 0.1 m, 0.1 s grid above.

With ``--driven``, a third comparison (``roadmap, driven``, and the planner's time): the Coordinator's
roadmap planned in ticks of 0.1 s by :func:`coordination.timed.plan`, once the walks are known: each robot
in turn (by name first) waits a tick or drives an edge, turning in place at ``omega_max`` to face it and then at
``v_max``, its centre checked at every tick against the people (walking as the Coordinator predicts from
their walks, 0.85 m) and the robots planned before (0.7 m). The makespan counts from t = 0. It is what the
roadmap allows to robots that drive a timed plan to the tick, before any margin for their errors; ``no
path for`` a robot where no order tried gets it one.

stdout: a markdown table (instance, makespan, sum of times, the plain lower bound's makespan for
comparison: each robot's straight-line distance over ``v_max``, and the roadmap's plans).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.ndimage import binary_dilation

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from coordination.coordinator import STEP_EXTRA, Coordinator, Person, Task  # noqa: E402
from coordination.prioritised import plan as prioritised_plan  # noqa: E402
from coordination.timed import NoTimedPath  # noqa: E402
from coordination.timed import plan as timed_plan  # noqa: E402
from coordination.walks import positions  # noqa: E402
from scenarios.generate import generate  # noqa: E402
from scenarios.robots import robot_map  # noqa: E402
from world.core import _loop_position  # noqa: E402

H = 0.1
PEOPLE_MARGIN, SEPARATION, WALL_GAP = 0.35, 0.7, 0.05
NEIGHBOURS = np.ones((3, 3), bool)


def plan(scenario, horizon: float) -> dict[str, float] | str:
    """Each robot's arrival time [s] (see the module's docstring), or the name of the first robot with no path."""
    b = scenario.bounds
    v = scenario.v_max
    xs = np.arange(b.x_min + H / 2, b.x_max, H)
    ys = np.arange(b.y_min + H / 2, b.y_max, H)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    radius = max(r.radius for r in scenario.robots)
    free = (X > b.x_min + radius) & (X < b.x_max - radius) & (Y > b.y_min + radius) & (Y < b.y_max - radius)
    for w in scenario.walls:
        a, d = np.array([w.x0, w.y0]), np.array([w.x1 - w.x0, w.y1 - w.y0])
        u = np.clip(((X - a[0]) * d[0] + (Y - a[1]) * d[1]) / max(float(d @ d), 1e-12), 0.0, 1.0)
        free &= np.hypot(X - a[0] - u * d[0], Y - a[1] - u * d[1]) > radius + WALL_GAP
    for o in scenario.obstacles:
        free &= np.hypot(X - o.x, Y - o.y) > radius + o.radius + WALL_GAP
    dt = H / v
    steps = int(horizon / dt)
    free_of_people = np.repeat(free[None], steps, axis=0)
    for m in scenario.moving:
        wp = np.asarray(m.waypoints or [(m.x, m.y)], float)
        for k in range(steps):
            px, py = (_loop_position(wp, m.speed * k * dt)[:2] if len(wp) >= 2 else (m.x, m.y))
            free_of_people[k] &= np.hypot(X - px, Y - py) > radius + m.radius + PEOPLE_MARGIN

    def cell(x: float, y: float) -> tuple[int, int]:
        return int((x - b.x_min) / H), int((y - b.y_min) / H)

    planned: list[list[tuple[int, int]]] = []
    arrivals: dict[str, float] = {}
    for r in sorted(scenario.robots, key=lambda r: r.name):
        start, goal = cell(r.start.x, r.start.y), cell(r.goal.x, r.goal.y)

        def open_at(k: int) -> np.ndarray:
            out = free_of_people[k].copy()
            for path in planned:
                i, j = path[min(k, len(path) - 1)]
                out &= np.hypot(X - xs[i], Y - ys[j]) > SEPARATION
            return out

        reach = [np.zeros_like(free)]
        reach[0][start] = True
        arrived = None
        for k in range(1, steps):
            reach.append(binary_dilation(reach[-1], NEIGHBOURS) & open_at(k))
            if reach[-1][goal] and all(open_at(j)[goal] for j in range(k, steps, 5)):
                arrived = k
                break
        if arrived is None:
            return r.name
        path = [goal]
        for k in range(arrived - 1, -1, -1):
            i, j = path[-1]
            path.append(next((i + di, j + dj) for di in (0, -1, 1) for dj in (0, -1, 1)
                             if 0 <= i + di < len(xs) and 0 <= j + dj < len(ys) and reach[k][i + di, j + dj]))
        planned.append(path[::-1])
        arrivals[r.name] = arrived * dt
    return arrivals


def _learned(scenario, known_by: float = 12.0, dt: float = 0.05) -> tuple[Coordinator, float, np.ndarray]:
    """The Coordinator shown the people's exact motion, robots at their starts, until every walk's end is known
    (``known_by`` at most); with that time [s] and the known discs."""
    m = robot_map(scenario)
    discs = np.array([(d.x, d.y, d.radius) for d in m.discs], float).reshape(-1, 3)
    walls = np.array([(w.x0, w.y0, w.x1, w.y1) for w in m.walls], float).reshape(-1, 4)
    c = Coordinator(tuple(m.bounds), discs, walls, separation=SEPARATION + 0.1, speed=scenario.v_max,
                    turn_rate=scenario.omega_max)
    for r in scenario.robots:
        c.add(Task(r.name, r.start.x, r.start.y, (r.goal.x, r.goal.y), r.radius))
    where = {r.name: (r.start.x, r.start.y) for r in scenario.robots}

    def people(t: float) -> dict[str, Person]:
        out = {}
        for d in scenario.moving:
            x, y, ux, uy = _loop_position(np.asarray(d.waypoints, float), d.speed * t)
            out[d.id] = Person(x, y, d.radius, ux * d.speed, uy * d.speed)
        return out

    def unknown() -> bool:
        return any((o.vx or o.vy) and len(positions(o.x, o.y, o.vx, o.vy, c._trails.get(k, np.zeros((0, 2))),
                                                    np.zeros(1))) < 2 for k, o in c._people.items())

    t = dt
    c.observe(t, where, people(t))
    while unknown() and t < known_by:
        t += dt
        c.observe(t, where, people(t))
    return c, t, discs


def _roadmap(c: Coordinator, scenario, discs: np.ndarray):
    names = sorted(c.tasks)
    xy = np.array([(c.tasks[n].x, c.tasks[n].y) for n in names] + [c.tasks[n].goal for n in names], float)
    return c._roadmap(discs, max(r.radius for r in scenario.robots), xy)[:2]


def roadmap_timed(scenario) -> tuple[float, float | None]:
    """When every walk's end was known [s], and the makespan [s] of the prioritised plan timed round the people
    on the Coordinator's roadmap then (None: not found); see the module's docstring."""
    c, t, discs = _learned(scenario)
    names = sorted(c.tasks)
    roadmap, ids = _roadmap(c, scenario, discs)
    hazard = c._hazard(roadmap)
    n = len(names)
    paths = prioritised_plan(roadmap, ids[:n].tolist(), ids[n:].tolist(), hazard=hazard)
    step = roadmap.spacing / c.speed + STEP_EXTRA
    return t, None if paths is None else (paths.shape[1] - 1) * step


TICK = 0.1


def roadmap_driven(scenario, horizon: float = 90.0, paths: dict[str, np.ndarray] | None = None,
                   stats: dict[str, float] | None = None) -> dict[str, float] | str:
    """Each robot's arrival time [s] from t = 0 when driving the roadmap to the tick (see the module's
    docstring; :func:`coordination.timed.plan`), or the name of the robot no order tried gets a path; ``paths`` gets
    each robot's centre at every tick from when the walks are known (``(T + 1, 2)``) and ``"t0"`` that time, as
    a 1-array; ``stats`` gets ``"solve_s"``, the planner's own time [s] (wall clock)."""
    c, t0, discs = _learned(scenario)
    roadmap, ids = _roadmap(c, scenario, discs)
    robots = sorted(scenario.robots, key=lambda r: r.name)
    n = len(robots)
    tau = np.arange(int(round(horizon / TICK)) + 1) * TICK
    radius = max(r.radius for r in robots)
    people, reach = [], []  # to and fro between their walk's ends, as the Coordinator predicts
    for key, o in sorted(c._people.items()):
        if o.vx or o.vy:
            people.append(np.stack(positions(o.x, o.y, o.vx, o.vy, c._trails.get(key, np.zeros((0, 2))), tau)[-1],
                                   axis=-1))
            reach.append(radius + o.radius + PEOPLE_MARGIN)
    started = time.perf_counter()
    try:
        planned = timed_plan(roadmap, ids[:n].tolist(), ids[n:].tolist(), [r.start.theta for r in robots],
                             v_max=scenario.v_max, omega_max=scenario.omega_max, separation=SEPARATION,
                             people=np.array(people).reshape(-1, len(tau), 2), reach=reach, tick=TICK,
                             horizon=horizon, t0=t0)
    except NoTimedPath as exc:
        return robots[exc.index].name
    finally:
        if stats is not None:
            stats["solve_s"] = time.perf_counter() - started
    if paths is not None:
        for r, trajectory in zip(robots, planned):
            paths[r.name] = trajectory.poses[np.minimum(np.arange(len(tau)), len(trajectory.t) - 1), :2]
        paths["t0"] = np.array([t0])
    return {r.name: float(trajectory.t[-1]) for r, trajectory in zip(robots, planned)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--kinds", default="swap")
    parser.add_argument("--sizes", default="6,8")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--people", type=int, default=2)
    parser.add_argument("--no-give-way", action="store_true")
    parser.add_argument("--horizon", type=float, default=124.0, help="simulated seconds searched [s]")
    parser.add_argument("--driven", action="store_true", help="add the roadmap driven to the tick (coordination.timed)")
    args = parser.parse_args(argv)
    print("| instance | makespan (s) | sum of times (s) | straight-line bound (s) | walks known at (s) "
          "| roadmap, timed (s) |" + (" roadmap, driven (s) | its solve (s) |" if args.driven else ""))
    print("|---|---:|---:|---:|---:|---:|" + ("---:|---:|" if args.driven else ""))
    for kind in args.kinds.split(","):
        for n in map(int, args.sizes.split(",")):
            for seed in range(args.seeds):
                s, _ = generate(kind, n, seed, people=args.people, give_way=not args.no_give_way)
                out = plan(s, args.horizon)
                bound = max(math.dist((r.start.x, r.start.y), (r.goal.x, r.goal.y)) for r in s.robots) / s.v_max
                known, timed = roadmap_timed(s) if s.moving else (0.0, None)
                road = "—" if not s.moving else "none" if timed is None else f"{timed:.1f}"
                tail = f"{bound:.1f} | {known:.1f} | {road} |"
                if args.driven:
                    stats: dict[str, float] = {}
                    driven = roadmap_driven(s, stats=stats) if s.moving else {}
                    tail += (f" no path for {driven} |" if isinstance(driven, str)
                             else f" {max(driven.values(), default=0.0):.1f} |")
                    tail += f" {stats['solve_s']:.2f} |" if stats else " — |"
                if isinstance(out, str):
                    print(f"| {s.name} | no path for {out} | — | {tail}", flush=True)
                else:
                    print(f"| {s.name} | {max(out.values()):.1f} | {sum(out.values()):.0f} | {tail}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
