"""Path planning: start pose -> goal pose -> a collision-free, time-parameterised path.

Three planners share one contract (:class:`PlanResult`: ``ok``, the poses,
and a ``reason`` when ``ok`` is false — never a partial path reported as a
success); :func:`plan` wraps the recommended one and raises :class:`NoPath`.

1. :func:`plan_potential_field` — the thesis' planner (ch. 3, fig. 3.8):
   gradient descent on ``U = U_att + U_rep``,

       U_att(q) = ½ k_att |q - g|²                         (conic beyond d*),
       U_rep(q) = ½ η (1/ρ(q) - 1/ρ₀)²  if ρ(q) < ρ₀, else 0,
       ρ(q)     = d(q) - R   (gap between the robot's disc and the obstacles),
       q_{k+1}  = q_k - α ∇U/|∇U|.

   It gets trapped where ``∇U = 0`` away from the goal (U-shaped obstacles,
   mazes).  A trap is detected — the descent stops making progress over a
   window of steps — and reported as ``ok=False, reason="local minimum ..."``.

2. :func:`plan_navigation_function` — numerical potential field in the
   spirit of Barraquand & Latombe (1992): a Dijkstra wavefront ``D`` over
   the free cells of the configuration space (see :mod:`control.grid`), which
   has no local minimum but the goal; its steepest descent is followed, then

   * shortcut: from each kept vertex jump to the farthest later vertex whose
     straight segment keeps ``R + c`` from the *true* obstacles (exact check);
   * corner cutting (Chaikin): replace a corner ``p`` by ``p + t(p₋ - p)`` and
     ``p + t(p₊ - p)`` only if the new chord keeps the clearance, so the
     smoothed path is still provably collision-free.

3. :func:`plan_astar` — optimal 8-connected grid path on the same grid (the
   benchmark's reference), optionally shortcut the same way.

:func:`time_parameterise` turns a path into a :class:`control.tracking.Trajectory`
at a maximum speed (and, optionally, acceleration and turn-rate limits).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from control.geometry import (
    Array,
    Circle,
    Obstacle,
    Obstacles,
    ObstacleSet,
    Polygon,
    bounds_of,
    distance_gradient,
    obstacle_set,
    segment_clearance,
    signed_distance,
    wall,
)
from control.grid import (
    OccupancyGrid,
    astar,
    descend,
    navigation_function,
    occupancy_grid,
)
from control.tracking import Trajectory

__all__ = [
    "Circle",
    "NoPath",
    "PlanResult",
    "Polygon",
    "cut_corners",
    "path_length",
    "plan",
    "plan_astar",
    "plan_navigation_function",
    "plan_potential_field",
    "shortcut",
    "time_parameterise",
    "wall",
]


class NoPath(Exception):
    """No collision-free path with the requested clearance; the message says why."""


@dataclass(frozen=True)
class PlanResult:
    """Outcome of a planner: ``ok`` and poses ``(N, 3)``, or ``ok=False`` and a ``reason``.

    When ``ok`` is false ``path`` holds what was explored (e.g. the descent up
    to the local minimum) for display only: it does not reach the goal.
    """

    ok: bool
    path: Array
    reason: str = ""
    iterations: int = 0
    info: dict[str, float] = field(default_factory=dict)

    @property
    def length(self) -> float:
        return path_length(self.path)

    def unwrap(self) -> Array:
        """The poses, or :class:`NoPath` with the reason."""
        if not self.ok:
            raise NoPath(self.reason)
        return self.path


def path_length(path: ArrayLike) -> float:
    """Sum of the segment lengths of a polyline ``(N, >=2)``."""
    p = np.asarray(path, dtype=float)[:, :2]
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def _poses(points: Array, start: Array, goal: Array) -> Array:
    """Poses along ``points (N, 2)``: start/goal headings at the ends, the direction of travel between."""
    seg = np.diff(points, axis=0)
    heading = np.arctan2(seg[:, 1], seg[:, 0]) if len(seg) else np.zeros(0)
    theta = (
        np.concatenate([[start[2]], heading[1:], [goal[2]]])
        if len(points) > 1
        else np.array([goal[2]])
    )
    return np.column_stack([points, theta])


def _as_pose(p: ArrayLike) -> Array:
    a = np.asarray(p, dtype=float).ravel()
    return np.array([a[0], a[1], a[2] if len(a) > 2 else 0.0])


# --------------------------------------------------------------------------- (a) plain potential field


def plan_potential_field(
    start: ArrayLike,
    goal: ArrayLike,
    obstacles: Obstacles,
    robot_radius: float,
    clearance: float = 0.0,
    *,
    k_att: float = 1.0,
    d_star: float = 2.0,
    eta: float = 1.0,
    rho0: float = 1.0,
    step: float = 0.05,
    goal_tolerance: float | None = None,
    max_iterations: int = 5000,
    stall_window: int = 50,
) -> PlanResult:
    """Thesis potential-field planner (gradient descent); reports local minima instead of looping.

    Stops with ``ok=False`` when

    * the net displacement over ``stall_window`` steps is below
      ``stall_window·step/10`` away from the goal (oscillation in a local
      minimum of ``U``) or ``∇U`` vanishes: ``reason`` starts with ``"local minimum"``;
    * ``max_iterations`` are exhausted: ``"iteration limit"``;
    * the descent comes closer than ``R + c`` to an obstacle: ``"clearance violated"``.
    """
    s, g = _as_pose(start), _as_pose(goal)
    obstacles = obstacle_set(obstacles)  # packed once: U is evaluated at every step
    tol = step if goal_tolerance is None else goal_tolerance
    need = robot_radius + clearance
    q = s[:2].copy()
    trail = [q.copy()]

    def fail(reason: str, k: int) -> PlanResult:
        return PlanResult(False, _poses(np.array(trail), s, g), reason, k)

    if signed_distance(q, obstacles) < need:
        return fail(
            f"start ({q[0]:.2f}, {q[1]:.2f}) is closer than R + c = {need:.2f} to an obstacle",
            0,
        )
    for k in range(1, max_iterations + 1):
        e = q - g[:2]
        dist = float(np.hypot(*e))
        if dist <= tol:
            trail.append(g[:2].copy())
            points = np.array(trail)
            if segment_clearance(points[-2:-1], points[-1:], obstacles)[0] < need:
                return fail("clearance violated on the last step", k)
            return PlanResult(True, _poses(points, s, g), "", k)
        # Attractive gradient: quadratic near the goal, conic (bounded) far from it.
        grad = k_att * e if dist <= d_star else k_att * d_star * e / dist
        rho = float(signed_distance(q, obstacles)) - robot_radius
        if rho < rho0:
            grad = grad - eta * (1.0 / rho - 1.0 / rho0) / rho**2 * distance_gradient(
                q, obstacles
            )
        norm = float(np.hypot(*grad))
        if norm < 1e-9:
            return fail(
                f"local minimum at ({q[0]:.2f}, {q[1]:.2f}): the gradient vanishes {dist:.2f} m from the goal",
                k,
            )
        q = q - step * min(1.0, dist / step) * grad / norm
        if signed_distance(q, obstacles) < need:
            return fail(f"clearance violated at ({q[0]:.2f}, {q[1]:.2f})", k)
        trail.append(q.copy())
        if (
            k >= stall_window
            and np.hypot(*(q - trail[-1 - stall_window])) < stall_window * step / 10.0
        ):
            return fail(
                f"local minimum at ({q[0]:.2f}, {q[1]:.2f}): the descent oscillates {dist:.2f} m from the goal",
                k,
            )
    return fail(f"iteration limit ({max_iterations}) reached", max_iterations)


# --------------------------------------------------------------------------- smoothing


def shortcut(points: ArrayLike, obstacles: Obstacles, required: float) -> Array:
    """String pulling: from each kept vertex jump to a far vertex reachable by a free chord.

    Two passes, both keeping only chords whose exact segment clearance is
    ``>= required`` (``[p_i, p_{i+1}]`` is taken as free: the input path is).

    1. Galloping on the dense input: from ``i`` test ``j = i + 1, i + 2, i + 4, …``
       at once, then bisect between the last free and the first blocked
       offset — ``O(log N)`` chords per kept vertex instead of ``O(N)``.
    2. Greedy on the (short) result: from ``i`` all later vertices are tested
       at once and the farthest free one is kept.
    """
    p = np.asarray(points, dtype=float)[:, :2]
    obstacles = obstacle_set(obstacles)

    def free(i: int, js: NDArray[np.int64]) -> NDArray[np.bool_]:
        src = np.repeat(p[i : i + 1], len(js), 0)
        return (js == i + 1) | (segment_clearance(src, p[js], obstacles) >= required)

    keep, i, n = [0], 0, len(p)
    while i < n - 1:
        steps = 2 ** np.arange(int(np.log2(n - 1 - i)) + 1)
        ok = free(i, i + steps)
        if ok.all():
            lo, hi = (
                int(steps[-1]),
                n - i,
            )  # last free offset, first offset known blocked (or past the end)
            if free(i, np.array([n - 1]))[0]:
                lo = hi = n - 1 - i
        else:
            k = int(np.argmin(ok))  # first blocked offset
            lo, hi = int(steps[k - 1]), int(steps[k])
        while hi - lo > 1:
            mid = (lo + hi) // 2
            lo, hi = (mid, hi) if free(i, np.array([i + mid]))[0] else (lo, mid)
        i += lo
        keep.append(i)
    p = p[keep]
    keep, i = [0], 0
    while i < len(p) - 1:
        j = np.arange(i + 1, len(p))
        i = int(j[np.flatnonzero(free(i, j))[-1]])
        keep.append(i)
    return p[keep]


def cut_corners(
    points: ArrayLike,
    obstacles: Obstacles,
    required: float,
    iterations: int = 3,
    t: float = 0.25,
) -> Array:
    """Chaikin corner cutting that keeps clearance ``required``.

    Corner ``p_k`` becomes ``a = p_k + t(p_{k-1} - p_k)``, ``b = p_k + t(p_{k+1} - p_k)``.
    The pieces ``[p_{k-1}, a]`` and ``[b, p_{k+1}]`` lie on the old path, so
    only the new chord ``[a, b]`` is checked; corners whose chord would come
    too close keep their old vertex.  Ends are kept.
    """
    p = np.asarray(points, dtype=float)[:, :2]
    obstacles = obstacle_set(obstacles)
    for _ in range(iterations):
        if len(p) < 3:
            break
        mid = p[1:-1]
        a = mid + t * (p[:-2] - mid)
        b = mid + t * (p[2:] - mid)
        ok = segment_clearance(a, b, obstacles) >= required
        # New vertex list: for each corner either (a, b) or the old corner.
        pieces = [p[:1]]
        for k in range(len(mid)):
            pieces.append(np.stack([a[k], b[k]]) if ok[k] else mid[k : k + 1])
        pieces.append(p[-1:])
        p = np.concatenate(pieces)
    return p


# --------------------------------------------------------------------------- (b) navigation function, A*


@dataclass(frozen=True)
class _Problem:
    start: Array
    goal: Array
    grid: OccupancyGrid
    need: float
    obstacles: ObstacleSet


def _problem(
    start: ArrayLike,
    goal: ArrayLike,
    obstacles: Sequence[Obstacle],
    robot_radius: float,
    clearance: float,
    bounds: tuple[float, float, float, float] | None,
    resolution: float,
    reach: float = 0.0,
) -> _Problem:
    s, g = _as_pose(start), _as_pose(goal)
    need = robot_radius + clearance
    if isinstance(obstacles, ObstacleSet):
        raise TypeError(
            "pass the obstacles themselves (the planning bounds are computed from them)"
        )
    for name, p in (("start", s), ("goal", g)):
        d = float(signed_distance(p[:2], obstacles))
        if d < need:
            raise NoPath(
                f"{name} ({p[0]:.2f}, {p[1]:.2f}) is {d:.2f} m from an obstacle, less than R + c = {need:.2f}"
            )
    if bounds is None:
        # The obstacles' box, the start and the goal, plus room to go round.
        xmin, ymin, xmax, ymax = (
            bounds_of(obstacles) if obstacles else (s[0], s[1], s[0], s[1])
        )
        pad = 2.0 * need + 2.0 * resolution
        bounds = (
            min(xmin, s[0], g[0]) - pad,
            min(ymin, s[1], g[1]) - pad,
            max(xmax, s[0], g[0]) + pad,
            max(ymax, s[1], g[1]) + pad,
        )
    if not all(
        bounds[0] + need <= p[0] <= bounds[2] - need
        and bounds[1] + need <= p[1] <= bounds[3] - need
        for p in (s, g)
    ):
        raise NoPath("start or goal is outside the planning bounds (minus R + c)")
    grid = occupancy_grid(obstacles, bounds, resolution, need, reach)
    return _Problem(s, g, grid, need, obstacle_set(obstacles))


def _attach(
    pb: _Problem, point: Array, radius_cells: int = 3
) -> tuple[np.ndarray, Array]:
    """Free cells near ``point`` joined to it by a free straight segment: ``(cells (K, 2), distances (K,))``."""
    i0, j0 = pb.grid.cell_of(point)
    r = radius_cells
    ii, jj = np.mgrid[i0 - r : i0 + r + 1, j0 - r : j0 + r + 1]
    cells = np.stack([ii.ravel(), jj.ravel()], axis=1)
    rows, cols = pb.grid.shape
    inside = (
        (cells[:, 0] >= 0)
        & (cells[:, 0] < rows)
        & (cells[:, 1] >= 0)
        & (cells[:, 1] < cols)
    )
    cells = cells[inside]
    cells = cells[pb.grid.free[cells[:, 0], cells[:, 1]]]
    if len(cells) == 0:
        return cells, np.zeros(0)
    centres = pb.grid.centres(cells)
    ok = (
        segment_clearance(
            np.repeat(point[None, :2], len(cells), 0), centres, pb.obstacles
        )
        >= pb.need
    )
    cells, centres = cells[ok], centres[ok]
    return cells, np.linalg.norm(centres - point[:2], axis=1)


def _finish(
    pb: _Problem,
    cells: np.ndarray,
    smooth: bool,
    iterations: int,
    info: dict[str, float],
) -> PlanResult:
    pts = np.vstack([pb.start[:2], pb.grid.centres(cells), pb.goal[:2]])
    if smooth:
        pts = shortcut(pts, pb.obstacles, pb.need)
        pts = cut_corners(pts, pb.obstacles, pb.need)
    # Drop repeated points (e.g. a start exactly on a cell centre).
    keep = np.concatenate(
        [[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-12]
    )
    keep[-1] = True
    pts = pts[keep]
    return PlanResult(True, _poses(pts, pb.start, pb.goal), "", iterations, info)


def plan_navigation_function(
    start: ArrayLike,
    goal: ArrayLike,
    obstacles: Sequence[Obstacle],
    robot_radius: float,
    clearance: float = 0.0,
    *,
    resolution: float = 0.1,
    bounds: tuple[float, float, float, float] | None = None,
    obstacle_weight: float = 0.0,
    influence: float = 1.0,
    smooth: bool = True,
) -> PlanResult:
    """Steepest descent on a grid navigation function (no local minima), then shortcut and smooth.

    ``obstacle_weight > 0`` adds a distance-to-obstacle term: entering a cell
    costs ``1 + w·max(0, 1 - (d - R - c)/influence)``, which keeps the raw
    path away from walls (the field stays free of local minima).  Raises
    nothing: failures come back as ``ok=False`` with the reason.
    """
    try:
        reach = influence if obstacle_weight > 0.0 else 0.0
        pb = _problem(
            start, goal, obstacles, robot_radius, clearance, bounds, resolution, reach
        )
    except NoPath as e:
        return PlanResult(False, np.zeros((0, 3)), str(e))
    goal_cells, goal_d = _attach(pb, pb.goal)
    if len(goal_cells) == 0:
        return PlanResult(
            False,
            np.zeros((0, 3)),
            "no free grid cell can be joined to the goal (refine the resolution)",
        )
    gcell = tuple(goal_cells[np.argmin(goal_d)])
    cost = None
    if obstacle_weight > 0.0:
        gap = pb.grid.distance - pb.need
        cost = 1.0 + obstacle_weight * np.clip(1.0 - gap / influence, 0.0, 1.0)
    start_cells, start_d = _attach(pb, pb.start)
    if len(start_cells) == 0:
        return PlanResult(
            False,
            np.zeros((0, 3)),
            "no free grid cell can be joined to the start (refine the resolution)",
        )
    stop = [(int(i), int(j)) for i, j in start_cells]
    D = navigation_function(pb.grid, gcell, cost, stop_at=stop)
    total = D[start_cells[:, 0], start_cells[:, 1]] + start_d
    k = int(np.argmin(total))
    if not np.isfinite(total[k]):
        return PlanResult(
            False,
            np.zeros((0, 3)),
            f"the goal is not reachable from the start: no corridor of width 2(R + c) = {2 * pb.need:.2f} m "
            f"(+ grid margin {resolution / np.sqrt(2):.2f} m) joins them",
        )
    cells = descend(D, tuple(start_cells[k]))
    if tuple(cells[-1]) != gcell:  # cannot happen for a Dijkstra field; guard anyway
        return PlanResult(
            False, np.zeros((0, 3)), "steepest descent stopped before the goal"
        )
    return _finish(pb, cells, smooth, len(cells), {"cells": float(pb.grid.free.size)})


def plan_astar(
    start: ArrayLike,
    goal: ArrayLike,
    obstacles: Sequence[Obstacle],
    robot_radius: float,
    clearance: float = 0.0,
    *,
    resolution: float = 0.1,
    bounds: tuple[float, float, float, float] | None = None,
    smooth: bool = False,
) -> PlanResult:
    """Optimal 8-connected path on the same configuration-space grid (raw unless ``smooth``)."""
    try:
        pb = _problem(
            start, goal, obstacles, robot_radius, clearance, bounds, resolution
        )
    except NoPath as e:
        return PlanResult(False, np.zeros((0, 3)), str(e))
    (sc, sd), (gc, gd) = _attach(pb, pb.start), _attach(pb, pb.goal)
    if len(sc) == 0 or len(gc) == 0:
        return PlanResult(
            False,
            np.zeros((0, 3)),
            "no free grid cell can be joined to the start or the goal",
        )
    cells = astar(pb.grid, tuple(sc[np.argmin(sd)]), tuple(gc[np.argmin(gd)]))
    if cells is None:
        return PlanResult(
            False,
            np.zeros((0, 3)),
            "the goal is not reachable from the start on the grid",
        )
    return _finish(pb, cells, smooth, len(cells), {})


# --------------------------------------------------------------------------- time parameterisation


def time_parameterise(
    path: ArrayLike,
    v_max: float,
    *,
    a_max: float | None = None,
    omega_max: float | None = None,
    ds: float | None = None,
    t0: float = 0.0,
) -> Trajectory:
    """Trajectory along a polyline at speed ``<= v_max``.

    Samples: the vertices plus points every ``ds`` of arc length (so linear
    interpolation stays *on* the path and keeps its clearance).  Speed profile

        v(s) = min(v_max, ω_max/|κ(s)|),
        then, with ``a_max``, forward/backward passes
        v_{k+1} <= sqrt(v_k² + 2 a_max Δs),  v_k <= sqrt(v_{k+1}² + 2 a_max Δs),
        from rest to rest;

    times ``Δt_k = 2 Δs_k / (v_k + v_{k+1})`` (exact for constant
    acceleration between samples); ``θ`` is the direction of travel,
    ``ω = Δθ/Δt``.  Without ``a_max`` the robot moves at ``v_max`` from
    ``t0`` (the thesis' supervisor model).
    """
    p = np.asarray(path, dtype=float)[:, :2]
    keep = np.concatenate([[True], np.linalg.norm(np.diff(p, axis=0), axis=1) > 1e-12])
    p = p[keep]
    if len(p) == 1:
        th = (
            float(np.asarray(path, dtype=float)[0, 2])
            if np.asarray(path).shape[1] > 2
            else 0.0
        )
        return Trajectory(
            np.array([t0]), p[:, 0], p[:, 1], np.array([th]), np.zeros(1), np.zeros(1)
        )
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s_vert = np.concatenate([[0.0], np.cumsum(seg)])
    L = s_vert[-1]
    step = ds if ds is not None else max(L / 500.0, 1e-3)
    s = np.union1d(s_vert, np.arange(0.0, L, step))
    s = s[np.concatenate([[True], np.diff(s) > 1e-9])]
    s[-1] = L
    x, y = np.interp(s, s_vert, p[:, 0]), np.interp(s, s_vert, p[:, 1])
    dx, dy = np.diff(x), np.diff(y)
    heading = np.arctan2(dy, dx)
    theta = np.unwrap(np.concatenate([heading, heading[-1:]]))
    d_s = np.diff(s)
    v = np.full(len(s), float(v_max))
    if omega_max is not None:
        # Curvature at a sample: turn to the next heading over the mean adjacent step.
        dth = np.abs(np.diff(theta))
        kappa = np.zeros(len(s))
        kappa[1:-1] = dth[1:] / (0.5 * (d_s[:-1] + d_s[1:]))
        with np.errstate(divide="ignore"):
            v = np.minimum(v, np.where(kappa > 0, omega_max / kappa, np.inf))
    if a_max is not None:
        v[0] = v[-1] = 0.0
        for k in range(len(s) - 1):
            v[k + 1] = min(v[k + 1], np.sqrt(v[k] ** 2 + 2 * a_max * d_s[k]))
        for k in range(len(s) - 2, -1, -1):
            v[k] = min(v[k], np.sqrt(v[k + 1] ** 2 + 2 * a_max * d_s[k]))
    dt = 2.0 * d_s / np.maximum(v[:-1] + v[1:], 1e-12)
    t = t0 + np.concatenate([[0.0], np.cumsum(dt)])
    omega = np.concatenate([np.diff(theta) / dt, [0.0]])
    return Trajectory(t, x, y, theta, v, omega)


def plan(
    start: ArrayLike,
    goal: ArrayLike,
    obstacles: Sequence[Obstacle],
    robot_radius: float,
    v_max: float,
    clearance: float = 0.0,
    *,
    a_max: float | None = None,
    omega_max: float | None = None,
    resolution: float = 0.1,
    bounds: tuple[float, float, float, float] | None = None,
) -> Trajectory:
    """Plan with the navigation function and time-parameterise; :class:`NoPath` if there is none."""
    path = plan_navigation_function(
        start,
        goal,
        obstacles,
        robot_radius,
        clearance,
        resolution=resolution,
        bounds=bounds,
    ).unwrap()
    return time_parameterise(path, v_max, a_max=a_max, omega_max=omega_max)
