"""Multi-agent path finding on a roadmap with the geometric conflict rule: LaCAM over configurations,
PIBT as its configuration generator, both generalised from "one agent per vertex" to
:mod:`coordination.conflicts`.

LaCAM (Okumura, AAAI 2023)
--------------------------
A depth-first search over configurations ``Q`` (one vertex per agent).  Each configuration node carries a
lazily grown breadth-first tree of *constraints* ``C = ((i_1, v_1), ..., (i_k, v_k))`` ("agent ``i_1`` goes
to ``v_1``, ...", agents in the node's priority order).  Each time a node is visited, one constraint is
popped, its children (the next agent, every vertex it can reach in one step) are queued, and PIBT
generates a successor configuration that respects it.  A new successor becomes a node; a known one is
visited again.  Every successor of a configuration is eventually generated from some constraint, so the
search is complete on a finite roadmap: it ends with a solution or exhausts the configurations.

PIBT (Okumura et al., AIJ 2022), generalised
--------------------------------------------
Agents are decided in priority order (priority: steps since the agent was last at its goal, plus a
fractional tie-break).  Agent ``a`` at ``u`` tries its candidates ``v`` (its neighbours and ``u``) by
increasing shortest-path distance to its goal (ties by the seed).  A move ``u -> v`` is admissible if it
conflicts with no reserved move, and with no stay of an agent whose own call is still open (an
*ancestor*, and ``a`` itself in its children: a pushed agent never moves into its pusher's place, which
also rules out rotations).  Every not-yet-decided agent ``b`` whose *staying* conflicts with ``u -> v``
(``d(x_b, [x_u, x_v]) < D``, not only the occupant of ``v``) must be pushed: PIBT is called on ``b``
with ``u -> v`` tentatively reserved; if one fails, ``a`` tries its next candidate.  An agent whose
candidates all fail is reserved to stay.

Invariant: every reserved move is compatible with the stay of every undecided agent (reservations check
undecided stays and push the ones they break).  Hence an agent that is not pushed can always stay, the
failure of a pushed agent can be settled by its staying, and a successor configuration always exists
when no constraint is imposed.  A swap conflicts by the rule, so none is generated; a cycle of follows
could only close through an ancestor (see above), and LaCAM's constraints are checked for it explicitly.

Starts (and goals) closer than ``D`` to each other are rejected with a ``ValueError`` naming the two agents:
a configuration in the plan is always separated.
"""

from __future__ import annotations

import random
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from coordination.conflicts import ConflictRule, follow_cycle
from coordination.roadmap import Roadmap


@dataclass(frozen=True)
class Solution:
    """``paths (N, T+1)``: the vertex of each agent at each step (goals held at the end)."""

    paths: NDArray[np.int64]
    solved: bool
    time_s: float
    nodes: int  # configurations generated (LaCAM high-level nodes)
    expansions: int  # constraints popped (PIBT calls)

    @property
    def makespan(self) -> int:
        return self.paths.shape[1] - 1


