"""The Supervisor's coordinator, executed by simulated robots that drive their released vertices on
straight legs at 1 m/s: goals reached, the separation kept, waits explained and never circular, a
stopped robot waited for, a robot that left and an obstacle learned re-solved around, every run alike."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from control.geometry import point_segment_distance
from coordination.coordinator import STEP_EXTRA, Coordinator, Person, Release, Task, _Agent

DT = 0.05
SPEED = 1.0
BOUNDS = (0.0, 0.0, 10.0, 10.0)
WALLS = np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0]], float)
#: Four robots swapping places pairwise: a <-> b across, c <-> d up and down, all through the centre.
SWAPS = {"a": ((2.0, 5.0), (8.0, 5.0)), "b": ((8.0, 5.0), (2.0, 5.0)),
         "c": ((5.0, 2.0), (5.0, 8.0)), "d": ((5.0, 8.0), (5.0, 2.0))}


def coordinator(lacam_grid_plan: bool = False) -> Coordinator:
    """``lacam_grid_plan``: LaCAM's plan on the grid itself (neither prioritised nor straightened), for the tests
    that read its timeline off (who waits where). Releases are the roadmap plan's moves, people or not (timed
    paths are tested on their own)."""
    c = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS, clearance=0.05, spacing=0.85,  # the layout the tests read off
                    smooth=not lacam_grid_plan, prioritised=not lacam_grid_plan, timed="never")
    for name, (start, goal) in SWAPS.items():
        c.add(Task(name, *start, goal))
    solved = c.plan()
    assert solved.solved and solved.plan == 1, solved
    return c


class Fleet:
    """Robots that drive their released points in straight lines at 1 m/s and ask for more once they have
    none left (or are within ``reach`` of the last, where the coordinator counts it done); a new plan
    replaces what is left, as :meth:`robot.route.RouteDriver.start` does. Every tick checks what must hold
    throughout: no point given twice, the waits explained and never circular."""

    def __init__(self, c: Coordinator, ask_order=sorted, people=None):
        """``ask_order``: the order the robots that ask at a step ask in; ``people``: t -> the moving obstacles
        then (``Coordinator.observe``)."""
        self.c = c
        self.ask_order, self.people = ask_order, people
        self.pos = {n: (t.x, t.y) for n, t in c.tasks.items()}
        self.queue: dict[str, list[tuple[float, float]]] = {n: [] for n in self.pos}
        self.given = dict.fromkeys(self.pos, 0)  # points received in the robot's current plan
        self.plan_of = dict.fromkeys(self.pos, 0)
        self.last: dict[str, Release] = {}
        self.releases: list[tuple[float, str, Release]] = []
        self.waits: list[tuple[float, list[dict]]] = []
        self.frozen: set[str] = set()
        self.gone: set[str] = set()
        self.t = 0.0
        self.ticks = 0
        self.min_gap = math.inf
        self.settled_at_solve: list[bool] = []  # per re-solve: were all released moves done?
        self.legs: dict[int, list[tuple[tuple[float, float], tuple[float, float]]]] = {}  # plan -> released legs
        self.cap: dict[str, tuple[float, float] | None] = dict.fromkeys(self.pos)  # a release's limit on the last leg
        self.min_gap_following = math.inf  # the least gap while someone stood at or drove to a limit

    def tick(self) -> None:
        self.ticks += 1
        self.t = self.ticks * DT
        for name, queue in self.queue.items():
            if name in self.frozen or name in self.gone:
                continue
            budget = SPEED * DT
            while queue and budget > 0:
                capped = len(queue) == 1 and self.cap[name] is not None
                (x, y), (tx, ty) = self.pos[name], self.cap[name] if capped else queue[0]
                d = math.hypot(tx - x, ty - y)
                if d <= budget:
                    self.pos[name] = (tx, ty)
                    if capped:  # held short of its vertex: it stands at the limit
                        break
                    queue.pop(0)
                    budget -= d
                else:
                    self.pos[name] = (x + (tx - x) * budget / d, y + (ty - y) * budget / d)
                    budget = 0.0
        for a, b in itertools.combinations(sorted(self.pos), 2):
            self.min_gap = min(self.min_gap, math.dist(self.pos[a], self.pos[b]))
            if self.cap[a] is not None or self.cap[b] is not None:
                self.min_gap_following = min(self.min_gap_following, math.dist(self.pos[a], self.pos[b]))
        self.c.observe(self.t, dict(self.pos), None if self.people is None else self.people(self.t))
        solves = len(self.c.solves)
        for name in self.ask_order(self.pos):
            queue = self.queue[name]
            # It asks once it has nothing left to drive, or (as a robot on its last leg) once within
            # reach of its last point, where the coordinator counts that move done, or held at a limit.
            at_cap = len(queue) == 1 and self.cap[name] is not None and math.dist(self.pos[name], self.cap[name]) < 1e-9
            last_leg_done = len(queue) == 1 and math.dist(self.pos[name], queue[0]) <= self.c.reach
            if name in self.gone or (queue and not last_leg_done and not at_cap):
                continue
            settled = all(not q or (len(q) == 1 and math.dist(self.pos[n], q[0]) <= self.c.reach)
                          or (len(q) == 1 and self.cap[n] is not None and math.dist(self.pos[n], self.cap[n]) < 1e-9)
                          for n, q in self.queue.items() if n not in self.gone)
            r = self.c.release(name)
            if len(self.c.solves) > solves:
                self.settled_at_solve.append(settled)
                solves = len(self.c.solves)
            self.releases.append((self.t, name, r))
            self.last[name] = r
            if r.plan != self.plan_of[name] or r.stop:  # a new plan, or taken back: from where it stands
                self.plan_of[name], self.given[name] = r.plan, 0 if r.plan != self.plan_of[name] else r.first
                queue.clear()
                self.cap[name] = None
            if r.status == "go" or r.points:
                assert r.points, (self.t, name, r)
                assert r.first == self.given[name], f"{self.t}: {name} given moves {r.first}.. again: {r}"
                if self.cap[name] is not None:  # the vertex it was held short of comes again
                    queue.pop()
                legs = self.legs.setdefault(r.plan, [])
                for k, p in enumerate(r.points):
                    last = queue[-1] if queue else self.pos[name]
                    partial = r.limit is not None and k == len(r.points) - 1
                    if partial:
                        assert point_segment_distance(r.limit, last, p) < 1e-9, (self.t, name, r)
                    legs.append((last, r.limit if partial else p))
                    queue.append(p)
                self.given[name] += len(r.points) - (r.limit is not None)
                self.cap[name] = r.limit
            if r.status == "wait":
                row = {w["robot"]: w for w in self.c.waits()}[name]
                assert row["waiting_for"] == list(r.waiting_for), (self.t, name, r, row)
        rows = self.c.waits()
        waiting = {n for n, r in self.last.items() if r.status == "wait"}
        assert {w["robot"] for w in rows} <= waiting, (self.t, rows, waiting)
        if rows:
            self.waits.append((self.t, rows))
        assert self.c.cycle() == [], (self.t, rows)

    def run(self, seconds: float) -> None:
        for _ in range(round(seconds / DT)):
            self.tick()
            if self.finished():
                return

    def finished(self) -> bool:
        return all(n in self.last and self.last[n].status == "done" and not self.queue[n]
                   for n in self.pos if n not in self.gone)

    def assert_at_goals(self) -> None:
        assert self.finished(), {n: self.last.get(n) for n in self.pos}
        for name in set(self.pos) - self.gone:
            assert math.dist(self.pos[name], SWAPS[name][1]) < 1e-9, (name, self.pos[name])

    def waited_on(self, name: str, t0: float = -math.inf, t1: float = math.inf) -> set[str]:
        """Who waited for ``name`` between ``t0`` and ``t1``."""
        return {w["robot"] for t, rows in self.waits if t0 <= t <= t1 for w in rows if name in w["waiting_for"]}


def test_four_robots_swap_places():
    fleet = Fleet(coordinator())
    fleet.run(60.0)
    fleet.assert_at_goals()
    assert fleet.min_gap >= fleet.c.separation - 0.02, fleet.min_gap
    assert fleet.waits, "nobody ever waited: the swap does not exercise the dependencies"
    assert all(w["waiting_for"] for _, rows in fleet.waits for w in rows)
    assert len(fleet.c.solves) == 1 and fleet.c.plan_id == 1
    assert fleet.c.waits() == []


def test_a_stopped_robot_is_waited_for_and_the_others_resume():
    baseline = Fleet(coordinator())
    baseline.run(60.0)
    fleet = Fleet(coordinator())
    fleet.run(1.0)
    fleet.frozen.add("d")
    frozen_at = fleet.t
    fleet.run(5.0)
    assert not fleet.finished()
    blocked = fleet.waited_on("d", frozen_at, fleet.t)
    assert blocked, "nobody waited for the stopped robot"
    assert all("d" in w["waiting_for"] for w in fleet.c.waits() if w["robot"] in blocked)
    resumed_at = fleet.t
    fleet.frozen.clear()
    fleet.run(60.0)
    fleet.assert_at_goals()
    assert fleet.min_gap >= fleet.c.separation - 0.02, fleet.min_gap
    for name in blocked:
        assert any(t > resumed_at and n == name and r.status == "go" for t, n, r in fleet.releases), name
    assert fleet.t > baseline.t + 4.0, "the stop did not delay the run"


def legs_clear_of(legs, xy) -> float:
    return min(float(point_segment_distance(xy, a, b)) for a, b in legs)


def test_a_robot_that_left_is_an_obstacle_to_the_re_solved_plan():
    fleet = Fleet(coordinator(lacam_grid_plan=True))
    # b stands waiting at an inner vertex after about 3.5 s (see the swap's plan): it leaves there.
    while not (fleet.t > 3.0 and not fleet.queue["b"] and fleet.last["b"].status == "wait"):
        fleet.tick()
        assert fleet.t < 20.0
    stays = fleet.pos["b"]
    assert math.dist(stays, SWAPS["b"][0]) > 1.0 and math.dist(stays, SWAPS["b"][1]) > 1.0
    busy = {n for n, q in fleet.queue.items() if q}
    assert busy, "everyone stands already: nothing to wait for before the re-solve"
    fleet.c.leave("b")
    fleet.gone.add("b")
    left_at = fleet.t
    fleet.run(60.0)
    assert len(fleet.c.solves) == 2 and fleet.c.plan_id == 2
    assert fleet.settled_at_solve == [True], "re-solved while released moves were still driven"
    assert fleet.c.solves[1].solved and fleet.c.solves[1].robots == 3
    resolved_at = fleet.c.solves[1].t
    assert resolved_at > left_at
    assert any(left_at < t <= resolved_at and r.status == "wait" and r.reason.startswith("re-solving")
               for t, _, r in fleet.releases)
    assert {r.plan for t, _, r in fleet.releases if t > resolved_at} == {2}
    assert all(r.status != "go" or r.plan == 1 for t, _, r in fleet.releases if left_at < t < resolved_at)
    fleet.assert_at_goals()
    assert legs_clear_of(fleet.legs[2], stays) >= fleet.c.separation - 1e-6
    assert fleet.min_gap >= fleet.c.separation - 0.02, fleet.min_gap


def test_a_learned_obstacle_is_re_solved_around():
    fleet = Fleet(coordinator())
    obstacle = (6.7, 5.1, 0.3)  # on a's way east, after b has passed it going west
    fleet.run(2.5)
    assert all(math.dist(p, obstacle[:2]) > 1.0 for p in fleet.pos.values())
    a = fleet.c._agents[fleet.c._names.index("a")]
    ahead = list(zip([fleet.pos["a"], *a.targets[a.done:-1]], a.targets[a.done:]))
    assert legs_clear_of(ahead, obstacle[:2]) < obstacle[2], "the first plan did not pass through it"
    assert fleet.c.learn("ob-1", *obstacle) is True
    assert fleet.c.learn("ob-1", *obstacle) is False
    fleet.run(60.0)
    assert len(fleet.c.solves) == 2 and fleet.c.plan_id == 2 and fleet.c.solves[1].solved
    assert fleet.settled_at_solve == [True]
    fleet.assert_at_goals()
    radius = max(t.radius for t in fleet.c.tasks.values())
    assert legs_clear_of(fleet.legs[2], obstacle[:2]) >= obstacle[2] + radius - 1e-6
    assert fleet.min_gap >= fleet.c.separation - 0.02, fleet.min_gap


def test_a_robot_standing_short_of_its_moves_is_told_to_stand_and_the_re_solve_does_not_wait():
    """A re-solve is due while a robot is held with moves left to drive (the guard, someone walking past):
    once it has stood still for a second and asks, what it has not driven is taken back, and the plan is
    solved from where everyone stands without waiting ``settle`` for it."""
    fleet = Fleet(coordinator())
    fleet.run(1.0)
    d = fleet.c._agents[fleet.c._names.index("d")]
    assert d.released > d.done and fleet.queue["d"], "d has nothing left to drive: the test proves nothing"
    fleet.frozen.add("d")
    fleet.c.learn("ob-1", 9.5, 9.5, 0.1)  # off every route: only the re-solve matters
    due = fleet.t
    fleet.run(0.5)
    moving = fleet.c.release("d")
    assert not moving.stop and fleet.c.plan_id == 1, "told to stand before it stood still for a second"
    while fleet.t < due + 1.5:
        fleet.tick()
    r = fleet.c.release("d")
    assert r.stop and r.status == "wait" and not r.points and r.reason.startswith("re-solving"), r
    assert (d.released, d.limit) == (d.done, 0.0)
    fleet.queue["d"].clear()
    fleet.cap["d"] = None
    fleet.frozen.clear()
    fleet.run(60.0)
    assert fleet.c.plan_id == 2 and fleet.c.solves[1].t < due + fleet.c.settle / 2, fleet.c.solves
    fleet.assert_at_goals()
    assert fleet.min_gap >= fleet.c.separation - 0.02, fleet.min_gap


def scripted_run() -> Fleet:
    """A stop, a robot leaving and an obstacle learned: every kind of call."""
    fleet = Fleet(coordinator())
    fleet.run(1.0)
    fleet.frozen.add("d")
    fleet.run(2.0)
    fleet.frozen.clear()
    fleet.c.learn("ob-1", 6.7, 5.1, 0.3)
    fleet.run(4.0)
    return fleet


def test_the_same_calls_give_the_same_releases():
    one, two = scripted_run(), scripted_run()
    assert one.releases == two.releases
    assert one.waits == two.waits
    assert [(s.plan, s.t, s.makespan, s.vertices) for s in one.c.solves] == \
        [(s.plan, s.t, s.makespan, s.vertices) for s in two.c.solves]
    assert len(one.c.solves) == 2, "the scripted run did not re-solve"


@pytest.mark.parametrize("name", ["a", "c"])
def test_leaving_before_anything_is_released_re_solves_at_once(name):
    c = coordinator()
    c.leave(name)
    r = c.release(sorted(set(SWAPS) - {name})[0])
    assert len(c.solves) == 2 and c.plan_id == 2 and r.plan == 2
    assert name not in c._names


def test_a_robot_stopped_just_short_of_its_vertex_is_not_passed_too_close():
    # A move counts done within `reach` (0.05 m) of its vertex: a robot stopped there costs at most that much
    # of the plan's separation, which keeps the safety radius plus a margin larger than it.
    fleet = Fleet(coordinator(lacam_grid_plan=True))
    # b stops short of its 4th point, within reach (counted done there), for 5 s, then goes on.
    while not (fleet.given["b"] - len(fleet.queue["b"]) == 3 and fleet.queue["b"]
               and 1e-6 < math.dist(fleet.pos["b"], fleet.queue["b"][0]) <= fleet.c.reach):
        fleet.tick()
        assert fleet.t < 20.0
    fleet.frozen.add("b")
    fleet.run(5.0)
    fleet.frozen.clear()
    fleet.run(60.0)
    fleet.assert_at_goals()
    assert fleet.min_gap >= fleet.c.separation - fleet.c.reach - 0.02, fleet.min_gap


def test_a_robot_that_left_is_not_reported_waiting():
    fleet = Fleet(coordinator(lacam_grid_plan=True))
    while not (fleet.t > 3.0 and not fleet.queue["b"] and fleet.last["b"].status == "wait"):
        fleet.tick()
        assert fleet.t < 20.0
    assert "b" in {w["robot"] for w in fleet.c.waits()}
    fleet.c.leave("b")
    fleet.gone.add("b")
    fleet.tick()
    assert fleet.c.plan_id == 1, "already re-solved: the stale entry would have been cleared"
    assert "b" not in {w["robot"] for w in fleet.c.waits()}, fleet.c.waits()


def test_a_follower_keeps_the_separation_behind_a_robot_still_on_its_move():
    """Three robots in a row, each going where the one ahead stands: the followers are released limits
    on their moves (they need not wait for the leader's whole move) and never come closer than D."""
    c = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS, clearance=0.05, spacing=0.85)
    row = {"a": ((4.0, 5.0), (7.0, 5.0)), "b": ((3.0, 5.0), (4.0, 5.0)), "c": ((2.0, 5.0), (3.0, 5.0))}
    for name, (start, goal) in row.items():
        c.add(Task(name, *start, goal))
    assert c.plan().solved
    fleet = Fleet(c)
    fleet.run(30.0)
    assert fleet.finished()
    for name, (_, goal) in row.items():
        assert math.dist(fleet.pos[name], goal) < 1e-9, (name, fleet.pos[name])
    limited = {name for _, name, r in fleet.releases if r.limit is not None}
    assert limited, "nobody followed: every move waited for the whole move ahead"
    assert fleet.min_gap_following >= c.separation - 1e-6, fleet.min_gap_following
    assert fleet.min_gap >= c.separation - 1e-6, fleet.min_gap


