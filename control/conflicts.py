"""Supervisor conflict resolution between planned paths (thesis ch. 7, algorithm 2).

Model
-----
Robot ``i`` asks to follow path ``P_i``.  The supervisor time-parameterises it
at a constant speed ``v`` from a start time ``τ`` (before ``τ`` the robot waits
at its start, after arrival it stays at its goal — it is still there):

    p_i(t) = P_i(clip(v (t - τ), 0, L_i))      (arc-length parameterisation).

Every robot carries a *safety disc* of radius ``r`` (0.7 m in the thesis:
"intersections de leurs zones de sécurité (rayon de 70 cm autour des
robots)").  Two robots **conflict** when their discs intersect at the same
time:

    |p_i(t) - p_j(t)| < 2 r     for some t.

Resolution (FIFO)
-----------------
Requests are served in arrival order.  The first is granted at ``v_max``.
Each later one is checked against all granted ones; if it conflicts, its
speed is lowered: the discrete levels ``v_max·k/K`` (``k = K … 1``) are tried
from the top and the first conflict-free level ``v_k`` is refined by bisection
on ``[v_k, v_{k+1}]`` (the largest conflict-free speed below the first
conflicting one, to ``speed_tolerance``).  If no level works, or only one
below ``SLOWEST · v_max`` (a crawl), the start is delayed by multiples of
``delay_step`` (each with the same speed search) and the choice that arrives
first wins, up to the time by which every granted robot has arrived; after that the world is
static, so a remaining conflict (a granted robot parked on the path, or two
overlapping starts) cannot be solved by timing: the request is **refused**
(the robot stays at its start, and later requests must avoid it there).

Certified, not just sampled
---------------------------
Positions are compared on a time grid of step ``dt``.  ``|p_i - p_j|`` changes
at most at rate ``v_i + v_j <= 2 V``, so between two samples it can dip at most
``V·dt`` below the sampled values; a candidate is accepted only if every
sampled distance is ``>= 2r + V·dt``, which guarantees ``>= 2r`` in continuous
time.

Neighbour search
----------------
Granted paths whose bounding boxes (grown by ``2r``) do not overlap the new
path's box are skipped; :func:`neighbour_pairs` finds all pairs of robots
closer than a radius at a same sample by spatial hashing of ``(t, cell)`` keys
(cells of the radius' size, the 3×3 cells around), ``O(N T)`` instead of
``O(N² T)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from control.planning import path_length, time_parameterise
from control.tracking import Trajectory

SAFETY_RADIUS = 0.7
"""Thesis safety radius around each robot [m]; discs conflict below ``2 * SAFETY_RADIUS``."""
SLOWEST = 0.25
"""Below this fraction of ``v_max`` a slowed start is weighed against delayed ones (earliest arrival wins)."""
LEAVING_SLACK = 0.15
"""How much closer than it starts a robot already too close to a parked one may come on its way out [m]."""

__all__ = [
    "SAFETY_RADIUS",
    "authorise",
    "parked_on",
    "TrajectoryConflict",
    "Grant",
    "Resolution",
    "brute_force_pairs",
    "detect_conflicts",
    "neighbour_pairs",
    "positions",
    "resolve",
]


@dataclass(frozen=True)
class TrajectoryConflict:
    """Robots ``i < j`` closer than ``2r`` from ``t_start`` to ``t_end``; closest ``min_distance`` at ``t_min``.
    (What the supervisor draws of it on ``world/conflicts`` is a :class:`world.models.Conflict` zone.)"""

    i: int
    j: int
    t_start: float
    t_end: float
    min_distance: float
    t_min: float
    where: tuple[float, float]  # midpoint of the two robots at ``t_min``


@dataclass(frozen=True)
class Grant:
    """The supervisor's answer to one request (index ``robot`` in FIFO order)."""

    robot: int
    status: Literal["granted", "slowed", "delayed", "refused"]
    speed: float  # 0.0 when refused
    delay: float
    trajectory: (
        Trajectory  # what the robot will do (a robot refused stays at its start)
    )
    conflicts: tuple[
        TrajectoryConflict, ...
    ] = ()  # conflicts its path had at v_max, start 0, with earlier grants


@dataclass(frozen=True)
class Resolution:
    grants: list[Grant]
    conflicts: list[TrajectoryConflict] = field(
        default_factory=list
    )  # all conflicts found at v_max (the "yellow zones")

    @property
    def speeds(self) -> NDArray[np.float64]:
        return np.array([g.speed for g in self.grants])


