"""Limit-cycle (orbital) obstacle avoidance (Adouane 2009; thesis Annex A, algorithm 3).

Every obstacle is a disc of centre ``c`` and radius of influence
``R_I = R_obstacle + R_robot + margin``.  In the frame of the obstacle to avoid
(origin ``c``), the robot position ``(xs, ys)`` follows the limit cycle::

    xs' =  s ys + xs (Rc^2 - xs^2 - ys^2)
    ys' = -s xs + ys (Rc^2 - xs^2 - ys^2)

whose unique periodic orbit is the circle of radius ``Rc`` (in polar
coordinates ``r' = r (Rc^2 - r^2)``, ``phi' = -s``): it is reached from inside
and from outside, clockwise for ``s = +1``, counter-clockwise for ``s = -1``.
The desired heading is ``theta = atan2(ys', xs')``.  The field is rotation
invariant, so world-aligned offsets ``p - c`` are used directly.

Algorithm 3 (``(x_O, y_O)``: robot in the obstacle frame whose X axis is
parallel to the line robot -> target)::

    if x_O <= 0: Rc = R_I - xi     (attraction phase, xi << margin)
    else:        Rc = R_I + xi     (repulsion phase: smooth exit)
    if the avoidance was active at t-1: keep the same direction s
    else:        s = +1 if y_O >= 0 else -1      (+1: clockwise)

Choices made here (documented, deterministic):

* **Activation.** An obstacle *hinders* the robot when the segment
  robot -> target meets its influence disc and the robot is within
  ``R_I + detection_range`` of its centre.  The controller is active while some
  obstacle hinders; it avoids the hindering obstacle whose influence boundary is
  nearest (``|p - c| - R_I``).
* **Ties.** Obstacles whose distances are within ``tie_tolerance`` of the
  nearest are equidistant; among them the one whose centre makes the smallest
  angle with the direction robot -> target is chosen, then the lowest index.
* **Direction memory.** ``s`` is kept while the controller stays active, even
  when the nearest obstacle changes, which prevents oscillating between
  obstacles; it is chosen afresh at each activation.
* **U-shaped dead ends.** Obstacles whose influence discs overlap form a
  cluster (connected components); a cluster of several obstacles is replaced
  by one enclosing virtual disc (centre: mean of the member centres; radius:
  ``max |c_i - centre| + R_I,i``), which has no cavity to get trapped in.  A
  cluster is not merged when the robot or the target lies inside its enclosing
  disc (the members are then avoided one by one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from control.unicycle import UnicycleLimits, heading_control

__all__ = [
    "LimitCycleParams",
    "limit_cycle_field",
    "obstacle_frame",
    "cycle_radius",
    "avoidance_direction",
    "merge_overlapping",
    "hindering",
    "nearest_obstacle",
    "LimitCycleAvoider",
]


@dataclass(frozen=True)
class LimitCycleParams:
    """Parameters: ``R_I = radius + robot_radius + margin``; ``xi`` [m] with ``0 < xi < margin``."""

    robot_radius: float = 0.2
    margin: float = 0.3
    xi: float = 0.05
    detection_range: float = np.inf
    tie_tolerance: float = 1e-9
    merge_clusters: bool = True

    def __post_init__(self) -> None:
        if not 0.0 < self.xi < self.margin:
            raise ValueError("need 0 < xi < margin")


def limit_cycle_field(
    xs: ArrayLike, ys: ArrayLike, rc: ArrayLike, s: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Limit-cycle vector field ``(xs', ys')`` (vectorised)::

    xs' = s ys + xs (Rc^2 - xs^2 - ys^2),   ys' = -s xs + ys (Rc^2 - xs^2 - ys^2)
    """
    xs = np.asarray(xs, dtype=float)
    ys = np.asarray(ys, dtype=float)
    radial = np.asarray(rc, dtype=float) ** 2 - xs * xs - ys * ys
    s = np.asarray(s, dtype=float)
    return s * ys + xs * radial, -s * xs + ys * radial


