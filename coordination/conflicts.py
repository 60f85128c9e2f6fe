"""The geometric conflict rule between two robots' moves of one plan step: the single definition that the
solver (:mod:`coordination.mapf`), the validator (:mod:`coordination.execution`) and the dependency builder
(:mod:`coordination.dependencies`) share.

At step ``t`` robot ``i`` moves along the closed segment ``s_i = [x_i(t-1), x_i(t)]`` (a wait is the
degenerate segment, a point).  With ``d`` the Euclidean distance between closed sets and ``D`` the
separation, the moves of ``i`` and ``j`` are compatible iff

* ``x_i(t) != x_j(t)`` and ``|x_i(t) - x_j(t)| >= D`` (vertex rule), and
* a **swap** (``x_i(t) = x_j(t-1)`` and ``x_j(t) = x_i(t-1)``, one of them moving) never is;
* ``j`` **follows** ``i`` when ``i`` moves and ``j``'s sweep comes within ``D`` of where ``i`` leaves,
  ``d(s_j, x_i(t-1)) < D`` (entering the vertex ``i`` leaves, ``x_j(t) = x_i(t-1)``, is the plain case; a
  terminal off the grid line is the other).  If each follows the other (a swap, or as good as one) they
  conflict; if only ``j`` follows ``i``: compatible iff ``d(s_j, x_i(t)) >= D`` (and ``d(s_i, x_j(t-1)) >= D``,
  which is that ``i`` does not follow ``j``) -- execution starts ``j`` only once ``i`` has arrived, so
  ``j``'s sweep meets only ``i``'s arrival point and ``i``'s sweep only ``j``'s start; symmetrically when
  ``i`` follows ``j``.  (This generalises "follow = entering the vertex left": a robot next to a one-lane
  aisle's grid line would otherwise block it for good.)
* otherwise ``d(s_i, s_j) >= D``: the full sweeps, since execution may run them at any relative timing.

Starts closer than ``D``
-----------------------
A plan may start from where the robots happen to stand, two of them closer than ``D`` (one stepped aside
reactively).  Such a pair ``(i, j)``, ``d_0 = |x_i(0) - x_j(0)| < D``, is *exempt* until the first plan
configuration ``tau_ij`` in which they are ``>= D`` apart: the rule above between their moves at step ``t``
uses ``d_0`` (less :data:`TOLERANCE`) instead of ``D`` while ``t <= tau_ij``, and ``D`` after
(:func:`close_starts`, :func:`exemption_ends`, :func:`pair_threshold`).  So they never come closer than
they started, and every other pair keeps ``D``.

Vertex ids stand for points: two distinct vertices are distinct points (the roadmap merges terminals
closer than 1e-6), so ``x_i(t) = x_j(t)`` is tested on ids.
"""

from __future__ import annotations

from collections.abc import Mapping
from math import hypot

import numpy as np
from numpy.typing import NDArray

from control.geometry import Array, point_segment_distance, segment_segment_distance

#: Slack of an exempt pair's threshold: moving straight away from each other keeps ``d_0`` up to rounding.
TOLERANCE = 1e-9

#: Per pair ``(i, j)``, ``i < j``: the separation that applies to it instead of ``D``.
PairThresholds = Mapping[tuple[int, int], float]


def close_starts(xy: Array, starts: NDArray[np.int64], D: float) -> dict[tuple[int, int], float]:
    """The pairs ``(i, j)``, ``i < j``, whose start vertices are closer than ``D``: their start distance less
    :data:`TOLERANCE` (the threshold while they are exempt; see the module docstring)."""
    from scipy.spatial import cKDTree

    pts = np.asarray(xy, dtype=float)[np.asarray(starts, dtype=np.int64)]
    if len(pts) < 2:
        return {}
    pairs = cKDTree(pts).query_pairs(float(np.nextafter(D, 0.0)), output_type="ndarray")
    out: dict[tuple[int, int], float] = {}
    for i, j in sorted(map(tuple, np.asarray(pairs, dtype=np.int64).reshape(-1, 2).tolist())):
        d = float(np.hypot(*(pts[i] - pts[j])))
        if d < D:
            out[(int(i), int(j))] = d - TOLERANCE
    return out