# --------------------------------------------------------------------------- sampling and neighbours


def positions(
    trajectories: Sequence[Trajectory], times: ArrayLike
) -> NDArray[np.float64]:
    """Positions ``(N, T, 2)`` of every trajectory at ``times`` (held still outside their span)."""
    t = np.asarray(times, dtype=float)
    return np.stack(
        [
            np.column_stack([np.interp(t, tr.t, tr.x), np.interp(t, tr.t, tr.y)])
            for tr in trajectories
        ]
    )


def brute_force_pairs(P: ArrayLike, radius: float) -> NDArray[np.int64]:
    """Pairs ``(K, 2)``, ``i < j``, with ``min_t |P_i(t) - P_j(t)| < radius`` — all pairs, ``O(N² T)``."""
    P = np.asarray(P, dtype=float)
    i, j = np.triu_indices(len(P), 1)
    if len(i) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    d = np.linalg.norm(P[i] - P[j], axis=-1).min(-1)
    return np.column_stack([i, j])[d < radius]


def neighbour_pairs(P: ArrayLike, radius: float) -> NDArray[np.int64]:
    """Same result as :func:`brute_force_pairs` by spatial hashing of ``(time, cell)``.

    Cell size = ``radius``: two points closer than ``radius`` lie in the same
    or adjacent cells.  Samples are sorted by key ``(k, cx, cy)``; for each of
    the 9 neighbouring offsets the matching key range is found with
    ``searchsorted`` and the candidate pairs are expanded, then checked exactly.
    """
    P = np.asarray(P, dtype=float)
    N, T = P.shape[:2]
    if N < 2:
        return np.zeros((0, 2), dtype=np.int64)
    c = np.floor(P / radius).astype(np.int64)
    c -= c.reshape(-1, 2).min(0) - 1  # >= 1, so offsets -1 stay >= 0
    wx, wy = int(c[..., 0].max()) + 2, int(c[..., 1].max()) + 2
    robot = np.repeat(np.arange(N), T)
    k = np.tile(np.arange(T), N)
    cx, cy = c[..., 0].ravel(), c[..., 1].ravel()
    key = (k * wx + cx) * wy + cy
    order = np.argsort(key, kind="stable")
    skey = key[order]
    found = []
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            q = (k * wx + cx + dx) * wy + cy + dy
            lo, hi = np.searchsorted(skey, q, "left"), np.searchsorted(skey, q, "right")
            n = hi - lo
            a = np.repeat(np.arange(len(q)), n)
            # Position inside each range: 0..n-1, via a running index minus each range's start.
            within = np.arange(len(a)) - np.repeat(np.cumsum(n) - n, n)
            b = order[np.repeat(lo, n) + within]
            keep = robot[a] < robot[b]
            a, b = a[keep], b[keep]
            close = (
                np.linalg.norm(P[robot[a], k[a]] - P[robot[b], k[b]], axis=-1) < radius
            )
            found.append(np.column_stack([robot[a][close], robot[b][close]]))
    pairs = np.concatenate(found)
    return np.unique(pairs, axis=0) if len(pairs) else np.zeros((0, 2), dtype=np.int64)


def _conflict(
    i: int,
    j: int,
    times: NDArray[np.float64],
    Pi: NDArray[np.float64],
    Pj: NDArray[np.float64],
    limit: float,
) -> TrajectoryConflict | None:
    d = np.linalg.norm(Pi - Pj, axis=-1)
    bad = np.flatnonzero(d < limit)
    if len(bad) == 0:
        return None
    m = int(np.argmin(d))
    mid = (Pi[m] + Pj[m]) / 2.0
    return TrajectoryConflict(
        min(i, j),
        max(i, j),
        float(times[bad[0]]),
        float(times[bad[-1]]),
        float(d[m]),
        float(times[m]),
        (float(mid[0]), float(mid[1])),
    )


def _time_grid(t_end: float, dt: float) -> NDArray[np.float64]:
    return np.arange(max(2, int(np.ceil(t_end / dt)) + 1), dtype=np.float64) * dt


