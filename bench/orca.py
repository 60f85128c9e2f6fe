"""ORCA (RVO2, through pyrvo) on a Robotopia scenario file: the baseline of ``bench/coordination.py``.

    .venv-peers/bin/python bench/orca.py SCENARIO.json [--separation 0.7] [--dt 0.05] [--seed 0]
                                          [--perturbation 1e-4]

Runs in the peers' environment (``.venv-peers``: ``pyrvo`` from ``bench/peers/requirements.txt``),
which does not have Robotopia: the scenario is read as plain JSON (the schema is
``scenarios/model.py`` and ``world/models.py``). stdout gets one JSON line::

    {"completed", "reached", "robots", "makespan", "sum_of_times", "collisions",
     "min_centre_distance", "deadlock", "sim_time_s", "wall_time_s", "steps"}

The model, kept simple on purpose:

* every robot is a holonomic ORCA agent of radius ``separation / 2`` (the centre distance our
  Supervisor keeps, 0.7 m -> 0.35 m) and maximum speed its ``v_max`` (else the scenario's, else 1);
  ORCA parameters: neighbour distance 3 m, 10 neighbours, time horizon 2 s, obstacle horizon 1 s;
* its preferred velocity points straight at its goal at ``v_max`` (slowing to land on it). Where
  walls, polygons or static discs block the straight segment (within the agent's radius), a grid
  A* (0.1 m cells, obstacles inflated by the agent's radius + 5 cm) gives it waypoints, string-pulled
  against the true geometry; it steers at the first waypoint it cannot skip (RVO2's
  ``query_visibility`` with its radius, checked every 0.5 s); as in RVO2's examples, the preferred
  velocity is perturbed by < 0.1 mm/s in a random direction (``--seed``), without which perfectly
  symmetric instances (the antipodal circle) freeze;
* walls, polygon edges and the map's borders (``border_walls``) are RVO2 obstacles, each edge a
  two-vertex (segment) obstacle; a static disc is a circumscribed octagon (counterclockwise);
* people (``moving``) are ORCA agents that do not avoid anyone (no neighbours): each step their
  position and velocity are set to their script (the world's: a closed loop through ``waypoints``
  at ``speed`` from the first one, or constant ``vx``/``vy``), and one with ``give_way`` waits as
  the world's does. RVO2 has no moving obstacles, so robots see people as agents and, ORCA being
  reciprocal, take only half of the avoidance on themselves: the standard ORCA assumption,
  wrong for people who do not avoid (a source of contacts, counted);
* time step 0.05 s, stop at the scenario's ``timeouts.sim``, when every robot is within the goal
  tolerance (``expected.goal_tolerance``) at once, or at a deadlock: no robot moved more than 1 cm
  over the last 10 s while not every one has arrived.

Measured with the true radii from the file: ``collisions`` counts robot-robot and robot-person
contacts begun (a pair touching again after parting counts again), ``min_centre_distance`` is the
smallest robot-robot centre distance. A robot's time is its *last* arrival: ORCA agents may be
pushed out of the tolerance and come back. ``makespan`` and ``sum_of_times`` are null unless
``completed`` (every robot within the tolerance at once before the timeout).

Everything but :func:`simulate` is plain Python (no pyrvo, no numpy), so that
``tests/test_orca_baseline.py`` checks it from the project's environment.
"""

from __future__ import annotations

import argparse
import heapq
import json
import math
import sys
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

Point = tuple[float, float]
Segment = tuple[float, float, float, float]

DT = 0.05
SEPARATION = 0.7
NEIGHBOUR_DIST, MAX_NEIGHBOURS, TIME_HORIZON, TIME_HORIZON_OBST = 3.0, 10, 2.0, 1.0
GRID_RESOLUTION, GRID_MARGIN = 0.1, 0.05
DEADLOCK_WINDOW_S, DEADLOCK_MOVE_M = 10.0, 0.01
SKIP_CHECK_S = 0.5
PERTURBATION = 1e-4  # m/s, as RVO2's examples


# -- the scenario, as plain data ------------------------------------------------------------------------


@dataclass(frozen=True)
class Robot:
    name: str
    start: Point
    goal: Point
    radius: float
    v_max: float