def test_a_robot_standing_closer_to_an_obstacle_than_the_clearance_is_still_planned_for():
    """It avoided an obstacle and stopped 0.23 m from it (radius 0.2 + the clearance 0.05 would need 0.25)."""
    c = coordinator()
    x, y = SWAPS["a"][0]
    assert c.learn("rock", x, y + 0.23 + 0.3, 0.3)  # its centre 0.23 m from the rock's edge
    c.observe(0.1, {n: (t.x, t.y) for n, t in c.tasks.items()})
    c.release("a")
    assert len(c.solves) == 2 and c.solves[-1].solved, c.solves[-1]
    fleet = Fleet(c)
    fleet.run(80.0)
    fleet.assert_at_goals()


def test_a_ring_of_robots_each_taking_the_next_place_moves_as_one_train():
    """Eight robots in a ring, each going to the next one's place: one straight step for all, a cycle of
    follows. Each is released up to the separation behind what the one ahead has left, so they all set off
    at once and arrive together, never closer than the separation."""
    ang = 2 * np.pi * np.arange(8) / 8
    places = [(5.0 + 2.5 * math.cos(a), 5.0 + 2.5 * math.sin(a)) for a in ang]
    c = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS)
    for k, p in enumerate(places):
        c.add(Task(f"r{k}", *p, places[(k + 1) % 8]))
    solved = c.plan()
    assert solved.solved and solved.planner == "straight" and solved.makespan == 1, solved
    fleet = Fleet(c)
    fleet.run(30.0)
    assert fleet.finished()
    for k in range(8):
        assert math.dist(fleet.pos[f"r{k}"], places[(k + 1) % 8]) < 1e-9
    chord = math.dist(places[0], places[1])
    assert fleet.t < 1.5 * chord / SPEED, fleet.t  # together: one by one would take 8 chords
    assert fleet.min_gap >= c.separation - 0.02, fleet.min_gap
    assert fleet.min_gap_following >= c.separation - 0.02


