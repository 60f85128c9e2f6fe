"""The action-dependency graph of a plan (Hönig et al., RA-L 2019), generalised to the geometric rule of
:mod:`coordination.conflicts`: which of the others' moves a robot must wait for before each of its own.

Regions
-------
Agent ``i``'s *region* at plan step ``k`` is ``R_i(0) = {x_i(0)}`` and ``R_i(k) = [x_i(k-1), x_i(k)]``: the
set it occupies while executing its step-``k`` move (a wait: a point) and, after it, while resting at
``x_i(k)`` (which is also the start of ``R_i(k+1)``).  *Progress*: ``p_i = (step of i's next move not yet
completed) - 1`` (``T`` once all are), waits counting as done at once: ``p_i >= m`` means that every move of
``i`` up to step ``m`` is completed.

Rule
----
For ``j``'s move at step ``l`` (a real move; waits need nothing) and another agent ``i``, let
``k* = max{k < l : d(R_i(k), s_j(l)) < D}``, ``s_j(l) = R_j(l)``.  Then ``j`` may start only once
``p_i >= m`` with

    m = k*        if d(x_i(k*), s_j(l)) >= D,        else  m = k* + 1.

(The brief's ``1 + k*`` is this rule's conservative form; it can wait for ``i``'s step-``l`` move when ``k* = l-1``
and, with the symmetric requirement, deadlock.  Here ``m = k* + 1`` happens only when ``k* = l - 1`` and
``j`` *follows* ``i`` at step ``l``: for ``k* < l - 1``, ``x_i(k*)`` lies on ``R_i(k*+1)``, which is not close by
maximality of ``k*``; for ``k* = l - 1`` the conflict rule at step ``l`` keeps ``x_i(l-1)`` at ``>= D`` from
``s_j(l)`` unless ``j`` follows ``i``.)  Requirements with ``m >= 1`` are kept (``m = 0`` is always met).

Acyclic, but for trains
-----------------------
Every requirement of ``(j, l)`` is on a move of ``i`` at a step ``<= l - 1``, except ``m = l`` when ``j``
follows ``i`` at ``l``.  A valid plan has no swap, so the order "by step, then along follow chains" is a
topological order -- except in a *rotation*, a ring of robots each following the next at one step, which
the validator accepts only when it is loose enough to drive as a train
(:func:`coordination.conflicts.tight_rotation`).  Such a ring's requirements form a cycle; its members are
released the part of their moves that keeps ``D`` from what the one ahead has left
(:meth:`coordination.coordinator.Coordinator.release`), and the one furthest behind can always go on, so
the ring moves as one and no wait is for ever.

Separation under any timing
---------------------------
While ``j`` executes ``s_j(l)``, ``p_i >= m``, so ``i`` is in ``{x_i(m)}`` or in some ``R_i(k)``, ``k > m``.
For ``m <= k < l`` these are not close (maximality of ``k*``; ``x_i(m)`` by the choice of ``m``).  ``k = l``: the
plan's rule at step ``l`` keeps the sweeps apart unless one follows the other, and then the follower waits
for the leader's step-``l`` move (``m = l``).  ``k > l`` with ``R_i(k)`` close to ``s_j(l)``: the same rule seen
from ``i`` has ``k*_i >= l``, so ``i`` does not start step ``k`` before ``j`` completed step ``l``.  Hence the
regions of two robots are always ``>= D`` apart, whatever the speeds, pauses and delays; and since every
requirement is eventually met along a topological order, execution never deadlocks.

Starts closer than ``D``
------------------------
For a pair exempt at the start (:mod:`coordination.conflicts`), ``D`` is replaced by the threshold
``delta(k, l)`` between ``R_i(k)`` and ``s_j(l)``: ``d_0`` if ``min(k, l) <= tau``, else ``D``.  It is symmetric
and non-decreasing in each step, which is all the argument above uses (``x_i(k*)`` lies on ``R_i(k*+1)``,
tested against a threshold at least as large), and at ``k = l`` it is the plan's own rule.  So such a pair's
regions stay ``>= d_0`` apart: never closer than they started.

Computation
-----------
Agent ``i``'s regions are grouped into *items*: each real move (one step) and each maximal run of waits (one
point over a range of steps; step 0 included).  Pairs of items of two agents that may be within ``D`` are
found with k-d trees on their midpoints (radius ``D`` + the longest edge between moves, ``D`` + half of it
between a move and a wait run), the exact distances are taken on
those pairs only, and ``k*`` is the largest step of a close item before ``l`` (``min(r_1, l - 1)`` for a run
``[r_0, r_1]`` with ``r_0 < l``), by one sort.  The few exempt pairs are done step by step.
"""

from __future__ import annotations

from bisect import bisect_right

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from control.geometry import Array, point_segment_distance
from coordination.conflicts import close_starts, exemption_ends, paired_segment_distances, segment_distances
from coordination.roadmap import Roadmap