@dataclass(frozen=True)
class Person:
    """A scenario's ``moving`` disc: a closed loop through ``waypoints`` at ``speed``, or ``vx``/``vy``."""

    id: str
    x: float
    y: float
    radius: float
    vx: float = 0.0
    vy: float = 0.0
    waypoints: tuple[Point, ...] | None = None
    speed: float = 0.0
    give_way: float = 0.0


@dataclass(frozen=True)
class Instance:
    bounds: tuple[float, float, float, float]  # x_min, y_min, x_max, y_max
    robots: list[Robot]
    discs: list[tuple[float, float, float]]  # static: x, y, radius
    segments: list[Segment]  # walls, polygon edges, borders
    polygons: list[list[Point]]  # closed outlines (also in segments, edge by edge)
    people: list[Person]
    timeout: float
    tolerance: float


def parse_scenario(data: dict) -> Instance:
    """A scenario file's JSON (already loaded) -> :class:`Instance` (the defaults of ``scenarios/model.py``).

    Robots without a goal (formation followers) are left out: ORCA has no formations. Unexpected static
    obstacles (``unexpected`` without a velocity) are static discs known from the start: RVO2 has no
    obstacle that appears later, and knowing it early only helps ORCA.
    """
    b = data["bounds"]
    bounds = (float(b.get("x_min", 0.0)), float(b.get("y_min", 0.0)), float(b["x_max"]), float(b["y_max"]))
    default_v = data.get("v_max") or 1.0
    robots = [Robot(name=r["name"], start=(float(r["start"]["x"]), float(r["start"]["y"])),
                    goal=(float(r["goal"]["x"]), float(r["goal"]["y"])), radius=float(r.get("radius", 0.2)),
                    v_max=float(r.get("v_max") or default_v))
              for r in data["robots"] if r.get("goal") is not None]
    discs = [(float(d.get("x", 0.0)), float(d.get("y", 0.0)), float(d["radius"])) for d in data.get("obstacles", [])]
    discs += [(float(d.get("x", 0.0)), float(d.get("y", 0.0)), float(d["radius"])) for d in data.get("unexpected", [])
              if not (d.get("vx") or d.get("vy"))]
    segments: list[Segment] = [(float(w["x0"]), float(w["y0"]), float(w["x1"]), float(w["y1"]))
                               for w in data.get("walls", [])]
    polygons = [[(float(x), float(y)) for x, y in p["points"]] for p in data.get("polygons", [])]
    for ring in polygons:
        segments += [(a[0], a[1], c[0], c[1]) for a, c in zip(ring, ring[1:] + ring[:1])]
    if data.get("border_walls", True):
        x0, y0, x1, y1 = bounds
        segments += [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]
    people = [Person(id=d["id"], x=float(d.get("x", 0.0)), y=float(d.get("y", 0.0)), radius=float(d["radius"]),
                     vx=float(d.get("vx", 0.0)), vy=float(d.get("vy", 0.0)),
                     waypoints=tuple((float(x), float(y)) for x, y in d["waypoints"]) if d.get("waypoints") else None,
                     speed=float(d.get("speed", 0.0)), give_way=float(d.get("give_way", 0.0)))
              for d in data.get("moving", [])]
    timeout = float(data.get("timeouts", {}).get("sim", 120.0))
    tolerance = float(data.get("expected", {}).get("goal_tolerance", 0.3))
    return Instance(bounds, robots, discs, segments, polygons, people, timeout, tolerance)


# -- people -------------------------------------------------------------------------------------------------