def one_robot_on(origin, targets) -> Coordinator:
    """A coordinator whose only robot ``r`` has been released every move of the route ``origin -> targets``."""
    c = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS)
    n = len(targets)
    c._set(["r"], [_Agent(origin=origin, moves=list(range(1, n + 1)), targets=list(targets),
                          requirements=[{} for _ in targets], released=n)])
    return c


def done_along(c: Coordinator, track) -> list[int]:
    out = []
    for k, xy in enumerate(track):
        c.observe(DT * (k + 1), {"r": xy})
        out.append(c._agents[0].done)
    return out


def test_a_robot_that_rejoins_its_route_beside_a_vertex_is_credited_with_it():
    """It gave way beside its route and comes back onto it past an in-line vertex it missed by 0.17 m:
    that move is done once it drives on the next leg (the robots waiting for it are not held for ever)."""
    c = one_robot_on((0.0, 0.0), [(1.0, 0.0), (2.0, 0.0), (3.0, 0.0)])
    assert done_along(c, [(0.3, 0.0), (0.6, 0.3), (1.0, 0.2), (1.2, 0.17), (1.5, 0.05)]) == [0, 0, 0, 0, 1]
    assert done_along(c, [(2.0, 0.0), (3.0, 0.02)]) == [2, 3]


def test_a_robot_standing_at_the_vertex_after_next_is_credited_with_both():
    c = one_robot_on((0.0, 0.0), [(1.0, 0.0), (1.0, 1.0), (2.0, 1.0)])
    assert done_along(c, [(0.5, 0.4), (0.98, 1.01)]) == [0, 2]


