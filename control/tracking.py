"""Trajectory tracking: Kanayama's law on a time-parameterised reference.

A reference (virtual) unicycle moves with ``x_r' = v_r cos(theta_r)``,
``y_r' = v_r sin(theta_r)``, ``theta_r' = omega_r`` (thesis eq. 3.8).  The
posture error expressed in the robot frame (eq. 3.9) is::

    [e_x]   [ cos(theta)  sin(theta)] [x_r - x]
    [e_y] = [-sin(theta)  cos(theta)] [y_r - y],     e_theta = wrap(theta_r - theta)

and Kanayama's law (Kanayama 1991, thesis eq. 3.11) is::

    v     = v_r cos(e_theta) + K_x e_x
    omega = omega_r + v_r (K_y e_y + K_theta sin(e_theta))

With the Lyapunov function (eq. 3.13)::

    V = 1/2 (e_x^2 + e_y^2) + (1 - cos(e_theta)) / K_y

the closed loop gives ``V' = -K_x e_x^2 - (K_theta / K_y) v_r sin^2(e_theta) <= 0``
(eq. 3.14) for ``K_x, K_y, K_theta > 0`` and ``v_r >= 0`` (inputs unclipped).

Every function is vectorised: poses are arrays ``[..., 3]`` of ``(x, y, theta)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from control.unicycle import UnicycleLimits, clip_inputs, wrap_angle

__all__ = [
    "Trajectory",
    "KanayamaGains",
    "tracking_errors",
    "kanayama",
    "lyapunov",
    "track",
]


@dataclass(frozen=True)
class Trajectory:
    """A time-parameterised reference for a unicycle (what planners produce).

    Fields (1-D arrays of the same length ``N >= 1``, SI units):

    * ``t`` -- sample times [s], strictly increasing;
    * ``x``, ``y`` -- reference position [m] at ``t``;
    * ``theta`` -- reference heading [rad] at ``t`` (any branch; it is unwrapped
      before interpolation, so consecutive samples must differ by less than pi);
    * ``v`` -- reference linear speed [m/s] at ``t`` (``>= 0`` for tracking);
    * ``omega`` -- reference angular speed [rad/s] at ``t``.

    :meth:`at` interpolates linearly between samples.  Outside ``[t[0], t[-1]]``
    the reference is the first / last pose held still (``v = omega = 0``), so a
    tracker parks the robot at the end of the path.
    """

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    theta: NDArray[np.float64]
    v: NDArray[np.float64]
    omega: NDArray[np.float64]
    _unwrapped: NDArray[np.float64] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        names = ("t", "x", "y", "theta", "v", "omega")
        arrays = [np.atleast_1d(np.asarray(getattr(self, n), dtype=float)) for n in names]
        n = arrays[0].shape
        if any(a.ndim != 1 or a.shape != n for a in arrays):
            raise ValueError("Trajectory fields must be 1-D arrays of the same length")
        if n[0] == 0 or np.any(np.diff(arrays[0]) <= 0):
            raise ValueError("Trajectory.t must be non-empty and strictly increasing")
        for name, a in zip(names, arrays):
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        object.__setattr__(self, "_unwrapped", np.unwrap(arrays[3]))

    @property
    def duration(self) -> float:
        """``t[-1] - t[0]`` [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def poses(self) -> NDArray[np.float64]:
        """The samples as poses ``[N, 3]``."""
        return np.stack([self.x, self.y, self.theta], axis=-1)

    def knots(self, tol: float = 1e-9) -> Trajectory:
        """The same reference from fewer samples: those where it bends (a sample ``k`` is dropped when every
        field at ``k`` is the linear interpolation of ``k - 1`` and ``k + 1``, within ``tol``), so
        :meth:`at` gives the same everywhere for a piecewise-linear reference (turns in place, straight
        drives, waits: what a timed plan is)."""
        if len(self.t) < 3:
            return self
        fields = np.stack([self.x, self.y, self._unwrapped, self.v, self.omega])
        w = (self.t[1:-1] - self.t[:-2]) / (self.t[2:] - self.t[:-2])
        between = fields[:, :-2] + w * (fields[:, 2:] - fields[:, :-2])
        keep = np.ones(len(self.t), bool)
        keep[1:-1] = np.any(np.abs(fields[:, 1:-1] - between) > tol, axis=0)
        return Trajectory(self.t[keep], self.x[keep], self.y[keep], self._unwrapped[keep], self.v[keep],
                          self.omega[keep])

    def at(self, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Reference ``(pose_r [..., 3], v_r, omega_r)`` at time(s) ``t`` (any shape)."""
        tq = np.asarray(t, dtype=float)
        x = np.interp(tq, self.t, self.x)
        y = np.interp(tq, self.t, self.y)
        theta = wrap_angle(np.interp(tq, self.t, self._unwrapped))
        inside = (tq >= self.t[0]) & (tq <= self.t[-1])
        v = np.where(inside, np.interp(tq, self.t, self.v), 0.0)
        omega = np.where(inside, np.interp(tq, self.t, self.omega), 0.0)
        return np.stack([x, y, theta], axis=-1), v, omega


@dataclass(frozen=True)
class KanayamaGains:
    """Positive gains of Kanayama's law (``K_x`` [1/s], ``K_y`` [1/m^2], ``K_theta`` [1/m])."""

    k_x: float = 1.0
    k_y: float = 4.0
    k_theta: float = 2.0


def tracking_errors(pose: ArrayLike, pose_r: ArrayLike) -> NDArray[np.float64]:
    """Posture error ``[..., 3] = (e_x, e_y, e_theta)`` in the robot frame (eq. 3.9)."""
    p = np.asarray(pose, dtype=float)
    r = np.asarray(pose_r, dtype=float)
    dx = r[..., 0] - p[..., 0]
    dy = r[..., 1] - p[..., 1]
    c, s = np.cos(p[..., 2]), np.sin(p[..., 2])
    e_x = c * dx + s * dy
    e_y = -s * dx + c * dy
    e_theta = wrap_angle(r[..., 2] - p[..., 2])
    return np.stack(np.broadcast_arrays(e_x, e_y, e_theta), axis=-1)


def kanayama(
    pose: ArrayLike,
    pose_r: ArrayLike,
    v_r: ArrayLike,
    omega_r: ArrayLike,
    gains: KanayamaGains = KanayamaGains(),
    limits: UnicycleLimits | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Kanayama's tracking command ``(v, omega)`` (eq. 3.11), clipped to ``limits`` if given::

        v     = v_r cos(e_theta) + K_x e_x
        omega = omega_r + v_r (K_y e_y + K_theta sin(e_theta))
    """
    e = tracking_errors(pose, pose_r)
    e_x, e_y, e_theta = e[..., 0], e[..., 1], e[..., 2]
    v_r = np.asarray(v_r, dtype=float)
    v = v_r * np.cos(e_theta) + gains.k_x * e_x
    omega = np.asarray(omega_r, dtype=float) + v_r * (gains.k_y * e_y + gains.k_theta * np.sin(e_theta))
    if limits is None:
        return v, omega
    return clip_inputs(v, omega, limits.v_max, limits.omega_max)


def lyapunov(errors: ArrayLike, k_y: float = KanayamaGains.k_y) -> NDArray[np.float64]:
    """``V = 1/2 (e_x^2 + e_y^2) + (1 - cos(e_theta)) / K_y`` (eq. 3.13) of errors ``[..., 3]``."""
    e = np.asarray(errors, dtype=float)
    return 0.5 * (e[..., 0] ** 2 + e[..., 1] ** 2) + (1.0 - np.cos(e[..., 2])) / k_y


def track(
    trajectory: Trajectory,
    t: ArrayLike,
    pose: ArrayLike,
    gains: KanayamaGains = KanayamaGains(),
    limits: UnicycleLimits | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Sample ``trajectory`` at time ``t`` and return Kanayama's ``(v, omega)`` for ``pose``."""
    pose_r, v_r, omega_r = trajectory.at(t)
    return kanayama(pose, pose_r, v_r, omega_r, gains, limits)
