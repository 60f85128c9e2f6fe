"""The Supervisor's side of joint coordination: one plan for the fleet, each move released in order.

A :class:`Coordinator` holds what the Supervisor knows of the fleet and of the map, and answers three
things, all pure functions of what it was told (no clocks, no I/O), so that a lock-step run decides
the same on every run:

1. **Tasks.** Each member says once where it is and where it goes (:class:`Task`). Once every member
   expected has, :meth:`Coordinator.plan` builds the roadmap (:func:`coordination.roadmap.build_roadmap`,
   every start and goal a vertex) and solves the joint problem (:func:`coordination.mapf.solve`).
2. **Progress.** The world's poses, in simulated-time order (:meth:`Coordinator.observe`): a robot
   has done its next move once its centre is within ``reach`` of that move's vertex. Its *progress*
   is the plan step before its next move not yet done (waits count as done).
3. **Releases.** A robot asks for its next moves (:meth:`Coordinator.release`): the moves whose
   requirements (:func:`coordination.dependencies.dependencies`: "robot *i* has progressed to step
   *m*") hold now are released, at most ``horizon`` ahead of what it has done. Requirements always
   point to earlier plan steps, so nobody waits for ever on a robot that keeps going; and a robot
   late or early never meets another closer than the plan's separation (the proof is in
   :mod:`coordination.dependencies`). When the next move waits for others, the part of it that keeps
   ``separation`` from what they have left to drive before they have progressed far enough is
   released as a *limit* (:meth:`Coordinator._partial`): a follower keeps its distance behind a robot
   ahead instead of waiting for the end of its move. What the others have left only shrinks, so a
   limit only grows.

**Re-solving.** Something the plan did not foresee (:meth:`Coordinator.replan_needed`: a robot left the
roadmap to avoid an obstacle, an obstacle appeared, a robot died or joined late) stops further
releases; once every released move is done (or ``settle`` simulated seconds have passed), the next
release re-solves from where everyone stands, with what is now known (obstacles learned, robots
that left as static discs), and numbers the new plan. A robot that asks meanwhile, standing still
short of what it was released (held by the guard, at a limit behind a robot that waits too), is told
to stand where it is: the re-solve does not wait for it.

**People's walks.** Where people walked, and where they head, is learned from the poses
(:meth:`Coordinator.observe`); a release that would leave a robot standing in a walk, or take it where
someone walking would meet it (people walking on, or turning at their walk's ends:
:mod:`coordination.walks`; also where nobody has walked yet), is cut back to the last vertex out of every
walk, unless that would close a cycle of waits (:meth:`Coordinator._hold_out_of_walks`).

**Timed paths.** Where people walk (``timed="auto"``, once the poses show someone walking; ``"always"``;
``"never"``), each plan is also timed to the tick round the people's predicted walks and between the
robots (:func:`coordination.timed.plan`), and a release is that robot's :class:`control.tracking.Trajectory`
to track in simulated time, not moves to drive. It is planned again when a robot is ``TIMED_LATE`` off
its reference, when a walk becomes known (someone starts walking, or turns and so shows where their walk
ends: until then every place ahead they may turn at is avoided), and when something the plan did not foresee
happens, at most every ``TIMED_EVERY`` s. A robot that finds no timed path for now (boxed in by people and
robots) stands where it is, the others timed round it, and it is timed again at the next plan. The robots
that fell behind or stood are repaired first, round the others' paths; a repair that succeeds is the whole
plan (the joint plan is not solved again), unless it would leave a robot standing that was not: then everyone
is timed again. Where no timed plan is found, releases are the roadmap plan's.

**Why nobody moves.** :meth:`Coordinator.waits` says, for every robot held back, whom it waits for and
since when, so that a run which does not complete can say who waited for whom.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Literal, NamedTuple

import numpy as np

from control.tracking import Trajectory
from coordination.conflicts import prefix_clear
from coordination.dependencies import Dependencies, dependencies, makespan_estimate
from coordination.mapf import solve
from coordination.prioritised import Hazard
from coordination.prioritised import plan as prioritised_plan
from coordination.roadmap import Roadmap, TerminalInCollision, build_roadmap
from coordination.smoothing import SegmentsFree, segments_free, straight_plan, straighten
from coordination.timed import NoTimedPath
from coordination.timed import plan as timed_plan
from coordination.walks import free_ahead, positions, possible_walks

Status = Literal["go", "wait", "done"]

#: Above this many robots the prioritised plan is not tried: its count budget rarely suffices, and LaCAM's scales.
PRIORITISED_MAX = 64

#: Clearances [m] tried, in turn, when a robot stands closer than ``clearance`` to an obstacle.
CLEARANCE_FALLBACK = (0.1, 0.05, 0.02)

#: Where people walked is kept on a grid of this pitch [m] ...
WALK_CELL = 0.1
#: ... with where each person will be over this many seconds at their velocity [s] (a walk is known ahead of
#: the first time it is walked; past its turn this marks a little more than it is) ...
WALK_AHEAD = 1.5
#: ... and a robot about to cross a walk is released up to this many moves beyond ``horizon`` to get across.
CROSSING_MOVES = 12
#: A robot is released across a walk only if it would meet nobody there from this long before [s] to this
#: long after [s] it gets to each place on the way, looking this far ahead [s] (:meth:`Coordinator._meets`).
GAP_EARLY, GAP_LATE, GAP_HORIZON = 0.5, 0.75, 4.0
#: A robot held this long [s] for a gap that does not come (two people pacing out of phase across its way)
#: takes a gap that keeps this much [m] from them, from this long before [s] to this long after [s] it gets to
#: each place: what a driving robot's give-way keeps (:data:`robot.give_way.DRIVING_MARGIN`).
GAP_PATIENCE, TIGHT_MARGIN, TIGHT_EARLY, TIGHT_LATE = 5.0, 0.15, 0.25, 0.5
#: Planning round people (:meth:`Coordinator._hazard`): a plan step is taken to last a roadmap spacing at
#: ``speed`` and this much more [s] (turns), over this many steps, judged at this many moments of each.
STEP_EXTRA, HAZARD_STEPS, HAZARD_SAMPLES = 0.25, 120, 5
#: Of each person, this many of the places they were (one per ``WALK_CELL`` walked) tell where their walk ends.
TRAIL = 1000
#: While a re-solve is due, a robot that asks having stood still (within ``reach``) this long [s] short of
#: what it was released is told to stand: the re-solve need not wait for it (:meth:`Coordinator.release`).
STILL = 1.0
#: Timed paths (``timed``, :mod:`coordination.timed`): planned over this long [s] in ticks of this long [s];
#: a robot further than this [m] from its reference is re-planned, at most once every this long [s].
TIMED_HORIZON, TIMED_TICK, TIMED_LATE, TIMED_EVERY = 90.0, 0.1, 0.3, 1.0
#: Each robot keeps off where the robots planned after it stand for this long [s], and may stand at its start
#: as if nobody walked for this long [s] (its give-way meets who walks at it): the planner's hold and grace.
TIMED_HOLD, TIMED_GRACE, TIMED_RESTARTS = 3.0, 2.0, 10
#: A* states a timed plan may expand over all its robots and orders: it bounds the time a solve takes.
TIMED_BUDGET = 500_000
#: Whether the robots that fell behind are timed again round the others' paths first; how fast [m/s] robots that
#: start too close must part (None: they keep the separation from the start).
TIMED_REPAIR, TIMED_PART = True, 0.25
#: Before a person's walk has an end ahead, they may turn every this far [m] (coordination.walks.possible_walks).
WALK_SPACING = 0.5
#: A timed path ends this close [m] to where the robot stands once its time is up: it is done.
TIMED_DONE = 0.1
#: Timed paths are planned on a grid this fine [m]: they keep the separation tick by tick, not vertex by vertex
#: as the joint plan's steps do (its grid is at least the separation), and a finer one has the ways round a
#: person's walk and the places to wait beside it that a 0.85 m grid has not (a door with a walk through it).
TIMED_SPACING = 0.5
#: Timed paths drive and turn at this fraction of the robots' top speeds: a robot that fell behind (a step's
#: delay, the guard's braking) catches up instead of staying behind until it is re-planned.
TIMED_SLACK = 0.9


class Person(NamedTuple):
    """A moving obstacle as the world's poses say: where, how big [m], how fast [m/s]."""

    x: float
    y: float
    radius: float
    vx: float = 0.0
    vy: float = 0.0