def test_a_route_that_comes_back_is_not_credited_before_it_turns():
    """Out and back (a robot dodging into a bay): on the way out it is on the way back's line, and its next
    vertex but one is where it is now; neither counts."""
    c = one_robot_on((0.0, 0.0), [(1.0, 0.0), (0.0, 0.0), (-1.0, 0.0)])
    assert done_along(c, [(0.0, 0.0), (0.3, 0.0), (0.7, 0.05), (1.0, 0.0), (0.5, 0.0), (0.0, 0.01)]) == \
        [0, 0, 0, 1, 1, 2]


def test_a_route_that_comes_back_over_its_leg_is_not_credited_on_the_way_out():
    """Up from (4.51, 6.41) to (4.51, 7.36), then back down to (4.51, 6.81), on the way up: driving through
    (4.51, 6.81) on the way up is not standing there after the turn. Counted so, the robots that waited for
    it went on while it was short of (4.51, 7.36), and a swap of 32 robots deadlocked there."""
    c = one_robot_on((4.51, 6.41), [(4.51, 7.36), (4.51, 6.81), (5.46, 6.81)])
    assert done_along(c, [(4.51, 6.6), (4.52, 6.81), (4.53, 7.09), (4.51, 7.35), (4.51, 7.0), (4.51, 6.82)]) == \
        [0, 0, 0, 1, 1, 2]


def across_a_walk(waiting_for_it: bool = False, goal_in_walk: bool = False, o_waits_for_it: bool = False
                  ) -> Coordinator:
    """``r`` drives east along y = 5 through (1, 5) ... (5, 5); a person walks up and down x = 2.5, so that
    (2, 5) and (3, 5) are in the walk (within 0.2 + 0.3 + 0.35 m of it). ``o`` crosses ``r``'s way at x = 4
    first: ``r``'s move to (4, 5) waits for it. ``waiting_for_it``: ``p``'s move waits for ``r`` to have gone
    past (2, 5). ``goal_in_walk``: ``r`` ends at (3, 5). ``o_waits_for_it``: ``o`` crosses at step 3, once
    ``r`` has gone past (2, 5)."""
    targets = [(1.0, 5.0), (2.0, 5.0), (3.0, 5.0)] + ([] if goal_in_walk else [(4.0, 5.0), (5.0, 5.0)])
    o_step = 3 if o_waits_for_it else 1
    agents = [_Agent(origin=(0.0, 5.0), moves=list(range(1, len(targets) + 1)), targets=targets,
                     requirements=[{}, {}, {}, {1: o_step}, {}][:len(targets)]),
              _Agent(origin=(4.0, 7.0), moves=[o_step], targets=[(4.0, 3.0)],
                     requirements=[{0: 2} if o_waits_for_it else {}])]
    names = ["r", "o"]
    if waiting_for_it:
        agents.append(_Agent(origin=(0.0, 2.0), moves=[3], targets=[(0.0, 1.0)], requirements=[{0: 2}]))
        names.append("p")
    c = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS)
    c._set(names, agents)
    where = {n: a.origin for n, a in zip(names, agents)}
    for k in range(41):
        c.observe(0.05 * k, where, {"person-1": Person(2.5, 3.0 + 0.1 * k, 0.3, 0.0, 2.0)})
    return c


def test_a_robot_waits_out_of_a_walk_until_it_can_cross_it_in_one_go():
    c = across_a_walk()
    first = c.release("r")
    assert (first.status, first.points, first.limit) == ("go", ((1.0, 5.0),), None), first
    c.observe(2.1, {"r": (1.0, 5.0)})
    held = c.release("r")
    assert held.status == "wait" and held.held and held.waiting_for == ("o",) and "people" in held.reason, held
    assert [w["robot"] for w in c.waits()] == ["r"]
    assert c.release("o").status == "go"
    c.observe(2.2, {"o": (4.0, 3.0)})
    across = c.release("r")
    assert across.status == "go" and across.points == ((2.0, 5.0), (3.0, 5.0), (4.0, 5.0), (5.0, 5.0)), across


def test_a_robot_someone_waits_for_is_held_out_of_a_walk_all_the_same():
    """``p`` waits for ``r`` to go past (2, 5), and ``r`` for ``o``, who waits for nobody: ``p`` waits a little
    longer, and ``r`` waits out of the walk (in a door's queue, each robot waits for the one ahead)."""
    c = across_a_walk(waiting_for_it=True)
    c.release("r")
    c.observe(2.1, {"r": (1.0, 5.0)})
    held = c.release("r")
    assert held.status == "wait" and held.held and held.waiting_for == ("o",), held


def test_a_robot_is_not_held_out_of_a_walk_when_that_closes_a_cycle_of_waits():
    """``o`` waits for ``r`` to go past (2, 5), and ``r`` needs ``o`` gone to get out of the walk: held back, it
    would wait for ever. It goes as far as it may (to where its way keeps clear of ``o``'s, in the walk)."""
    c = across_a_walk(o_waits_for_it=True)
    c.release("r")
    c.observe(2.1, {"r": (1.0, 5.0)})
    into = c.release("r")
    assert into.status == "go" and into.points[:2] == ((2.0, 5.0), (3.0, 5.0)) and into.limit is not None, into
    assert not into.held


def test_a_robot_let_into_a_walk_to_break_a_cycle_still_waits_for_a_person_coming():
    """As above, but the person walks down the walk towards where ``r`` would enter it: stopping in the walk is
    allowed (the cycle), meeting them there is not. ``r`` waits until they have passed; they pass, so nobody
    waits for ever."""
    c = across_a_walk(o_waits_for_it=True)
    c.observe(2.05, {}, {"person-1": Person(2.5, 6.7, 0.3, 0.0, -0.6)})
    first = c.release("r")
    assert first.status == "go" and first.held and first.points == ((1.0, 5.0),), first
    c.observe(2.1, {"r": (1.0, 5.0)}, {"person-1": Person(2.5, 6.6, 0.3, 0.0, -0.6)})
    held = c.release("r")
    assert held.status == "wait" and held.held, held
    c.observe(5.1, {"r": (1.0, 5.0)}, {"person-1": Person(2.5, 3.8, 0.3, 0.0, -0.6)})
    into = c.release("r")
    assert into.status == "go" and into.points[:2] == ((2.0, 5.0), (3.0, 5.0)) and not into.held, into