def detect_conflicts(
    trajectories: Sequence[Trajectory],
    safety_radius: float = SAFETY_RADIUS,
    dt: float | None = None,
) -> list[TrajectoryConflict]:
    """All pairs whose safety discs intersect at a same time (sampled every ``dt``), via :func:`neighbour_pairs`."""
    if len(trajectories) < 2:
        return []
    vmax = max(float(np.max(tr.v)) for tr in trajectories) or 1.0
    step = dt if dt is not None else 0.1 * safety_radius / vmax
    times = _time_grid(max(float(tr.t[-1]) for tr in trajectories), step)
    P = positions(trajectories, times)
    out = []
    for i, j in neighbour_pairs(P, 2.0 * safety_radius):
        c = _conflict(int(i), int(j), times, P[i], P[j], 2.0 * safety_radius)
        if c is not None:
            out.append(c)
    return out


# --------------------------------------------------------------------------- FIFO resolution


def _box(path: NDArray[np.float64], grow: float) -> NDArray[np.float64]:
    return np.concatenate([path.min(0) - grow, path.max(0) + grow])


def resolve(
    paths: Sequence[ArrayLike],
    v_max: float | ArrayLike,
    safety_radius: float = SAFETY_RADIUS,
    *,
    levels: int = 20,
    speed_tolerance: float = 1e-3,
    delay_step: float | None = None,
    dt: float | None = None,
) -> Resolution:
    """FIFO supervisor: grant ``paths`` (``(N_i, >=2)`` each, in request order) with the largest safe speed.

    ``v_max`` is one speed or one per robot.  ``speed_tolerance`` is relative
    to ``v_max``.  ``delay_step`` defaults to a tenth of the granted robots'
    latest arrival time.  The result's trajectories are conflict-free with
    each other (certified as described in the module docstring).
    """
    pts = [np.asarray(p, dtype=float)[:, :2] for p in paths]
    n = len(pts)
    vm = np.broadcast_to(np.asarray(v_max, dtype=float), (n,))
    V = float(vm.max())
    limit = 2.0 * safety_radius
    step = dt if dt is not None else 0.05 * safety_radius / V
    margin = (
        V * step
    )  # Lipschitz bound on the dip between samples (see module docstring)
    # Each box grown by half the accepted distance: boxes apart means never that close.
    boxes = (
        np.array([_box(p, (limit + margin) / 2) for p in pts])
        if n
        else np.zeros((0, 4))
    )
    grants: list[Grant] = []
    found: list[TrajectoryConflict] = []
    granted: list[Trajectory] = []
    granted_ids: list[int] = []

    for r in range(n):
        # Bounding-box prefilter: only granted robots whose swept boxes overlap can conflict.
        lo, hi = boxes[granted_ids, :2], boxes[granted_ids, 2:]
        overlap = (
            np.all((lo <= boxes[r, 2:]) & (boxes[r, :2] <= hi), axis=1)
            if granted_ids
            else np.zeros(0, bool)
        )
        near = [(granted_ids[k], granted[k]) for k in np.flatnonzero(overlap)]
        grant, at_full = _grant(
            r, pts[r], float(vm[r]), near, step, limit, margin, levels, speed_tolerance, delay_step
        )
        found.extend(at_full)
        grants.append(grant)
        tr = grant.trajectory
        granted.append(tr)
        granted_ids.append(r)
    return Resolution(grants, found)


def _grant(
    robot: int,
    path: NDArray[np.float64],
    v_max: float,
    near: list[tuple[int, Trajectory]],
    step: float,
    limit: float,
    margin: float,
    levels: int,
    speed_tolerance: float,
    delay_step: float | None,
    floors: NDArray[np.float64] | None = None,
    min_speed: float = 0.0,
) -> tuple[Grant, list[TrajectoryConflict]]:
    """One FIFO step: the largest safe ``(speed, delay)`` for ``path`` against the granted ``near`` ones
    (``floors``: per near robot, a smaller distance that is enough, see :func:`authorise`)."""
    req = _FastRequest(robot, path, near, step, limit, floors)
    at_full = req.clashes(req.trajectory(v_max, 0.0))
    delays = [0.0]
    if near:
        d_step = delay_step if delay_step is not None else max(req.t_granted / 10.0, step)
        delays += list(np.arange(1, int(np.ceil(req.t_granted / d_step)) + 1) * d_step)
    # A robot parked for good on the path from t_end on: no start later than t_end - s*/v_max can pass.
    latest = req.latest_delay(v_max, limit + margin)
    delays = [d for d in delays if d < latest]
    choice = _largest_free_speed(req, v_max, delays, levels, speed_tolerance, limit + margin,
                                 min_speed=min_speed)
    if choice is None:
        return Grant(robot, "refused", 0.0, 0.0, req.trajectory(0.0, 0.0), tuple(at_full)), at_full
    speed, delay = choice
    status: Literal["granted", "slowed", "delayed", "refused"] = (
        "delayed" if delay > 0 else ("granted" if speed >= v_max else "slowed"))
    return Grant(robot, status, speed, delay, req.trajectory(speed, delay), tuple(at_full)), at_full


