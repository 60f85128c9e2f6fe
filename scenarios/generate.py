"""Generated scenarios: N robots in a standard multi-robot layout, with their organisation, for a seed.

:func:`generate` is pure: it returns the :class:`~scenarios.model.ScenarioFile` and the organisation's
XML text (``specs.generate.organisation`` for N robots and the navigation mode asked); :func:`write`
puts them side by side in a folder (``<name>.json``, ``<name>.xml``). ``robotopia generate`` is the
command (:func:`add_generate_command`). The kinds:

* ``circle``: robots on a circle, each going to the (nearly, for an odd N) diametrically opposite start;
* ``rotation``: a ring of N parking places, every robot going to the next one's place;
* ``swap``: two groups on either side of a wall with one door, exchanging sides (mirrored places);
* ``crossing``: random starts and goals in a square field with random static discs;
* ``warehouse``: racks in rows, aisles 2 m wide, starts and goals in the aisles, half the goals
  being other robots' starts.

Every layout keeps starts (and goals) at least :data:`SEPARATION` apart centre to centre and
:data:`CLEAR` clear of walls and obstacles, inside the map; the same arguments give the same
scenario. ``people`` adds moving discs walking loops across the robots' area (clear of every start
and goal), ``unexpected`` discs put down on robots' straight lines at a time no robot can be under
them yet.
"""

from __future__ import annotations

import argparse
import json
import math
import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from agents.cli import positive, whole
from control.geometry import inside_polygon, point_segment_distance
from scenarios.model import (
    Bounds,
    Disc,
    Expected,
    GoalPose,
    Polygon,
    Pose,
    Robot,
    ScenarioFile,
    Timeouts,
    Unexpected,
    Wall,
)
from specs.generate import MODES
from specs.generate import organisation as organisation_xml

KINDS = ("circle", "rotation", "swap", "crossing", "warehouse")
#: Navigation modes a generated scenario can have (the scenario's ``mode``, the organisation's template).
NAV_MODES = tuple(MODES)
COORDINATIONS = ("mapf", "fifo")
SEPARATION = 0.9  # least centre distance between two starts (or two goals) [m]
CLEAR = 0.3  # least gap between a robot standing at a start or goal and a wall or disc [m]
PERSON_RADIUS, PERSON_SPEED, GIVE_WAY = 0.3, 0.6, 0.3
PERSON_GAP = 0.25  # a person's path keeps this gap to walls, discs and robots' starts and goals [m]
UNEXPECTED_RADIUS = 0.4
OMEGA_MAX = 2.0

Point = tuple[float, float]


# -- the static world, for clearance queries -------------------------------------------------------------


@dataclass
class _Statics:
    """Walls (incl. the border and polygon edges), discs and polygons: distance from a point to the nearest."""

    bounds: Bounds
    discs: list[Disc] = field(default_factory=list)
    walls: list[Wall] = field(default_factory=list)
    polygons: list[Polygon] = field(default_factory=list)

    def __post_init__(self) -> None:
        b = self.bounds
        border = Polygon(id="border", points=[(b.x_min, b.y_min), (b.x_max, b.y_min), (b.x_max, b.y_max),
                                              (b.x_min, b.y_max)])
        segments = list(self.walls) + [w for p in [*self.polygons, border] for w in p.walls()]
        ends = np.array([(w.x0, w.y0, w.x1, w.y1) for w in segments], float)
        self._a, self._b = ends[:, :2], ends[:, 2:]
        self._discs = np.array([(d.x, d.y, d.radius) for d in self.discs], float).reshape(-1, 3)

    def clearance(self, x: float, y: float) -> float:
        """Gap from ``(x, y)`` to the nearest wall or disc surface; negative inside a polygon or disc,
        or outside the map."""
        return float(self.clearances(np.array([(x, y)], float))[0])

    def clearances(self, points: np.ndarray) -> np.ndarray:
        """:meth:`clearance` of each of ``points (P, 2)``."""
        p = np.asarray(points, float).reshape(-1, 2)
        gap = np.min(point_segment_distance(p[:, None, :], self._a, self._b), axis=1)
        if len(self._discs):
            centres = np.hypot(p[:, None, 0] - self._discs[:, 0], p[:, None, 1] - self._discs[:, 1])
            gap = np.minimum(gap, np.min(centres - self._discs[:, 2], axis=1))
        b = self.bounds
        outside = (p[:, 0] < b.x_min) | (p[:, 0] > b.x_max) | (p[:, 1] < b.y_min) | (p[:, 1] > b.y_max)
        for polygon in self.polygons:
            outside |= inside_polygon(p, polygon.points)
        return np.where(outside, -1.0, gap)