def test_a_robot_in_a_walk_is_not_sent_deeper_in_to_stop_there():
    """``r`` stands at the edge of a walk (x = 2.5) and may drive to its middle, (2.5, 5), but no further until
    ``o`` has gone by there: it waits at the edge, then crosses in one go."""
    agents = [_Agent(origin=(1.75, 5.0), moves=[1, 2, 3], targets=[(2.5, 5.0), (3.5, 5.0), (4.5, 5.0)],
                     requirements=[{}, {1: 1}, {}]),
              _Agent(origin=(2.6, 6.5), moves=[1], targets=[(2.6, 3.5)], requirements=[{}])]
    c = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS)
    c._set(["r", "o"], agents)
    for k in range(41):
        c.observe(0.05 * k, {"r": (1.75, 5.0), "o": (2.6, 6.5)},
                  {"person-1": Person(2.5, 3.0 + 0.1 * k, 0.3, 0.0, 2.0)})
    assert c._in_walk(0, [(1.75, 5.0)])[0], "r does not stand in the walk: the test tests nothing"
    held = c.release("r")
    assert held.status == "wait" and held.held and held.waiting_for == ("o",), held
    c.observe(2.1, {"o": (2.6, 3.5)})
    across = c.release("r")
    assert across.status == "go" and across.points == ((2.5, 5.0), (3.5, 5.0), (4.5, 5.0)), across


def test_a_robot_waits_for_a_person_to_come_back_from_the_end_of_their_walk():
    """The person has paced x = 2.5 from y = 3 to 7 and walks north again, away from ``r``'s way (y = 5), 1 m
    short of the end: they will turn there and be back on ``r``'s way in 3 s, while ``r`` crosses. Walking
    straight on they would not; on their first walk north nobody knows they turn, and ``r`` crosses."""
    def at_the_walk(paced: bool) -> Release:
        c = across_a_walk()
        c.release("r")
        assert c.release("o").status == "go"
        if paced:
            for k in range(11):  # back down to y = 6, and turning north again
                c.observe(2.0 + 0.01 * k, {}, {"person-1": Person(2.5, 7.0 - 0.1 * k, 0.3, 0.0, -1.0)})
        else:
            c._trails.clear()  # as if they had only walked north so far: no end seen ahead of them
        c.observe(2.15, {"o": (4.0, 3.0), "r": (1.0, 5.0)}, {"person-1": Person(2.5, 6.0, 0.3, 0.0, 1.0)})
        return c.release("r")

    assert at_the_walk(paced=True).status == "wait"
    across = at_the_walk(paced=False)
    assert across.status == "go" and across.points[-1] == (5.0, 5.0), across


def test_a_goal_in_a_walk_is_released():
    c = across_a_walk(goal_in_walk=True)
    c.release("r")
    c.observe(2.1, {"r": (1.0, 5.0)})
    last = c.release("r")
    assert last.status == "go" and last.points == ((2.0, 5.0), (3.0, 5.0)), last


def test_a_walk_is_known_ahead_of_the_person():
    """Seen once, walking north at 0.6 m/s: where it will be over the next 1.5 s is a walk already."""
    c = across_a_walk()
    fresh = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS)
    fresh._set(["r"], c._agents[:1])
    fresh.observe(0.0, {"r": (0.0, 5.0)}, {"person-1": Person(2.5, 4.0, 0.3, 0.0, 0.6)})
    assert fresh._in_walk(0, [(2.5, 4.0), (2.5, 4.85), (3.2, 4.5)]).tolist() == [True, True, True]
    assert fresh._in_walk(0, [(2.5, 5.9), (2.5, 3.0), (3.5, 4.5)]).tolist() == [False, False, False]


def test_a_robot_crosses_a_walk_only_when_nobody_is_coming():
    """Nothing else holds ``r`` back (``o`` has passed), but the person walks down the walk towards where ``r``
    would cross it 2.5 s from now: ``r`` is released to (1, 5), before the walk, and across once they have
    passed."""
    c = across_a_walk()
    assert c.release("o").status == "go"
    c.observe(2.05, {"o": (4.0, 3.0)}, {"person-1": Person(2.5, 6.2, 0.3, 0.0, -0.6)})
    first = c.release("r")
    assert first.status == "go" and first.points == ((1.0, 5.0),) and first.held, first
    c.observe(3.1, {"r": (1.0, 5.0)}, {"person-1": Person(2.5, 5.6, 0.3, 0.0, -0.6)})
    assert c.release("r").status == "wait"  # 1.5 s to the walk: the person is there then
    c.observe(5.1, {"r": (1.0, 5.0)}, {"person-1": Person(2.5, 3.8, 0.3, 0.0, -0.6)})
    across = c.release("r")
    assert across.status == "go" and across.points == ((2.0, 5.0), (3.0, 5.0), (4.0, 5.0), (5.0, 5.0)), across


def test_a_robot_is_not_released_where_a_person_walks_before_anyone_walked_there():
    """At the start nobody has walked anywhere yet: a person 2 m south of ``r``'s way, walking north at
    0.6 m/s, is at (4.5, 5) in 3.3 s, when ``r`` would get there. Only what lies ahead of the person is known
    (1.5 s of their walk, up to y = 3.9); ``r`` is held short of where they head all the same."""
    agents = [_Agent(origin=(0.0, 5.0), moves=[1, 2, 3, 4], targets=[(2.0, 5.0), (4.0, 5.0), (6.0, 5.0),
                                                                       (8.0, 5.0)], requirements=[{}] * 4)]
    c = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS)
    c._set(["r"], agents)
    c.observe(0.0, {"r": (0.0, 5.0)}, {"person-1": Person(4.5, 3.0, 0.3, 0.0, 0.6)})
    assert not c._in_walk(0, [(4.5, 5.0)])[0], "the way is in a walk already: the test tests nothing"
    first = c.release("r")
    assert first.status == "go" and first.held and first.points == ((2.0, 5.0),), first


