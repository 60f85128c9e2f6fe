"""A scenario file (``specs/scenarios/*.json``): the world a run starts with, and what the run is for.

:class:`ScenarioFile` composes the world's own models (:mod:`world.models`): known and moving
obstacles are :class:`~world.models.Disc`, walls :class:`~world.models.Wall`, unexpected obstacles
:class:`~world.models.Unexpected` (the world puts each down when due or triggered, and publishes its
``world/obstacles/add``). It adds what the world does not need but a run does: goals, the
organisation, the mode, formations, expected outcomes and timeouts. :meth:`ScenarioFile.to_world` gives the
:class:`~world.models.Scenario` the world process loads.

Checks happen in three layers, each naming the file and the field at fault:

1. pydantic (types, unknown fields, ranges) — :func:`parse`;
2. geometry and references inside the file — :func:`check_world`;
3. the organisation: the file exists, validates, its roles can be played — :func:`check_organisation`.

:func:`load_file` runs all three and raises :class:`ScenarioError` with every problem at once.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from control.geometry import inside_polygon, point_segment_distance
from world.models import (  # noqa: F401 (GoalPose, Pose, Trigger: re-exported)
    Disc,
    GoalPose,
    Join,
    Name,
    Pose,
    Scenario,
    Trigger,
    Unexpected,
    Wall,
)

_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)

ScenarioMode = Literal["centralised", "distributed", "prp", "formation", "heterogeneous", "warehouse"]
#: How the Supervisor coordinates supervised paths: ``fifo`` is the thesis' scheme (each path, in the order
#: asked, slowed or delayed against those already authorised); ``mapf`` plans every robot jointly on a
#: roadmap and releases each move once the robots planned to pass before it have left (docs/coordination.md).
Coordination = Literal["fifo", "mapf"]
#: Under ``mapf``, whether plans are also timed to the tick round people's walks (coordination.timed): ``auto``
#: once someone is seen walking, ``always``, ``never`` (docs/coordination.md).
TimedPaths = Literal["auto", "always", "never"]
#: Scenario modes whose robots are organised in formations (every robot has a ``group``, one leader per group).
FORMATION_MODES: frozenset[str] = frozenset({"formation", "heterogeneous"})
Speed = Annotated[float, Field(gt=0)]


class Robot(BaseModel):
    """A robot of the scenario. ``rank``, ``leader`` and ``group`` matter for formations only.

    A follower may leave ``goal`` out: its target is the slot the leader gives it.
    """

    model_config = _STRICT
    name: Name
    start: Pose
    goal: GoalPose | None = None
    radius: float = Field(default=0.2, gt=0)
    v_max: Speed | None = None  # None: the scenario's v_max
    omega_max: Speed | None = None
    rank: int | None = Field(default=None, ge=1)  # formation hierarchy: a contested slot goes to the higher rank
    leader: bool = False
    group: Name | None = None  # formation (heterogeneous: the organisation's sub-group id)
    role: str | None = None  # the role it offers to play; None: rRobot-<its number> if the spec has it

    def join(self) -> Join:
        return Join(name=self.name, x=self.start.x, y=self.start.y, theta=self.start.theta, radius=self.radius)


class Bounds(BaseModel):
    """The map's rectangle, in metres."""

    model_config = _STRICT
    x_min: float = 0.0
    y_min: float = 0.0
    x_max: float
    y_max: float

    @model_validator(mode="after")
    def _ordered(self) -> Bounds:
        if self.x_max <= self.x_min or self.y_max <= self.y_min:
            raise ValueError("x_max must exceed x_min and y_max exceed y_min")
        return self

    def inside(self, x: float, y: float, margin: float = 0.0) -> bool:
        return (self.x_min + margin <= x <= self.x_max - margin) and (self.y_min + margin <= y <= self.y_max - margin)