def _far(p: Point, others: Sequence[Point], gap: float) -> bool:
    return all(math.hypot(p[0] - q[0], p[1] - q[1]) >= gap for q in others)


def _r(v: float) -> float:
    """Coordinates to the millimetre: tidy files, the same bytes on every machine."""
    return round(v, 3) + 0.0


# -- layouts: where the robots start and go, and the static world ---------------------------------------


@dataclass
class _Layout:
    bounds: Bounds
    starts: list[Point]
    goals: list[Point]
    statics: _Statics
    title: str
    description: str
    #: candidate segments for people to walk: rng -> (a, b)
    lane: Callable[[random.Random], tuple[Point, Point]]


def _box_lane(b: Bounds, margin: float) -> Callable[[random.Random], tuple[Point, Point]]:
    """Segments 3-8 m long in any direction, from a random point of the map."""
    def lane(rng: random.Random) -> tuple[Point, Point]:
        a = (rng.uniform(b.x_min + margin, b.x_max - margin), rng.uniform(b.y_min + margin, b.y_max - margin))
        heading, length = rng.uniform(0, 2 * math.pi), rng.uniform(3.0, 8.0)
        return a, (a[0] + length * math.cos(heading), a[1] + length * math.sin(heading))
    return lane


def _ring(n: int, spacing: float, least: float) -> tuple[float, list[float]]:
    """Radius of a ring of ``n`` places ``spacing`` apart (at least ``least``), and their angles."""
    radius = max(least, spacing / 2 / math.sin(math.pi / n))
    return radius, [2 * math.pi * k / n for k in range(n)]