def test_a_plan_made_while_people_walk_is_timed_round_them():
    """Two robots cross the room west to east at y = 4 and y = 6 while a person paces x = 5 between y = 1 and
    y = 9 (seen walking it once, up, and just turned back): the plan solved then is the prioritised one
    timed round them (``Coordinator._hazard``), in which no robot's leg comes within reach of where the
    person will be when it drives it."""
    c = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS, smooth=False, timed="never")
    c.add(Task("a", 1.0, 4.0, (9.0, 4.0)))
    c.add(Task("b", 1.0, 6.0, (9.0, 6.0)))
    where = {"a": (1.0, 4.0), "b": (1.0, 6.0)}
    for k in range(81):  # up from y = 1 to 9 at 0.6 m/s, then down to 8.4
        c.observe(k / 6, where, {"person-1": Person(5.0, 1.0 + 0.1 * k, 0.3, 0.0, 0.6)})
    for k in range(1, 7):
        c.observe(80 / 6 + k / 6, where, {"person-1": Person(5.0, 9.0 - 0.1 * k, 0.3, 0.0, -0.6)})
    solved = c.plan()
    assert solved.solved and solved.planner == "prioritised", solved
    terminals = np.array([[1.0, 4.0], [1.0, 6.0], [9.0, 4.0], [9.0, 6.0]])
    roadmap = c._roadmap(np.zeros((0, 3)), 0.2, terminals)[0]
    assert c._hazard(roadmap) is not None
    step = roadmap.spacing / c.speed + STEP_EXTRA  # what the hazard takes a step to last
    for agent in c._agents:
        legs = [agent.origin] + agent.targets
        for (ax, ay), (bx, by), move in zip(legs, legs[1:], agent.moves):
            t = (move - 0.5) * step
            person = 8.4 - 0.6 * t
            gap = min(math.hypot(5.0 - (ax + u * (bx - ax)), person - (ay + u * (by - ay))) for u in (0, 0.5, 1))
            assert gap > 0.5, (agent.origin, move, (ax, ay), (bx, by), gap)


def test_a_person_told_of_as_standing_is_forgotten_once_seen_walking():
    """A robot tells of what it sees standing that its map does not show; a person who gives way stands
    while they wait. Once seen walking, they are a person: no disc of theirs stays in the plans."""
    c = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS)
    c.learn("person-1", 3.0, 3.0, 0.3)
    c.learn("crate", 6.0, 6.0, 0.4)
    c.observe(0.0, {}, {"person-1": Person(3.0, 3.0, 0.3, 0.0, 0.0)})
    assert set(c.learned) == {"person-1", "crate"}
    c.observe(0.1, {}, {"person-1": Person(3.0, 3.06, 0.3, 0.0, 0.6)})
    assert set(c.learned) == {"crate"}


def test_a_robot_is_held_for_a_person_who_turns_back_onto_its_way_later_on():
    """The person paces x = 7 between y = 1 and y = 9 and walks north, away from ``r``'s way (y = 5), 0.4 m
    short of the end: back down, they are at y = 5 in 7.3 s, when ``r``, released to (9.5, 5) at once, would
    cross there, 6 m on. Judged only 4 s ahead, the crossing looked clear; ``r`` is held short of the walk."""
    agents = [_Agent(origin=(0.5, 5.0), moves=list(range(1, 7)),
                     targets=[(2.0, 5.0), (3.5, 5.0), (5.0, 5.0), (6.5, 5.0), (8.0, 5.0), (9.5, 5.0)],
                     requirements=[{}] * 6)]
    c = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS)
    c._set(["r"], agents)
    where, t = {"r": (0.5, 5.0)}, 0.0
    for y0, y1 in ((1.0, 9.0), (9.0, 1.0), (1.0, 8.6)):
        for y in np.arange(y0, y1, 0.1 if y1 > y0 else -0.1):
            t += 1 / 6
            c.observe(t, where, {"person-1": Person(7.0, float(y), 0.3, 0.0, 0.6 if y1 > y0 else -0.6)})
    first = c.release("r")
    assert first.status == "go" and first.held and first.points == ((2.0, 5.0), (3.5, 5.0), (5.0, 5.0)), first


def test_a_robot_held_long_for_a_gap_takes_a_tighter_one():
    """The person has just crossed ``r``'s way, walking north, 0.3 m past it: a robot crossing now would pass
    closer to them than the gap rule keeps (0.85 m). ``r`` waits; held for a gap ``GAP_PATIENCE`` s (two
    people pacing out of phase leave no wider one), it takes one that keeps the driving give-way's margin."""
    from coordination.coordinator import GAP_PATIENCE

    c = across_a_walk()
    assert c.release("r").points == ((1.0, 5.0),)  # held out of the walk until ``o`` has crossed
    c.observe(2.1, {"r": (1.0, 5.0)})
    assert c.release("o").status == "go"
    behind = {"person-1": Person(2.5, 5.3, 0.3, 0.0, 0.6)}
    c.observe(2.2, {"o": (4.0, 3.0)}, behind)
    held = c.release("r")
    assert held.status == "wait" and held.held and "gap" in held.reason, held
    c.observe(2.2 + GAP_PATIENCE - 0.1, {}, behind)
    assert c.release("r").status == "wait"
    c.observe(2.2 + GAP_PATIENCE + 0.1, {}, behind)
    across = c.release("r")
    assert across.status == "go" and across.points[-1] == (5.0, 5.0), across


def test_a_robot_that_must_turn_first_gets_there_later():
    """The same way across a walk, from the same place: a robot that faces away from it turns in place first
    (at ``turn_rate``), and a person walking up to the crossing meets it then."""
    c = across_a_walk()
    assert c.release("o").status == "go"
    c.observe(2.05, {"o": (4.0, 3.0)}, {})
    c.release("r")
    c.observe(2.1, {"r": (1.0, 5.0)}, {})
    way = [(1.0, 5.0), (2.0, 5.0), (3.0, 5.0), (4.0, 5.0)]
    c._people = {"person-1": Person(2.5, 2.4, 0.3, 0.0, 0.6)}  # at (2.5, 5) in 4.3 s
    assert c._meets(0, way) == math.inf  # facing east, along its last move: it has crossed by then
    c._agents[0].origin = (2.0, 5.0)  # as if its last move had been west, from (2, 5) to (1, 5)
    assert c._meets(0, way) < math.inf


def test_with_people_the_answers_do_not_depend_on_who_asks_first():
    """Robots asking at the same step may reach the Supervisor in any order: the same releases, in every
    order, while a person paces across the swap (its walk learned, robots held out of it)."""
    def person(t: float) -> dict[str, Person]:
        phase = (0.6 * t) % 12.0  # to and fro along x = 3.5, y from 1 to 7, at 0.6 m/s
        y, vy = (1.0 + phase, 0.6) if phase < 6.0 else (13.0 - phase, -0.6)
        return {"person-1": Person(3.5, y, 0.3, 0.0, vy)}

    runs = []
    for order in (sorted, lambda names: sorted(names, reverse=True)):
        c = coordinator()
        for k in range(400):  # it has walked there for 20 s before the robots set off
            c.observe(k * DT - 20.0, {}, person(k * DT - 20.0))
        fleet = Fleet(c, ask_order=order, people=person)
        fleet.run(90.0)
        runs.append(fleet)
    a, b = ([(t, n, r) for t, n, r in f.releases] for f in runs)
    assert sorted(a, key=lambda e: (e[0], e[1])) == sorted(b, key=lambda e: (e[0], e[1]))
    assert any(r.held for _, _, r in runs[0].releases), "nobody was held out of the walk: the test tests nothing"
    runs[0].assert_at_goals()


