"""Prioritised planning in space-time (Silver 2005; Erdmann and Lozano-Pérez 1987) with the geometric
conflict rule of :mod:`coordination.conflicts`: a short plan where robots hardly meet.

LaCAM (:mod:`coordination.mapf`) is complete, but its first plan moves every robot one step at a time
under PIBT's priorities, and detours and waits that nobody needed make it a quarter to three quarters
longer than the longest single shortest path. Where the robots' ways hardly cross (a field of random
crossings, a warehouse) planning them one after the other is close to optimal:

* agents in order of decreasing shortest-path length (hops; ties by index);
* each by A* over ``(vertex, step)``, cost = steps, heuristic = hops to its goal (admissible), among the
  moves already planned: a move at step ``t`` must meet the rule with every move planned at ``t``, with
  the agents already at their goals (they stay there), and with the agents not planned yet, which stand
  at their starts (*reserved starts*);
* it may end only where it can stay: at its goal, after the last step at which a planned move would
  conflict with its standing there (*reserved goals*).

With a :class:`Hazard` (people walking, where they will be step by step), a move that would meet one of
them at its step is not taken, nor is a wait where one will pass: the plan goes round a walk, or waits out
of it, while someone walks there, and through it once they have passed. Standing at the goal once there is
left to the robots (they give way).

It is incomplete: a goal on an unplanned agent's start is never free (a rotation, a circle), a lane may be
closed by robots parked in it. An agent that finds no path within ``expansions`` goes to the front of
the order and the whole is planned again, ``restarts`` times at most; then :func:`plan` returns None and
the caller keeps LaCAM's plan. Starts closer than the separation (a re-solve after robots stepped aside)
are left to LaCAM, whose pair thresholds handle them. A plan is returned only if
:func:`coordination.execution.validate` accepts it (no cycle of follows included). Everything is a count,
nothing a clock: the same input gives the same plan on every machine.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from coordination.conflicts import ConflictRule, close_starts
from coordination.execution import validate
from coordination.roadmap import Roadmap

EXPANSIONS = 10_000  #: A* states expanded per agent at most
BUDGET = 20_000  #: A* states expanded in all at most (about 1.5 s on a slow core for 32 robots)
RESTARTS = 3  #: orders tried at most


@dataclass(frozen=True)
class Hazard:
    """Where people will be, by plan step: ``vertex[t, v]`` whether a robot at ``v`` during step ``t`` would
    meet one, ``edge[t, k]`` the same for the edge at CSR position ``k`` (driving it during step ``t``). Steps
    past the table's end are free."""

    vertex: NDArray[np.bool_]
    edge: NDArray[np.bool_]

    @classmethod
    def of(cls, roadmap: Roadmap, people: NDArray[np.float64], reach: NDArray[np.float64]) -> Hazard:
        """From ``people`` ``(T, S, P, 2)``: where each of ``P`` people may be at ``S`` moments of each step
        (NaN: not known), and ``reach`` ``(P,)``: the centre distance [m] closer than which a robot meets
        them. An edge is judged at its ends and its middle."""
        xy = np.asarray(roadmap.xy, float)
        u = np.repeat(np.arange(roadmap.n_vertices), np.diff(roadmap.indptr))
        middle = (xy[u] + xy[roadmap.indices]) / 2.0
        T, S, P, _ = people.shape
        q = people.reshape(T, S * P, 2)
        r = np.tile(np.asarray(reach, float), S)

        def met(points: NDArray[np.float64]) -> NDArray[np.bool_]:
            d = np.hypot(points[None, :, None, 0] - q[:, None, :, 0], points[None, :, None, 1] - q[:, None, :, 1])
            with np.errstate(invalid="ignore"):
                return np.asarray((d < r[None, None, :]).any(axis=2))

        vertex = met(xy)
        edge = vertex[:, u] | vertex[:, roadmap.indices] | met(middle)
        return cls(vertex, edge)

    def blocks(self, roadmap: Roadmap, v: int, w: int, t: int) -> bool:
        """Whether moving ``v -> w`` (``v == w``: waiting) during step ``t`` would meet someone."""
        if t >= len(self.vertex):
            return False
        if v == w:
            return bool(self.vertex[t, v])
        k = int(roadmap.indptr[v]) + int(np.searchsorted(roadmap.neighbours(v), w))
        return bool(self.edge[t, k])