def authorise(
    path: ArrayLike,
    v_max: float,
    granted: Sequence[Trajectory],
    safety_radius: float = SAFETY_RADIUS,
    *,
    levels: int = 20,
    speed_tolerance: float = 1e-3,
    delay_step: float | None = None,
    dt: float | None = None,
    min_speed: float = SLOWEST,
) -> Grant:
    """A supervisor serving requests as they come (the on-line form of :func:`resolve`).

    ``path`` starts now, at ``t = 0``; ``granted`` are the trajectories already
    authorised, in that same time frame (one that began in the past has
    ``t[0] < 0``; each is held still outside its span: a robot that arrived
    stays at its goal).  The answer is FIFO's for the request that comes last:
    the largest conflict-free speed, else a delayed start, else ``refused``;
    ``Grant.robot`` is ``len(granted)`` and ``TrajectoryConflict.i`` indexes ``granted``.

    **No crawling.** A speed below ``min_speed · v_max`` (default :data:`SLOWEST`) is never granted:
    in a crowd the only free speed at some start can be a few cm/s, a trajectory of ten minutes that
    every later request then has to keep clear of. Such a request is refused instead; the robot
    asks again a little later, when the others have moved on (the off-line :func:`resolve` keeps
    the thesis' behaviour: any speed above zero).

    **Moving away is always allowed.** A robot that already stands within ``2r`` of one that has
    arrived (``t[-1] <= 0``: parked for good; it got there unsupervised, avoiding something) could
    otherwise never be authorised again: every path starts in conflict. Against such a parked robot
    the requirement is to get no closer than it starts (less :data:`LEAVING_SLACK`: a grid planner's
    path out wiggles by a fraction of its cell) instead of ``2r``.
    """
    pts = np.asarray(path, dtype=float)[:, :2]
    V = max([float(v_max)] + [float(np.max(tr.v)) for tr in granted])
    limit = 2.0 * safety_radius
    step = dt if dt is not None else 0.05 * safety_radius / V
    margin = V * step
    box = _box(pts, (limit + margin) / 2)
    near = []
    for k, tr in enumerate(granted):
        future = tr.t >= 0.0
        xy = np.column_stack([tr.x, tr.y])[future] if future.any() else np.column_stack([tr.x, tr.y])[-1:]
        other = _box(np.vstack([xy, tr.at(0.0)[0][None, :2]]), (limit + margin) / 2)
        if np.all(other[:2] <= box[2:]) and np.all(box[:2] <= other[2:]):
            near.append((k, tr))
    floors = np.full(len(near), np.inf)
    for g, (_, tr) in enumerate(near):
        if float(tr.t[-1]) <= 0.0:
            start_distance = float(np.hypot(pts[0, 0] - tr.x[-1], pts[0, 1] - tr.y[-1]))
            if start_distance < limit + margin:
                floors[g] = start_distance - LEAVING_SLACK
    grant, _ = _grant(
        len(granted), pts, float(v_max), near, step, limit, margin, levels, speed_tolerance, delay_step, floors,
        min_speed
    )
    return grant


