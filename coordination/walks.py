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
    return [straight, _to_and_fro(x, y, ux, uy, speed, behind, ahead, np.asarray(when, float))]


def _to_and_fro(x: float, y: float, ux: float, uy: float, speed: float, behind: float, ahead: float,
                when: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The module's triangle wave: at ``(x, y)`` walking at ``speed`` along ``(ux, uy)`` between the ends
    ``behind <= 0`` and ``ahead`` of the line, where they are ``when`` seconds from now."""
    length = max(ahead - behind, 1e-6)
    d = np.mod(-behind + speed * when, 2 * length)
    s = behind + np.where(d <= length, d, 2 * length - d)
    return x + s * ux, y + s * uy


def free_ahead(x: float, y: float, ux: float, uy: float, walls: np.ndarray,
               bounds: tuple[float, float, float, float], radius: float = 0.0) -> float:
    """How far [m] a disc of ``radius`` at ``(x, y)`` can walk along the unit ``(ux, uy)`` before a wall
    ``(M, 4)`` or the ``bounds`` ``(x_min, y_min, x_max, y_max)`` stop it: there it must turn, at the latest.

    The ray ``p + s u`` meets the segment ``a + r (b - a)``, ``r`` in [0, 1], where ``s = ((a - p) x e) / (u x e)``
    with ``e = b - a`` and ``x`` the 2-D cross product."""
    x0, y0, x1, y1 = bounds
    along = [np.inf]
    for lo, hi, p, u in ((x0, x1, x, ux), (y0, y1, y, uy)):
        if u > 1e-12:
            along.append((hi - p) / u)
        elif u < -1e-12:
            along.append((lo - p) / u)
    segments = np.asarray(walls, float).reshape(-1, 4)
    if len(segments):
        ex, ey = segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1]
        ax, ay = segments[:, 0] - x, segments[:, 1] - y
        denominator = ux * ey - uy * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            s = (ax * ey - ay * ex) / denominator
            r = (ax * uy - ay * ux) / denominator
        hit = (np.abs(denominator) > 1e-12) & (s >= 0) & (r >= 0) & (r <= 1)
        if hit.any():
            along.append(float(s[hit].min()))
    return max(min(along) - radius, 0.0)


def possible_walks(x: float, y: float, vx: float, vy: float, trail: np.ndarray, when: np.ndarray,
                   farthest: float, spacing: float = 0.5) -> list[tuple[np.ndarray, np.ndarray]]:
    """Every to-and-fro the person may be on at the times ``when`` (seconds from now), each a pair of ``(x, y)``
    arrays shaped as ``when``: the one between the known ends (the module's equation), or, before the end
    ahead is known, one for each place ahead they may turn at: every ``spacing`` m up to ``farthest``
    (:func:`free_ahead`), where they must, each until they would be back where they came from (NaN after:
    by then they have turned, and the walk is known). Someone standing is where they stand."""
    speed = float(np.hypot(vx, vy))
    if speed < 1e-3:
        return [(np.full(np.shape(when), x, float), np.full(np.shape(when), y, float))]
    ux, uy = vx / speed, vy / speed
    behind, ahead = ends(x, y, ux, uy, trail)
    if ahead >= KNOWN_AHEAD:
        turns = np.array([ahead])
    else:
        turns = np.append(np.arange(spacing, farthest, spacing), max(farthest, 0.0))
    when = np.asarray(when, float)
    walks = []
    for turn in turns:
        wx, wy = _to_and_fro(x, y, ux, uy, speed, behind, float(turn), when)
        if ahead < KNOWN_AHEAD:
            # A guess until they are back where they came from: by then they have turned, and the walk is known.
            guessed = when <= (2 * turn - behind) / speed
            wx, wy = np.where(guessed, wx, np.nan), np.where(guessed, wy, np.nan)
        walks.append((wx, wy))
    return walks
