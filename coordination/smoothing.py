"""Straightening a joint plan: each robot's runs of moves pulled tight where the plan stays valid.

An 8-connected grid bends a straight way into a staircase of axis and diagonal moves, and a robot on
the grid's legs stops and turns in place at every bend (:mod:`robot.route`). A *shortcut* replaces the
vertices ``x_a(i+1) .. x_a(j-1)`` of a run of moves of robot ``a`` (``x_a(k-1) != x_a(k)`` for
``i < k <= j``: no wait inside) by points on the segment ``[x_a(i), x_a(j)]``, at the same fractions of
the run's length as before,

    x'_a(k) = x_a(i) + (c_k / c_j) (x_a(j) - x_a(i)),      c_k = sum_{i < l <= k} |x_a(l) - x_a(l-1)|,

so that the robot drives the whole run as one leg, in as many plan steps as before. It is kept only if
the segment is free (clearance ``margin`` to the map) and the plan stays valid: at every step ``i < t <= j``
the new move meets the rule of :mod:`coordination.conflicts` with every other robot's move (the pair
thresholds of robots that started closer than the separation included) and closes no cycle of follows
too tight to drive as a train (:func:`coordination.conflicts.tight_rotation`).
Runs are tried greedily from their first vertex, the longest shortcut first (string pulling); agents in
name order; a few passes, until nothing changes. Everything is a function of the plan, so the result is
the same on every run. The dependencies (:mod:`coordination.dependencies`) of the straightened plan are
built from its geometry, so execution keeps the separation whatever the timing, as for any valid plan.

The new points become vertices of a copy of the roadmap, each linked to its neighbours on the paths.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from control.geometry import Circle, obstacle_set, segment_clearance, wall
from coordination.conflicts import (
    close_starts,
    exemption_ends,
    moves_conflict,
    pair_threshold,
    point_segment,
    tight_rotation,
)
from coordination.roadmap import Roadmap

#: ``free(p0, p1)``: whether the segments ``[p0, p1]`` (``(S, 2)`` each) are clear of the map.
SegmentsFree = Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.bool_]]

PASSES = 3  #: passes over the agents at most
LONGEST_RUN = 24  #: moves per shortcut at most (bounds the work on long paths)
BUDGET = 4000  #: shortcuts tried at most (about 2 s on a slow core for 100 robots)
TRIES = (1.0, 0.75, 0.5, 0.33, 0.2, 0.0)  #: the shortcuts tried from a vertex, as fractions of the run left


def segments_free(discs: ArrayLike, walls: ArrayLike, margin: float) -> SegmentsFree:
    """The map's test: clearance at least ``margin`` (a robot's radius plus the roadmap's clearance) to the
    discs ``(K, 3)`` and walls ``(M, 4)``. Segments between free points inside the bounds stay inside them."""
    packed = obstacle_set([Circle(*map(float, d)) for d in np.asarray(discs, float).reshape(-1, 3)]
                          + [wall(*map(float, w)) for w in np.asarray(walls, float).reshape(-1, 4)
                             if np.hypot(w[2] - w[0], w[3] - w[1]) > 0])

    def free(p0: NDArray[np.float64], p1: NDArray[np.float64]) -> NDArray[np.bool_]:
        return segment_clearance(p0, p1, packed) >= margin

    return free


def straighten(roadmap: Roadmap, paths: NDArray[np.int64], free: SegmentsFree, *,
               passes: int = PASSES, budget: int = BUDGET) -> tuple[Roadmap, NDArray[np.int64]]:
    """The roadmap with the new vertices, and the straightened ``paths (N, T+1)`` (see the module's
    docstring); ``(roadmap, paths)`` themselves if nothing could be straightened. At most ``budget``
    shortcuts are tried (a count, not a time: the result must not depend on the machine)."""
    P = np.array(paths, dtype=np.int64)
    N, T1 = P.shape
    if N == 0 or T1 < 3:
        return roadmap, P
    D = roadmap.separation
    pts: list[tuple[float, float]] = [(float(x), float(y)) for x, y in roadmap.xy]
    buf = np.empty((2 * len(pts) + 64, 2))  # the vertices' points, new ones appended (room doubled as needed)
    buf[:len(pts)] = roadmap.xy
    exempt = close_starts(roadmap.xy, P[:, 0], D)
    ends = exemption_ends(roadmap.xy, P, exempt, D)
    # Exempt pairs' thresholds depend on where they first part: their moves before that stay as planned.
    fixed_until = np.zeros(N, dtype=np.int64)
    for (i, j), tau in ends.items():
        fixed_until[i] = max(fixed_until[i], tau)
        fixed_until[j] = max(fixed_until[j], tau)
    changed_any = False
    for _ in range(passes):
        changed = False
        for a in range(N):
            t = int(fixed_until[a])
            while t < T1 - 2 and budget > 0:
                if P[a, t + 1] == P[a, t]:
                    t += 1
                    continue
                end = t + 1
                while end + 1 < T1 and P[a, end + 1] != P[a, end] and end - t < LONGEST_RUN:
                    end += 1
                done = False
                for j in _candidates(t, end):
                    if _collinear(pts, P[a, t:j + 1]):
                        t, done = j, True  # already straight up to j
                        break
                    new = _shortcut(pts, P[a, t:j + 1])
                    if new is None:
                        continue
                    budget -= 1
                    base = len(pts)
                    if base + len(new) > len(buf):
                        buf = np.vstack([buf, np.empty_like(buf)])
                    pts.extend(new)
                    buf[base:base + len(new)] = new
                    row = P[a].copy()
                    row[t + 1:j] = np.arange(base, base + len(new))
                    X = buf[:len(pts)]
                    if (_valid(pts, X, P, a, row, t + 1, j, D, exempt, ends)
                            and bool(free(X[[P[a, t]]], X[[P[a, j]]])[0])):
                        P[a] = row
                        changed = changed_any = done = True
                        t = j
                        break
                    del pts[base:]
                if not done:
                    t += 1
        if not changed:
            break
    if not changed_any:
        return roadmap, P
    return _with_vertices(roadmap, buf[:len(pts)].copy(), P), P


def straight_plan(roadmap: Roadmap, starts: NDArray[np.int64], goals: NDArray[np.int64], free: SegmentsFree
                  ) -> tuple[Roadmap, NDArray[np.int64]] | None:
    """The straightest plan of all: every robot straight to its goal in one step, if its leg is free and the
    plan is valid (a ring of robots each taking the next one's place is, when it is loose enough to drive as
    a train); None otherwise. The legs become edges of a copy of the roadmap."""
    from coordination.execution import validate

    s, g = np.asarray(starts, dtype=np.int64), np.asarray(goals, dtype=np.int64)
    moving = s != g
    if not moving.any() or not free(roadmap.xy[s[moving]], roadmap.xy[g[moving]]).all():
        return None
    P = np.stack([s, g], axis=1)
    road = _with_vertices(roadmap, np.asarray(roadmap.xy, dtype=float), P)
    return (road, P) if not validate(road, P, g.tolist()) else None


def _candidates(t: int, end: int) -> list[int]:
    """Ends of the shortcuts tried from ``t``: the whole run first, then a few ever shorter ones."""
    return sorted({t + 2 + round((end - t - 2) * f) for f in TRIES}, reverse=True)


def _collinear(pts: list[tuple[float, float]], run: NDArray[np.int64], tol: float = 1e-9) -> bool:
    (ax, ay), (bx, by) = pts[run[0]], pts[run[-1]]
    lx, ly = bx - ax, by - ay
    norm = float(np.hypot(lx, ly))
    if norm < 1e-12:
        return False
    return all(abs((pts[v][0] - ax) * ly - (pts[v][1] - ay) * lx) / norm <= tol for v in run[1:-1])


def _shortcut(pts: list[tuple[float, float]], run: NDArray[np.int64]) -> list[tuple[float, float]] | None:
    """The run's inner vertices on its chord, at their fractions of its length; None for a closed run."""
    xy = np.array([pts[v] for v in run])
    c = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    a, b = xy[0], xy[-1]
    if float(np.hypot(*(b - a))) < 1e-9:
        return None
    f = c[1:-1] / c[-1]
    return [(float(x), float(y)) for x, y in a + f[:, None] * (b - a)]