def _circle(n: int, rng: random.Random, seed: int, radius: float) -> _Layout:
    ring, angles = _ring(n, 1.2, 3.0)
    phase = 0.0 if seed == 0 else rng.uniform(0, 2 * math.pi / n)
    size = 2 * ring + 4.0
    c = size / 2
    starts = [(c + ring * math.cos(a + phase), c + ring * math.sin(a + phase)) for a in angles]
    goals = [starts[(i + n // 2) % n] for i in range(n)]
    bounds = Bounds(x_max=_r(size), y_max=_r(size))
    return _Layout(bounds, starts, goals, _Statics(bounds), f"Antipodal circle: {n} robots cross the centre",
                   f"{n} robots on a circle of radius {ring:.2f} m (neighbours {2 * ring * math.sin(math.pi / n):.2f}"
                   " m apart); each goes to the start of the robot "
                   + ("diametrically opposite" if n % 2 == 0 else f"{n // 2} places on (nearly opposite, N odd)")
                   + ", so every path crosses the centre.", _box_lane(bounds, 1.0))


def _rotation(n: int, rng: random.Random, seed: int, radius: float) -> _Layout:
    ring, angles = _ring(n, 1.6, 2.5)
    phase = 0.0 if seed == 0 else rng.uniform(0, 2 * math.pi / n)
    size = 2 * ring + 4.0
    c = size / 2
    starts = [(c + ring * math.cos(a + phase), c + ring * math.sin(a + phase)) for a in angles]
    goals = [starts[(i + 1) % n] for i in range(n)]
    bounds = Bounds(x_max=_r(size), y_max=_r(size))
    return _Layout(bounds, starts, goals, _Statics(bounds), f"Rotation: {n} robots move one parking place on",
                   f"A ring of {n} parking places {2 * ring * math.sin(math.pi / n):.2f} m apart "
                   f"(radius {ring:.2f} m), "
                   "one robot on each; every robot's goal is the next robot's place, so all must move at once "
                   "(a cycle: no robot can go first into a free place).", _box_lane(bounds, 1.0))


def _swap(n: int, rng: random.Random, seed: int, radius: float, door: float) -> _Layout:
    half = math.ceil(n / 2)
    rows = min(half, max(2, math.ceil(math.sqrt(2 * half))))
    cols = math.ceil(half / rows)
    step, margin, gap = 1.2, 1.5, 3.0
    height = max(6.0, (rows - 1) * step + 2 * margin)
    wall_x = margin + (cols - 1) * step + gap
    width = 2 * wall_x
    y0 = height / 2 - (rows - 1) * step / 2
    places = [(margin + c * step, y0 + k * step) for c in range(cols) for k in range(rows)][:half]
    places.sort(key=lambda p: (-p[0], p[1]))  # nearest the wall first
    mirror = lambda p: (width - p[0], p[1])  # noqa: E731
    west = places
    east = [mirror(p) for p in places[: n - half]]
    starts = west + east
    goals = [mirror(p) for p in west] + [mirror(p) for p in east]
    if door >= height - 1.0:
        raise ValueError(f"--door {door} is as wide as the wall ({height:.1f} m): give less than {height - 1.0:.1f}")
    lo, hi = height / 2 - door / 2, height / 2 + door / 2
    walls = [Wall(id="wall-south", x0=_r(wall_x), y0=0.0, x1=_r(wall_x), y1=_r(lo)),
             Wall(id="wall-north", x0=_r(wall_x), y0=_r(hi), x1=_r(wall_x), y1=_r(height))]
    bounds = Bounds(x_max=_r(width), y_max=_r(height))
    return _Layout(bounds, starts, goals, _Statics(bounds, walls=walls),
                   f"Swap: two groups of {n // 2}{'' if n % 2 == 0 else '-' + str(half)} exchange sides "
                   f"through a {door:g} m door",
                   f"A wall splits the map at x = {wall_x:.2f} m, with one door {door:g} m wide in its middle. "
                   f"{half} robots start west of it and {n - half} east, in {cols} column(s) of {rows}; each goes to "
                   "the mirror image of its start on the other side (the start of a robot of the other group), "
                   "so every robot passes the door, both ways.", _box_lane(bounds, 0.8))


def _sample(rng: random.Random, ok: Callable[[Point], bool], pick: Callable[[], Point], what: str,
            tries: int = 20000) -> Point:
    for _ in range(tries):
        p = pick()
        if ok(p):
            return p
    raise ValueError(f"no room for {what}: try fewer robots or obstacles, or another seed")


def _crossing(n: int, rng: random.Random, seed: int, radius: float) -> _Layout:
    size = max(10.0, math.ceil(4.0 * math.sqrt(n) * 2) / 2)
    bounds = Bounds(x_max=size, y_max=size)
    count = round(0.06 * size * size / (math.pi * 0.55 ** 2))
    discs: list[Disc] = []
    passage = 2 * radius + 2 * CLEAR + 0.4  # between two discs, or a disc and the border: room to pass
    for k in range(count):
        r = _r(rng.uniform(0.3, 0.8))

        def free(p: Point, r: float = r) -> bool:
            return (bounds.inside(*p, r + passage)
                    and all(math.hypot(p[0] - d.x, p[1] - d.y) - r - d.radius >= passage for d in discs))
        try:
            x, y = _sample(rng, free, lambda: (rng.uniform(0, size), rng.uniform(0, size)), "obstacles", 500)
        except ValueError:
            break
        discs.append(Disc(id=f"disc-{k + 1}", x=_r(x), y=_r(y), radius=r))
    statics = _Statics(bounds, discs=discs)
    pick = lambda: (_r(rng.uniform(0, size)), _r(rng.uniform(0, size)))  # noqa: E731
    starts: list[Point] = []
    for _ in range(n):
        starts.append(_sample(rng, lambda p: statics.clearance(*p) >= radius + CLEAR and _far(p, starts, SEPARATION),
                              pick, f"{n} starts"))
    goals: list[Point] = []
    for i in range(n):
        goals.append(_sample(rng, lambda p, i=i: statics.clearance(*p) >= radius + CLEAR
                             and _far(p, goals, SEPARATION) and math.dist(p, starts[i]) >= size / 2, pick,
                             f"{n} goals"))
    return _Layout(bounds, starts, goals, statics, f"Crossing: {n} robots across a field of {len(discs)} obstacles",
                   f"A {size:g} m square with {len(discs)} static discs (radius 0.3-0.8 m, at least {passage:.1f} m "
                   f"apart, so that there is always a way round); {n} robots start at random places and go to "
                   f"random goals at least {size / 2:g} m away (seed {seed}), so their paths cross.",
                   _box_lane(bounds, 0.8))


def _warehouse(n: int, rng: random.Random, seed: int, radius: float) -> _Layout:
    cols, rack_w, rack_h, aisle, cross = 3, 5.5, 1.0, 2.0, 3.0
    rows = max(2, math.ceil(1.6 * n / (4 * cols)) - 1)
    width = cross + cols * (rack_w + cross)
    height = (rows + 1) * aisle + rows * rack_h
    bounds = Bounds(x_max=width, y_max=height)
    polygons = []
    for k in range(rows):
        y = aisle + k * (aisle + rack_h)
        for c in range(cols):
            x = cross + c * (rack_w + cross)
            polygons.append(Polygon(id=f"rack-{k + 1}-{c + 1}",
                                    points=[(x, y), (x + rack_w, y), (x + rack_w, y + rack_h), (x, y + rack_h)]))
    statics = _Statics(bounds, polygons=polygons)
    # places on the lower side of every aisle, between the racks; the upper side stays a lane
    places = [(_r(cross + c * (rack_w + cross) + 0.65 + j * 1.4), _r(k * (aisle + rack_h) + 0.6))
              for k in range(rows + 1) for c in range(cols) for j in range(4)]
    rng.shuffle(places)
    starts = places[:n]
    shared = n // 2
    goals = starts[:shared] + places[n: 2 * n - shared]
    for _ in range(1000):  # no robot goes to its own start
        rng.shuffle(goals)
        if all(g != s for g, s in zip(goals, starts)):
            break
    else:  # pragma: no cover - a derangement of n >= 2 places is found long before
        goals = goals[1:] + goals[:1]

    def lane(rng: random.Random) -> tuple[Point, Point]:
        if rng.random() < 0.5:  # along an aisle, on its free side
            y = rng.randrange(rows + 1) * (aisle + rack_h) + 1.4
            xs = sorted(rng.uniform(1.0, width - 1.0) for _ in range(2))
            return (xs[0], y), (xs[1], y)
        x = cross / 2 + rng.randrange(cols + 1) * (rack_w + cross)  # along a cross aisle
        ys = sorted(rng.uniform(0.8, height - 0.8) for _ in range(2))
        return (x, ys[0]), (x, ys[1])

    return _Layout(bounds, starts, goals, statics,
                   f"Warehouse: {n} robots among {rows * cols} racks, parked in the aisles",
                   f"{rows} rows of {cols} racks ({rack_w:g} m x {rack_h:g} m) with aisles {aisle:g} m wide between "
                   f"them and cross aisles {cross:g} m wide; {len(places)} parking places on the lower side of the "
                   f"aisles. The robots start at {n} of them (seed {seed}); {shared} goals are other robots' starts "
                   "and the others free places, so robots leave places that others need.", lane)


# -- people and unexpected obstacles ---------------------------------------------------------------------


def _people(k: int, layout: _Layout, rng: random.Random, give_way: bool) -> list[Disc]:
    people: list[Disc] = []
    places = np.array(layout.starts + layout.goals, float)
    keep = PERSON_RADIUS + PERSON_GAP
    for i in range(k):
        for _ in range(5000):
            a, b = layout.lane(rng)
            a, b = (_r(a[0]), _r(a[1])), (_r(b[0]), _r(b[1]))
            if math.dist(a, b) < 3.0 or not _far(a, [(d.x, d.y) for d in people], 2 * PERSON_RADIUS + 0.3):
                continue
            path = np.linspace(a, b, max(2, math.ceil(math.dist(a, b) / 0.1) + 1))
            near = np.min(np.hypot(path[:, None, 0] - places[:, 0], path[:, None, 1] - places[:, 1]))
            if near >= keep + 0.2 + 0.3 and np.min(layout.statics.clearances(path)) >= keep:
                people.append(Disc(id=f"person-{i + 1}", x=a[0], y=a[1], radius=PERSON_RADIUS, waypoints=[a, b],
                                   speed=PERSON_SPEED, give_way=GIVE_WAY if give_way else 0.0))
                break
        else:
            raise ValueError(f"no room for {k} people walking clear of the robots' places: ask for fewer")
    return people


def _unexpected(k: int, layout: _Layout, rng: random.Random, names: list[str], radius: float,
                v_max: float) -> list[Unexpected]:
    """Discs on robots' straight lines, down when no robot can have reached them yet (at v_max)."""
    out: list[Unexpected] = []
    order = list(range(len(names)))
    rng.shuffle(order)
    room = UNEXPECTED_RADIUS + 2 * radius + 0.2  # a robot can pass between it and a wall or disc
    for i in order * k:  # round the robots, one obstacle per robot's line per round
        if len(out) == k:
            break
        (sx, sy), (gx, gy) = layout.starts[i], layout.goals[i]
        fractions = [0.5 + d for step in range(7) for d in ((0.05 * step, -0.05 * step) if step else (0.0,))]
        for f in fractions:
            p = (_r(sx + (gx - sx) * f), _r(sy + (gy - sy) * f))
            if layout.statics.clearance(*p) < room:
                continue
            if not _far(p, layout.goals + layout.starts, UNEXPECTED_RADIUS + radius + CLEAR + 0.2):
                continue
            if not _far(p, [(u.x, u.y) for u in out], 2 * UNEXPECTED_RADIUS + 2 * radius + 0.2):
                continue
            when = (min(math.dist(p, s) for s in layout.starts) - UNEXPECTED_RADIUS - radius - CLEAR) / v_max
            if when < 0.2:
                continue
            out.append(Unexpected(id=f"unexpected-{len(out) + 1}", x=p[0], y=p[1], radius=UNEXPECTED_RADIUS,
                                  appear_at=_r(math.floor(when * 10) / 10)))
            break
    if len(out) < k:
        raise ValueError(f"only {len(out)} unexpected obstacle(s) fit on the robots' straight lines, not {k}")
    return out


# -- the contract ------------------------------------------------------------------------------------------


def generate(kind: str, robots: int, seed: int = 0, *, mode: str = "prp", coordination: str = "mapf",
             people: int = 0, give_way: bool = True, unexpected: int = 0, door: float = 1.2,
             radius: float = 0.2, v_max: float = 1.0) -> tuple[ScenarioFile, str]:
    """The scenario and its organisation's XML text; :class:`ValueError` says which argument is wrong."""
    if kind not in KINDS:
        raise ValueError(f"unknown kind {kind!r} (known: {', '.join(KINDS)})")
    if robots < 2:
        raise ValueError(f"--robots {robots}: a generated scenario needs at least 2 robots")
    if mode not in NAV_MODES:
        raise ValueError(f"unknown navigation mode {mode!r} (known: {', '.join(NAV_MODES)})")
    if coordination not in COORDINATIONS:
        raise ValueError(f"unknown coordination {coordination!r} (known: {', '.join(COORDINATIONS)})")
    if people < 0 or unexpected < 0:
        raise ValueError("--people and --unexpected count obstacles: give 0 or more")
    if not 0.1 <= radius <= 0.35:
        raise ValueError(f"robot radius {radius} m: the layouts are made for 0.1-0.35 m")
    if v_max <= 0:
        raise ValueError(f"v_max {v_max}: give a positive speed")
    least_door = 2 * radius + 0.3
    if kind == "swap" and door < least_door:
        raise ValueError(f"--door {door} m is too narrow for a robot of radius {radius} m: give at least "
                         f"{least_door:.2f} m")
    if kind == "rotation" and unexpected:
        raise ValueError("--unexpected: a rotation's robots go to the next place, 1.6 m away: no room for an "
                         "obstacle on so short a line (use circle, swap, crossing or warehouse)")
    rng = random.Random(f"{kind}:{robots}:{seed}")
    if kind == "swap":
        layout = _swap(robots, rng, seed, radius, door)
    else:
        layout = {"circle": _circle, "rotation": _rotation, "crossing": _crossing,
                  "warehouse": _warehouse}[kind](robots, rng, seed, radius)
    names = [f"robot-{i}" for i in range(1, robots + 1)]
    if kind == "swap" and seed != 0:  # which robot stands where (and asks first)
        order = list(range(robots))
        rng.shuffle(order)
        layout.starts = [layout.starts[k] for k in order]
        layout.goals = [layout.goals[k] for k in order]
    moving = _people(people, layout, rng, give_way)
    dropped = _unexpected(unexpected, layout, rng, names, radius, v_max)

    name = f"{kind}-{robots}-s{seed}" + "".join(
        suffix for suffix, on in [(f"-{mode}", mode != "prp"), (f"-{coordination}", coordination != "mapf"),
                                  (f"-door{door:g}", kind == "swap" and door != 1.2),
                                  (f"-p{people}", people > 0), ("-nogiveway", people > 0 and not give_way),
                                  (f"-u{unexpected}", unexpected > 0)] if on)
    extras = []
    if people:
        extras.append(f"{people} people walk loops across the robots' area at {PERSON_SPEED} m/s"
                      + (f" (they wait rather than come within {GIVE_WAY} m of a robot)" if give_way
                         else " (they do not give way)"))
    if unexpected:
        extras.append(f"{unexpected} unexpected obstacle(s) are put down on robots' straight lines")
    how = {"prp": "supervised planning, reactive avoidance of unexpected obstacles, re-planning (PRP)",
           "centralised": "supervised planning, re-planning on an unexpected obstacle (centralised)",
           "distributed": "reactive navigation only, no supervision of paths (distributed)"}[mode]
    description = (layout.description + (" " + "; ".join(extras) + "." if extras else "")
                   + f" Generated (seed {seed}): {how}; paths coordinated by {coordination}.")
    robots_list = []
    for nm, (sx, sy), (gx, gy) in zip(names, layout.starts, layout.goals):
        robots_list.append(Robot(name=nm, start=Pose(x=_r(sx), y=_r(sy), theta=_r(math.atan2(gy - sy, gx - sx))),
                                 goal=GoalPose(x=_r(gx), y=_r(gy)), radius=radius))
    s = layout.statics
    scenario = ScenarioFile(
        name=name, title=layout.title + (f", {people} people" if people else "")
        + (f", {unexpected} unexpected" if unexpected else ""),
        description=description, organisation=f"{name}.xml", mode=mode, coordination=coordination,
        bounds=layout.bounds, v_max=v_max, omega_max=OMEGA_MAX, robots=robots_list, obstacles=s.discs,
        walls=s.walls, polygons=s.polygons, moving=moving, unexpected=dropped, expected=Expected(collisions=0),
        timeouts=Timeouts(sim=60.0 + 8.0 * robots, wall=300.0 + 20.0 * robots))
    return scenario, organisation_xml(robots, id=name, mode=mode)


def write(scenario: ScenarioFile, organisation_xml: str, out_dir: Path) -> Path:
    """``<out_dir>/<name>.json`` and the organisation it names (``<name>.xml``); returns the json's path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / scenario.organisation).write_text(organisation_xml, encoding="utf-8")
    path = out_dir / f"{scenario.name}.json"
    data = scenario.model_dump(mode="json", exclude_none=True)
    path.write_text(json.dumps(data, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    return path


# -- the command --------------------------------------------------------------------------------------------


def add_generate_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``generate KIND --robots N --out DIR ...``; ``func(args)`` returns the exit status."""
    parser = subparsers.add_parser(
        "generate", help="write a generated scenario and its organisation (circle, rotation, swap, ...)",
        description="Write <DIR>/<name>.json and <DIR>/<name>.xml: N robots in a standard layout (" + ", ".join(KINDS)
                    + "), with the organisation of the navigation mode for N robots. Prints the scenario's path; "
                      "`robotopia list --dir DIR` lists it, `robotopia run DIR/<name>.json` runs it.")
    parser.add_argument("kind", metavar="KIND", help=f"the layout: {', '.join(KINDS)}")
    parser.add_argument("--robots", type=whole, required=True, metavar="N", help="how many robots (at least 2)")
    parser.add_argument("--seed", type=whole, default=0, metavar="S", help="the random seed (default 0)")
    parser.add_argument("--out", required=True, metavar="DIR", help="where the files go (created if need be)")
    parser.add_argument("--mode", default="prp", metavar="MODE",
                        help=f"the navigation mode: {' | '.join(NAV_MODES)} (default prp)")
    parser.add_argument("--coordination", default="mapf", metavar="C",
                        help="how the Supervisor coordinates paths: mapf | fifo (default mapf)")
    parser.add_argument("--people", type=whole, default=0, metavar="K", help="people walking loops (default 0)")
    parser.add_argument("--no-give-way", dest="give_way", action="store_false",
                        help="people do not wait for robots")
    parser.add_argument("--unexpected", type=whole, default=0, metavar="K",
                        help="unexpected obstacles put down on robots' lines (default 0)")
    parser.add_argument("--door", type=positive, default=1.2, metavar="W", help="swap: the door's width (1.2 m)")
    parser.set_defaults(func=cmd_generate)
    return parser


def cmd_generate(args: argparse.Namespace) -> int:
    scenario, xml = generate(args.kind, args.robots, args.seed, mode=args.mode, coordination=args.coordination,
                             people=args.people, give_way=args.give_way, unexpected=args.unexpected,
                             door=args.door)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {args.out}: not a directory")
    try:
        path = write(scenario, xml, out)
    except OSError as e:
        raise ValueError(f"--out {args.out}: cannot write there ({e.strerror or e})") from None
    print(path)
    return 0