def parked_on(
    path: ArrayLike,
    granted: Sequence[Trajectory],
    safety_radius: float = SAFETY_RADIUS,
    margin: float | None = None,
) -> list[int]:
    """Indices of the ``granted`` trajectories whose *final* position is within ``2r + margin`` of ``path``.

    ``margin`` defaults to the sampling margin :func:`authorise` certifies with (``0.05 r``): a robot
    standing between ``2r`` and ``2r + margin`` from the path would otherwise make every timing fail
    while no conflict is reported.

    A robot that has arrived stays there for good: no speed or delay lets another robot pass
    through that place afterwards, and passing before it arrives is a race. A supervisor can refuse
    such a path at once and tell the robot where to plan around (the distance from a point to a
    polyline is exact, so this is not sampled).

    A path that *starts* that close to one of them is on it only if it gets closer still: moving
    away is allowed (as in :func:`authorise`).
    """
    pts = np.asarray(path, dtype=float)[:, :2]
    if len(granted) == 0:
        return []
    ends = np.array([[tr.x[-1], tr.y[-1]] for tr in granted])  # (G, 2)
    if len(pts) == 1:
        d = np.linalg.norm(ends - pts[0], axis=1)
    else:
        a, b = pts[:-1], pts[1:]  # segments (S, 2)
        ab = b - a
        t = np.einsum("gsk,sk->gs", ends[:, None, :] - a[None], ab) / np.maximum(np.einsum("sk,sk->s", ab, ab), 1e-12)
        nearest = a[None] + np.clip(t, 0.0, 1.0)[..., None] * ab[None]  # (G, S, 2)
        d = np.linalg.norm(nearest - ends[:, None, :], axis=-1).min(axis=1)
    extra = 0.05 * safety_radius if margin is None else margin
    limit = 2.0 * safety_radius + extra
    start = np.linalg.norm(ends - pts[0], axis=1)
    leaving = (start < limit) & (d >= start - LEAVING_SLACK)
    return [int(k) for k in np.flatnonzero((d < limit) & ~leaving)]