def exemption_ends(xy: Array, paths: NDArray[np.int64], pairs: PairThresholds, D: float) -> dict[tuple[int, int], int]:
    """For each exempt pair, ``tau``: the first configuration of ``paths (N, T+1)`` in which the two are
    ``>= D`` apart (``T + 1`` if none is)."""
    P = np.asarray(paths, dtype=np.int64)
    X = np.asarray(xy, dtype=float)
    out: dict[tuple[int, int], int] = {}
    for i, j in pairs:
        far = np.hypot(*(X[P[i]] - X[P[j]]).T) >= D
        out[(i, j)] = int(np.argmax(far)) if far.any() else P.shape[1]
    return out


def pair_threshold(pairs: PairThresholds, ends: Mapping[tuple[int, int], int], D: float, i: int, j: int,
                   k: int, m: int) -> float:
    """The separation between ``i``'s region at step ``k`` and ``j``'s at step ``m``: ``d_0`` if the pair is
    exempt and ``min(k, m) <= tau``, else ``D`` (symmetric in the two, non-decreasing in each step)."""
    key = (i, j) if i < j else (j, i)
    d0 = pairs.get(key)
    return d0 if d0 is not None and min(k, m) <= ends[key] else D


def point_segment(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """``d(p, [a, b])``, scalar (the solver's inner loop: plain floats beat numpy on one pair)."""
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    if den == 0.0:
        return hypot(px - ax, py - ay)
    u = ((px - ax) * dx + (py - ay) * dy) / den
    u = 0.0 if u < 0.0 else 1.0 if u > 1.0 else u
    return hypot(px - ax - u * dx, py - ay - u * dy)


def segment_segment(a: tuple[float, float], b: tuple[float, float], c: tuple[float, float],
                    e: tuple[float, float]) -> float:
    """``d([a, b], [c, e])``, scalar: 0 if they properly cross, else the least endpoint-to-segment distance."""
    ax, ay = a
    bx, by = b
    cx, cy = c
    ex, ey = e
    d1 = (ex - cx) * (ay - cy) - (ey - cy) * (ax - cx)
    d2 = (ex - cx) * (by - cy) - (ey - cy) * (bx - cx)
    d3 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    d4 = (bx - ax) * (ey - ay) - (by - ay) * (ex - ax)
    if d1 * d2 < 0.0 and d3 * d4 < 0.0:
        return 0.0
    return min(
        point_segment(ax, ay, cx, cy, ex, ey),
        point_segment(bx, by, cx, cy, ex, ey),
        point_segment(cx, cy, ax, ay, bx, by),
        point_segment(ex, ey, ax, ay, bx, by),
    )


def segment_distances(p0: Array, p1: Array, q0: Array, q1: Array) -> Array:
    """All distances between segments ``[p0, p1] (S, 2)`` and ``[q0, q1] (E, 2)`` -> ``(S, E)`` (degenerate
    segments are points); :mod:`control.geometry`'s exact segment distance."""
    return segment_segment_distance(p0, p1, q0, q1)


def paired_segment_distances(p0: Array, p1: Array, q0: Array, q1: Array) -> Array:
    """``d([p0_k, p1_k], [q0_k, q1_k])`` for each ``k`` -> ``(K,)`` (all ``(K, 2)``; elementwise, not all pairs)."""
    p0, p1, q0, q1 = (np.asarray(x, dtype=float) for x in (p0, p1, q0, q1))
    d = np.minimum.reduce([point_segment_distance(p0, q0, q1), point_segment_distance(p1, q0, q1),
                           point_segment_distance(q0, p0, p1), point_segment_distance(q1, p0, p1)])
    r, sv, qp = p1 - p0, q1 - q0, q0 - p0

    def cross(u: Array, v: Array) -> Array:
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    den = cross(r, sv)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(qp, sv) / den
        u = cross(qp, r) / den
    crossing = (den != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    return np.where(crossing, 0.0, d)


def points_to_segment(points: Array, a: Array, b: Array) -> Array:
    """``d(points (P, 2), [a, b])`` -> ``(P,)``."""
    return np.asarray(point_segment_distance(points, a, b), dtype=float)


class ConflictRule:
    """The rule on one roadmap, with what the solver's inner loop needs precomputed (lazily, per move).

    * :meth:`conflict` -- the rule above for moves ``(u1 -> v1)`` and ``(u2 -> v2)`` (memoised);
    * :meth:`blocking` -- the vertices ``w`` with ``d(x_w, [x_u, x_v]) < D``: a robot standing there
      cannot stay while ``u -> v`` is executed (``u`` itself excluded);
    * :meth:`nearby` -- the vertices within ``D + L/2`` of the segment, ``L`` the longest roadmap edge:
      a robot whose move comes within ``D`` of ``u -> v`` has its start or its end there (every point of
      a segment of length ``l <= L`` is within ``l/2`` of an end).
    """

    def __init__(self, xy: Array, separation: float, longest_edge: float) -> None:
        from scipy.spatial import cKDTree

        self.xy = np.asarray(xy, dtype=float)
        self.pts: list[tuple[float, float]] = [(float(x), float(y)) for x, y in self.xy]
        self.D = float(separation)
        self.reach = self.D + 0.5 * float(longest_edge)
        self._tree = cKDTree(self.xy)
        self._conflict: dict[tuple[int, int, int, int], bool] = {}
        self._near: dict[tuple[int, int], tuple[list[int], list[int]]] = {}

    def _around(self, u: int, v: int) -> tuple[list[int], list[int]]:
        key = (u, v) if u <= v else (v, u)
        hit = self._near.get(key)
        if hit is None:
            a, b = self.xy[u], self.xy[v]
            half = 0.5 * float(np.hypot(*(b - a)))
            cand = np.asarray(self._tree.query_ball_point(0.5 * (a + b), half + self.reach), dtype=np.int64)
            d = points_to_segment(self.xy[cand], a, b) if len(cand) else np.zeros(0)
            near = sorted(int(w) for w in cand[d < self.reach])
            block = sorted(int(w) for w in cand[d < self.D])
            hit = (near, block)
            self._near[key] = hit
        return hit

    def nearby(self, u: int, v: int) -> list[int]:
        """Vertices whose robots may conflict with the move ``u -> v`` (see the class docstring)."""
        return self._around(u, v)[0]

    def blocking(self, u: int, v: int) -> list[int]:
        """Vertices ``w != u`` whose point is closer than ``D`` to ``[x_u, x_v]`` (``v`` included if ``v != u``)."""
        return [w for w in self._around(u, v)[1] if w != u]

    def conflict(self, u1: int, v1: int, u2: int, v2: int) -> bool:
        """Whether the moves ``u1 -> v1`` and ``u2 -> v2`` of two robots at one step conflict."""
        key = (u1, v1, u2, v2)
        hit = self._conflict.get(key)
        if hit is None:
            hit = moves_conflict(self.pts, self.D, u1, v1, u2, v2)
            self._conflict[key] = hit
            self._conflict[(u2, v2, u1, v1)] = hit
        return hit


def moves_conflict(pts: list[tuple[float, float]], D: float, u1: int, v1: int, u2: int, v2: int) -> bool:
    """The conflict rule of the module docstring, on points ``pts`` indexed by vertex id."""
    if v1 == v2:
        return True
    p_u1, p_v1, p_u2, p_v2 = pts[u1], pts[v1], pts[u2], pts[v2]
    if hypot(p_v1[0] - p_v2[0], p_v1[1] - p_v2[1]) < D:
        return True
    j_follows = u1 != v1 and point_segment(*p_u1, *p_u2, *p_v2) < D
    i_follows = u2 != v2 and point_segment(*p_u2, *p_u1, *p_v1) < D
    if j_follows and i_follows:  # a swap, or as good as one
        return True
    if j_follows:
        return point_segment(*p_v1, *p_u2, *p_v2) < D
    if i_follows:
        return point_segment(*p_v2, *p_u1, *p_v1) < D
    return segment_segment(p_u1, p_v1, p_u2, p_v2) < D


def follows(xy: Array, D: float, cur: NDArray[np.int64], nxt: NDArray[np.int64],
            pair_D: PairThresholds | None = None) -> list[list[int]]:
    """For each agent ``j``, the agents it follows in the step ``cur -> nxt``: the moving ``i`` with
    ``d(s_j, x_i(t-1)) < D`` (``pair_D[(i, j)]`` instead of ``D`` for the pairs it names, each at most ``D``)."""
    moving = np.flatnonzero(cur != nxt)
    out: list[list[int]] = [[] for _ in range(len(cur))]
    if len(moving) < 2:
        return out
    from scipy.spatial import cKDTree

    a, b = xy[cur[moving]], xy[nxt[moving]]
    tree = cKDTree(a)
    half = 0.5 * np.hypot(*(b - a).T)
    for k, j in enumerate(moving):
        cand = np.asarray(tree.query_ball_point(0.5 * (a[k] + b[k]), half[k] + D), dtype=np.int64)
        cand = cand[cand != k]
        if len(cand):
            dist = points_to_segment(a[cand], a[k], b[k])
            if pair_D:
                thr = np.array([pair_D.get((min(int(j), int(moving[c])), max(int(j), int(moving[c]))), D)
                                for c in cand])
            else:
                thr = np.full(len(cand), D)
            out[int(j)] = [int(moving[c]) for c in cand[dist < thr]]
    return out


def follow_cycle(xy: Array, D: float, cur: NDArray[np.int64], nxt: NDArray[np.int64],
                 pair_D: PairThresholds | None = None) -> list[int] | None:
    """Agents of a cycle of follows in one step (``a`` follows ``b`` follows ... follows ``a``): a rotation,
    which the follow rule's execution (start only once the one ahead has arrived) would deadlock.
    ``None`` if there is none (depth-first search)."""
    ahead = follows(xy, D, np.asarray(cur), np.asarray(nxt), pair_D)
    state = [0] * len(ahead)  # 0 new, 1 on the stack, 2 done
    for s in range(len(ahead)):
        if state[s] or not ahead[s]:
            continue
        stack = [(s, iter(ahead[s]))]
        path = [s]
        state[s] = 1
        while stack:
            k, it = stack[-1]
            nxt_k = next(it, None)
            if nxt_k is None:
                stack.pop()
                path.pop()
                state[k] = 2
            elif state[nxt_k] == 1:
                return path[path.index(nxt_k):]
            elif state[nxt_k] == 0:
                state[nxt_k] = 1
                stack.append((nxt_k, iter(ahead[nxt_k])))
                path.append(nxt_k)
    return None


#: A rotation (a cycle of follows) is driven as a train -- each robot released up to the separation from what the
#: one ahead has left of its move (:meth:`coordination.coordinator.Coordinator.release`) -- if, whatever the
#: progress, the robot furthest behind may always go ``TRAIN_ADVANCE`` further [m], the one ahead being taken
#: ``TRAIN_BACK`` behind where it is (the Coordinator's ``reach``).
TRAIN_ADVANCE, TRAIN_BACK, TRAIN_SAMPLES = 0.15, 0.05, 20


def trainable(a: tuple[float, float], b: tuple[float, float], p: tuple[float, float], q: tuple[float, float],
              D: float) -> bool:
    """Whether a robot moving ``a -> b`` can follow one moving ``p -> q`` in a train: for every fraction ``f``
    of the leader's move done, the follower's move up to ``f`` (plus ``TRAIN_ADVANCE``) keeps ``D`` from the
    rest of the leader's (from ``f``, less ``TRAIN_BACK``).  Checked on ``f_k = k / TRAIN_SAMPLES``, pairing
    the follower's end at ``f_{k+1}`` with the leader's start at ``f_k``: the distance only grows as the
    follower's prefix shrinks or the leader's rest does, so this covers every ``f`` in between."""
    lj, li = hypot(b[0] - a[0], b[1] - a[1]), hypot(q[0] - p[0], q[1] - p[1])
    if lj < 1e-9 or li < 1e-9:
        return False
    for k in range(TRAIN_SAMPLES):
        u = min(1.0, (k + 1) / TRAIN_SAMPLES + TRAIN_ADVANCE / lj)
        w = max(0.0, k / TRAIN_SAMPLES - TRAIN_BACK / li)
        end = (a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]))
        rest = (p[0] + w * (q[0] - p[0]), p[1] + w * (q[1] - p[1]))
        if segment_segment(a, end, rest, q) < D:
            return False
    return True