class Walker:
    """A person as the world moves it (``world/core.py``, ``_move_discs``): arc length ``s`` along the
    closed polyline, or constant velocity; with ``give_way`` it does not take a step that brings it
    closer to a robot it would then be within ``give_way`` of (disc to disc)."""

    def __init__(self, person: Person):
        self.person = person
        self.s = 0.0
        self.vx, self.vy = 0.0, 0.0
        if person.waypoints is not None and len(person.waypoints) >= 2 and person.speed > 0:
            ring = list(person.waypoints) + [person.waypoints[0]]
            self.lengths = [math.dist(a, c) for a, c in zip(ring, ring[1:])]
            self.total = sum(self.lengths)
            self.x, self.y = person.waypoints[0]
        else:
            self.lengths, self.total = [], 0.0
            self.x, self.y = person.x, person.y

    def at(self, s: float) -> tuple[float, float, float, float]:
        """Position and unit direction at arc length ``s`` of the loop."""
        wps = self.person.waypoints or ((self.x, self.y),)
        if self.total <= 0.0:
            return wps[0][0], wps[0][1], 0.0, 0.0
        s %= self.total
        for k, length in enumerate(self.lengths):
            if s < length or k == len(self.lengths) - 1:
                a, c = wps[k], wps[(k + 1) % len(wps)]
                ux, uy = (c[0] - a[0]) / max(length, 1e-12), (c[1] - a[1]) / max(length, 1e-12)
                return a[0] + ux * s, a[1] + uy * s, ux, uy
            s -= length
        raise AssertionError("unreachable")

    def step(self, dt: float, robots: Sequence[tuple[float, float, float]]) -> None:
        """Advance by ``dt``; ``robots`` are ``(x, y, radius)`` now."""
        p = self.person
        if self.total > 0.0:
            s = self.s + p.speed * dt
            x, y, ux, uy = self.at(s)
            vx, vy = ux * p.speed, uy * p.speed
        elif p.vx or p.vy:
            s, x, y, vx, vy = self.s, self.x + p.vx * dt, self.y + p.vy * dt, p.vx, p.vy
        else:
            self.vx = self.vy = 0.0
            return
        if self._gives_way(x, y, robots):
            self.vx = self.vy = 0.0
            return
        self.s, self.x, self.y, self.vx, self.vy = s, x, y, vx, vy

    def _gives_way(self, x: float, y: float, robots: Sequence[tuple[float, float, float]]) -> bool:
        if self.person.give_way <= 0.0:
            return False
        for rx, ry, rr in robots:
            after, before = math.hypot(rx - x, ry - y), math.hypot(rx - self.x, ry - self.y)
            if after - rr - self.person.radius < self.person.give_way and after < before:
                return True
        return False


# -- bookkeeping: arrivals, contacts, deadlock ---------------------------------------------------------------


@dataclass
class Bookkeeping:
    """What a run measures, fed one :meth:`update` per step (plain Python, no simulator)."""

    goals: list[Point]
    radii: list[float]
    tolerance: float
    dt: float
    person_radii: list[float] = field(default_factory=list)
    window_s: float = DEADLOCK_WINDOW_S
    move_m: float = DEADLOCK_MOVE_M
    t: float = 0.0
    arrived_at: list[float | None] = field(init=False)  # the last time each entered the tolerance (None: not in it)
    collisions: int = 0
    min_centre_distance: float = math.inf
    deadlock: bool = False
    _touching: set[tuple[str, int, int]] = field(init=False, default_factory=set)
    _history: deque = field(init=False)

    def __post_init__(self) -> None:
        self.arrived_at = [None] * len(self.goals)
        self._history = deque(maxlen=int(round(self.window_s / self.dt)) + 1)

    @property
    def all_arrived(self) -> bool:
        return all(a is not None for a in self.arrived_at)

    def update(self, t: float, robots: Sequence[Point], people: Sequence[Point] = ()) -> None:
        """The positions at time ``t`` (robots in the order of ``goals``)."""
        self.t = t
        for i, (p, g) in enumerate(zip(robots, self.goals)):
            inside = math.dist(p, g) <= self.tolerance
            if not inside:
                self.arrived_at[i] = None
            elif self.arrived_at[i] is None:
                self.arrived_at[i] = t
        touching: set[tuple[str, int, int]] = set()
        n = len(robots)
        for i in range(n):
            xi, yi = robots[i]
            for j in range(i + 1, n):
                d = math.hypot(robots[j][0] - xi, robots[j][1] - yi)
                if d < self.min_centre_distance:
                    self.min_centre_distance = d
                if d < self.radii[i] + self.radii[j]:
                    touching.add(("r", i, j))
            for k, q in enumerate(people):
                if math.hypot(q[0] - xi, q[1] - yi) < self.radii[i] + self.person_radii[k]:
                    touching.add(("p", i, k))
        self.collisions += len(touching - self._touching)
        self._touching = touching
        self._history.append(tuple(robots))
        if len(self._history) == self._history.maxlen and not self.all_arrived:
            then = self._history[0]
            if all(math.dist(a, c) <= self.move_m for a, c in zip(then, robots)):
                self.deadlock = True

    def result(self) -> dict:
        reached = sum(a is not None for a in self.arrived_at)
        completed = reached == len(self.goals)
        times = [a for a in self.arrived_at if a is not None]
        return {
            "completed": completed,
            "reached": reached,
            "robots": len(self.goals),
            "makespan": round(max(times), 3) if completed and times else None,
            "sum_of_times": round(sum(times), 3) if completed else None,
            "collisions": self.collisions,
            "min_centre_distance": round(self.min_centre_distance, 4) if math.isfinite(self.min_centre_distance)
            else None,
            "deadlock": self.deadlock,
        }