#: For each agent, its moves in order: ``(step l, {agent i: m})`` -- wait until ``p_i >= m``.
Dependencies = list[list[tuple[int, dict[int, int]]]]


def _items(P: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64],
                                          NDArray[np.int64], NDArray[np.bool_]]:
    """Items of every agent: ``agent, r0, r1, end step`` (the configuration a move ends at / a run stays at)
    and ``is_move`` (module docstring)."""
    N, T1 = P.shape
    move = np.zeros((N, T1), dtype=bool)
    move[:, 1:] = P[:, 1:] != P[:, :-1]
    ag_m, st_m = np.nonzero(move)
    wait = ~move
    prev = np.ones((N, T1), dtype=bool)
    prev[:, 1:] = move[:, :-1]
    nxt = np.ones((N, T1), dtype=bool)
    nxt[:, :-1] = move[:, 1:]
    ag_w, r0 = np.nonzero(wait & prev)
    _, r1 = np.nonzero(wait & nxt)  # same row-major order: run k starts at r0[k], ends at r1[k]
    agent = np.concatenate([ag_m, ag_w])
    lo = np.concatenate([st_m, r0])
    hi = np.concatenate([st_m, r1])
    return agent, lo, hi, hi.copy(), np.concatenate([np.ones(len(ag_m), bool), np.zeros(len(ag_w), bool)])


def dependencies(roadmap: Roadmap, paths: NDArray[np.int64]) -> Dependencies:
    """The requirements of every move of every agent (module docstring)."""
    P = np.asarray(paths, dtype=np.int64)
    N, T1 = P.shape
    D = roadmap.separation
    xy = roadmap.xy
    X = xy[P]  # (N, T+1, 2)
    out: Dependencies = [[(int(step), {}) for step in np.flatnonzero(P[j, 1:] != P[j, :-1]) + 1] for j in range(N)]
    if N < 2 or T1 < 2:
        return out
    slot = [{step: c for c, (step, _) in enumerate(moves)} for moves in out]
    exempt = close_starts(xy, P[:, 0], D)

    agent, lo, hi, end, is_move = _items(P)
    b = X[agent, end]
    a = np.where(is_move[:, None], X[agent, np.maximum(end - 1, 0)], b)
    mid = 0.5 * (a + b)
    # Candidate pairs by midpoints: move-move within D + L, move-wait within D + L/2 (waits are points);
    # wait-wait pairs need nothing.
    longest = roadmap.longest_edge
    mv_ids, wt_ids = np.flatnonzero(is_move), np.flatnonzero(~is_move)
    pairs = np.zeros((0, 2), dtype=np.int64)
    if len(mv_ids):
        t_mv = cKDTree(mid[mv_ids])
        mm = t_mv.query_pairs(D + longest + 1e-9, output_type="ndarray").astype(np.int64)
        parts = [mv_ids[mm]] if len(mm) else []
        if len(wt_ids):
            mw = t_mv.sparse_distance_matrix(cKDTree(mid[wt_ids]), D + 0.5 * longest + 1e-9, output_type="ndarray")
            if len(mw):
                parts.append(np.stack([mv_ids[mw["i"]], wt_ids[mw["j"]]], axis=1))
        if parts:
            pairs = np.concatenate(parts)
    if len(pairs):
        p, q = pairs[:, 0], pairs[:, 1]
        keep = agent[p] != agent[q]
        p, q = p[keep], q[keep]
        if exempt:
            ex = np.array(sorted(exempt), dtype=np.int64)
            code = np.minimum(agent[p], agent[q]) * N + np.maximum(agent[p], agent[q])
            keep = ~np.isin(code, ex[:, 0] * N + ex[:, 1])
            p, q = p[keep], q[keep]
        close = paired_segment_distances(a[p], b[p], a[q], b[q]) < D
        p, q = p[close], q[close]
        # Directed: item ``src`` (agent i, steps lo..hi) before the move ``mv`` (agent j, step l).
        src = np.concatenate([p, q])
        mv = np.concatenate([q, p])
        ok = is_move[mv] & (lo[src] < lo[mv])
        src, mv = src[ok], mv[ok]
        k = np.minimum(hi[src], lo[mv] - 1)
        # The largest k per (move, i).
        order = np.lexsort((k, agent[src], mv))
        src, mv, k = src[order], mv[order], k[order]
        last = np.ones(len(mv), dtype=bool)
        last[:-1] = (mv[1:] != mv[:-1]) | (agent[src][1:] != agent[src][:-1])
        src, mv, k = src[last], mv[last], k[last]
        i = agent[src]
        d_end = point_segment_distance(X[i, k], a[mv], b[mv])
        m = k + (d_end < D)
        sel = m >= 1
        for jj, ll, ii, mm in zip(agent[mv][sel].tolist(), lo[mv][sel].tolist(), i[sel].tolist(), m[sel].tolist()):
            out[jj][slot[jj][ll]][1][ii] = mm

    if exempt:
        A = np.concatenate([X[:, :1], X[:, :-1]], axis=1)  # region starts: R(k) = [A(k), X(k)]
        ends = exemption_ends(xy, P, exempt, D)
        steps = np.arange(T1)
        for (i0, j0), d0 in exempt.items():
            tau = ends[(i0, j0)]
            for i, j in ((i0, j0), (j0, i0)):
                L = np.asarray([step for step, _ in out[j]], dtype=np.int64)
                if not len(L):
                    continue
                a_j, b_j = A[j, L], X[j, L]
                thr = np.where(np.minimum(steps[:, None], L[None, :]) <= tau, d0, D)  # (T+1, |L|)
                close = (segment_distances(A[i], X[i], a_j, b_j) < thr) & (steps[:, None] < L[None, :])
                k_star = np.where(close, steps[:, None], -1).max(axis=0)
                cols = np.flatnonzero(k_star >= 0)
                ks = k_star[cols]
                d_end = point_segment_distance(X[i, ks], a_j[cols], b_j[cols])
                m = ks + (d_end < thr[ks, cols])
                for c, mm in zip(cols.tolist(), m.tolist()):
                    if mm >= 1:
                        out[j][c][1][i] = int(mm)
    return out


