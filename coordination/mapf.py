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

Two additions for lanes (warehouse aisles).  *Swap* (LaCAM*, Okumura 2023): when ``a``'s best move is
blocked by one undecided ``b`` and pushing ``b`` along a lane towards ``a``'s goal would leave ``b`` needing
to come back past ``a`` (``swap_required``), while pulling back reaches room to pass (``swap_possible``),
``a`` tries its candidates in reverse order and, if its retreat succeeds, ``b`` follows into ``a``'s place.
A lane is recognised geometrically: at ``vq``, reached by ``vp -> vq``, there is room to pass if two
neighbours ``w1, w2`` allow a robot at ``w1`` while another moves ``vp -> vq -> w2``.  A pull that closes a
rotation makes that step be regenerated without swaps.  *Lookahead*: a candidate that must push two or
more agents is skipped when one of them has no admissible move at all (its failure would leave the others'
moves reserved for nothing).

Invariant: every reserved move is compatible with the stay of every undecided agent (reservations check
undecided stays and push the ones they break).  Hence an agent that is not pushed can always stay, the
failure of a pushed agent can be settled by its staying, and a successor configuration always exists
when no constraint is imposed.  A swap conflicts by the rule, so none is generated; a cycle of follows
could only close through an ancestor (see above), and LaCAM's constraints are checked for it explicitly.

Starts closer than ``D``
-----------------------
Accepted (a re-solve from where the robots stand): such a pair is *exempt* -- the rule between the two uses
their start distance instead of ``D`` until the first configuration in which they are ``>= D`` apart
(:mod:`coordination.conflicts`).  A search node is the configuration together with the pairs still exempt.
Two starts on one vertex, and goals closer than ``D`` to each other, are a ``ValueError`` naming the agents.