def _valid(pts: list[tuple[float, float]], X: NDArray[np.float64], P: NDArray[np.int64], a: int,
           row: NDArray[np.int64], t0: int, t1: int, D: float, exempt: dict[tuple[int, int], float],
           ends: dict[tuple[int, int], int]) -> bool:
    """Whether agent ``a`` on ``row`` instead of ``P[a]`` keeps the plan valid at steps ``t0 .. t1``."""
    others = np.array([b for b in range(len(P)) if b != a], dtype=np.int64)
    for t in range(t0, t1 + 1):
        u, v = int(row[t - 1]), int(row[t])
        (ux, uy), (vx, vy) = pts[u], pts[v]
        # Only robots whose move comes within D of this one can conflict with it (cheap bound first).
        ou, ov = X[P[others, t - 1]], X[P[others, t]]
        lo = np.minimum(ou, ov) - D
        hi = np.maximum(ou, ov) + D
        near = ((lo[:, 0] <= max(ux, vx)) & (hi[:, 0] >= min(ux, vx)) & (lo[:, 1] <= max(uy, vy))
                & (hi[:, 1] >= min(uy, vy)))
        ahead, behind = False, False
        for b in others[near].tolist():
            bu, bv = int(P[b, t - 1]), int(P[b, t])
            threshold = pair_threshold(exempt, ends, D, a, b, t, t)
            if moves_conflict(pts, threshold, u, v, bu, bv):
                return False
            ahead = ahead or (bu != bv and point_segment(*pts[bu], ux, uy, vx, vy) < threshold)
            behind = behind or (u != v and point_segment(ux, uy, *pts[bu], *pts[bv]) < threshold)
        # A rotation through ``a`` needs ``a`` to follow someone and someone to follow ``a``.
        if ahead and behind and _rotates(pts, X, P, a, row, t, exempt, ends, D):
            return False
    return True