def distance_tables(roadmap: Roadmap, goals: Sequence[int]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Shortest-path lengths ``(G, V)`` from each distinct goal (Euclidean edge lengths) and each agent's row."""
    uniq, row = np.unique(np.asarray(goals, dtype=np.int64), return_inverse=True)
    n = roadmap.n_vertices
    src = np.repeat(np.arange(n), np.diff(roadmap.indptr))
    w = np.hypot(*(roadmap.xy[roadmap.indices] - roadmap.xy[src]).T)
    g = csr_matrix((w, roadmap.indices, roadmap.indptr), shape=(n, n))
    return np.atleast_2d(dijkstra(g, directed=False, indices=uniq)), row.astype(np.int64)


class _Generator:
    """PIBT, generalised (module docstring): one successor configuration under constraints."""

    def __init__(self, roadmap: Roadmap, rule: ConflictRule, dist: list[list[float]], rng: random.Random) -> None:
        self.nbrs = [[int(w) for w in roadmap.neighbours(v)] + [v] for v in range(roadmap.n_vertices)]
        self.rule = rule
        self.dist = dist
        self.rng = rng
        self.V = roadmap.n_vertices

    def __call__(self, cur: Sequence[int], order: Sequence[int],
                 constraints: Sequence[tuple[int, int]]) -> tuple[int, ...] | None:
        N = len(cur)
        rule, nbrs, dist, rnd = self.rule, self.nbrs, self.dist, self.rng.random
        nxt = [-1] * N
        open_ = [False] * N  # an open call: its stay must be preserved by its descendants
        occ_cur = [-1] * self.V
        occ_nxt = [-1] * self.V
        for a, u in enumerate(cur):
            occ_cur[u] = a
        conflict = rule.conflict

        def check(a: int, u: int, v: int) -> list[int] | None:
            """Agents to push for ``a: u -> v``, or ``None`` if the move is inadmissible."""
            push: list[int] = []
            for z in rule.nearby(u, v):
                for c in (occ_cur[z], occ_nxt[z]):
                    if c == -1 or c == a:
                        continue
                    cu = cur[c]
                    cn = nxt[c]
                    if cn != -1:
                        if conflict(u, v, cu, cn) or (open_[c] and conflict(u, v, cu, cu)):
                            return None
                    elif z == cu and conflict(u, v, cu, cu) and c not in push:
                        push.append(c)
            return push

        def reserve(a: int, v: int) -> None:
            nxt[a] = v
            occ_nxt[v] = a

        def release(a: int) -> None:
            occ_nxt[nxt[a]] = -1
            nxt[a] = -1

        def decide(a: int) -> bool:
            u = cur[a]
            da = dist[a]
            for v in sorted(nbrs[u], key=lambda w: (da[w], rnd())):
                push = check(a, u, v)
                if push is None:
                    continue
                reserve(a, v)
                open_[a] = True
                ok = True
                for b in push:
                    if nxt[b] != -1:  # settled meanwhile by a sibling's call
                        if conflict(u, v, cur[b], nxt[b]):
                            ok = False
                            break
                    elif not decide(b):
                        ok = False
                        break
                open_[a] = False
                if ok:
                    return True
                release(a)
            reserve(a, u)
            return False

        must: list[int] = []
        for a, v in constraints:
            push = check(a, cur[a], v)
            if push is None:
                return None
            reserve(a, v)
            must += push
        for b in must:
            if nxt[b] == -1 and not decide(b):
                return None
        for b in must:
            if nxt[b] == cur[b]:
                return None
        for a in order:
            if nxt[a] == -1:
                decide(a)
        if constraints and follow_cycle(self.rule.xy, self.rule.D, np.asarray(cur), np.asarray(nxt)) is not None:
            return None
        return tuple(nxt)


@dataclass
class _Node:
    config: tuple[int, ...]
    parent: _Node | None
    order: list[int]
    priority: list[float]
    tree: deque[tuple[tuple[int, int], ...]]


def _check_separated(roadmap: Roadmap, vertices: Sequence[int], what: str) -> None:
    xy = roadmap.xy[np.asarray(vertices, dtype=np.int64)]
    D = roadmap.separation
    pairs = cKDTree(xy).query_pairs(float(np.nextafter(D, 0.0)), output_type="ndarray") if len(xy) else []
    for i, j in sorted(map(tuple, np.asarray(pairs).reshape(-1, 2))):
        d = float(np.hypot(*(xy[i] - xy[j])))
        raise ValueError(f"the {what} of agents {i} and {j} are {d:.3f} apart, closer than the separation {D}")


def solve(roadmap: Roadmap, starts: Sequence[int], goals: Sequence[int], *, time_limit: float = 5.0,
          seed: int = 0) -> Solution:
    """Plan every agent from ``starts`` to ``goals`` (vertex ids); see the module docstring.

    Deterministic for a given input and ``seed`` (up to ``time_limit``).  ``solved=False`` with the start
    configuration alone when the time limit is hit or the search space is exhausted.
    """
    t0 = time.perf_counter()
    s = [int(v) for v in starts]
    g = [int(v) for v in goals]
    if len(s) != len(g):
        raise ValueError(f"{len(s)} starts for {len(g)} goals")
    N = len(s)
    _check_separated(roadmap, s, "starts")
    _check_separated(roadmap, g, "goals")
    if N == 0:
        return Solution(np.zeros((0, 1), np.int64), True, time.perf_counter() - t0, 0, 0)
    table, row = distance_tables(roadmap, g)
    for a in range(N):
        if not np.isfinite(table[row[a], s[a]]):
            raise ValueError(f"agent {a} cannot reach its goal {g[a]} from {s[a]} on the roadmap")
    rows = [r.tolist() for r in table]
    dist = [rows[r] for r in row]
    rng = random.Random(seed)
    rule = ConflictRule(roadmap.xy, roadmap.separation, roadmap.longest_edge)
    gen = _Generator(roadmap, rule, dist, rng)
    goal_t = tuple(g)

    def make(config: tuple[int, ...], parent: _Node | None) -> _Node:
        if parent is None:
            pr = [dist[a][config[a]] / (1.0 + max(dist[a][s[a]] for a in range(N))) for a in range(N)]
        else:
            pr = [p + 1.0 if config[a] != g[a] else p - np.floor(p) for a, p in enumerate(parent.priority)]
        order = sorted(range(N), key=lambda a: -pr[a])
        return _Node(config, parent, order, pr, deque([()]))

    root = make(tuple(s), None)
    open_: list[_Node] = [root]
    explored = {root.config: root}
    expansions = 0
    found: _Node | None = None
    while open_:
        if time.perf_counter() - t0 > time_limit:
            break
        node = open_[-1]
        if node.config == goal_t:
            found = node
            break
        if not node.tree:
            open_.pop()
            continue
        C = node.tree.popleft()
        if len(C) < N:
            a = node.order[len(C)]
            cands = list(gen.nbrs[node.config[a]])
            rng.shuffle(cands)
            node.tree.extend(C + ((a, v),) for v in cands)
        expansions += 1
        q = gen(node.config, node.order, C)
        if q is None:
            continue
        known = explored.get(q)
        if known is not None:
            open_.append(known)
            continue
        child = make(q, node)
        explored[q] = child
        open_.append(child)
    elapsed = time.perf_counter() - t0
    if found is None:
        return Solution(np.asarray(s, dtype=np.int64)[:, None], False, elapsed, len(explored), expansions)
    configs = []
    n: _Node | None = found
    while n is not None:
        configs.append(n.config)
        n = n.parent
    paths = np.asarray(configs[::-1], dtype=np.int64).T
    keep = np.concatenate([[True], np.any(paths[:, 1:] != paths[:, :-1], axis=0)])
    return Solution(paths[:, keep], True, elapsed, len(explored), expansions)