def makespan_estimate(xy: Array, paths: NDArray[np.int64], deps: Dependencies, *, v_max: float = 1.0,
                      omega_max: float = 2.0, in_line: float = 0.07) -> float:
    """The time the plan takes when every robot drives as soon as its requirements allow: the longest path
    of the dependency graph, a move lasting ``|leg| / v_max`` plus, where its leg turns from the robot's
    previous one by more than ``in_line`` rad, ``|turn| / omega_max`` (the route driver turns in place).

    A move ``(j, l)`` starts once ``j``'s previous move is done and, for each requirement ``(i, m)``, ``i``'s
    last move at a step ``<= m``; moves are taken by step, and within a step along follow chains (the order
    the module docstring proves acyclic), so one pass of repeated relaxation per step settles them."""
    P = np.asarray(paths, dtype=np.int64)
    X = np.asarray(xy, dtype=float)
    N = len(P)
    steps = [[s for s, _ in moves] for moves in deps]
    done: list[list[float]] = [[0.0] * len(m) for m in steps]
    duration: list[list[float]] = []
    for j in range(N):
        row, heading = [], None
        for s in steps[j]:
            d = X[P[j, s]] - X[P[j, s - 1]]
            h = float(np.arctan2(d[1], d[0]))
            t = float(np.hypot(*d)) / v_max
            if heading is not None:
                turn = abs((h - heading + np.pi) % (2 * np.pi) - np.pi)
                t += turn / omega_max if turn > in_line else 0.0
            heading = h
            row.append(t)
        duration.append(row)
    by_step: dict[int, list[tuple[int, int]]] = {}
    for j in range(N):
        for c, s in enumerate(steps[j]):
            by_step.setdefault(s, []).append((j, c))

    def finished(i: int, m: int) -> float:
        c = bisect_right(steps[i], m) - 1  # i's last move at a step <= m
        return done[i][c] if c >= 0 else 0.0

    for s in sorted(by_step):
        rings = _trains(by_step[s], deps, s)
        for _ in range(len(by_step[s]) + 1):
            changed = False
            for j, c in by_step[s]:
                start = done[j][c - 1] if c > 0 else 0.0
                ring = rings.get(j)
                for i, m in deps[j][c][1].items():
                    if ring is None or i not in ring:
                        start = max(start, finished(i, m))
                end = start + duration[j][c]
                if end > done[j][c]:
                    done[j][c], changed = end, True
            for ring in {id(r): r for r in rings.values()}.values():  # a train arrives with its last robot
                last = max(done[j][steps[j].index(s)] for j in ring)
                for j in ring:
                    c = steps[j].index(s)
                    if done[j][c] < last:
                        done[j][c], changed = last, True
            if not changed:
                break
    return max((row[-1] for row in done if row), default=0.0)


def _trains(moves: list[tuple[int, int]], deps: Dependencies, s: int) -> dict[int, set[int]]:
    """The rotations among the moves of step ``s`` (strongly connected "waits for the other's step-``s``
    move"): for each agent in one, its ring."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    agents = sorted({j for j, _ in moves})
    index = {j: k for k, j in enumerate(agents)}
    edges = [(index[j], index[i]) for j, c in moves for i, m in deps[j][c][1].items() if m == s and i in index]
    if not edges:
        return {}
    src, dst = np.array(edges).T
    graph = coo_matrix((np.ones(len(edges)), (src, dst)), shape=(len(agents), len(agents)))
    _, label = connected_components(graph, directed=True, connection="strong")
    rings: dict[int, set[int]] = {}
    for comp in np.unique(label):
        ring = {agents[k] for k in np.flatnonzero(label == comp)}
        if len(ring) > 1:
            for j in ring:
                rings[j] = ring
    return rings