# -- geometry and the grid route -------------------------------------------------------------------------------


def point_segment_distance(p: Point, s: Segment) -> float:
    ax, ay, bx, by = s
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    u = 0.0 if L2 == 0 else max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / L2))
    return math.hypot(p[0] - ax - u * dx, p[1] - ay - u * dy)


def _cross(o: Point, a: Point, b: Point) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def segment_segment_distance(s: Segment, w: Segment) -> float:
    a, b, c, d = (s[0], s[1]), (s[2], s[3]), (w[0], w[1]), (w[2], w[3])
    d1, d2, d3, d4 = _cross(c, d, a), _cross(c, d, b), _cross(a, b, c), _cross(a, b, d)
    if ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0)) and d1 * d2 != 0 and d3 * d4 != 0:
        return 0.0
    return min(point_segment_distance(a, w), point_segment_distance(b, w),
               point_segment_distance(c, s), point_segment_distance(d, s))


def inside_polygon(p: Point, ring: Sequence[Point]) -> bool:
    inside = False
    for a, b in zip(ring, list(ring[1:]) + [ring[0]]):
        if (a[1] > p[1]) != (b[1] > p[1]) and p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]):
            inside = not inside
    return inside


def clearance(inst: Instance, p: Point) -> float:
    """Distance from ``p`` to the nearest static obstacle (0 inside a polygon)."""
    if any(inside_polygon(p, ring) for ring in inst.polygons):
        return 0.0
    best = min((math.hypot(p[0] - x, p[1] - y) - r for x, y, r in inst.discs), default=math.inf)
    return min(best, min((point_segment_distance(p, s) for s in inst.segments), default=math.inf))


def segment_free(inst: Instance, a: Point, b: Point, radius: float) -> bool:
    """Does the straight segment ``a -> b`` keep ``radius`` from every wall, disc and polygon?"""
    seg = (a[0], a[1], b[0], b[1])
    if any(segment_segment_distance(seg, s) < radius for s in inst.segments):
        return False
    if any(point_segment_distance((x, y), seg) < r + radius for x, y, r in inst.discs):
        return False
    return not any(inside_polygon(a, ring) or inside_polygon(b, ring) for ring in inst.polygons)


