"""Potential fields: attraction to a (moving) target, repulsion from obstacles (Khatib 1986).

Attractive potential and force toward the goal ``g`` (``k_att > 0``)::

    U_att = 1/2 k_att |p - g|^2,                  F_att = -k_att (p - g)

Repulsive potential of a disc obstacle (centre ``c``, radius ``R``) at
clearance ``rho = |p - c| - R``, active within the influence distance ``rho_0``::

    U_rep = 1/2 eta (1/rho - 1/rho_0)^2           if rho <= rho_0, else 0
    F_rep = eta (1/rho - 1/rho_0) (1/rho^2) (p - c)/|p - c|

The robot follows ``F = F_att + sum F_rep`` (= ``-grad U``): the desired
heading is ``atan2(F_y, F_x)``.  Like every plain potential field this has
local minima (e.g. inside a U-shaped obstacle); the limit-cycle controller
(:mod:`control.limit_cycle`) or a numerical potential planner are the remedies.

Attraction to a moving target ``p_T`` of velocity ``v_T`` uses velocity
feed-forward::

    u = v_T + k_att (p_T - p),    heading = atan2(u_y, u_x),   speed = |u|

so the position error decays like ``exp(-k_att t)`` for a holonomic point,
and the unicycle follows it with :func:`control.unicycle.heading_control`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from control.unicycle import UnicycleLimits, heading_control

__all__ = [
    "PotentialParams",
    "attractive_force",
    "repulsive_force",
    "potential",
    "field_command",
    "pursuit_command",
]

#: Clearances below this are treated as this (avoids the singularity at contact).
MIN_CLEARANCE = 1e-6


@dataclass(frozen=True)
class PotentialParams:
    """``k_att`` [1/s], ``eta`` (repulsion gain), ``rho_0`` influence distance [m] from the surface."""

    k_att: float = 1.0
    eta: float = 0.5
    rho_0: float = 1.0


def attractive_force(p: ArrayLike, goal: ArrayLike, k_att: float) -> NDArray[np.float64]:
    """``F_att = -k_att (p - g)`` for positions ``[..., 2]``."""
    return -k_att * (np.asarray(p, dtype=float) - np.asarray(goal, dtype=float))


def _clearance(p: NDArray[np.float64], centres: NDArray[np.float64], radii: NDArray[np.float64]):
    d = p[..., None, :] - centres  # [..., M, 2]
    dist = np.maximum(np.linalg.norm(d, axis=-1), 1e-12)
    rho = np.maximum(dist - radii, MIN_CLEARANCE)
    return d, dist, rho


def repulsive_force(
    p: ArrayLike, centres: ArrayLike, radii: ArrayLike, eta: float, rho_0: float
) -> NDArray[np.float64]:
    """``sum_i eta (1/rho_i - 1/rho_0) / rho_i^2 * (p - c_i)/|p - c_i|`` over obstacles within ``rho_0``."""
    p = np.asarray(p, dtype=float)
    c = np.asarray(centres, dtype=float).reshape(-1, 2)
    d, dist, rho = _clearance(p, c, np.asarray(radii, dtype=float).reshape(-1))
    mag = np.where(rho <= rho_0, eta * (1.0 / rho - 1.0 / rho_0) / rho**2, 0.0)
    return np.sum((mag / dist)[..., None] * d, axis=-2)


def potential(
    p: ArrayLike, goal: ArrayLike, centres: ArrayLike, radii: ArrayLike, params: PotentialParams = PotentialParams()
) -> NDArray[np.float64]:
    """Total potential ``U = U_att + sum U_rep`` at positions ``[..., 2]``."""
    p = np.asarray(p, dtype=float)
    u_att = 0.5 * params.k_att * np.sum((p - np.asarray(goal, dtype=float)) ** 2, axis=-1)
    c = np.asarray(centres, dtype=float).reshape(-1, 2)
    _, _, rho = _clearance(p, c, np.asarray(radii, dtype=float).reshape(-1))
    u_rep = np.where(rho <= params.rho_0, 0.5 * params.eta * (1.0 / rho - 1.0 / params.rho_0) ** 2, 0.0)
    return u_att + np.sum(u_rep, axis=-1)


def field_command(
    pose: ArrayLike,
    goal: ArrayLike,
    centres: ArrayLike,
    radii: ArrayLike,
    limits: UnicycleLimits,
    params: PotentialParams = PotentialParams(),
    *,
    k_heading: float = 3.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Reactive avoidance command: follow ``F = F_att + F_rep`` at speed ``min(|F|, v_max)``."""
    pose = np.asarray(pose, dtype=float)
    f = attractive_force(pose[..., :2], goal, params.k_att) + repulsive_force(
        pose[..., :2], centres, radii, params.eta, params.rho_0
    )
    heading = np.arctan2(f[..., 1], f[..., 0])
    return heading_control(pose, heading, np.linalg.norm(f, axis=-1), limits, k_heading=k_heading)


def pursuit_command(
    pose: ArrayLike,
    target: ArrayLike,
    target_velocity: ArrayLike,
    limits: UnicycleLimits,
    *,
    k_att: float = 1.0,
    k_heading: float = 3.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Attraction to a fixed (``target_velocity = 0``) or moving target: ``u = v_T + k_att (p_T - p)``."""
    pose = np.asarray(pose, dtype=float)
    u = np.asarray(target_velocity, dtype=float) + attractive_force(pose[..., :2], target, k_att)
    heading = np.arctan2(u[..., 1], u[..., 0])
    return heading_control(pose, heading, np.linalg.norm(u, axis=-1), limits, k_heading=k_heading)
