"""Unicycle kinematics with bounded inputs and exact (arc) integration.

Model (thesis ch. 3, DESIGN.md section 4)::

    x' = v cos(theta),   y' = v sin(theta),   theta' = omega,
    |v| <= v_max,        |omega| <= omega_max.

For inputs held constant over a step ``dt`` the model integrates in closed form
(the robot moves on a circular arc of radius ``v / omega``)::

    theta+ = theta + omega dt
    x+     = x + v/omega (sin(theta+) - sin(theta))
    y+     = y - v/omega (cos(theta+) - cos(theta))

As ``omega -> 0`` this tends to the straight line ``x+ = x + v dt cos(theta)``,
``y+ = y + v dt sin(theta)``.  To avoid dividing by a tiny ``omega`` we write
the arc with the exact identities

    sin(a+b) - sin(a) =  2 cos(a + b/2) sin(b/2)
    cos(a+b) - cos(a) = -2 sin(a + b/2) sin(b/2)

so that ``x+ = x + v dt sinc(omega dt / 2) cos(theta + omega dt / 2)`` (and the
same with ``sin`` for ``y``), where ``sinc(u) = sin(u)/u`` is evaluated with
its Taylor series ``1 - u^2/6`` below a small threshold (selected with
``np.where``).  Every function is vectorised over any leading shape: a pose is
an array ``[..., 3]`` holding ``(x, y, theta)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["UnicycleLimits", "bearing", "clip_inputs", "heading_control", "step", "wrap_angle"]

#: Below this |omega dt / 2| the sinc is replaced by its Taylor expansion.
SMALL_ANGLE = 1e-6


@dataclass(frozen=True)
class UnicycleLimits:
    """Input bounds of a unicycle: ``|v| <= v_max`` [m/s], ``|omega| <= omega_max`` [rad/s]."""

    v_max: float
    omega_max: float

    def clip(self, v: ArrayLike, omega: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Clip ``(v, omega)`` to these bounds (see :func:`clip_inputs`)."""
        return clip_inputs(v, omega, self.v_max, self.omega_max)


@overload
def wrap_angle(angle: float) -> float: ...
@overload
def wrap_angle(angle: ArrayLike) -> NDArray[np.float64]: ...
def wrap_angle(angle: ArrayLike) -> float | NDArray[np.float64]:
    """Wrap angles to ``(-pi, pi]``: ``pi - ((pi - a) mod 2 pi)``.

    A float gives a float, by the same arithmetic in plain Python (Python's ``%`` is ``np.mod``):
    the drivers wrap one bearing at a time, every control period, where numpy's overhead dominates.
    """
    if isinstance(angle, float | int):
        return math.pi - (math.pi - angle) % (2.0 * math.pi)
    a = np.asarray(angle, dtype=float)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def bearing(x: float, y: float, theta: float, target_x: float, target_y: float) -> float:
    """Where ``(target_x, target_y)`` lies seen from the pose ``(x, y, theta)``, in ``(-pi, pi]``:
    ``wrap(atan2(ty - y, tx - x) - theta)`` (0 straight ahead, positive to the left)."""
    return wrap_angle(math.atan2(target_y - y, target_x - x) - theta)


def clip_inputs(
    v: ArrayLike,
    omega: ArrayLike,
    v_max: float | None = None,
    omega_max: float | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Clip ``v`` to ``[-v_max, v_max]`` and ``omega`` to ``[-omega_max, omega_max]``.

    A bound of ``None`` leaves the corresponding input unclipped.
    """
    v_out = np.asarray(v, dtype=np.float64)
    omega_out = np.asarray(omega, dtype=np.float64)
    if v_max is not None:
        v_out = np.clip(v_out, -v_max, v_max)
    if omega_max is not None:
        omega_out = np.clip(omega_out, -omega_max, omega_max)
    return v_out, omega_out


def _sinc(u: NDArray[np.float64]) -> NDArray[np.float64]:
    """``sin(u)/u`` with the series ``1 - u^2/6`` near 0 (no division by ~0)."""
    small = np.abs(u) < SMALL_ANGLE
    safe = np.where(small, 1.0, u)
    return np.where(small, 1.0 - u * u / 6.0, np.sin(safe) / safe)


def step(
    pose: ArrayLike,
    v: ArrayLike,
    omega: ArrayLike,
    dt: float,
    *,
    v_max: float | None = None,
    omega_max: float | None = None,
) -> NDArray[np.float64]:
    """Advance unicycle poses by ``dt`` for constant, clipped inputs (exact arc).

    Parameters
    ----------
    pose : array ``[..., 3]`` of ``(x, y, theta)``.
    v, omega : linear [m/s] and angular [rad/s] speeds, broadcastable to ``pose[..., 0]``.
    dt : step duration [s].
    v_max, omega_max : optional bounds; inputs are clipped first (:func:`clip_inputs`).

    Returns
    -------
    The new poses, shape ``broadcast(pose[..., 0], v, omega).shape + (3,)``, with
    ``theta`` wrapped to ``(-pi, pi]``::

        half = omega dt / 2
        x+ = x + v dt sinc(half) cos(theta + half)
        y+ = y + v dt sinc(half) sin(theta + half)
        theta+ = wrap(theta + omega dt)
    """
    p = np.asarray(pose, dtype=float)
    v, omega = clip_inputs(v, omega, v_max, omega_max)
    x, y, theta = p[..., 0], p[..., 1], p[..., 2]
    half = 0.5 * omega * dt
    chord = v * dt * _sinc(half)  # length of the chord of the arc
    mid = theta + half  # the chord points along the mid-step heading
    x_new = x + chord * np.cos(mid)
    y_new = y + chord * np.sin(mid)
    theta_new = wrap_angle(theta + omega * dt)
    return np.stack(np.broadcast_arrays(x_new, y_new, theta_new), axis=-1)


def heading_control(
    pose: ArrayLike,
    heading: ArrayLike,
    speed: ArrayLike,
    limits: UnicycleLimits,
    *,
    k_heading: float = 3.0,
    heading_rate: ArrayLike = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Turn a desired heading into a bounded unicycle command ``(v, omega)``::

        e     = wrap(heading - theta)
        omega = heading_rate + k_heading e          (feed-forward + proportional)
        v     = speed max(cos e, 0)                 (slow down while turning, never reverse)

    then both are clipped to ``limits``.  ``speed`` is the desired speed along
    the heading (e.g. ``limits.v_max``).
    """
    p = np.asarray(pose, dtype=float)
    e = wrap_angle(np.asarray(heading, dtype=float) - p[..., 2])
    omega = np.asarray(heading_rate, dtype=float) + k_heading * e
    v = np.asarray(speed, dtype=float) * np.maximum(np.cos(e), 0.0)
    return limits.clip(v, omega)