class Grid:
    """Free cells of the map for a disc of ``need`` metres (cell centres at least ``need`` from obstacles)."""

    def __init__(self, inst: Instance, need: float, resolution: float = GRID_RESOLUTION):
        self.inst, self.need, self.h = inst, need, resolution
        x0, y0, x1, y1 = inst.bounds
        self.x0, self.y0 = x0, y0
        self.cols = max(1, int(math.ceil((x1 - x0) / resolution)))
        self.rows = max(1, int(math.ceil((y1 - y0) / resolution)))
        self._free: dict[tuple[int, int], bool] = {}  # computed on first look: A* visits few cells

    def is_free(self, i: int, j: int) -> bool:
        if not (0 <= i < self.rows and 0 <= j < self.cols):
            return False
        known = self._free.get((i, j))
        if known is None:
            known = self._free[(i, j)] = clearance(self.inst, self.centre((i, j))) >= self.need
        return known

    def centre(self, cell: tuple[int, int]) -> Point:
        return (self.x0 + (cell[1] + 0.5) * self.h, self.y0 + (cell[0] + 0.5) * self.h)

    def cell(self, p: Point) -> tuple[int, int]:
        return (min(self.rows - 1, max(0, int((p[1] - self.y0) / self.h))),
                min(self.cols - 1, max(0, int((p[0] - self.x0) / self.h))))

    def nearest_free(self, p: Point, reach: int = 5) -> tuple[int, int] | None:
        i0, j0 = self.cell(p)
        best = None
        for i in range(i0 - reach, i0 + reach + 1):
            for j in range(j0 - reach, j0 + reach + 1):
                if self.is_free(i, j):
                    d = math.dist(self.centre((i, j)), p)
                    if best is None or d < best[0]:
                        best = (d, (i, j))
        return None if best is None else best[1]

    def astar(self, a: Point, b: Point) -> list[Point] | None:
        """8-connected A* from the free cell nearest ``a`` to the one nearest ``b``: cell centres, or None."""
        s, g = self.nearest_free(a), self.nearest_free(b)
        if s is None or g is None:
            return None
        h = lambda c: math.hypot(c[0] - g[0], c[1] - g[1])  # noqa: E731
        cost = {s: 0.0}
        parent: dict[tuple[int, int], tuple[int, int]] = {}
        heap = [(h(s), s)]
        steps = [(di, dj, math.hypot(di, dj)) for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj]
        while heap:
            _, c = heapq.heappop(heap)
            if c == g:
                path = [c]
                while path[-1] in parent:
                    path.append(parent[path[-1]])
                return [self.centre(q) for q in reversed(path)]
            for di, dj, w in steps:
                q = (c[0] + di, c[1] + dj)
                if not self.is_free(*q):
                    continue
                if di and dj and not (self.is_free(c[0] + di, c[1]) and self.is_free(c[0], c[1] + dj)):
                    continue  # no corner cutting
                nc = cost[c] + w
                if nc < cost.get(q, math.inf):
                    cost[q], parent[q] = nc, c
                    heapq.heappush(heap, (nc + h(q), q))
        return None


def string_pull(inst: Instance, points: list[Point], radius: float) -> list[Point]:
    """Keep only the points a straight free segment (``radius`` from everything) cannot skip."""
    if len(points) <= 2:
        return points
    out, k = [points[0]], 0
    while k < len(points) - 1:
        j = len(points) - 1
        while j > k + 1 and not segment_free(inst, points[k], points[j], radius):
            j -= 1
        out.append(points[j])
        k = j
    return out


def route(inst: Instance, robot: Robot, radius: float, grid: Callable[[], Grid]) -> list[Point]:
    """The points ``robot`` steers at, its goal last: the goal alone where the straight line is free of walls
    (keeping ``radius``), else the string-pulled A* route on ``grid()`` (built once, on first need)."""
    if segment_free(inst, robot.start, robot.goal, radius):
        return [robot.goal]
    cells = grid().astar(robot.start, robot.goal)
    if cells is None:
        return [robot.goal]  # no route at this inflation: steer straight and let ORCA fail honestly
    return string_pull(inst, [robot.start] + cells[1:-1] + [robot.goal], radius)[1:]


def preferred_velocity(p: Point, target: Point, v_max: float, dt: float, final: bool) -> Point:
    """At ``v_max`` towards ``target``; towards the final goal, no faster than lands on it in one step."""
    dx, dy = target[0] - p[0], target[1] - p[1]
    d = math.hypot(dx, dy)
    if d < 1e-9:
        return (0.0, 0.0)
    speed = min(v_max, d / dt) if final else v_max
    return (dx / d * speed, dy / d * speed)


# -- the simulation (needs pyrvo) ----------------------------------------------------------------------------


def octagon(x: float, y: float, r: float) -> list[Point]:
    """A counterclockwise octagon circumscribing the disc (RVO2's obstacles are counterclockwise polygons)."""
    R = r / math.cos(math.pi / 8)
    return [(x + R * math.cos(k * math.pi / 4 + math.pi / 8), y + R * math.sin(k * math.pi / 4 + math.pi / 8))
            for k in range(8)]


def counterclockwise(ring: list[Point]) -> list[Point]:
    area = sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(ring, ring[1:] + ring[:1]))
    return ring if area > 0 else list(reversed(ring))