def _timed_run(c: Coordinator, robots: dict, walker, *, held: tuple[str, float, float] | None = None,
               until: float = 60.0):
    """Robots that are exactly where their timed releases say (asked every 0.5 s, as a following robot does),
    one of them ``held`` still from ``t0`` to ``t1``; the person at ``walker(t)``. Returns the closest each came to
    the person and to each other, and when each was done."""
    where = {n: start for n, (start, _) in robots.items()}
    for n, (start, goal) in sorted(robots.items()):
        c.add(Task(n, *start, goal))
    references: dict[str, Release] = {}
    done: dict[str, float] = {}
    person_gap, robot_gap = math.inf, math.inf
    for k in range(1, int(until / 0.1) + 1):
        t = round(k * 0.1, 6)
        px, py, vx, vy = walker(t)
        c.observe(t, dict(where), {"person-1": Person(px, py, 0.3, vx, vy)},
                  {n: 0.0 for n in where} if k == 1 else None)
        if k == 1:
            c.plan()
        for n in sorted(robots):
            if n not in done and (n not in references or k % 5 == 0):
                answer = c.release(n)
                if answer.status == "done":
                    done[n] = t
                    continue
                assert answer.status == "go" and answer.trajectory, (t, n, answer)
                references[n] = answer
        for n, answer in references.items():
            if n in done or (held and n == held[0] and held[1] <= t < held[2]):
                continue
            knots = np.array(answer.trajectory)
            where[n] = (float(np.interp(t, knots[:, 0], knots[:, 1])), float(np.interp(t, knots[:, 0], knots[:, 2])))
        xy = np.array(list(where.values()))
        person_gap = min(person_gap, float(np.hypot(*(xy - (px, py)).T).min()))
        gaps = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
        robot_gap = min(robot_gap, float(gaps[np.triu_indices(len(xy), 1)].min()))
        if len(done) == len(robots):
            break
    return person_gap, robot_gap, done


def _pacer(t: float):
    """Someone pacing x = 5 between y = 2 and y = 8 at 0.6 m/s, up first: (x, y, vx, vy)."""
    s = (0.6 * t) % 12.0
    return (5.0, 2.0 + s, 0.0, 0.6) if s <= 6.0 else (5.0, 14.0 - s, 0.0, -0.6)


CROSSERS = {"a": ((1.0, 4.0), (9.0, 4.0)), "b": ((1.0, 6.0), (9.0, 6.0)), "c": ((9.0, 5.0), (1.0, 5.0))}


def test_once_someone_walks_releases_are_timed_paths_that_keep_clear_of_them_and_of_each_other():
    """Three robots cross a room a person paces across: each release is a timed path (its knots), every robot
    is done at its goal, never within reach of the person nor closer than the separation to another."""
    c = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS)
    person_gap, robot_gap, done = _timed_run(c, CROSSERS, _pacer)
    assert set(done) == set(CROSSERS), done
    assert all(s.planner == "timed" for s in c.solves if s.solved), c.solves
    assert person_gap >= 0.2 + 0.3 + c.walk_margin - 0.05  # the reach, less a tick's walk between checks
    assert robot_gap >= c.separation - 1e-6


def test_a_robot_held_back_is_timed_again_from_where_it_stands():
    """Held still 3 s early on (the guard, a give-way), robot a is soon TIMED_LATE off its reference: the plan is
    timed again (from where everyone is) and everyone still gets there, clear of the person and of each other."""
    c = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS)
    person_gap, robot_gap, done = _timed_run(c, CROSSERS, _pacer, held=("a", 1.0, 4.0))
    assert set(done) == set(CROSSERS), done
    assert any("a is" in s.why and "off its timed path" in s.why for s in c.solves), [s.why for s in c.solves]
    assert person_gap >= 0.2 + 0.3 + c.walk_margin - 0.05 and robot_gap >= c.separation - 1e-6


def test_never_timed_releases_are_moves_even_where_people_walk():
    c = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS, timed="never")
    for n, (start, goal) in CROSSERS.items():
        c.add(Task(n, *start, goal))
    for k in range(1, 4):
        c.observe(k * 0.1, {n: s for n, (s, _) in CROSSERS.items()}, {"person-1": Person(*_pacer(k * 0.1)[:2], 0.3,
                                                                                          0.0, 0.6)})
    c.plan()
    assert all(not c.release(n).trajectory for n in CROSSERS) and c.solves[-1].planner != "timed"


def test_a_robot_off_its_timed_path_is_repaired_round_the_others_kept_paths():
    """Robot a is pushed 0.5 m off its reference: the next solve times a again from where it stands and keeps b's
    and c's paths as they were (they need not change for it); and that is all it solves: the joint plan on the
    roadmap, a fallback for when no timed plan is found, is not solved again (its solve has no plan steps)."""
    c = Coordinator(BOUNDS, np.zeros((0, 3)), WALLS)
    where = {n: start for n, (start, _) in CROSSERS.items()}
    for n, (start, goal) in sorted(CROSSERS.items()):
        c.add(Task(n, *start, goal))
    c.observe(0.1, where, {"person-1": Person(*_pacer(0.1))}, {n: 0.0 for n in where})
    c.plan()
    before = {n: c.release(n) for n in sorted(CROSSERS)}
    assert all(r.trajectory for r in before.values()) and c.solves[-1].planner == "timed"
    t = 2.0
    at = {n: (float(np.interp(t, k[:, 0], k[:, 1])), float(np.interp(t, k[:, 0], k[:, 2])))
          for n, k in ((n, np.array(r.trajectory)) for n, r in before.items())}  # each where its path says
    at["a"] = (at["a"][0], at["a"][1] - 0.5)
    c.observe(t, at, {"person-1": Person(*_pacer(t))})
    after = {n: c.release(n) for n in sorted(CROSSERS)}
    solve = c.solves[-1]
    assert "a is 0.5" in solve.why and solve.planner == "timed" and not solve.reason, solve
    assert c.solves[0].makespan > 0 and solve.makespan == 0, c.solves
    assert after["b"].trajectory == before["b"].trajectory[-len(after["b"].trajectory):]
    assert after["c"].trajectory == before["c"].trajectory[-len(after["c"].trajectory):]
    assert after["a"].trajectory[0][0] == pytest.approx(t) and after["a"].trajectory[0][1:3] == pytest.approx(at["a"])


