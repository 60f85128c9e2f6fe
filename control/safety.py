"""Collision guard: the largest safe forward speed, a last check on whatever controller drives.

Every controller (tracking, limit cycles, formation) aims somewhere; none of them alone sees all
there is (a limit cycle round a person ignores the rack behind it). The guard is the last word:
it only ever slows the translation, never steers, and turning on the spot is always allowed (a
disc's footprint does not change when it turns).

A disc robot of radius ``R`` at ``p`` with heading ``theta`` and commanded forward speed ``v``
moves, over a short horizon ``h`` and to first order, to ``p + s e`` with ``e = (cos theta,
sin theta)`` and ``s = v h``. Its gap to

* a disc of centre ``c``, radius ``r``, moving at ``u`` (a person; robots are taken as standing)::

      g(s) = |p + s e - (c + u h)| - r - R

* a wall seen at its nearest point ``q``: the half-plane beyond ``q`` facing the robot (exact for
  a straight wall, on the safe side at a convex corner), with ``n = (q - p) / |q - p|``::

      g(s) = (q - p) . n - s (e . n) - R

A speed is *admissible* when, for every thing, ``g(v h) >= min_gap`` or ``g(v h) >= g(0)`` (it ends
no closer than standing still would leave it: a robot already too close may always move away).
:func:`admissible_speed` returns the largest admissible speed among ``v k / steps``,
``k = steps .. 0``; ``0`` is admissible by definition.

Two robots that both guard their commands stay apart: each keeps ``min_gap`` from where the other
*is*, and the other moves by at most ``v_max dt`` meanwhile, so ``min_gap > v_max dt`` (0.05 m at
1 m/s and 20 Hz) keeps their discs from touching.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["admissible_speed"]


def admissible_speed(pose: ArrayLike, v: float, *, radius: float, horizon: float = 0.1, min_gap: float = 0.05,
                     discs: ArrayLike | None = None, disc_velocities: ArrayLike | None = None,
                     disc_gaps: ArrayLike | None = None, walls: ArrayLike | None = None,
                     steps: int = 10) -> float:
    """The largest admissible speed in ``[0, v]`` (``[v, 0]`` backwards), see the module docstring.

    ``discs``: ``(n, 3)`` rows ``x, y, r``; ``disc_velocities``: ``(n, 2)`` (default standing);
    ``disc_gaps``: the ``min_gap`` of each disc (default ``min_gap``, e.g. more for robots, whose
    motion is not known); ``walls``: ``(m, 2)`` nearest points of walls.
    """
    if v == 0.0:
        return 0.0
    x, y, theta = (float(a) for a in np.asarray(pose, dtype=float)[:3])
    p = np.array([x, y])
    e = np.array([np.cos(theta), np.sin(theta)]) * np.sign(v)
    s = abs(v) * horizon * np.arange(steps, -1, -1) / steps  # candidate displacements, largest first
    admissible = np.ones(steps + 1, dtype=bool)
    d = np.zeros((0, 3)) if discs is None else np.asarray(discs, dtype=float).reshape(-1, 3)
    if len(d):
        u = np.zeros((len(d), 2)) if disc_velocities is None else np.asarray(disc_velocities, float).reshape(-1, 2)
        need = np.broadcast_to(np.asarray(min_gap if disc_gaps is None else disc_gaps, float), (len(d),))
        c = d[:, :2] + u * horizon
        moved = p[None, None, :] + s[:, None, None] * e[None, None, :] - c[None, :, :]  # (k, n, 2)
        g = np.hypot(moved[..., 0], moved[..., 1]) - d[None, :, 2] - radius
        admissible &= np.all((g >= need[None, :]) | (g >= g[-1][None, :]), axis=1)  # g[-1]: s = 0
    nearest = np.zeros((0, 2)) if walls is None else np.asarray(walls, dtype=float).reshape(-1, 2)
    if len(nearest):
        q = nearest - p[None, :]
        distance = np.hypot(q[:, 0], q[:, 1])
        n = q / np.maximum(distance, 1e-9)[:, None]
        g = distance[None, :] - s[:, None] * (n @ e)[None, :] - radius
        admissible &= np.all((g >= min_gap) | (g >= g[-1][None, :]), axis=1)
    k = int(np.argmax(admissible))  # the first (largest) admissible; s = 0 always is
    return float(v) if k == 0 else float(v) * (steps - k) / steps