def _along_across(a: tuple[float, float], b: tuple[float, float], p: tuple[float, float]
                  ) -> tuple[float, float, float]:
    """Where ``p`` is along the line ``a -> b`` from ``a``, how far across it, and the leg's length; along is
    0 for a leg of no length."""
    lx, ly = b[0] - a[0], b[1] - a[1]
    dx, dy = p[0] - a[0], p[1] - a[1]
    length = math.hypot(lx, ly)
    if length < 1e-9:
        return 0.0, math.hypot(dx, dy), 0.0
    return (dx * lx + dy * ly) / length, abs(dx * ly - dy * lx) / length, length


@dataclass(frozen=True)
class Task:
    """A member of the fleet: where it stands when it asks, where it goes (None: stays), its radius [m]."""

    name: str
    x: float
    y: float
    goal: tuple[float, float] | None
    radius: float = 0.2


@dataclass(frozen=True)
class Release:
    """The answer to a robot: the vertices it may drive to, in order, numbered from ``first`` (the index
    of the first of them among the plan's moves for it), in plan ``plan``; ``waiting_for`` the robots
    whose progress holds back its next move (when ``status`` is ``wait``), ``reason`` why, in words."""

    status: Status
    plan: int
    first: int = 0
    points: tuple[tuple[float, float], ...] = ()
    waiting_for: tuple[str, ...] = ()
    reason: str = ""
    limit: tuple[float, float] | None = None  # a point on the way to the last of ``points``: no further yet
    held: bool = False  # held back out of people's walks (:meth:`Coordinator._hold_out_of_walks`)
    stop: bool = False  # what it was released and has not driven is taken back: it stands where it is
    #: A timed plan's: ``(t, x, y, theta, v, omega)`` knots of the reference to track (see MoveRelease)
    trajectory: tuple[tuple[float, float, float, float, float, float], ...] = ()


@dataclass(frozen=True)
class Solved:
    """One solve of the joint problem, for the report."""

    plan: int
    t: float
    robots: int
    solved: bool
    time_s: float
    makespan: int  # plan steps
    vertices: int
    reason: str = ""
    planner: str = ""  # whose plan was kept: "lacam", "prioritised" or "straight"
    estimate_s: float = 0.0  # its expected makespan (coordination.dependencies.makespan_estimate)
    why: str = ""  # what made it due (empty: the first plan)
    due: float = 0.0  # since when it was due [simulated s]: releases stopped from then until ``t``


@dataclass
class _Agent:
    origin: tuple[float, float]  # where it stood when the plan began
    moves: list[int]  # the plan steps at which it moves
    targets: list[tuple[float, float]]  # the vertex each move goes to
    requirements: list[dict[int, int]]  # per move: {other agent index: progress it must have reached}
    done: int = 0  # moves done
    released: int = 0  # moves released (>= done)
    limit: float = 0.0  # of move ``released``, the fraction released so far (a robot following another)


@dataclass
class _Wait:
    since: float
    on: tuple[str, ...]