class _Request:
    """One request checked against the granted robots ``near`` it (sampled once, every ``step``)."""

    def __init__(
        self,
        robot: int,
        path: NDArray[np.float64],
        near: list[tuple[int, Trajectory]],
        step: float,
        limit: float,
        floors: NDArray[np.float64] | None = None,
    ) -> None:
        self.robot, self.path, self.near, self.step, self.limit = (
            robot,
            path,
            near,
            step,
            limit,
        )
        # Per near robot, a distance below the threshold that is enough (moving away from a parked one).
        self.floors = np.full(len(near), np.inf) if floors is None else np.asarray(floors, float)
        self.length = path_length(path)
        # Never negative: granted trajectories that ended in the past stand still from t = 0.
        self.t_granted = max([0.0] + [float(tr.t[-1]) for _, tr in near])
        # After t_granted every granted robot stands still at its last sample.
        self.k_granted = int(np.ceil(self.t_granted / step)) + 1
        times = np.arange(self.k_granted) * step
        self.Pg = (
            positions([tr for _, tr in near], times) if near else np.zeros((0, 1, 2))
        )

    def trajectory(self, speed: float, delay: float) -> Trajectory:
        p = self.path
        if self.length <= 1e-12 or speed <= 0.0:
            return Trajectory(
                np.array([0.0]),
                p[:1, 0],
                p[:1, 1],
                np.zeros(1),
                np.zeros(1),
                np.zeros(1),
            )
        # Constant speed: the vertices alone interpolate exactly.
        return time_parameterise(p, speed, t0=delay, ds=self.length)

    def gaps(
        self, tr: Trajectory
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Times ``(T,)``, the new robot's positions ``(T, 2)``, its distances to the near granted ones ``(G, T)``."""
        times = np.arange(max(self.k_granted, int(np.ceil(float(tr.t[-1]) / self.step)) + 1),
                          dtype=np.float64) * self.step
        Pn = positions([tr], times)[0]
        held = np.concatenate(
            [self.Pg, np.repeat(self.Pg[:, -1:], len(times) - self.k_granted, axis=1)],
            axis=1,
        )
        return times, Pn, np.linalg.norm(held - Pn, axis=-1)

    def clashes(self, tr: Trajectory) -> list[TrajectoryConflict]:
        if not self.near:
            return []
        times, Pn, _ = self.gaps(tr)
        held = positions([t for _, t in self.near], times)
        found = [
            _conflict(g, self.robot, times, held[k], Pn, self.limit)
            for k, (g, _) in enumerate(self.near)
        ]
        return [c for c in found if c is not None]

    def thresholds(self, threshold: float) -> NDArray[np.float64]:
        """The distance required from each near robot: ``threshold``, or its floor if smaller."""
        return np.minimum(threshold, self.floors)

    def free(self, speed: float, delay: float, threshold: float) -> bool:
        return not self.near or bool(
            (self.gaps(self.trajectory(speed, delay))[2] >= self.thresholds(threshold)[:, None]).all()
        )


def _largest_free_speed(
    req: _Request,
    v_max: float,
    delays: list[float],
    levels: int,
    tolerance: float,
    threshold: float,
    slowest: float = SLOWEST,
    min_speed: float = 0.0,
) -> tuple[float, float] | None:
    """``(speed, delay)``: without delay, the largest free speed (levels, then bisection) if it is at
    least ``slowest · v_max`` (the thesis: lower the speed); else, of every delay, the choice that
    arrives first (``delay + L / speed``; a crawl started now can arrive later than a wait at full speed)."""

    def fastest(delay: float) -> float | None:
        speeds = v_max * np.arange(levels, 0, -1) / levels
        for k, v in enumerate(speeds):
            if req.free(float(v), delay, threshold):
                lo, hi = float(v), float(speeds[k - 1]) if k > 0 else float(v)
                # Refine between the first free level and the conflicting one above it.
                while hi - lo > tolerance * v_max:
                    mid = 0.5 * (lo + hi)
                    lo, hi = (mid, hi) if req.free(mid, delay, threshold) else (lo, mid)
                return lo
        return None

    best: tuple[float, float] | None = None
    length = max(req.length, 1e-9)
    for delay in delays:
        if best is not None and delay + length / v_max >= best[1] + length / best[0]:
            break  # no later start can arrive sooner
        speed = fastest(delay)
        if speed is None or speed < min_speed * v_max:
            continue
        if delay == delays[0] and speed >= slowest * v_max:
            return speed, delay
        if best is None or delay + length / speed < best[1] + length / best[0]:
            best = (speed, delay)
    return best


_COARSE = 8


class _FastRequest(_Request):
    """:meth:`_Request.free`'s test, cheaper: squared distances, no ``(G, T, 2)`` concatenation, and every
    8th of the very same samples tried first (a violation there is a violation of the full test)."""

    def __init__(self, robot: int, path: NDArray[np.float64], near: list[tuple[int, Trajectory]], step: float,
                 limit: float, floors: NDArray[np.float64] | None = None) -> None:
        super().__init__(robot, path, near, step, limit, floors)
        self.final = self.Pg[:, -1] if near else np.zeros((0, 2))
        self.Pg_coarse = self.Pg[:, ::_COARSE]

    def free(self, speed: float, delay: float, threshold: float) -> bool:
        if not self.near:
            return True
        tr = self.trajectory(speed, delay)
        k = self.k_granted
        T = max(k, int(np.ceil(float(tr.t[-1]) / self.step)) + 1)
        thr2 = self.thresholds(threshold) ** 2  # (G,)
        times = np.arange(T) * self.step
        Pn = np.column_stack([np.interp(times, tr.t, tr.x), np.interp(times, tr.t, tr.y)])
        if (((self.Pg_coarse - Pn[:k:_COARSE]) ** 2).sum(-1) < thr2[:, None]).any():
            return False
        if T > k and (((Pn[k::_COARSE, None, :] - self.final[None]) ** 2).sum(-1) < thr2[None, :]).any():
            return False
        if (((self.Pg - Pn[:k]) ** 2).sum(-1) < thr2[:, None]).any():
            return False
        if T > k and (((Pn[k:, None, :] - self.final[None]) ** 2).sum(-1) < thr2[None, :]).any():
            return False
        return True

    def latest_delay(self, v_max: float, threshold: float) -> float:
        """No delay from this one on can be free: a granted robot parks for good (from ``t_end``) within
        ``threshold`` of the path at arc length ``s*``, which the new robot cannot reach before
        ``delay + s*/v_max``."""
        if not self.near:
            return np.inf
        P = self.path
        a, b = P[:-1], P[1:]
        ab = b - a
        L2 = np.maximum((ab * ab).sum(1), 1e-24)
        seg_s = np.concatenate([[0.0], np.cumsum(np.sqrt((ab * ab).sum(1)))])
        half = v_max * self.step / 2.0
        bound = np.inf
        limits = self.thresholds(threshold)
        for g, (_, tr) in enumerate(self.near):
            threshold = float(limits[g])
            q = self.final[g]
            t_end = max(float(tr.t[-1]), 0.0)
            u = np.clip(((q - a) * ab).sum(1) / L2, 0.0, 1.0)
            d = np.linalg.norm(a + u[:, None] * ab - q, axis=1)
            m = int(np.argmin(d))
            if d[m] + half < threshold:
                s_star = seg_s[m] + u[m] * np.sqrt(L2[m])
                bound = min(bound, t_end - s_star / v_max + self.step / 2.0)
        return bound