def _rotates(pts: list[tuple[float, float]], X: NDArray[np.float64], P: NDArray[np.int64], a: int,
             row: NDArray[np.int64], t: int, exempt: dict[tuple[int, int], float], ends: dict[tuple[int, int], int],
             D: float) -> bool:
    """Whether ``a`` on ``row`` makes step ``t`` a rotation too tight to drive as a train
    (:func:`coordination.conflicts.tight_rotation`). A depth-first search along "follows" from ``a`` first
    (the rule of :func:`coordination.conflicts.follows`): most steps have no cycle through ``a`` at all."""
    cur, nxt = P[:, t - 1].copy(), P[:, t].copy()
    cur[a], nxt[a] = row[t - 1], row[t]
    p0 = X[cur]
    moving = cur != nxt

    def ahead_of(j: int) -> list[int]:
        (ux, uy), (vx, vy) = pts[int(cur[j])], pts[int(nxt[j])]
        box = moving & (p0[:, 0] >= min(ux, vx) - D) & (p0[:, 0] <= max(ux, vx) + D) \
            & (p0[:, 1] >= min(uy, vy) - D) & (p0[:, 1] <= max(uy, vy) + D)
        box[j] = False
        return [i for i in np.flatnonzero(box).tolist()
                if point_segment(p0[i, 0], p0[i, 1], ux, uy, vx, vy) < pair_threshold(exempt, ends, D, i, j, t, t)]

    seen, stack, through = {a}, [a], False
    while stack and not through:
        for i in ahead_of(stack.pop()):
            if i == a:
                through = True
                break
            if i not in seen:
                seen.add(i)
                stack.append(i)
    if not through:
        return False
    now = {pair: d0 for pair, d0 in exempt.items() if t <= ends[pair]}
    return tight_rotation(X, D, cur, nxt, now) is not None


def _with_vertices(roadmap: Roadmap, xy: NDArray[np.float64], P: NDArray[np.int64]) -> Roadmap:
    """A copy of ``roadmap`` with the vertices ``xy[n_vertices:]`` and every move of ``P`` as an edge."""
    V = len(xy)
    old = roadmap.edges
    moves = np.stack([P[:, :-1].ravel(), P[:, 1:].ravel()], axis=1)
    moves = moves[moves[:, 0] != moves[:, 1]]
    both = np.vstack([old, moves, moves[:, ::-1], old[:, ::-1]])
    both = np.unique(both, axis=0)
    order = np.lexsort((both[:, 1], both[:, 0]))
    both = both[order]
    indptr = np.zeros(V + 1, dtype=np.int64)
    np.add.at(indptr, both[:, 0] + 1, 1)
    return Roadmap(xy=xy, indptr=np.cumsum(indptr), indices=both[:, 1].astype(np.int64),
                   separation=roadmap.separation, spacing=roadmap.spacing, n_grid=roadmap.n_grid)