def obstacle_frame(robot_xy: ArrayLike, target_xy: ArrayLike, centres: ArrayLike) -> NDArray[np.float64]:
    """Robot coordinates ``[..., 2] = (x_O, y_O)`` in each obstacle frame (X axis along robot -> target)."""
    p = np.asarray(robot_xy, dtype=float)
    g = np.asarray(target_xy, dtype=float)
    c = np.asarray(centres, dtype=float)
    u = g - p
    u = u / max(float(np.hypot(u[0], u[1])), 1e-12)
    d = p - c
    return np.stack([d[..., 0] * u[0] + d[..., 1] * u[1], -d[..., 0] * u[1] + d[..., 1] * u[0]], axis=-1)


def cycle_radius(x_o: ArrayLike, r_influence: ArrayLike, xi: float) -> NDArray[np.float64]:
    """``Rc = R_I - xi`` if ``x_O <= 0`` (attraction) else ``R_I + xi`` (repulsion)."""
    return np.where(np.asarray(x_o) <= 0.0, np.asarray(r_influence) - xi, np.asarray(r_influence) + xi)


def avoidance_direction(y_o: ArrayLike) -> NDArray[np.float64]:
    """``s = +1`` (clockwise) if ``y_O >= 0`` else ``-1`` (counter-clockwise)."""
    return np.where(np.asarray(y_o) >= 0.0, 1.0, -1.0)