@dataclass
class Coordinator:
    """See the module's docstring. ``separation`` [m] is what the plan keeps between robot centres
    (the safety radius plus a margin for tracking errors); ``discs`` ``(K, 3)`` and ``walls``
    ``(M, 4)`` the known map."""

    bounds: tuple[float, float, float, float]
    discs: np.ndarray
    walls: np.ndarray
    separation: float = 0.8
    clearance: float = 0.15  # beyond the radius, to walls and discs: the guard's gap and tracking errors
    spacing: float | None = None
    reach: float = 0.05
    horizon: int = 4
    settle: float = 10.0
    time_limit: float = 10.0
    seed: int = 0
    walk_margin: float = 0.35  # a robot standing this far beyond a person's reach is out of their way [m]
    speed: float = 1.0  # what the robots drive at [m/s], to judge when they get where
    turn_rate: float = 2.0  # how fast they turn in place [rad/s], likewise
    prioritised: bool = True  # also try prioritised planning (coordination.prioritised), keep the faster plan
    smooth: bool = True  # pull each robot's runs of moves tight (coordination.smoothing)
    tasks: dict[str, Task] = field(default_factory=dict)
    where: dict[str, tuple[float, float]] = field(default_factory=dict)  # latest observed centres
    learned: dict[str, tuple[float, float, float]] = field(default_factory=dict)  # obstacles met: id -> x, y, r
    gone: dict[str, tuple[float, float, float]] = field(default_factory=dict)  # robots that left: where they stay
    walked: dict[tuple[int, int], float] = field(default_factory=dict)  # where people walked: cell -> their radius
    solves: list[Solved] = field(default_factory=list)
    plan_id: int = 0
    t: float = 0.0  # of the latest observation
    _names: list[str] = field(default_factory=list)
    _agents: list[_Agent] = field(default_factory=list)
    _pending: tuple[float, str] | None = None  # (t, why) a re-solve is due since
    _waits: dict[str, _Wait] = field(default_factory=dict)
    _walks: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # ``walked`` as rows (x, y, r)
    _people: dict[str, Person] = field(default_factory=dict)  # the moving obstacles as last observed
    _trails: dict[str, np.ndarray] = field(default_factory=dict)  # where each was, a point per WALK_CELL walked
    _still: dict[str, tuple[float, tuple[float, float]]] = field(default_factory=dict)  # since when, where
    # Held out of walks, for whom: (at, since then, before then); see _note_hold.
    _holds: dict[int, tuple[float, frozenset[int], frozenset[int]]] = field(default_factory=dict)
    _gap_since: dict[int, float] = field(default_factory=dict)  # held for a gap since (simulated time)
    timed: Literal["auto", "always", "never"] = "auto"
    headings: dict[str, float] = field(default_factory=dict)  # latest observed headings [rad]
    _timed: dict[str, Trajectory] = field(default_factory=dict)  # this plan's timed paths (knots), if it has them
    _known_walks: set[tuple[str, str]] = field(default_factory=set)  # (person, "walks" | "turns") seen
    _timed_at: float = -math.inf  # simulated time of the last timed plan tried
    _late: set[str] | None = field(default_factory=set)  # whom the next solve is for (None: everyone)
    _standing: set[str] = field(default_factory=set)  # of the timed plan, those with no path for now: they stand

    # -- what the Supervisor is told ---------------------------------------------------------------

    def add(self, task: Task) -> None:
        """A member's task (again: its goal may have changed); after the first plan, a re-solve is due."""
        known = self.tasks.get(task.name)
        self.tasks[task.name] = task
        self.where.setdefault(task.name, (task.x, task.y))
        if self.planned and (known is None or known.goal != task.goal or task.name not in self._names):
            self.replan_needed(f"{task.name} {'joined' if known is None else 'has a new goal'}")

    def learn(self, obstacle_id: str, x: float, y: float, radius: float) -> bool:
        """An obstacle off the map; True if it is new (a re-solve is due)."""
        new = obstacle_id not in self.learned
        self.learned[obstacle_id] = (x, y, radius)
        if new and self.planned:
            self.replan_needed(f"obstacle {obstacle_id} at ({x:.2f}, {y:.2f})")
        return new

    def leave(self, name: str) -> None:
        """A robot left the run (its body stays where it stopped): a static obstacle from now on."""
        xy = self.where.get(name)
        self.tasks.pop(name, None)
        self._waits.pop(name, None)
        if xy is not None:
            self.gone[name] = (xy[0], xy[1], self.separation)
        if self.planned and name in self._names:
            self.replan_needed(f"{name} left the run")

    def rejoin(self, name: str, why: str) -> None:
        """``name`` left its legs (it avoided something): the moves released to it and not done are void, and
        the plan is solved again from where it stands."""
        if name in self._names:
            agent = self._agents[self._names.index(name)]
            agent.released, agent.limit = agent.done, 0.0
        if self.planned:
            self.replan_needed(why, {name})

    def replan_needed(self, why: str, robots: set[str] | None = None) -> None:
        """The plan is to be solved again (:meth:`release` does it), for ``robots`` (None: everyone, which is
        what changes to the map and the fleet need): a timed plan is repaired for them first (the module's
        docstring); for none (empty: only what is known of people changed), it is kept if no other is found."""
        if self._pending is None:
            self._pending = (self.t, why)
        if robots is None or self._late is None:
            self._late = None
        else:
            self._late |= robots

    def observe(self, t: float, where: Mapping[str, tuple[float, float]],
                people: Mapping[str, Person] | None = None, theta: Mapping[str, float] | None = None) -> None:
        """Poses at simulated time ``t`` (in order): who has done its next move; ``people``: the moving obstacles,
        learned as walks with where they head (:meth:`release` keeps robots from stopping in them)."""
        self.t = t
        self.where.update(where)
        self.headings.update(theta or {})
        for name, reference in sorted(self._timed.items()):
            if name in where and (self._late is None or name not in self._late):
                off = math.dist(where[name], tuple(reference.at(t)[0][:2]))
                if off > TIMED_LATE:
                    self.replan_needed(f"{name} is {off:.2f} m off its timed path", {name})
        for name, at in where.items():
            known = self._still.get(name)
            if known is None or math.dist(known[1], at) > self.reach:
                self._still[name] = (t, at)
        new = False
        if people is not None:
            self._people = dict(people)
        for key, o in (people or {}).items():
            if o.vx or o.vy:  # told of as standing (a person waiting to give way): a person, not an obstacle
                self.learned.pop(key, None)
            trail = self._trails.get(key)
            if trail is None or math.dist(trail[-1], (o.x, o.y)) >= WALK_CELL:
                point = np.array([[o.x, o.y]])
                self._trails[key] = point if trail is None else np.vstack([trail[-(TRAIL - 1):], point])
            ahead = WALK_AHEAD * math.hypot(o.vx, o.vy)
            for s in np.linspace(0.0, WALK_AHEAD, max(1, math.ceil(ahead / WALK_CELL)) + 1):
                cell = (round((o.x + s * o.vx) / WALK_CELL), round((o.y + s * o.vy) / WALK_CELL))
                if self.walked.get(cell, 0.0) < o.radius:
                    self.walked[cell], new = o.radius, True
        if people and self.timed != "never":
            seen: set[tuple[str, str]] = {(key, "walks") for key, o in self._people.items() if o.vx or o.vy}
            seen |= {(key, "turns") for key, o in self._people.items() if (o.vx or o.vy) and len(positions(
                o.x, o.y, o.vx, o.vy, self._trails.get(key, np.zeros((0, 2))), np.zeros(1))) > 1}
            if not seen <= self._known_walks and self.planned and self._timing:
                self.replan_needed("someone walks, or turns, where it was not known", set())
            self._known_walks |= seen
        if new:
            self._walks = np.array([(i * WALK_CELL, j * WALK_CELL, q) for (i, j), q in sorted(self.walked.items())])
        for k, agent in enumerate(self._agents):
            xy = where.get(self._names[k])
            while xy is not None and agent.done < agent.released:
                passed = self._passed(agent, xy)
                if not passed:
                    break
                agent.done += passed

    def _passed(self, agent: _Agent, xy: tuple[float, float]) -> int:
        """How many of its next moves the robot has done (0, 1 or 2). The next move is done when the robot is
        within ``reach`` of its vertex ``B``, went past it along the leg ``A -> B`` (a robot driving through an
        in-line vertex may not be sampled that close to it), or drives on the next leg ``B -> C`` beyond ``B``
        without being short of ``B`` along ``A -> B``; and the next two are done when it stands at ``C``, far from
        ``A``, unless it is still on its way along ``A -> B`` (``C`` may lie on that leg: the route comes back
        over it). A robot that rejoins its route after leaving it (giving way to a person) converges onto the
        route past a vertex it cut, and may stop at ``C``, the end of what it was released."""
        a = agent.targets[agent.done - 1] if agent.done > 0 else agent.origin
        b = agent.targets[agent.done]
        if math.dist(xy, b) <= self.reach:
            return 1
        along, across, length = _along_across(a, b, xy)
        beyond = along - length  # > 0: beyond b
        if length > 0 and 0 < beyond <= 4 * self.reach and across <= 2 * self.reach:
            return 1
        if agent.done + 1 >= agent.released:
            return 0
        c = agent.targets[agent.done + 1]
        # Still on its way along A -> B: a C on that leg (the route comes back over it) is driven through.
        short_of_b = length > 0 and across <= 2 * self.reach and beyond < -self.reach
        if math.dist(xy, c) <= self.reach and math.dist(a, c) > 2 * self.reach and not short_of_b:
            return 2
        on_next, off_next, next_length = _along_across(b, c, xy)
        return int(next_length > 0 and self.reach < on_next <= next_length and off_next <= 2 * self.reach
                   and (length == 0 or beyond >= -self.reach))

    # -- planning ------------------------------------------------------------------------------------

    @property
    def planned(self) -> bool:
        return self.plan_id > 0

    def plan(self) -> Solved:
        """Solve the joint problem from where every member stands now (see the module's docstring)."""
        names = sorted(self.tasks)
        starts = np.array([self.where.get(n, (self.tasks[n].x, self.tasks[n].y)) for n in names], float)
        goals = np.array([self.tasks[n].goal if self.tasks[n].goal is not None else tuple(starts[k])
                          for k, n in enumerate(names)], float).reshape(-1, 2)
        radius = max((self.tasks[n].radius for n in names), default=0.2)
        discs = [tuple(d) for d in np.asarray(self.discs, float).reshape(-1, 3)]
        discs += list(self.learned.values())
        # Robots out of the plan: no vertex closer than the separation to where they stand.
        discs += [(x, y, max(r - radius - self.clearance, 0.01)) for x, y, r in self.gone.values()]
        self.plan_id += 1
        due, why = self._pending if self._pending is not None else (self.t, "")
        self._pending = None
        self._waits.clear()
        self._holds.clear()
        self._gap_since.clear()
        old, late, repaired = self._timed, self._late, ""
        repair = bool(self._timing and TIMED_REPAIR and old and late and set(old) == set(names)
                      and late < set(names))
        if repair:
            # The robots that fell behind or left, timed again round the others' paths (kept): the joint plan,
            # a fallback only, is solved when that fails.
            started = time.perf_counter()
            try:
                fine, fine_ids, _ = self._roadmap(np.array(discs, float).reshape(-1, 3), radius,
                                                  np.vstack([starts, goals]), TIMED_SPACING)
                timed, stand = self._timed_plan(fine, names, fine_ids, radius,
                                                {m: old[m] for m in names if m not in (late or set())})
            except NoTimedPath as exc:
                repaired = f"no timed plan: {exc}"
            except ValueError:  # no fine roadmap from here: the whole plan falls back to the joint plan's
                pass
            else:
                if not stand - self._standing:
                    before = self._standing
                    self._timed, self._timed_at, self._late, self._standing = timed, self.t, set(), stand
                    solved = Solved(self.plan_id, self.t, len(names), True, 0.0, 0, int(len(fine.xy)))
                    return self._record(self._timed_solved(solved, before, started, ""), why, due)
                # One would stand for want of a path round the others': everyone is timed again instead.
                repaired = f"no timed repair: {', '.join(sorted(stand - self._standing))} would stand"
        try:
            roadmap, ids, clearance = self._roadmap(np.array(discs, float).reshape(-1, 3), radius,
                                                    np.vstack([starts, goals]))
        except ValueError as exc:
            solved = Solved(self.plan_id, self.t, len(names), False, 0.0, 0, 0, f"no roadmap: {exc}")
            self._set([], [])
            return self._record(solved, why, due)
        n = len(names)
        started = time.perf_counter()
        try:
            solution = solve(roadmap, ids[:n].tolist(), ids[n:].tolist(), time_limit=self.time_limit, seed=self.seed)
        except ValueError as exc:  # goals too close to each other, or one cut off from its start
            solved = Solved(self.plan_id, self.t, n, False, 0.0, 0, int(len(roadmap.xy)), f"no joint plan: {exc}")
            self._set([], [])
            return self._record(solved, why, due)
        free = segments_free(np.array(discs, float).reshape(-1, 3), self.walls, radius + clearance)
        best = self._best(roadmap, np.asarray(solution.paths) if solution.solved else None, ids[:n].tolist(),
                          ids[n:].tolist(), free)
        elapsed = time.perf_counter() - started
        if best is None:
            solved = Solved(self.plan_id, self.t, n, False, elapsed, 0, int(len(roadmap.xy)),
                            f"no joint plan for {n} robots within {self.time_limit:.0f} s")
            self._set([], [])
        else:
            road, paths, deps, planner, estimate = best
            self._set(names, self._agents_of(road.xy, paths, deps))
            solved = Solved(self.plan_id, self.t, n, True, elapsed, int(paths.shape[1] - 1), int(len(roadmap.xy)),
                            planner=planner, estimate_s=round(estimate, 3))
        self._timed, self._timed_at, self._late, standing = {}, self.t, set(), self._standing
        self._standing = set()
        if self._timing:
            started = time.perf_counter()
            try:
                fine, fine_ids, _ = self._roadmap(np.array(discs, float).reshape(-1, 3), radius,
                                                  np.vstack([starts, goals]), TIMED_SPACING)
            except ValueError:
                fine, fine_ids = roadmap, ids
            reason = repaired
            try:
                self._timed, self._standing = self._timed_plan(fine, names, fine_ids, radius, {})
            except NoTimedPath as exc:
                reason = f"no timed plan: {exc}"
            if not self._timed and old and late == set() and set(old) == set(names):
                # Only what is known of people changed: the old plan avoided every walk they might be on then.
                self._timed, self._standing, reason = old, standing, reason + "; the timed plan before is kept"
            solved = self._timed_solved(solved, standing, started, reason)
        return self._record(solved, why, due)

    def _timed_solved(self, solved: Solved, standing: set[str], started: float, reason: str) -> Solved:
        """``solved`` with the timed plan's time (since ``started``), planner, estimate and ``reason``, and who
        stands now that did not before (``standing``); those standing are timed again at the next plan."""
        solved = replace(solved, time_s=solved.time_s + time.perf_counter() - started, reason=reason)
        if self._timed:
            solved = replace(solved, planner="timed",
                             estimate_s=round(max((r.t[-1] for m, r in self._timed.items()
                                                   if m not in self._standing), default=self.t) - self.t, 3))
        if self._standing - standing:
            solved = replace(solved, reason=(solved.reason + "; " if solved.reason else "") +
                             f"{', '.join(sorted(self._standing - standing))}: no timed path for now, standing")
        if self._standing:
            self.replan_needed(f"{', '.join(sorted(self._standing))} stood with no timed path", self._standing)
        return solved

    @property
    def _timing(self) -> bool:
        """Whether plans are timed (see the module's docstring)."""
        return self.timed == "always" or (self.timed == "auto" and bool(self._known_walks))

    def _timed_plan(self, roadmap: Roadmap, names: list[str], ids: np.ndarray, radius: float,
                    keep: Mapping[str, Trajectory]) -> tuple[dict[str, Trajectory], set[str]]:
        """The timed paths of the robots not in ``keep`` from where they stand (:func:`coordination.timed.plan`),
        round every walk each person may be on (:func:`coordination.walks.possible_walks`) and round the paths
        kept; with those, every robot's, and who stands for want of one. :class:`NoTimedPath` if there are
        none."""
        n = len(names)
        tau = np.arange(int(round(TIMED_HORIZON / TIMED_TICK)) + 1) * TIMED_TICK
        walls = np.asarray(self.walls, float).reshape(-1, 4)
        people, reach = [], []
        for key, o in sorted(self._people.items()):
            speed = math.hypot(o.vx, o.vy)
            if speed == 0:
                continue  # someone standing is in the roadmap's way only while they stand: left to the give-way
            farthest = free_ahead(o.x, o.y, o.vx / speed, o.vy / speed, walls, self.bounds, o.radius)
            for walk in possible_walks(o.x, o.y, o.vx, o.vy, self._trails.get(key, np.zeros((0, 2))), tau,
                                       farthest, spacing=WALK_SPACING):
                people.append(np.stack(walk, axis=-1))
                reach.append(radius + o.radius + self.walk_margin)
        who = [k for k, m in enumerate(names) if m not in keep]
        fixed = np.array([keep[m].at(self.t + tau)[0][:, :2] for m in names if m in keep]).reshape(-1, len(tau), 2)
        stuck: set[int] = set()
        plans = timed_plan(roadmap, ids[who].tolist(), ids[[n + k for k in who]].tolist(),
                           [self.headings.get(names[k], 0.0) for k in who], v_max=self.speed * TIMED_SLACK,
                           omega_max=self.turn_rate * TIMED_SLACK, separation=self.separation,
                           people=np.array(people, float).reshape(-1, len(tau), 2), reach=reach, tick=TIMED_TICK,
                           horizon=TIMED_HORIZON, t0=self.t, grace=TIMED_GRACE, restarts=TIMED_RESTARTS,
                           hold=TIMED_HOLD, fixed=fixed, budget=TIMED_BUDGET, part=TIMED_PART, stand=stuck)
        # knots: what releases carry
        return dict(keep) | {names[k]: p.knots() for k, p in zip(who, plans)}, {names[who[i]] for i in stuck}

    def _record(self, solved: Solved, why: str, due: float) -> Solved:
        solved = replace(solved, why=why, due=due)
        self.solves.append(solved)
        return solved

    def _best(self, roadmap: Roadmap, lacam: np.ndarray | None, starts: list[int], goals: list[int],
              free: SegmentsFree) -> tuple[Roadmap, np.ndarray, Dependencies, str, float] | None:
        """Of LaCAM's plan (None: not found in time), the prioritised one and the straight one (each robot
        straight to its goal at once; :func:`coordination.smoothing.straight_plan`), when those succeed, the
        first two straightened, the one expected to end first (:func:`coordination.dependencies.makespan_estimate`);
        the earlier on a tie. While people walk, the prioritised plan timed round them (:meth:`_hazard`) alone,
        when it succeeds: the others know nothing of the people. None if none exists."""
        plans: list[tuple[str, Roadmap, np.ndarray]] = [("lacam", roadmap, lacam)] if lacam is not None else []
        prioritised = self.prioritised and len(starts) <= PRIORITISED_MAX
        hazard = self._hazard(roadmap) if prioritised else None
        timed = None if hazard is None else prioritised_plan(roadmap, starts, goals, hazard=hazard)
        if timed is not None:
            plans = [("prioritised", roadmap, timed)]
        else:
            other = prioritised_plan(roadmap, starts, goals) if prioritised else None
            if other is not None:
                plans.append(("prioritised", roadmap, other))
            direct = straight_plan(roadmap, np.asarray(starts), np.asarray(goals), free) if self.smooth else None
            if direct is not None:
                plans.append(("straight", *direct))
        best: tuple[Roadmap, np.ndarray, Dependencies, str, float] | None = None
        for planner, base, P in plans:
            road, Q = straighten(base, P, free) if self.smooth and planner != "straight" else (base, P)
            deps = dependencies(road, Q)
            estimate = makespan_estimate(road.xy, Q, deps)
            if best is None or estimate < best[4] - 1e-9:
                best = (road, Q, deps, planner, estimate)
        return best

    def _hazard(self, roadmap: Roadmap) -> Hazard | None:
        """Where the people walking now will be at each plan step (:class:`coordination.prioritised.Hazard`),
        from the ``k``-th step's start less :data:`GAP_EARLY` to its end plus :data:`GAP_LATE`: walking on
        for :data:`GAP_HORIZON` s, and to and fro between their walk's ends once both are known
        (:func:`coordination.walks.positions`). Met: closer than both radii and ``walk_margin``. The first
        step is left free (what stands in a walk now leaves it as it can). None if nobody walks."""
        people = sorted((key, o) for key, o in self._people.items() if o.vx or o.vy)
        if not people:
            return None
        step = roadmap.spacing / self.speed + STEP_EXTRA
        k = np.arange(HAZARD_STEPS, dtype=float)[:, None]
        when = (k - 1.0) * step - GAP_EARLY + np.linspace(0.0, 1.0, HAZARD_SAMPLES)[None, :] * (step + GAP_EARLY
                                                                                                  + GAP_LATE)
        radius = max((t.radius for t in self.tasks.values()), default=0.2)
        guesses, reach = [], []
        for key, o in people:
            for x, y in positions(o.x, o.y, o.vx, o.vy, self._trails.get(key, np.zeros((0, 2))), when,
                                  straight_for=GAP_HORIZON):
                guesses.append(np.stack([x, y], axis=-1))
                reach.append(radius + o.radius + self.walk_margin)
        where = np.stack(guesses, axis=2)  # (T, S, P, 2)
        where[:2] = np.nan
        return Hazard.of(roadmap, where, np.array(reach))

    def _roadmap(self, discs: np.ndarray, radius: float, terminals: np.ndarray, spacing: float | None = None
                 ) -> tuple[Roadmap, np.ndarray, float]:
        """The roadmap with ``clearance``; a robot that avoided something may stand closer to it than that, and
        the roadmap is then built with less (:data:`CLEARANCE_FALLBACK`; the guard keeps its own gap).
        ``spacing``: the grid's (default: the Coordinator's, else :func:`build_roadmap`'s)."""
        walls = np.asarray(self.walls, float).reshape(-1, 4)
        *first, last = [self.clearance, *(c for c in CLEARANCE_FALLBACK if c < self.clearance)]

        def build(clearance: float) -> tuple[Roadmap, np.ndarray, float]:
            return (*build_roadmap(self.bounds, discs, walls, radius, clearance=clearance, separation=self.separation,
                                   spacing=spacing or self.spacing, terminals=terminals), clearance)

        for clearance in first:
            try:
                return build(clearance)
            except TerminalInCollision:
                continue
        return build(last)

    @staticmethod
    def _agents_of(xy: np.ndarray, paths: np.ndarray, deps: Sequence[Sequence[tuple[int, dict[int, int]]]]
                   ) -> list[_Agent]:
        agents = []
        for j, path in enumerate(paths):
            moves = [int(step) for step, _ in deps[j]]
            agents.append(_Agent(origin=(float(xy[path[0], 0]), float(xy[path[0], 1])), moves=moves,
                                 targets=[(float(xy[path[s], 0]), float(xy[path[s], 1])) for s in moves],
                                 requirements=[dict(req) for _, req in deps[j]]))
        return agents

    def _set(self, names: list[str], agents: list[_Agent]) -> None:
        self._names, self._agents = names, agents

    def _progress(self, k: int) -> float:
        agent = self._agents[k]
        return math.inf if agent.done >= len(agent.moves) else agent.moves[agent.done] - 1

    def _settled(self) -> bool:
        return all(self._settled_agent(k) for k in range(len(self._agents)))

    def _settled_agent(self, k: int) -> bool:
        """It stands where it was released to (its last vertex, or its limit)."""
        agent = self._agents[k]
        return agent.done >= agent.released and (agent.limit == 0.0 or self._at_limit(k))

    def _leg(self, agent: _Agent, move: int) -> tuple[tuple[float, float], tuple[float, float]]:
        return (agent.targets[move - 1] if move > 0 else agent.origin), agent.targets[move]

    def _limit_point(self, agent: _Agent) -> tuple[float, float]:
        (ax, ay), (bx, by) = self._leg(agent, agent.released)
        return ax + agent.limit * (bx - ax), ay + agent.limit * (by - ay)

    def _at_limit(self, k: int) -> bool:
        xy = self.where.get(self._names[k])
        return xy is not None and math.dist(xy, self._limit_point(self._agents[k])) <= self.reach

    def _partial(self, k: int, unmet: list[int]) -> float:
        """How far along its next move ``k`` may go before the robots it waits for have progressed far enough.
        Until ``i`` has done its moves up to step ``m`` it stays on what is left of them: the polyline from
        where it is on its current leg (``p``) through their vertices.  The prefix of ``k``'s move that keeps
        ``D`` from all of those polylines is released (a robot following another keeps ``D`` behind it instead
        of waiting for the end of its move). 0: none worth driving.  ``p`` is taken along the leg, less
        ``reach``: a robot settling at the leg's start is still there."""
        agent = self._agents[k]
        a, b = self._leg(agent, agent.released)
        u = 1.0
        for i in unmet:
            other = self._agents[i]
            m = agent.requirements[agent.released][i]
            p = self.where.get(self._names[i])
            if p is None or other.done >= len(other.moves):
                return 0.0
            last = other.done
            while last + 1 < len(other.moves) and other.moves[last + 1] <= m:
                last += 1
            pa, q = self._leg(other, other.done)
            length = math.dist(pa, q)
            ux, uy = ((q[0] - pa[0]) / length, (q[1] - pa[1]) / length) if length > 1e-9 else (0.0, 0.0)
            s = min(max((p[0] - pa[0]) * ux + (p[1] - pa[1]) * uy - self.reach, 0.0), length)
            start = (pa[0] + s * ux, pa[1] + s * uy)
            for c in range(other.done, last + 1):
                u = min(u, prefix_clear(a, b, start if c == other.done else other.targets[c - 1], other.targets[c],
                                        self.separation))
                if u <= 0.0:
                    return 0.0
        return u if u * math.dist(a, b) >= 2 * self.reach else 0.0

    # -- releases --------------------------------------------------------------------------------------

    def release(self, name: str) -> Release:
        """What ``name`` may do now (see the module's docstring)."""
        if self._timing and self._pending is not None and self.t - self._timed_at >= TIMED_EVERY:
            self.plan()  # from where everyone stands: timed paths need not wait for released moves to be done
        reference = self._timed.get(name)
        if name in self._standing:  # it stands where it is (its give-way meets whoever walks at it)
            return replace(self._wait(name, (), "no timed path for now: standing until the next plan"), stop=True)
        if reference is not None:
            return self._follow(name, reference)
        stop = self._pending is not None and self._stand(name)
        if self._pending is not None and (self._settled() or self.t - self._pending[0] >= self.settle):
            self.plan()
            stop = False  # a new plan: the robot starts it from where it stands
        if name not in self._names:
            return self._wait(name, (), "not in the joint plan yet" if self.planned else "waiting for the plan")
        k = self._names.index(name)
        agent = self._agents[k]
        if agent.done >= len(agent.moves):
            self._waits.pop(name, None)
            return Release("done", self.plan_id, len(agent.moves))
        blockers: tuple[str, ...] = ()
        held = ""
        if self._pending is None:
            before = (agent.released, agent.limit)
            while agent.released < len(agent.moves) and agent.released - agent.done < self.horizon + (
                    CROSSING_MOVES if self._in_walk(k, [self._end(agent)])[0] else 0):
                unmet = [i for i, m in agent.requirements[agent.released].items() if self._progress(i) < m]
                if unmet:
                    # What others have left of their moves only shrinks: the limit only grows. Once the
                    # whole move keeps the separation from it, the move is released (a train's last metres).
                    agent.limit = max(agent.limit, self._partial(k, unmet))
                    if agent.limit < 1.0:
                        blockers = tuple(sorted(self._names[i] for i in unmet))
                        break
                agent.released += 1
                agent.limit = 0.0
            held = self._hold_out_of_walks(k, before)
            if not held:
                self._note_hold(k, frozenset())
        limit = self._limit_point(agent) if agent.limit > 0.0 else None
        points = tuple(agent.targets[agent.done:agent.released + (limit is not None)])
        moving = agent.released > agent.done or (limit is not None and not self._at_limit(k))
        if moving:
            self._waits.pop(name, None)
            return Release("go", self.plan_id, agent.done, points, limit=limit, held=bool(held))
        if limit is not None:  # standing at its limit: a wait (for the report), the limit kept
            following = self._wait(name, blockers, "following " + ", ".join(blockers))
            return replace(following, first=agent.done, points=points, limit=limit)
        if self._pending is not None:
            return replace(self._wait(name, (), f"re-solving: {self._pending[1]}"), stop=stop)
        if held:
            why = f"for {', '.join(blockers)} to pass" if blockers and held == "stop" else "for a gap in it"
            return replace(self._wait(name, blockers, f"waiting out of people's walk {why}"), held=True)
        return self._wait(name, blockers, "waiting for " + ", ".join(blockers) + " to pass")

    def _stand(self, name: str) -> bool:
        """A re-solve is due and ``name`` asks, short of what it was released, from where it has stood for
        :data:`STILL` s (the guard holds it, someone walks past, it waits at a limit for a robot that waits
        too): what it has not driven is taken back, and the re-solve does not wait for it (``settle``).
        Standing is always safe: the plan's requirements hold however late a robot is. True if taken back."""
        if name not in self._names:
            return False
        k = self._names.index(name)
        agent = self._agents[k]
        still = self._still.get(name)
        if still is None or self.t - still[0] < STILL or self._settled_agent(k):
            return False
        agent.released, agent.limit = agent.done, 0.0
        return True

    # -- people's walks --------------------------------------------------------------------------------

    def _end(self, agent: _Agent) -> tuple[float, float]:
        """Where it stands once it has driven what it was released (the limit left aside)."""
        return agent.targets[agent.released - 1] if agent.released > 0 else agent.origin

    def _in_walk(self, k: int, points: Sequence[tuple[float, float]] | np.ndarray) -> np.ndarray:
        """Whether a robot ``k`` standing at each of ``points`` would stand in someone's walk: closer to where a
        person walked than both radii and ``walk_margin`` (where :func:`robot.give_way.threat` would have it
        step aside)."""
        return self._depth(k, points) > 0.0

    def _depth(self, k: int, points: Sequence[tuple[float, float]] | np.ndarray) -> np.ndarray:
        """How far [m] a robot ``k`` standing at each of ``points`` would stand inside someone's walk (see
        :meth:`_in_walk`); 0 or less: out of every walk."""
        p = np.asarray(points, float).reshape(-1, 2)
        if not len(self._walks):
            return np.full(len(p), -math.inf)
        task = self.tasks.get(self._names[k])
        reach = (task.radius if task is not None else 0.2) + self._walks[:, 2] + self.walk_margin
        d = np.hypot(p[:, None, 0] - self._walks[None, :, 0], p[:, None, 1] - self._walks[None, :, 1])
        return (reach[None, :] - d).max(axis=1)

    def _waits_for(self) -> dict[int, set[int]]:
        """Who waits for whom: each robot's first move of its next ``horizon`` (from what it has done) whose
        requirements do not hold waits for the robots they name; a robot held out of a walk since an earlier
        step waits for those it was held for. Not from what the others were released, nor from holds of this
        step: those depend on who asked first at this step, and the answers must not."""
        edges: dict[int, set[int]] = {}
        for j, other in enumerate(self._agents):
            for move in range(other.done, min(other.done + self.horizon, len(other.moves))):
                unmet = {i for i, m in other.requirements[move].items() if self._progress(i) < m}
                if unmet:
                    edges[j] = unmet
                    break
        for j, (at, since, before) in self._holds.items():
            edges.setdefault(j, set()).update(since if at < self.t else before)
        return edges

    def _note_hold(self, k: int, on: frozenset[int]) -> None:
        """``k`` is held out of a walk for ``on`` (empty: not held) from now; what held before this step is
        kept beside it, for :meth:`_waits_for`."""
        at, since, before = self._holds.get(k, (-math.inf, frozenset(), frozenset()))
        self._holds[k] = (self.t, on, since if at < self.t else before)

    def _needs(self, k: int) -> frozenset[int]:
        """The robots whose progress ``k`` waits for to be released out of the walk it would stop in: the
        unmet requirements of its moves from the first not released up to the first that ends out of every
        walk (or its last)."""
        agent = self._agents[k]
        needs: set[int] = set()
        for move in range(agent.released, len(agent.moves)):
            needs |= {i for i, m in agent.requirements[move].items() if self._progress(i) < m}
            if not self._in_walk(k, [agent.targets[move]])[0]:
                break
        return frozenset(needs)

    def _holds_up(self, k: int, needs: frozenset[int]) -> bool:
        """Whether holding ``k`` until ``needs`` have progressed would close a cycle of waits: one of them
        waits, through others perhaps, for ``k``. Then it is not held (the plan's argument that nobody waits
        for ever must hold)."""
        edges = self._waits_for()
        seen, todo = set(needs), list(needs)
        while todo:
            j = todo.pop()
            if j == k:
                return True
            for i in edges.get(j, ()):
                if i not in seen:
                    seen.add(i)
                    todo.append(i)
        return False

    def _meets(self, k: int, way: Sequence[tuple[float, float]]) -> float:
        """How far along ``way`` (from where ``k`` stands) it would meet someone walking (in a walk or where they head,
        walked yet or not), driving it at ``speed`` after turning in place at ``turn_rate`` to face each leg
        (:meth:`_facing` first), with everyone walking on at their velocity for :data:`GAP_HORIZON` s, and to and
        fro between the ends of their walk seen so far all the way (:func:`coordination.walks.positions`); inf if
        nobody. Met: closer than both radii and ``walk_margin`` at any time from :data:`GAP_EARLY` s before to
        :data:`GAP_LATE` s after it gets there (people's speeds vary, the robot's tracking lags); once held for a gap
        :data:`GAP_PATIENCE` s, closer than both radii and :data:`TIGHT_MARGIN` from :data:`TIGHT_EARLY` s before to
        :data:`TIGHT_LATE` s after."""
        if not self._people or len(way) < 2:
            return math.inf
        w = np.asarray(way, float)
        steps = np.diff(w, axis=0)
        legs = np.hypot(*steps.T)
        keep = legs > 1e-6
        w, steps, legs = np.vstack([w[:1], w[1:][keep]]), steps[keep], legs[keep]
        if not len(legs):
            return math.inf
        at = np.concatenate([[0.0], np.cumsum(legs)])
        # When it gets to each vertex: its legs at ``speed``, and a turn in place before each, at ``turn_rate``.
        headings = np.arctan2(steps[:, 1], steps[:, 0])
        facing = np.concatenate([[self._facing(k, headings[0])], headings[:-1]])
        turns = np.abs((headings - facing + math.pi) % (2 * math.pi) - math.pi) / self.turn_rate
        leave = np.cumsum(turns) + np.concatenate([[0.0], np.cumsum(legs[:-1])]) / self.speed  # each leg's start
        s = np.arange(0.0, at[-1] + 1e-9, WALK_CELL)
        p = np.stack([np.interp(s, at, w[:, 0]), np.interp(s, at, w[:, 1])], axis=1)
        leg = np.clip(np.searchsorted(at, s, side="right") - 1, 0, len(legs) - 1)
        arrive = leave[leg] + (s - at[leg]) / self.speed
        task = self.tasks.get(self._names[k])
        radius = task.radius if task is not None else 0.2
        early, late, margin = GAP_EARLY, GAP_LATE, self.walk_margin
        if self.t - self._gap_since.get(k, math.inf) >= GAP_PATIENCE:
            early, late, margin = TIGHT_EARLY, TIGHT_LATE, TIGHT_MARGIN
        when = arrive[:, None] + np.linspace(-early, late, 9)[None, :]  # (N, 9)
        met = np.zeros(len(s), bool)
        for key, o in self._people.items():
            for ox, oy in positions(o.x, o.y, o.vx, o.vy, self._trails.get(key, np.zeros((0, 2))), when,
                                    straight_for=GAP_HORIZON):
                with np.errstate(invalid="ignore"):  # NaN: not known then
                    met |= (np.hypot(p[:, None, 0] - ox, p[:, None, 1] - oy) < radius + o.radius + margin).any(axis=1)
        return float(s[met][0]) if met.any() else math.inf

    def _facing(self, k: int, default: float) -> float:
        """Which way ``k`` faces [rad], as far as the plan says: along the last move it did (``default`` before
        its first)."""
        agent = self._agents[k]
        if agent.done == 0:
            return default
        (ax, ay), (bx, by) = self._leg(agent, agent.done - 1)
        return math.atan2(by - ay, bx - ax) if math.hypot(bx - ax, by - ay) > 1e-6 else default

    def _hold_out_of_walks(self, k: int, before: tuple[int, float]) -> str:
        """Take back what was just released to ``k`` (``before``: what it had been) beyond the last place out of
        people's walks, when it would stop in one, or when on its way it would meet someone walking
        (:meth:`_meets`): a robot crosses a walk in one go, once the moves that take it out again are released and
        nobody is coming, instead of waiting where people walk ("do not block the box"). A robot in a walk already
        leaves as it can: it is only kept from going deeper in to stop there (:meth:`_depth`). A robot others wait
        for is held all the same, unless holding it would close a cycle of waits (:meth:`_holds_up`): then it may
        stop in the walk, but not go where someone walking would meet it (they pass). Holding back never makes
        anyone wait for ever, so the plan's argument that nobody does still holds. A release that ends at its goal
        may stop there. Why it took something back: ``"stop"`` (it would stop in a walk) or ``"gap"`` (it would meet
        someone); empty if it did not."""
        agent = self._agents[k]
        if (agent.released, agent.limit) == before or not len(self._walks):
            return ""
        xy = self.where.get(self._names[k])
        if xy is None:
            return ""
        at_goal = agent.released >= len(agent.moves) and agent.limit == 0.0
        released = agent.released
        vertices = agent.targets[agent.done:released]
        way = [xy] + vertices + ([self._limit_point(agent)] if agent.limit > 0.0 else [])
        here, there = self._depth(k, [xy, way[-1]])
        stops_in_walk = not at_goal and there > 0.0
        if here > 0.0:
            # In a walk already, it leaves as it can; it is only kept from going deeper in to stop there.
            if not stops_in_walk or there <= here + WALK_CELL:
                return ""
            met = math.inf
        else:
            met = self._meets(k, way)
        if not stops_in_walk and met == math.inf:
            self._gap_since.pop(k, None)
            return ""
        # Someone coming: a gap comes. Stopping in a walk: held for those it needs, unless they wait for it; then
        # it may stop in the walk, but not where someone walking would meet it (they pass: no cycle in that).
        needs = self._needs(k) if stops_in_walk else frozenset()
        cycle = bool(needs) and self._holds_up(k, needs)
        if cycle:
            if met == math.inf:
                return ""
            stops_in_walk, needs = False, frozenset()
        self._note_hold(k, needs)
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(np.asarray(way, float), axis=0).T))])
        rs = list(range(max(before[0], agent.done) + 1, released + 1))
        ends = [agent.targets[r - 1] for r in rs]
        outside = ~self._in_walk(k, ends) if ends else np.zeros(0, bool)
        keep = [r for r, out in zip(rs, outside) if (out or cycle) and along[r - agent.done] < met]
        if keep:
            agent.released, agent.limit = keep[-1], 0.0
        else:
            agent.released, agent.limit = before
        if not stops_in_walk:
            self._gap_since.setdefault(k, self.t)
        return "stop" if stops_in_walk else "gap"

    def _follow(self, name: str, reference: Trajectory) -> Release:
        """A timed plan's release: the rest of ``name``'s reference (from the knot before now), or ``done``
        once its time is up and it stands at its end, at its goal."""
        end = (float(reference.x[-1]), float(reference.y[-1]))
        at, goal = self.where.get(name), self.tasks[name].goal
        if self.t >= reference.t[-1] and at is not None and math.dist(at, end) <= TIMED_DONE and (
                goal is None or math.dist(end, goal) <= self.reach):
            self._waits.pop(name, None)
            return Release("done", self.plan_id, 0)
        k = max(int(np.searchsorted(reference.t, self.t, side="right")) - 1, 0)
        rows = np.stack([reference.t, reference.x, reference.y, reference.theta, reference.v, reference.omega],
                        axis=-1)[k:]
        return Release("go", self.plan_id, 0, points=(end,), trajectory=tuple(map(tuple, rows.tolist())))

    def _wait(self, name: str, on: tuple[str, ...], reason: str) -> Release:
        known = self._waits.get(name)
        if known is None or known.on != on:
            self._waits[name] = _Wait(self.t, on)
        return Release("wait", self.plan_id, reason=reason, waiting_for=on)

    def waits(self) -> list[dict]:
        """Who is held back, by whom, since when (simulated time), longest first."""
        rows = [{"robot": name, "waiting_for": list(w.on), "since": round(w.since, 3)}
                for name, w in self._waits.items()]
        return sorted(rows, key=lambda r: (r["since"], r["robot"]))

    def cycle(self) -> list[str]:
        """A cycle in the wait-for graph, if any (robots each waiting for the next): a deadlock. Robots standing
        at a limit are left out: they follow the one ahead, and in a train (a rotation the plan keeps loose
        enough, :func:`coordination.conflicts.tight_rotation`) the one furthest behind can always go on."""
        following = {self._names[k] for k, a in enumerate(self._agents) if a.limit > 0.0}
        graph = {name: set(w.on) for name, w in self._waits.items() if name not in following}
        for start in sorted(graph):
            path, seen = [start], {start}
            while True:
                nxt = sorted(graph.get(path[-1], ()))
                nxt = [n for n in nxt if n in graph]
                if not nxt:
                    break
                if nxt[0] in seen:
                    return path[path.index(nxt[0]):]
                path.append(nxt[0])
                seen.add(nxt[0])
        return []