def plan(roadmap: Roadmap, starts: Sequence[int], goals: Sequence[int], *, expansions: int = EXPANSIONS,
         budget: int = BUDGET, restarts: int = RESTARTS, rule: ConflictRule | None = None,
         hazard: Hazard | None = None) -> NDArray[np.int64] | None:
    """Paths ``(N, T+1)`` from ``starts`` to ``goals`` (vertex ids), goals held at the end; None if prioritised
    planning fails (see the module's docstring)."""
    s = [int(v) for v in starts]
    g = [int(v) for v in goals]
    N = len(s)
    if N == 0 or close_starts(roadmap.xy, np.asarray(s), roadmap.separation):
        return None
    rule = rule or ConflictRule(roadmap.xy, roadmap.separation, roadmap.longest_edge)
    hops = _hops(roadmap, g)
    if not all(np.isfinite(hops[a][s[a]]) for a in range(N)):
        return None
    by_length = sorted(range(N), key=lambda a: (-hops[a][s[a]], a))
    left = [budget]  # expansions left, shared by every search
    for reserve in (False, True):
        order: list[int] | None = _ordered(rule, s, g, by_length) if reserve else by_length
        for _ in range(restarts):
            if order is None:
                break
            paths, failed = _plan_in_order(roadmap, rule, s, g, hops, order, expansions, reserve, left, hazard)
            if paths is not None:
                P = _padded(paths)
                if not validate(roadmap, P, g):
                    return P
                break
            if left[0] <= 0:
                return None
            order = [failed] + [a for a in order if a != failed]
            order = _ordered(rule, s, g, order) if reserve else order
    return None


def _ordered(rule: ConflictRule, s: list[int], g: list[int], preferred: list[int]) -> list[int] | None:
    """``preferred`` changed as little as possible so that an agent whose start is too close to another's
    goal comes before it (it must have left before the other can stay there); None if that is circular
    (a rotation: the goal of each is the start of the next)."""
    before: dict[int, set[int]] = {a: set() for a in preferred}
    for a in preferred:
        for b in preferred:
            if a != b and rule.conflict(g[a], g[a], s[b], s[b]):
                before[a].add(b)
    out: list[int] = []
    placed: set[int] = set()
    visiting: set[int] = set()

    def place(a: int) -> bool:
        if a in placed:
            return True
        if a in visiting:
            return False
        visiting.add(a)
        for b in sorted(before[a], key=preferred.index):
            if not place(b):
                return False
        visiting.discard(a)
        placed.add(a)
        out.append(a)
        return True

    for a in preferred:
        if not place(a):
            return None
    return out


def _hops(roadmap: Roadmap, goals: Sequence[int]) -> list[NDArray[np.float64]]:
    n = roadmap.n_vertices
    unit = csr_matrix((np.ones(len(roadmap.indices)), roadmap.indices, roadmap.indptr), shape=(n, n))
    uniq, inv = np.unique(np.asarray(goals, dtype=np.int64), return_inverse=True)
    table = np.atleast_2d(shortest_path(unit, directed=False, unweighted=True, indices=uniq))
    return [table[k] for k in inv]