def simulate(inst: Instance, separation: float = SEPARATION, dt: float = DT, seed: int = 0,
             perturbation: float = PERTURBATION) -> dict:
    import random

    import pyrvo  # the peers' environment only

    rng = random.Random(seed)

    radius = separation / 2.0
    sim = pyrvo.RVOSimulator(dt, NEIGHBOUR_DIST, MAX_NEIGHBOURS, TIME_HORIZON, TIME_HORIZON_OBST, radius, 1.0)
    for x0, y0, x1, y1 in inst.segments:
        sim.add_obstacle([(x0, y0), (x1, y1)])
    for x, y, r in inst.discs:
        sim.add_obstacle(octagon(x, y, r))
    sim.process_obstacles()

    robots = [sim.add_agent(r.start, NEIGHBOUR_DIST, MAX_NEIGHBOURS, TIME_HORIZON, TIME_HORIZON_OBST, radius,
                            r.v_max, (0.0, 0.0)) for r in inst.robots]
    walkers = [Walker(p) for p in inst.people]
    people = [sim.add_agent((w.x, w.y), 0.0, 0, TIME_HORIZON, 0.01, w.person.radius,
                            max(w.person.speed, math.hypot(w.person.vx, w.person.vy), 1e-3), (0.0, 0.0))
              for w in walkers]
    built: list[Grid] = []

    def grid() -> Grid:
        if not built:
            built.append(Grid(inst, radius + GRID_MARGIN))
        return built[0]

    routes = [route(inst, r, radius, grid) for r in inst.robots]
    book = Bookkeeping(goals=[r.goal for r in inst.robots], radii=[r.radius for r in inst.robots],
                       tolerance=inst.tolerance, dt=dt, person_radii=[p.radius for p in inst.people])
    positions = [r.start for r in inst.robots]
    book.update(0.0, positions, [(w.x, w.y) for w in walkers])
    skip_every = max(1, int(round(SKIP_CHECK_S / dt)))
    steps, started = 0, time.perf_counter()
    while steps * dt < inst.timeout - 1e-9 and not book.all_arrived and not book.deadlock:
        for k, (agent, r) in enumerate(zip(robots, inst.robots)):
            way = routes[k]
            while len(way) > 1 and (math.dist(positions[k], way[0]) < radius
                                    or (steps % skip_every == 0
                                        and sim.query_visibility(positions[k], way[1], radius))):
                way.pop(0)
            vx, vy = preferred_velocity(positions[k], way[0], r.v_max, dt, len(way) == 1)
            # RVO2's own examples (Blocks.cpp) perturb the preferred velocity by < 0.1 mm/s in a random
            # direction, so that perfectly symmetric instances do not freeze in a symmetric deadlock.
            angle, size = rng.uniform(0.0, 2.0 * math.pi), rng.uniform(0.0, perturbation)
            sim.set_agent_pref_velocity(agent, (vx + size * math.cos(angle), vy + size * math.sin(angle)))
        bodies = [(p[0], p[1], r.radius) for p, r in zip(positions, inst.robots)]
        for agent, w in zip(people, walkers):
            w.step(dt, bodies)
            sim.set_agent_pref_velocity(agent, (w.vx, w.vy))
        sim.do_step()
        for agent, w in zip(people, walkers):  # people follow their script exactly
            sim.set_agent_position(agent, (w.x, w.y))
            sim.set_agent_velocity(agent, (w.vx, w.vy))
        steps += 1
        positions = [sim.get_agent_position(a).to_tuple() for a in robots]
        book.update(steps * dt, positions, [(w.x, w.y) for w in walkers])
    return {**book.result(), "sim_time_s": round(steps * dt, 3),
            "wall_time_s": round(time.perf_counter() - started, 3), "steps": steps}


def run_file(path: str | Path, separation: float = SEPARATION, dt: float = DT, seed: int = 0,
             perturbation: float = PERTURBATION) -> dict:
    return simulate(parse_scenario(json.loads(Path(path).read_text(encoding="utf-8"))), separation, dt, seed,
                    perturbation)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", help="a Robotopia scenario JSON file")
    parser.add_argument("--separation", type=float, default=SEPARATION,
                        help="the centre distance the agents keep (agent radius = half of it; default 0.7)")
    parser.add_argument("--dt", type=float, default=DT, help="time step (s, default 0.05)")
    parser.add_argument("--seed", type=int, default=0, help="of the preferred velocities' perturbation")
    parser.add_argument("--perturbation", type=float, default=PERTURBATION,
                        help="largest random change of a preferred velocity (m/s, default 1e-4 as RVO2's examples)")
    args = parser.parse_args(argv)
    try:
        result = run_file(args.scenario, args.separation, args.dt, args.seed, args.perturbation)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        print(f"error: {args.scenario}: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(result), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
