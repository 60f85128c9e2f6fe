"""Where a person walking to and fro will be: their walk's known ends, learned from where they were.

People in a building pace the same ways again and again (a corridor, a door, between two desks). A
person at ``p`` walking at ``v`` (speed ``s = |v|``, direction ``u = v / s``) along a way whose known
ends lie ``a <= 0`` behind and ``b > 0`` ahead along ``u`` (the furthest points seen of them on that
line) turns at each end, so ``tau`` seconds from now they are at

    p + (a + w(-a + s tau)) u,      w(d) = d mod 2L  if that is <= L,  else 2L - (d mod 2L),    L = b - a,

a triangle wave between the ends. Before they have come back from the end ahead (``b`` unknown) they
are taken to walk straight on, ``p + v tau``. Both are guesses; a caller that must not be wrong checks
both (:func:`positions`).
"""

from __future__ import annotations

import numpy as np

#: Points of the trail this far [m] across the line of the walk count as on it.
ON_THE_LINE = 0.15
#: The end ahead is known once it lies this far [m] ahead at least (else: straight on).
KNOWN_AHEAD = 0.1


def ends(x: float, y: float, ux: float, uy: float, trail: np.ndarray) -> tuple[float, float]:
    """Along the unit direction ``(ux, uy)`` from ``(x, y)``, how far behind (<= 0) and ahead (>= 0) the
    ``(N, 2)`` ``trail`` reaches on that line (within :data:`ON_THE_LINE`)."""
    if not len(trail):
        return 0.0, 0.0
    rx, ry = trail[:, 0] - x, trail[:, 1] - y
    along = rx * ux + ry * uy
    on = np.abs(rx * uy - ry * ux) <= ON_THE_LINE
    if not on.any():
        return 0.0, 0.0
    return min(float(along[on].min()), 0.0), max(float(along[on].max()), 0.0)


def positions(x: float, y: float, vx: float, vy: float, trail: np.ndarray, when: np.ndarray,
              straight_for: float = np.inf) -> list[tuple[np.ndarray, np.ndarray]]:
    """Where the person may be at the times ``when`` (any shape, seconds from now): straight on, and, once
    the end ahead is known, to and fro between the ends (the module's equation). A list of ``(x, y)``
    arrays shaped as ``when``. Walking straight on is a guess for ``straight_for`` s only: NaN after."""
    straight = (x + vx * when, y + vy * when)
    if (vx or vy) and straight_for < np.inf:
        later = when > straight_for
        straight = (np.where(later, np.nan, straight[0]), np.where(later, np.nan, straight[1]))
    speed = float(np.hypot(vx, vy))
    if speed < 1e-3:
        return [straight]
    ux, uy = vx / speed, vy / speed
    behind, ahead = ends(x, y, ux, uy, trail)
    if ahead < KNOWN_AHEAD:
        return [straight]
    length = ahead - behind
    d = np.mod(-behind + speed * when, 2 * length)
    s = behind + np.where(d <= length, d, 2 * length - d)
    return [straight, (x + s * ux, y + s * uy)]