class _Reservations:
    """The moves planned so far, by step, indexed by the vertices they touch; and who stands for good where
    (agents at their goals from a step on, agents not planned yet at their starts from step 0)."""

    def __init__(self, rule: ConflictRule) -> None:
        self.rule = rule
        self.by_step: list[dict[int, list[tuple[int, int]]]] = []
        self.standing: dict[int, int] = {}  # vertex -> the step from which someone stands there for good

    def add_path(self, path: Sequence[int]) -> None:
        for t in range(1, len(path)):
            while len(self.by_step) <= t:
                self.by_step.append({})
            u, v = path[t - 1], path[t]
            self.by_step[t].setdefault(u, []).append((u, v))
            if v != u:
                self.by_step[t].setdefault(v, []).append((u, v))
        self.standing[path[-1]] = len(path) - 1

    def free(self, u: int, v: int, t: int) -> bool:
        """Whether the move ``u -> v`` at step ``t`` meets the rule with everything reserved."""
        rule = self.rule
        step = self.by_step[t] if t < len(self.by_step) else None
        for w in rule.nearby(u, v):
            since = self.standing.get(w)
            if since is not None and t > since and rule.conflict(u, v, w, w):
                return False
            if step is not None:
                for u2, v2 in step.get(w, ()):
                    if rule.conflict(u, v, u2, v2):
                        return False
        return True

    def last_conflict_with_standing(self, g: int) -> int:
        """The last step at which a reserved move conflicts with standing at ``g`` (0: none); -1 if someone
        stands for good where standing at ``g`` never is allowed."""
        rule = self.rule
        for w in rule.nearby(g, g):
            if w in self.standing and rule.conflict(g, g, w, w):
                return -1
        last = 0
        for t in range(len(self.by_step) - 1, 0, -1):
            step = self.by_step[t]
            if any(rule.conflict(g, g, u2, v2) for w in rule.nearby(g, g) for u2, v2 in step.get(w, ())):
                last = t
                break
        return last


def _plan_in_order(roadmap: Roadmap, rule: ConflictRule, s: list[int], g: list[int],
                   hops: list[NDArray[np.float64]], order: list[int], expansions: int, reserve: bool,
                   left: list[int], hazard: Hazard | None = None) -> tuple[dict[int, list[int]] | None, int]:
    res = _Reservations(rule)
    for a in order if reserve else ():  # the unplanned stand at their starts
        res.standing[s[a]] = 0
    paths: dict[int, list[int]] = {}
    horizon = int(max(h[s[a]] for a, h in zip(range(len(s)), hops))) * 3 + 2 * len(s) + 16
    for a in order:
        if reserve:
            del res.standing[s[a]]
        path = _search(roadmap, res, s[a], g[a], hops[a], horizon, expansions, left, hazard)
        if path is None:
            return None, a
        paths[a] = path
        res.add_path(path)
    return paths, -1


def _search(roadmap: Roadmap, res: _Reservations, start: int, goal: int, h: NDArray[np.float64], horizon: int,
            expansions: int, left: list[int], hazard: Hazard | None = None) -> list[int] | None:
    """A* over ``(vertex, step)`` to ``goal``, ending only once it can stay there (module docstring)."""
    ready = res.last_conflict_with_standing(goal)
    if ready < 0:
        return None
    xy = roadmap.xy
    heap: list[tuple[float, float, int, int, int]] = [(float(h[start]), 0.0, 0, start, 0)]
    parent: dict[tuple[int, int], tuple[int, int] | None] = {(start, 0): None}
    count = 0
    while heap and count < expansions and left[0] > 0:
        _, length, t, v, _tie = heapq.heappop(heap)
        if v == goal and t >= ready:
            path: list[int] = []
            node: tuple[int, int] | None = (v, t)
            while node is not None:
                path.append(node[0])
                node = parent[node]
            return path[::-1]
        count += 1
        left[0] -= 1
        if t >= horizon:
            continue
        for w in [*roadmap.neighbours(v).tolist(), v]:
            key = (w, t + 1)
            if key in parent or not np.isfinite(h[w]) or not res.free(v, w, t + 1):
                continue
            if hazard is not None and hazard.blocks(roadmap, v, w, t + 1):
                continue
            parent[key] = (v, t)
            step = float(np.hypot(*(xy[w] - xy[v])))
            # Ties on steps go to the shorter way in metres (the straighter one), then to the earlier.
            heapq.heappush(heap, (t + 1 + float(h[w]), length + step, t + 1, w, len(parent)))
    return None


def _padded(paths: dict[int, list[int]]) -> NDArray[np.int64]:
    T = max(len(p) for p in paths.values())
    return np.array([paths[a] + [paths[a][-1]] * (T - len(paths[a])) for a in sorted(paths)], dtype=np.int64)