class Polygon(BaseModel):
    """A closed obstacle outline (e.g. a shelf); the world sees its edges as walls ``<id>-<k>``."""

    model_config = _STRICT
    id: Name
    points: list[tuple[float, float]] = Field(min_length=3)

    def walls(self) -> list[Wall]:
        ring = self.points + self.points[:1]
        return [Wall(id=f"{self.id}-{k}", x0=a[0], y0=a[1], x1=b[0], y1=b[1])
                for k, (a, b) in enumerate(zip(ring, ring[1:]))]

    def contains(self, x: float, y: float) -> bool:
        """Even-odd rule: is ``(x, y)`` inside the outline."""
        return bool(inside_polygon((x, y), self.points))


class Formation(BaseModel):
    """The shape a group keeps; ``side`` is the triangle's edge (thesis fig. 3.12: equilateral)."""

    model_config = _STRICT
    shape: Literal["triangle"] = "triangle"
    side: float = Field(default=1.5, gt=0)


class Expected(BaseModel):
    """What a run of the scenario must show (tests and reports read it)."""

    model_config = _STRICT
    reach_goal: list[Name] | None = None  # robots that must arrive; None: every robot with a goal
    goal_tolerance: float = Field(default=0.3, gt=0)
    transitions: dict[Name, list[str]] = Field(default_factory=dict)  # robot -> transition ids, in order
    collisions: int = Field(default=0, ge=0)  # at most


class Timeouts(BaseModel):
    model_config = _STRICT
    sim: float = Field(default=120.0, gt=0)  # simulated seconds before the run is declared failed
    wall: float | None = Field(default=None, gt=0)  # wall seconds, None: no bound


class ScenarioFile(BaseModel):
    """One scenario: a superset of :class:`world.models.Scenario` (see the module's docstring)."""

    model_config = _STRICT
    name: Name  # what ``launch.py run`` takes; equal to the file's stem
    title: str = Field(min_length=1)
    description: str = ""  # what the thesis scenario shows
    organisation: str  # the specification XML, relative to this file
    mode: ScenarioMode  # what the run is (the organisation's kind), not a robot's navigation mode
    coordination: Coordination = "mapf"
    timed_paths: TimedPaths = "auto"
    bounds: Bounds
    border_walls: bool = True  # the map's edges are walls the robots perceive
    sensor_range: float = Field(default=2.0, gt=0)
    v_max: Speed | None = None
    omega_max: Speed | None = None
    robots: list[Robot] = Field(min_length=1)
    formations: dict[Name, Formation] = Field(default_factory=dict)  # group -> shape
    obstacles: list[Disc] = Field(default_factory=list)  # known and static
    walls: list[Wall] = Field(default_factory=list)
    polygons: list[Polygon] = Field(default_factory=list)
    moving: list[Disc] = Field(default_factory=list)  # known, moving (vx/vy or waypoints + speed)
    unexpected: list[Unexpected] = Field(default_factory=list)
    expected: Expected = Expected()
    timeouts: Timeouts = Timeouts()

    def all_walls(self) -> list[Wall]:
        """Walls, polygon edges and (if ``border_walls``) the four edges of the map."""
        walls = list(self.walls) + [w for p in self.polygons for w in p.walls()]
        if self.border_walls:
            b = self.bounds
            corners = [(b.x_min, b.y_min), (b.x_max, b.y_min), (b.x_max, b.y_max), (b.x_min, b.y_max)]
            walls += Polygon(id="border", points=corners).walls()
        return walls

    def to_world(self) -> Scenario:
        """What the world process loads: robots at their starts, known and moving obstacles, every wall,
        and the unexpected obstacles, which the world puts down itself when due (:mod:`world.unexpected`).
        The world bounds speeds for all robots at once, so it gets the largest robot limit.
        """
        def largest(own: list[float | None], default: float | None) -> float | None:
            values = [v if v is not None else default for v in own]
            return None if any(v is None for v in values) else max(values)  # type: ignore[type-var]

        return Scenario(sensor_range=self.sensor_range,
                        v_max=largest([r.v_max for r in self.robots], self.v_max),
                        omega_max=largest([r.omega_max for r in self.robots], self.omega_max),
                        robots=[r.join() for r in self.robots],
                        obstacles=list(self.obstacles) + list(self.moving),
                        walls=self.all_walls(), unexpected=list(self.unexpected))

    def robot(self, name: str) -> Robot:
        return next(r for r in self.robots if r.name == name)

    def organisation_path(self, source: Path) -> Path:
        return (source.parent / self.organisation).resolve()