def merge_overlapping(
    centres: ArrayLike,
    r_influence: ArrayLike,
    keep_outside: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Replace clusters of overlapping influence discs by enclosing discs.

    Returns ``(centres [K, 2], radii [K])``: singletons unchanged, then one
    enclosing disc per cluster, unless a point of ``keep_outside [P, 2]`` (the
    robot, the target) lies inside it, in which case its members stay separate.
    """
    c = np.asarray(centres, dtype=float).reshape(-1, 2)
    r = np.asarray(r_influence, dtype=float).reshape(-1)
    if len(c) < 2:
        return c, r
    dist = np.linalg.norm(c[:, None, :] - c[None, :, :], axis=-1)
    reach = dist <= r[:, None] + r[None, :]
    while True:  # transitive closure of the overlap relation
        nxt = (reach.astype(int) @ reach.astype(int)) > 0
        if np.array_equal(nxt, reach):
            break
        reach = nxt
    labels = np.argmax(reach, axis=1)  # smallest member index labels a cluster
    pts = np.zeros((0, 2)) if keep_outside is None else np.asarray(keep_outside, dtype=float).reshape(-1, 2)
    out_c: list[np.ndarray] = []
    out_r: list[float] = []
    for lab in np.unique(labels):
        idx = np.flatnonzero(labels == lab)
        centre = c[idx].mean(axis=0)
        radius = float(np.max(np.linalg.norm(c[idx] - centre, axis=1) + r[idx]))
        blocked = np.any(np.linalg.norm(pts - centre, axis=1) <= radius)
        if len(idx) == 1 or blocked:
            out_c.extend(c[idx])
            out_r.extend(r[idx])
        else:
            out_c.append(centre)
            out_r.append(radius)
    return np.array(out_c).reshape(-1, 2), np.array(out_r)


def hindering(
    robot_xy: ArrayLike, target_xy: ArrayLike, centres: ArrayLike, r_influence: ArrayLike
) -> NDArray[np.bool_]:
    """Mask of obstacles whose influence disc meets the segment robot -> target."""
    p = np.asarray(robot_xy, dtype=float)
    g = np.asarray(target_xy, dtype=float)
    c = np.asarray(centres, dtype=float).reshape(-1, 2)
    seg = g - p
    length2 = max(float(seg @ seg), 1e-24)
    t = np.clip(((c - p) @ seg) / length2, 0.0, 1.0)
    closest = p + t[:, None] * seg
    return np.linalg.norm(c - closest, axis=1) < np.asarray(r_influence, dtype=float)


def nearest_obstacle(
    robot_xy: ArrayLike,
    target_xy: ArrayLike,
    centres: ArrayLike,
    r_influence: ArrayLike,
    candidates: ArrayLike | None = None,
    tie_tolerance: float = 1e-9,
) -> int | None:
    """Index of the obstacle to avoid among ``candidates`` (mask), or ``None``.

    Nearest influence boundary ``|p - c| - R_I``; ties (within ``tie_tolerance``)
    broken by the smallest angle between robot -> centre and robot -> target,
    then by the lowest index.
    """
    p = np.asarray(robot_xy, dtype=float)
    c = np.asarray(centres, dtype=float).reshape(-1, 2)
    mask = np.ones(len(c), bool) if candidates is None else np.asarray(candidates, bool)
    if not mask.any():
        return None
    d = np.linalg.norm(c - p, axis=1) - np.asarray(r_influence, dtype=float)
    d = np.where(mask, d, np.inf)
    near = d <= d.min() + tie_tolerance
    to_target = np.asarray(target_xy, dtype=float) - p
    to_c = c - p
    cos_angle = (to_c @ to_target) / np.maximum(np.linalg.norm(to_c, axis=1) * np.linalg.norm(to_target), 1e-24)
    angle = np.where(near, np.arccos(np.clip(cos_angle, -1.0, 1.0)), np.inf)
    best = angle <= angle.min() + tie_tolerance
    return int(np.flatnonzero(best)[0])


class LimitCycleAvoider:
    """Algorithm 3 with its memory: the avoidance direction is kept while active.

    Attributes ``active`` (bool) and ``direction`` (``+1`` clockwise, ``-1``
    counter-clockwise, ``0`` when inactive) describe the current state.
    """

    def __init__(self, params: LimitCycleParams = LimitCycleParams()) -> None:
        self.params = params
        self.active = False
        self.direction = 0.0

    def reset(self) -> None:
        """Forget the direction (the next activation chooses it afresh)."""
        self.active = False
        self.direction = 0.0

    def desired_heading(
        self, robot_xy: ArrayLike, target_xy: ArrayLike, centres: ArrayLike, radii: ArrayLike
    ) -> float | None:
        """Desired heading ``atan2(ys', xs')`` around the obstacle to avoid, or ``None`` if none hinders.

        ``centres [M, 2]`` and physical ``radii [M]`` of the obstacles.
        """
        prm = self.params
        p = np.asarray(robot_xy, dtype=float)
        g = np.asarray(target_xy, dtype=float)
        c = np.asarray(centres, dtype=float).reshape(-1, 2)
        r_i = np.asarray(radii, dtype=float).reshape(-1) + prm.robot_radius + prm.margin
        if prm.merge_clusters:
            c, r_i = merge_overlapping(c, r_i, keep_outside=np.stack([p, g]))
        near = np.linalg.norm(c - p, axis=1) <= r_i + prm.detection_range
        k = nearest_obstacle(p, g, c, r_i, hindering(p, g, c, r_i) & near, prm.tie_tolerance)
        if k is None:
            self.reset()
            return None
        x_o, y_o = obstacle_frame(p, g, c[k])
        if not self.active:
            self.direction = float(avoidance_direction(y_o))
            self.active = True
        rc = cycle_radius(x_o, r_i[k], prm.xi)
        dx, dy = limit_cycle_field(p[0] - c[k, 0], p[1] - c[k, 1], rc, self.direction)
        return float(np.arctan2(dy, dx))

    def command(
        self,
        pose: ArrayLike,
        target_xy: ArrayLike,
        centres: ArrayLike,
        radii: ArrayLike,
        limits: UnicycleLimits,
        *,
        k_heading: float = 3.0,
        k_goal: float = 1.0,
        goal_tolerance: float = 0.05,
    ) -> tuple[float, float]:
        """Bounded ``(v, omega)``: the limit cycle while active, else straight to the target.

        Speed is ``min(v_max, k_goal * distance to target)`` (zero within
        ``goal_tolerance``); the heading is tracked with :func:`heading_control`.
        """
        p = np.asarray(pose, dtype=float)
        g = np.asarray(target_xy, dtype=float)
        dist = float(np.hypot(*(g - p[:2])))
        if dist <= goal_tolerance:
            return 0.0, 0.0
        heading = self.desired_heading(p[:2], g, centres, radii)
        if heading is None:
            heading = float(np.arctan2(g[1] - p[1], g[0] - p[0]))
        speed = min(limits.v_max, k_goal * dist)
        v, w = heading_control(p, heading, speed, limits, k_heading=k_heading)
        return float(v), float(w)