def _walking(m, t: float) -> Person:
    """Person ``m`` of a generated scenario at ``t``: to and fro between its two waypoints."""
    (ax, ay), (bx, by) = m.waypoints[0], m.waypoints[1]
    length = math.hypot(bx - ax, by - ay)
    s = (m.speed * t) % (2 * length)
    f, sign = (s / length, 1.0) if s <= length else (2 - s / length, -1.0)
    return Person(ax + f * (bx - ax), ay + f * (by - ay), m.radius, sign * m.speed * (bx - ax) / length,
                  sign * m.speed * (by - ay) / length)


def test_timed_paths_are_found_through_a_door_that_a_person_walks_through():
    """``generate swap --robots 6 --seed 3 --people 2 --no-give-way``: one person walks through the door, the other
    across its east side. Once both walks are known (6.5 s), every robot standing at its start gets a timed path
    (on the joint plan's 0.85 m grid, no order got robot-4 through), driven below the robots' top speeds."""
    from coordination.coordinator import TIMED_SLACK
    from scenarios.generate import generate

    scenario, _ = generate("swap", 6, 3, people=2, give_way=False)
    b = scenario.bounds
    walls = np.array([(w.x0, w.y0, w.x1, w.y1) for w in scenario.all_walls()], float).reshape(-1, 4)
    c = Coordinator((b.x_min, b.y_min, b.x_max, b.y_max), np.zeros((0, 3)), walls, separation=0.8)
    for r in scenario.robots:
        c.add(Task(r.name, r.start.x, r.start.y, (r.goal.x, r.goal.y)))
    where = {r.name: (r.start.x, r.start.y) for r in scenario.robots}
    for k in range(1, 131):
        c.observe(k * DT, where, {m.id: _walking(m, k * DT) for m in scenario.moving},
                  {r.name: r.start.theta for r in scenario.robots} if k == 1 else None)
    solved = c.plan()
    assert solved.planner == "timed" and not solved.reason, solved
    for r in scenario.robots:
        knots = np.array(c.release(r.name).trajectory)
        assert knots[-1, 1:3] == pytest.approx((r.goal.x, r.goal.y), abs=0.05), r.name
        assert np.abs(knots[:, 4]).max() <= TIMED_SLACK * c.speed + 1e-9
        assert np.abs(knots[:, 5]).max() <= TIMED_SLACK * c.turn_rate + 1e-9


def _corridor_pacer(t: float) -> Person:
    """Someone pacing a dead-end corridor (y 4.4-5.6, x 0-6) between x = 0.5 and x = 5.5 at 0.6 m/s, east first."""
    s = (0.6 * t) % 10.0
    return Person(0.5 + s, 5.0, 0.3, 0.6, 0.0) if s <= 5.0 else Person(10.5 - s, 5.0, 0.3, -0.6, 0.0)


def _in_the_corridor() -> tuple[Coordinator, dict[str, tuple[float, float]]]:
    """Robot a at x = 2.5 in the dead-end corridor of :func:`_corridor_pacer`, going east out of it, and b on
    its own north of it; with where each stands."""
    walls = np.vstack([WALLS, [[0, 4.4, 6, 4.4], [0, 5.6, 6, 5.6]]])
    c = Coordinator(BOUNDS, np.zeros((0, 3)), walls)
    robots = {"a": ((2.5, 5.0), (8.0, 5.0)), "b": ((1.0, 8.0), (9.0, 8.0))}
    for n, (start, goal) in robots.items():
        c.add(Task(n, *start, goal))
    return c, {n: start for n, (start, _) in robots.items()}


def test_a_robot_boxed_in_by_a_person_stands_and_is_timed_again_once_it_can_go():
    """Robot a stands in a dead-end corridor that someone paces, and she comes back at it: no timed path keeps
    clear of her (it could only flee into the dead end). a is told to stand (its give-way meets her), b is timed to
    its goal all the same, and once she has turned at the dead end and walks east behind a, a is timed again and
    drives out ahead of her."""
    c, where = _in_the_corridor()
    for k in range(1, 109):  # both ends of her walk seen; at 10.8 s she is at x = 4.0, walking west at a
        c.observe(k * 0.1, where, {"p": _corridor_pacer(k * 0.1)}, {n: 0.0 for n in where} if k == 1 else None)
    solved = c.plan()
    assert solved.planner == "timed" and "a: no timed path for now, standing" in solved.reason, solved
    a, b = c.release("a"), c.release("b")
    assert a.status == "wait" and a.stop and not a.trajectory, a
    assert b.status == "go" and b.trajectory[-1][1:3] == pytest.approx((9.0, 8.0))
    assert solved.estimate_s == pytest.approx(b.trajectory[-1][0] - solved.t)
    for k in range(109, 176):  # at 17.5 s she is at x = 1.0, walking east behind a
        c.observe(k * 0.1, where, {"p": _corridor_pacer(k * 0.1)})
    a = c.release("a")
    again = c.solves[-1]
    assert again.plan == 2 and "a stood with no timed path" in again.why and not again.reason, again
    assert a.status == "go" and a.trajectory[-1][1:3] == pytest.approx((8.0, 5.0)), a
    knots = np.array(a.trajectory)
    tau = np.arange(knots[0, 0], knots[-1, 0], 0.1)
    x = np.interp(tau, knots[:, 0], knots[:, 1])
    her = np.array([_corridor_pacer(t).x for t in tau])
    assert (np.hypot(x - her, np.interp(tau, knots[:, 0], knots[:, 2]) - 5.0) >= 0.2 + 0.3 + c.walk_margin - 0.05).all()


def test_a_repair_that_would_strand_a_robot_times_everyone_again():
    """Robot a is timed out of the dead-end corridor while she walks east behind it, but it is held where it
    stands until she has turned and walks west at it: round b's kept path there is no way for a, and a repair
    that leaves a robot standing that was not is no repair: everyone is timed again (the joint plan is solved
    too), and only then may a stand."""
    c, where = _in_the_corridor()
    for k in range(1, 176):  # both ends of her walk seen; at 17.5 s she walks east behind a
        c.observe(k * 0.1, where, {"p": _corridor_pacer(k * 0.1)}, {n: 0.0 for n in where} if k == 1 else None)
    c.plan()
    a, b = c.release("a"), c.release("b")
    assert a.status == "go" and b.status == "go", (a, b)
    knots = np.array(b.trajectory)
    for k in range(176, 275):  # a held at its start; at 27.4 s she walks west at it, 1.5 m away
        t = k * 0.1
        at = {"a": (2.5, 5.0), "b": (float(np.interp(t, knots[:, 0], knots[:, 1])),
                                     float(np.interp(t, knots[:, 0], knots[:, 2])))}
        c.observe(t, at, {"p": _corridor_pacer(t)})
    a = c.release("a")
    solve = c.solves[-1]
    assert "a is" in solve.why and "no timed repair: a would stand" in solve.reason, solve
    assert solve.makespan > 0, solve  # everyone timed again, the joint plan with them
    assert a.status == "wait" and a.stop, a
