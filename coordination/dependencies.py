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

Acyclic
-------
Every requirement of ``(j, l)`` is on a move of ``i`` at a step ``<= l - 1``, except ``m = l`` when ``j``
follows ``i`` at ``l``.  A valid plan has no swap and no cycle of follows within a step (the solver forbids
rotations), so the order "by step, then along follow chains" is a topological order: no cycle.

Separation under any timing
---------------------------
While ``j`` executes ``s_j(l)``, ``p_i >= m``, so ``i`` is in ``{x_i(m)}`` or in some ``R_i(k)``, ``k > m``.
For ``m <= k < l`` these are not close (maximality of ``k*``; ``x_i(m)`` by the choice of ``m``).  ``k = l``: the
plan's rule at step ``l`` keeps the sweeps apart unless one follows the other, and then the follower waits
for the leader's step-``l`` move (``m = l``).  ``k > l`` with ``R_i(k)`` close to ``s_j(l)``: the same rule seen
from ``i`` has ``k*_i >= l``, so ``i`` does not start step ``k`` before ``j`` completed step ``l``.  Hence the
regions of two robots are always ``>= D`` apart, whatever the speeds, pauses and delays; and since every
requirement is eventually met along a topological order, execution never deadlocks.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from control.geometry import point_segment_distance
from coordination.conflicts import segment_distances
from coordination.roadmap import Roadmap

#: For each agent, its moves in order: ``(step l, {agent i: m})`` -- wait until ``p_i >= m``.
Dependencies = list[list[tuple[int, dict[int, int]]]]


def dependencies(roadmap: Roadmap, paths: NDArray[np.int64]) -> Dependencies:
    """The requirements of every move of every agent (module docstring), vectorised per pair of agents
    whose paths' bounding boxes come within ``D``."""
    P = np.asarray(paths, dtype=np.int64)
    N, T1 = P.shape
    D = roadmap.separation
    X = roadmap.xy[P]  # (N, T+1, 2)
    A = np.concatenate([X[:, :1], X[:, :-1]], axis=1)  # region starts: R(k) = [A(k), X(k)]
    moving = [np.flatnonzero(P[j, 1:] != P[j, :-1]) + 1 for j in range(N)]
    lo, hi = X.min(axis=1), X.max(axis=1)
    near = np.all((lo[:, None, :] - D < hi[None, :, :]) & (lo[None, :, :] - D < hi[:, None, :]), axis=-1)
    out: Dependencies = [[(int(step), {}) for step in moving[j]] for j in range(N)]
    steps = np.arange(T1)
    for j in range(N):
        L = moving[j]
        if not len(L):
            continue
        a_j, b_j = A[j, L], X[j, L]
        for i in np.flatnonzero(near[j]):
            if i == j:
                continue
            close = segment_distances(A[i], X[i], a_j, b_j) < D  # (T+1, |L|): R_i(k) vs s_j(l)
            close &= steps[:, None] < L[None, :]
            k_star = np.where(close, steps[:, None], -1).max(axis=0)
            has = k_star >= 0
            if not has.any():
                continue
            cols = np.flatnonzero(has)
            ks = k_star[cols]
            pt = X[i, ks]
            d_end = point_segment_distance(pt, a_j[cols], b_j[cols])
            m = ks + (d_end < D)
            for c, mm in zip(cols, m):
                if mm >= 1:
                    out[j][int(c)][1][int(i)] = int(mm)
    return out