# -- problems -----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a scenario file: the field (``robots[2].start``) and what to do."""

    field: str
    message: str


@dataclass
class ScenarioError(Exception):
    """A scenario file that cannot be used; ``str()`` gives ``file: field: message``, one per line."""

    file: str
    problems: list[Problem] = field(default_factory=list)

    def __str__(self) -> str:
        return "\n".join(f"{self.file}: {p.field}: {p.message}" for p in self.problems)


def field_path(loc: tuple[int | str, ...]) -> str:
    """``("robots", 2, "start", "x")`` -> ``robots[2].start.x``."""
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(file)"


def parse(path: Path) -> ScenarioFile:
    """Read and type-check ``path``; every pydantic error becomes a :class:`Problem` naming its field."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise ScenarioError(str(path), [Problem("(file)", f"cannot read it: {e.strerror or e}")]) from None
    except json.JSONDecodeError as e:
        raise ScenarioError(str(path), [Problem("(file)", f"not JSON: {e.msg} at line {e.lineno} col {e.colno}")]) \
            from None
    try:
        return ScenarioFile.model_validate(data)
    except ValidationError as e:
        problems = [Problem(field_path(err["loc"]), _readable(err)) for err in e.errors()]
        raise ScenarioError(str(path), problems) from None


def _readable(err: dict) -> str:
    if err["type"] == "extra_forbidden":
        return "unknown field (a typo? see scenarios/model.py for the fields a scenario takes)"
    return str(err["msg"]).removeprefix("Value error, ")


# -- checks inside the file -----------------------------------------------------------------------------


def clearance(s: ScenarioFile, x: float, y: float) -> tuple[float, str]:
    """Distance from ``(x, y)`` to the nearest known static obstacle or wall (negative inside), and its id."""
    best, which = math.inf, ""
    for d in s.obstacles:
        gap = math.hypot(x - d.x, y - d.y) - d.radius
        if gap < best:
            best, which = gap, f"obstacle {d.id!r}"
    walls = s.all_walls()
    if walls:
        ends = np.array([(w.x0, w.y0, w.x1, w.y1) for w in walls], float)
        gaps = point_segment_distance((x, y), ends[:, :2], ends[:, 2:])
        k = int(np.argmin(gaps))
        if gaps[k] < best:
            best, which = float(gaps[k]), f"wall {walls[k].id!r}"
    for p in s.polygons:
        if p.contains(x, y):
            return -1.0, f"polygon {p.id!r}"
    return best, which


def check_world(s: ScenarioFile) -> list[Problem]:
    """Names unique, poses inside the map and clear of known obstacles, references resolved, formations sound."""
    problems: list[Problem] = []
    add = lambda where, message: problems.append(Problem(where, message))  # noqa: E731

    names = Counter(r.name for r in s.robots)
    for i, r in enumerate(s.robots):
        if names[r.name] > 1:
            add(f"robots[{i}].name", f"robot {r.name!r} is listed {names[r.name]} times: names must be unique")
        poses = [("start", r.start)] + ([("goal", r.goal)] if r.goal else [])
        for label, pose in poses:
            where = f"robots[{i}].{label}"
            if not s.bounds.inside(pose.x, pose.y, r.radius):
                add(where, f"({pose.x}, {pose.y}) is not inside the map {_box(s.bounds)} by the robot's radius "
                           f"{r.radius}: move it or widen bounds")
                continue
            gap, which = clearance(s, pose.x, pose.y)
            if gap < r.radius:
                add(where, f"({pose.x}, {pose.y}) is {max(gap, 0):.2f} m from {which}, less than the robot's "
                           f"radius {r.radius}: move it clear")
        if r.goal is None and (r.group is None or r.leader):
            add(f"robots[{i}].goal", "missing: only a formation follower may go without a goal")
    for i, a in enumerate(s.robots):
        for j in range(i + 1, len(s.robots)):
            b = s.robots[j]
            gap = math.hypot(a.start.x - b.start.x, a.start.y - b.start.y) - a.radius - b.radius
            if gap < 0:
                add(f"robots[{j}].start", f"overlaps robot {a.name!r} at the start: move one of them")

    ids = Counter([d.id for d in s.obstacles] + [d.id for d in s.moving] + [u.id for u in s.unexpected])
    for group, items in (("obstacles", s.obstacles), ("moving", s.moving), ("unexpected", s.unexpected)):
        for i, d in enumerate(items):
            if ids[d.id] > 1:
                add(f"{group}[{i}].id", f"obstacle id {d.id!r} is used {ids[d.id]} times: ids must be unique "
                                        "(the world replaces an obstacle of the same id)")
    walls = Counter(w.id for w in s.all_walls())
    for i, w in enumerate(s.walls):
        if walls[w.id] > 1:
            add(f"walls[{i}].id", f"wall id {w.id!r} is used twice (polygon edges are <polygon>-<k>, borders "
                                  "border-<k>)")
    for i, d in enumerate(s.obstacles):
        if d.moving:
            add(f"obstacles[{i}]", "moves: put moving obstacles under 'moving', 'obstacles' are static")
    for i, d in enumerate(s.moving):
        if not d.moving:
            add(f"moving[{i}]", "does not move: give vx/vy, or waypoints and a speed > 0 (or list it under "
                                "'obstacles')")
        for k, (x, y) in enumerate(d.waypoints or []):
            if not s.bounds.inside(x, y):
                add(f"moving[{i}].waypoints[{k}]", f"({x}, {y}) is outside the map {_box(s.bounds)}")
    for i, u in enumerate(s.unexpected):
        if not s.bounds.inside(u.x, u.y):
            add(f"unexpected[{i}]", f"({u.x}, {u.y}) is outside the map {_box(s.bounds)}")
        if u.trigger is not None and u.trigger.robot not in names:
            add(f"unexpected[{i}].trigger.robot", f"no robot {u.trigger.robot!r} in this scenario")

    expected = s.expected
    for k, name in enumerate(expected.reach_goal or []):
        if name not in names:
            add(f"expected.reach_goal[{k}]", f"no robot {name!r} in this scenario")
        elif s.robot(name).goal is None:
            add(f"expected.reach_goal[{k}]", f"robot {name!r} has no goal to reach")
    for name in expected.transitions:
        if name not in names:
            add(f"expected.transitions.{name}", f"no robot {name!r} in this scenario")

    problems += _check_formations(s)
    return problems


def _check_formations(s: ScenarioFile) -> list[Problem]:
    problems: list[Problem] = []
    groups: dict[str, list[int]] = {}
    for i, r in enumerate(s.robots):
        if r.group is not None:
            groups.setdefault(r.group, []).append(i)
        elif s.mode in FORMATION_MODES:
            problems.append(Problem(f"robots[{i}].group", f"missing: every robot of a {s.mode} scenario belongs "
                                                          "to a formation group"))
        if r.leader and r.group is None:
            problems.append(Problem(f"robots[{i}].leader", "a leader needs a group"))
    for group, members in groups.items():
        leaders = [i for i in members if s.robots[i].leader]
        if len(leaders) != 1:
            problems.append(Problem(f"robots[{members[0]}].group",
                                    f"group {group!r} has {len(leaders)} leaders: mark exactly one 'leader': true"))
        ranks = Counter(s.robots[i].rank for i in members if s.robots[i].rank is not None)
        for i in members:
            if s.robots[i].rank is not None and ranks[s.robots[i].rank] > 1:
                problems.append(Problem(f"robots[{i}].rank", f"rank {s.robots[i].rank} is shared in group "
                                                             f"{group!r}: ranks break ties, so they must differ"))
        if group not in s.formations:
            problems.append(Problem("formations", f"no shape for group {group!r}: add "
                                                  f"\"{group}\": {{\"shape\": \"triangle\", \"side\": 1.5}}"))
    for group in s.formations:
        if group not in groups:
            problems.append(Problem(f"formations.{group}", f"no robot is in group {group!r}"))
    return problems


def _box(b: Bounds) -> str:
    return f"[{b.x_min}, {b.x_max}] x [{b.y_min}, {b.y_max}]"