def tight_rotation(xy: Array, D: float, cur: NDArray[np.int64], nxt: NDArray[np.int64],
                   pair_D: PairThresholds | None = None) -> list[int] | None:
    """Agents of a cycle of follows in one step that cannot be driven as a train (None if there is none).

    A rotation can, if it is a simple ring (each member follows exactly one other member), none of its pairs
    is exempt (``pair_D``), and each member can follow the one ahead (:func:`trainable`): then the one
    furthest behind can always go on, so the ring never stops for good."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    ahead = follows(xy, D, np.asarray(cur), np.asarray(nxt), pair_D)
    edges = [(j, i) for j, lead in enumerate(ahead) for i in lead]
    if not edges:
        return None
    N = len(ahead)
    src, dst = np.array(edges).T
    graph = coo_matrix((np.ones(len(edges)), (src, dst)), shape=(N, N))
    _, label = connected_components(graph, directed=True, connection="strong")
    pts = np.asarray(xy, dtype=float)
    for comp in np.unique(label):
        members = np.flatnonzero(label == comp).tolist()
        if len(members) < 2:
            continue
        inside = set(members)
        for j in members:
            lead = [i for i in ahead[j] if i in inside]
            key = (min(j, lead[0]), max(j, lead[0])) if lead else None
            if len(lead) != 1 or (pair_D and key in pair_D):
                return members
            i = lead[0]
            a, b, p, q = pts[cur[j]], pts[nxt[j]], pts[cur[i]], pts[nxt[i]]
            if not trainable((a[0], a[1]), (b[0], b[1]), (p[0], p[1]), (q[0], q[1]), D):
                return members
    return None


def prefix_clear(a: tuple[float, float], b: tuple[float, float], p: tuple[float, float], q: tuple[float, float],
                 D: float) -> float:
    """The largest ``u`` in [0, 1] such that every point of ``[a, a + u (b - a)]`` is at least ``D`` from the
    segment ``[p, q]`` (0 if ``a`` itself is not).  The points closer than ``D`` form a capsule: the discs of
    radius ``D`` round ``p`` and ``q`` and the rectangle between them.  ``u`` is where the line ``a + u (b - a)``
    first enters one of the three (each convex: a quadratic for a disc, slab clipping for the rectangle)."""
    if point_segment(a[0], a[1], p[0], p[1], q[0], q[1]) < D:
        return 0.0
    dx, dy = b[0] - a[0], b[1] - a[1]
    enter = 1.0
    for cx, cy in (p, q):
        # |a + u d - c|^2 = D^2
        fx, fy = a[0] - cx, a[1] - cy
        A = dx * dx + dy * dy
        B = 2.0 * (fx * dx + fy * dy)
        C = fx * fx + fy * fy - D * D
        disc = B * B - 4.0 * A * C
        if A > 1e-18 and disc > 0.0:
            root = (-B - disc ** 0.5) / (2.0 * A)
            if 0.0 <= root < enter:
                enter = root
    ex, ey = q[0] - p[0], q[1] - p[1]
    L = hypot(ex, ey)
    if L > 1e-12:
        ux, uy = ex / L, ey / L
        # Along the segment s in [0, L], across it |t| < D: clip u in [0, enter] to both slabs.
        s0, s1 = (a[0] - p[0]) * ux + (a[1] - p[1]) * uy, dx * ux + dy * uy
        t0, t1 = -(a[0] - p[0]) * uy + (a[1] - p[1]) * ux, -dx * uy + dy * ux
        lo, hi = 0.0, enter
        for v0, v1, low, high in ((s0, s1, 0.0, L), (t0, t1, -D, D)):
            if abs(v1) < 1e-18:
                if not (low <= v0 <= high):
                    lo, hi = 1.0, 0.0
                    break
                continue
            u_a, u_b = (low - v0) / v1, (high - v0) / v1
            if u_a > u_b:
                u_a, u_b = u_b, u_a
            lo, hi = max(lo, u_a), min(hi, u_b)
        if lo < hi:
            enter = min(enter, lo)
    return max(0.0, min(1.0, enter))