Unreachable goals
-----------------
A goal in another component of the roadmap than its start raises :class:`UnreachableGoal` (a
``ValueError``; ``.agents`` lists every such agent), or, with ``on_unreachable="stay"``, those agents are
planned as parked at their starts and listed in :attr:`Solution.unreachable`.  (With the default, a caller
can equally drop those agents' goals -- goal := start -- and solve again.)
"""

from __future__ import annotations

import random
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from coordination.conflicts import ConflictRule, close_starts, moves_conflict, point_segment
from coordination.roadmap import Roadmap


@dataclass(frozen=True)
class Solution:
    """``paths (N, T+1)``: the vertex of each agent at each step (goals held at the end)."""

    paths: NDArray[np.int64]
    solved: bool
    time_s: float
    nodes: int  # configurations generated (LaCAM high-level nodes)
    expansions: int  # constraints popped (PIBT calls)
    unreachable: tuple[int, ...] = ()  # agents kept at their starts (``on_unreachable="stay"``)

    @property
    def makespan(self) -> int:
        return self.paths.shape[1] - 1


class UnreachableGoal(ValueError):
    """Some agents' goals are not connected to their starts on the roadmap; ``agents`` lists them."""

    def __init__(self, agents: Sequence[int], message: str) -> None:
        super().__init__(message)
        self.agents = [int(a) for a in agents]


def distance_tables(roadmap: Roadmap, goals: Sequence[int]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Shortest-path lengths ``(G, V)`` from each distinct goal (Euclidean edge lengths) and each agent's row."""
    uniq, row = np.unique(np.asarray(goals, dtype=np.int64), return_inverse=True)
    n = roadmap.n_vertices
    src = np.repeat(np.arange(n), np.diff(roadmap.indptr))
    w = np.hypot(*(roadmap.xy[roadmap.indices] - roadmap.xy[src]).T)
    g = csr_matrix((w, roadmap.indices, roadmap.indptr), shape=(n, n))
    return np.atleast_2d(dijkstra(g, directed=False, indices=uniq)), row.astype(np.int64)


LANE_WALK = 64  #: the longest lane the swap test follows (vertices)


class _Generator:
    """PIBT, generalised (module docstring): one successor configuration under constraints."""

    def __init__(self, roadmap: Roadmap, rule: ConflictRule, dist: list[list[float]], rng: random.Random,
                 swap: bool = True) -> None:
        self.nbrs = [[int(w) for w in roadmap.neighbours(v)] + [v] for v in range(roadmap.n_vertices)]
        self.swap = swap
        self.rule = rule
        self.dist = dist
        self.rng = rng
        self.V = roadmap.n_vertices

    def __call__(self, cur: Sequence[int], order: Sequence[int], constraints: Sequence[tuple[int, int]],
                 exempt: dict[tuple[int, int], float] | None = None) -> tuple[int, ...] | None:
        """``exempt``: the pairs ``(i, j)``, ``i < j``, still exempt, with their threshold (module docstring)."""
        N = len(cur)
        rule, nbrs, dist, rnd = self.rule, self.nbrs, self.dist, self.rng.random
        pts = rule.pts
        ex: list[dict[int, float]] = [{} for _ in range(N)] if exempt else []
        for (i, j), d0 in (exempt or {}).items():
            ex[i][j] = d0
            ex[j][i] = d0
        nxt = [-1] * N
        open_ = [False] * N  # an open call: its stay must be preserved by its descendants
        occ_cur = [-1] * self.V
        occ_nxt = [-1] * self.V
        for a, u in enumerate(cur):
            occ_cur[u] = a
        plain = rule.conflict
        swap = self.swap and not exempt
        pulled: list[int] = []

        def pair_conflict(a: int, c: int, u: int, v: int, cu: int, cn: int) -> bool:
            d0 = ex[a].get(c) if ex else None
            return plain(u, v, cu, cn) if d0 is None else moves_conflict(pts, d0, u, v, cu, cn)

        def check(a: int, u: int, v: int) -> list[int] | None:
            """Agents to push for ``a: u -> v``, or ``None`` if the move is inadmissible."""
            push: list[int] = []
            exa = ex[a] if ex else None
            for z in rule.nearby(u, v):
                for c in (occ_cur[z], occ_nxt[z]):
                    if c == -1 or c == a:
                        continue
                    cu = cur[c]
                    cn = nxt[c]
                    d0 = exa.get(c) if exa else None
                    if d0 is None:
                        if cn != -1:
                            if plain(u, v, cu, cn) or (open_[c] and plain(u, v, cu, cu)):
                                return None
                        elif z == cu and plain(u, v, cu, cu) and c not in push:
                            push.append(c)
                    elif cn != -1:
                        if moves_conflict(pts, d0, u, v, cu, cn) or (
                                open_[c] and moves_conflict(pts, d0, u, v, cu, cu)):
                            return None
                    elif z == cu and moves_conflict(pts, d0, u, v, cu, cu) and c not in push:
                        push.append(c)
            return push

        def reserve(a: int, v: int) -> None:
            nxt[a] = v
            occ_nxt[v] = a

        def release(a: int) -> None:
            occ_nxt[nxt[a]] = -1
            nxt[a] = -1

        def lane(vp: int, vq: int) -> int:
            """Coming ``vp -> vq``: ``-2`` if there is room to pass at ``vq`` (two neighbours ``w1, w2`` of ``vq``
            such that a robot at ``w1`` lets one move ``vp -> vq -> w2``), ``-1`` a dead end, else the farthest
            neighbour along the lane."""
            xy = rule.xy
            side = [w for w in nbrs[vq][:-1] if w != vp and not plain(vp, vq, w, w) and not plain(vp, vp, w, w)]
            if not side:
                return -1
            for w1 in side:
                for w2 in side:
                    if w1 != w2 and not plain(vq, w2, w1, w1):
                        return -2
            p = xy[vp]
            return max(side, key=lambda w: float((xy[w][0] - p[0]) ** 2 + (xy[w][1] - p[1]) ** 2))

        def swap_required(a: int, b: int, vp: int, vq: int) -> bool:
            """LaCAM*'s test (Okumura 2023): ``a`` pushing ``b`` along a lane towards ``a``'s goal ends with
            ``b`` needing to come back past ``a``."""
            da, db = dist[a], dist[b]
            for _ in range(LANE_WALK):
                if not da[vq] < da[vp]:
                    break
                w = lane(vp, vq)
                if w == -2:
                    return False
                if w == -1:
                    break
                vp, vq = vq, w
            # (the goal may be a terminal beside the lane: "at the goal" is "one step from it")
            return db[vp] < db[vq] and (min(da[w] for w in nbrs[vp]) == 0.0 or da[vq] < da[vp])

        def swap_possible(vp: int, vq: int) -> bool:
            """Pulled back from ``vq`` away from ``vp``, does the pair reach a place with room to pass?"""
            origin = vp
            for _ in range(LANE_WALK):
                if vq == origin:
                    return False
                w = lane(vp, vq)
                if w == -2:
                    return True
                if w == -1:
                    return False
                vp, vq = vq, w
            return False

        def swap_partner(a: int, u: int, v: int) -> int:
            if v == u:
                return -1
            push = check(a, u, v)
            if not push or len(push) != 1:
                return -1
            b = push[0]
            if nxt[b] == -1 and u in nbrs[cur[b]] and swap_required(a, b, u, cur[b]) and swap_possible(cur[b], u):
                return b
            return -1

        def decide(a: int) -> bool:
            u = cur[a]
            da = dist[a]
            cands = sorted(nbrs[u], key=lambda w: (da[w], rnd()))
            partner = swap_partner(a, u, cands[0]) if swap else -1
            if partner != -1:
                cands.reverse()  # retreat, pulling the partner along, until there is room to pass
            for idx, v in enumerate(cands):
                push = check(a, u, v)
                if push is None:
                    continue
                reserve(a, v)
                open_[a] = True
                if len(push) >= 2 and not all(nxt[b] != -1 or any(
                        w != cur[b] and check(b, cur[b], w) is not None for w in nbrs[cur[b]]) for b in push):
                    open_[a] = False  # one of those it pushes would have nowhere to go: not worth the pushes
                    release(a)
                    continue
                ok = True
                for b in push:
                    if nxt[b] != -1:  # settled meanwhile by a sibling's call
                        if pair_conflict(a, b, u, v, cur[b], nxt[b]):
                            ok = False
                            break
                    elif not decide(b):
                        ok = False
                        break
                open_[a] = False
                if ok:
                    if idx == 0 and partner != -1 and nxt[partner] == -1 and occ_nxt[u] == -1 and v != u:
                        if check(partner, cur[partner], u) == []:
                            reserve(partner, u)
                            pulled.append(partner)
                    return True
                release(a)
            reserve(a, u)
            return False

        def cycle() -> bool:
            """A cycle of follows in ``cur -> nxt`` (as :func:`~coordination.conflicts.follow_cycle`, on the
            rule's cached blocking lists: ``j`` follows the moving ``i`` iff ``x_i(t-1)`` blocks ``j``'s move)."""
            ahead: dict[int, list[int]] = {}
            for j in range(N):
                u, v = cur[j], nxt[j]
                if u == v:
                    continue
                lst = []
                for w in rule.blocking(u, v):
                    i = occ_cur[w]
                    if i == -1 or nxt[i] == w:
                        continue
                    d0 = ex[j].get(i) if ex else None
                    if d0 is not None and point_segment(*pts[w], *pts[u], *pts[v]) >= d0:
                        continue
                    lst.append(i)
                if lst:
                    ahead[j] = lst
            state: dict[int, int] = {}  # 1 on the stack, 2 done
            for root in ahead:
                if root in state:
                    continue
                state[root] = 1
                stack = [(root, iter(ahead[root]))]
                while stack:
                    k, it = stack[-1]
                    f = next(it, -1)
                    if f == -1:
                        state[k] = 2
                        stack.pop()
                    elif state.get(f) == 1:
                        return True
                    elif f not in state and f in ahead:
                        state[f] = 1
                        stack.append((f, iter(ahead[f])))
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
        if pulled and not constraints and cycle():
            self.swap, kept = False, self.swap  # a pull closed a rotation: this step without swaps
            try:
                return self(cur, order, constraints, exempt)
            finally:
                self.swap = kept
        if (constraints or pulled) and cycle():
            return None
        return tuple(nxt)


@dataclass
class _Node:
    config: tuple[int, ...]
    parent: _Node | None
    order: list[int]
    priority: list[float]
    tree: deque[tuple[tuple[int, int], ...]]
    exempt: dict[tuple[int, int], float]  # the pairs still exempt in this configuration, their thresholds


def _check_separated(roadmap: Roadmap, vertices: Sequence[int], what: str) -> None:
    xy = roadmap.xy[np.asarray(vertices, dtype=np.int64)]
    D = roadmap.separation
    pairs = cKDTree(xy).query_pairs(float(np.nextafter(D, 0.0)), output_type="ndarray") if len(xy) else []
    for i, j in sorted(map(tuple, np.asarray(pairs).reshape(-1, 2))):
        d = float(np.hypot(*(xy[i] - xy[j])))
        raise ValueError(f"the {what} of agents {i} and {j} are {d:.3f} apart, closer than the separation {D}")


def solve(roadmap: Roadmap, starts: Sequence[int] | NDArray[np.int64], goals: Sequence[int] | NDArray[np.int64], *,
          time_limit: float = 5.0, seed: int = 0, on_unreachable: Literal["raise", "stay"] = "raise") -> Solution:
    """Plan every agent from ``starts`` to ``goals`` (vertex ids); see the module docstring.

    Deterministic for a given input and ``seed`` (up to ``time_limit``).  ``solved=False`` with the start
    configuration alone when the time limit is hit or the search space is exhausted.  Starts may be closer
    than the separation (such pairs never come closer than they start); goals may not.  A goal not
    connected to its start raises :class:`UnreachableGoal`, or with ``on_unreachable="stay"`` the agent
    stays at its start (``Solution.unreachable``).
    """
    t0 = time.perf_counter()
    s = [int(v) for v in starts]
    g = [int(v) for v in goals]
    if len(s) != len(g):
        raise ValueError(f"{len(s)} starts for {len(g)} goals")
    N = len(s)
    first: dict[int, int] = {}
    for a, v in enumerate(s):
        if v in first:
            raise ValueError(f"agents {first[v]} and {a} start on the same vertex {v}")
        first[v] = a
    if N == 0:
        return Solution(np.zeros((0, 1), np.int64), True, time.perf_counter() - t0, 0, 0)
    table, row = distance_tables(roadmap, g)
    lost = [a for a in range(N) if not np.isfinite(table[row[a], s[a]])]
    if lost and on_unreachable != "stay":
        raise UnreachableGoal(lost, "agent{} {} cannot reach {} goal{} on the roadmap (goal vertices {})".format(
            "s" if len(lost) > 1 else "", ", ".join(map(str, lost)), "their" if len(lost) > 1 else "its",
            "s" if len(lost) > 1 else "", ", ".join(str(g[a]) for a in lost)))
    for a in lost:
        g[a] = s[a]
    _check_separated(roadmap, g, "goals")
    if lost:
        table, row = distance_tables(roadmap, g)
    rows = [r.tolist() for r in table]
    dist = [rows[r] for r in row]
    rng = random.Random(seed)
    rule = ConflictRule(roadmap.xy, roadmap.separation, roadmap.longest_edge)
    gen = _Generator(roadmap, rule, dist, rng)
    goal_t = tuple(g)
    D = roadmap.separation
    xy = roadmap.xy

    def still_exempt(config: tuple[int, ...], exempt: dict[tuple[int, int], float]) -> dict[tuple[int, int], float]:
        return {(i, j): d0 for (i, j), d0 in exempt.items()
                if float(np.hypot(*(xy[config[i]] - xy[config[j]]))) < D}

    def make(config: tuple[int, ...], parent: _Node | None, exempt: dict[tuple[int, int], float]) -> _Node:
        if parent is None:
            pr = [dist[a][config[a]] / (1.0 + max(dist[a][s[a]] for a in range(N))) for a in range(N)]
        else:
            pr = [p + 1.0 if config[a] != g[a] else p - np.floor(p) for a, p in enumerate(parent.priority)]
        order = sorted(range(N), key=lambda a: -pr[a])
        return _Node(config, parent, order, pr, deque([()]), exempt)

    def key(config: tuple[int, ...], exempt: dict[tuple[int, int], float]) -> object:
        return (config, tuple(sorted(exempt))) if exempt else config

    root = make(tuple(s), None, close_starts(xy, np.asarray(s), D))
    open_: list[_Node] = [root]
    explored: dict[object, _Node] = {key(root.config, root.exempt): root}
    expansions = 0
    found: _Node | None = None
    while open_:
        if time.perf_counter() - t0 > time_limit:
            break
        node = open_[-1]
        if node.config == goal_t:  # (no pair is exempt there: goals are separated)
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
        q = gen(node.config, node.order, C, node.exempt)
        if q is None:
            continue
        ex = still_exempt(q, node.exempt) if node.exempt else node.exempt
        k = key(q, ex)
        known = explored.get(k)
        if known is not None:
            open_.append(known)
            continue
        child = make(q, node, ex)
        explored[k] = child
        open_.append(child)
    elapsed = time.perf_counter() - t0
    lost_t = tuple(lost)
    if found is None:
        return Solution(np.asarray(s, dtype=np.int64)[:, None], False, elapsed, len(explored), expansions, lost_t)
    configs = []
    n: _Node | None = found
    while n is not None:
        configs.append(n.config)
        n = n.parent
    paths = np.asarray(configs[::-1], dtype=np.int64).T
    keep = np.concatenate([[True], np.any(paths[:, 1:] != paths[:, :-1], axis=0)])
    return Solution(paths[:, keep], True, elapsed, len(explored), expansions, lost_t)
