"""Known obstacles and exact distances to them.

Two obstacle shapes cover the thesis' worlds: discs and polygons (a wall is a
thin polygon, or an open polyline with ``closed=False``).  Everything the
planners need reduces to one quantity, the **signed distance** from a point to
the obstacle set,

    d(p) = min_k d_k(p),   d_disc(p) = |p - c| - r,
    d_poly(p) = ± min_edges dist(p, edge)   (negative inside a closed polygon),

and to its exact counterpart for a straight segment, so that a path made of
segments can be *proved* to keep a clearance (no sampling):

    seg_clearance(a, b) = min_k min_{p in [a, b]} d_k(p).

A robot of radius ``R`` keeps clearance ``c`` along a polyline iff every
segment has ``seg_clearance >= R + c``.  All functions are vectorised over
points (``(..., 2)`` arrays) or segments.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Disc:
    """A disc obstacle of centre ``(x, y)`` and radius ``r``."""

    x: float
    y: float
    r: float


@dataclass(frozen=True)
class Polygon:
    """A polygon obstacle (vertices in order, either orientation).

    ``closed=False`` makes it an open polyline (a wall of zero thickness): it
    has no inside, only a distance to its edges.
    """

    vertices: Array = field(repr=False)
    closed: bool = True

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=float).reshape(-1, 2)
        if len(v) < (3 if self.closed else 2):
            raise ValueError("a polygon needs 3 vertices (an open polyline 2)")
        object.__setattr__(self, "vertices", v)

    @property
    def edges(self) -> tuple[Array, Array]:
        """Edge start and end points, each ``(E, 2)``."""
        v = self.vertices
        if self.closed:
            return v, np.roll(v, -1, axis=0)
        return v[:-1], v[1:]


Obstacle = Disc | Polygon


def wall(x0: float, y0: float, x1: float, y1: float, thickness: float = 0.0) -> Polygon:
    """A straight wall from ``(x0, y0)`` to ``(x1, y1)``; a rectangle if ``thickness > 0``."""
    if thickness <= 0.0:
        return Polygon(np.array([[x0, y0], [x1, y1]]), closed=False)
    d = np.array([x1 - x0, y1 - y0], dtype=float)
    n = np.array([-d[1], d[0]]) / np.hypot(*d) * thickness / 2.0
    a, b = np.array([x0, y0]), np.array([x1, y1])
    return Polygon(np.array([a - n, b - n, b + n, a + n]))


def bounds_of(obstacles: Sequence[Obstacle]) -> tuple[float, float, float, float]:
    """Axis-aligned box ``(xmin, ymin, xmax, ymax)`` enclosing all obstacles."""
    lo, hi = np.full(2, np.inf), np.full(2, -np.inf)
    for o in obstacles:
        if isinstance(o, Disc):
            c = np.array([o.x, o.y])
            lo, hi = np.minimum(lo, c - o.r), np.maximum(hi, c + o.r)
        else:
            lo, hi = np.minimum(lo, o.vertices.min(0)), np.maximum(hi, o.vertices.max(0))
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


# --------------------------------------------------------------------------- points


def _point_segment_distance(p: Array, a: Array, b: Array) -> Array:
    """Distance from points ``p (..., 1, 2)`` to segments ``[a, b] (E, 2)`` -> ``(..., E)``.

    Projection parameter ``u = clip(((p - a)·(b - a)) / |b - a|², 0, 1)``.
    """
    ab = b - a
    ap = p - a
    den = np.maximum(np.einsum("...i,...i->...", ab, ab), 1e-300)
    u = np.clip(np.einsum("...i,...i->...", ap, ab) / den, 0.0, 1.0)
    return np.linalg.norm(ap - u[..., None] * ab, axis=-1)


def _inside(p: Array, a: Array, b: Array) -> NDArray[np.bool_]:
    """Even-odd (ray crossing) test of points ``p (..., 1, 2)`` against closed edges -> ``(...)``."""
    px, py = p[..., 0], p[..., 1]
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    straddles = (ay > py) != (by > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = ax + (py - ay) * (bx - ax) / (by - ay)
    return np.count_nonzero(straddles & (px < x_cross), axis=-1) % 2 == 1


def signed_distance(points: ArrayLike, obstacles: Sequence[Obstacle]) -> Array:
    """Signed distance from ``points (..., 2)`` to the nearest obstacle (``inf`` if none).

    Negative inside an obstacle.  Exact for discs and polygons.
    """
    p = np.asarray(points, dtype=float)
    out = np.full(p.shape[:-1], np.inf)
    for o in obstacles:
        if isinstance(o, Disc):
            d = np.hypot(p[..., 0] - o.x, p[..., 1] - o.y) - o.r
        else:
            a, b = o.edges
            d = _point_segment_distance(p[..., None, :], a, b).min(-1)
            if o.closed:
                d = np.where(_inside(p[..., None, :], a, b), -d, d)
        out = np.minimum(out, d)
    return out


def distance_gradient(points: ArrayLike, obstacles: Sequence[Obstacle], h: float = 1e-5) -> Array:
    """Gradient ``∇d`` of the signed distance at ``points (..., 2)`` (central differences).

    ``d`` is 1-Lipschitz and smooth away from the medial axis, where the
    central difference still gives a usable (bounded) direction.
    """
    p = np.asarray(points, dtype=float)
    ex, ey = np.array([h, 0.0]), np.array([0.0, h])
    gx = signed_distance(p + ex, obstacles) - signed_distance(p - ex, obstacles)
    gy = signed_distance(p + ey, obstacles) - signed_distance(p - ey, obstacles)
    return np.stack([gx, gy], axis=-1) / (2.0 * h)


# --------------------------------------------------------------------------- segments


def _segment_segment_distance(p0: Array, p1: Array, a: Array, b: Array) -> Array:
    """Distance between segments ``[p0, p1] (S, 2)`` and ``[a, b] (E, 2)`` -> ``(S, E)``.

    Zero if they cross, else the smallest of the four endpoint-to-segment distances.
    """
    P0, P1 = p0[:, None, :], p1[:, None, :]
    d = np.minimum.reduce(
        [
            _point_segment_distance(P0, a, b),
            _point_segment_distance(P1, a, b),
            _endpoint_to_segments(a, p0, p1),
            _endpoint_to_segments(b, p0, p1),
        ]
    )

    def cross(u: Array, v: Array) -> Array:
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    r, s = P1 - P0, (b - a)[None]
    den = cross(r, s)
    qp = a[None] - P0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(qp, s) / den
        u = cross(qp, r) / den
    crossing = (den != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    return np.where(crossing, 0.0, d)


def _endpoint_to_segments(q: Array, p0: Array, p1: Array) -> Array:
    """Distance from each point ``q (E, 2)`` to each segment ``[p0, p1] (S, 2)`` -> ``(S, E)``."""
    return _point_segment_distance(q[None, :, None, :], p0[:, None, None, :], p1[:, None, None, :])[..., 0]


def segment_clearance(p0: ArrayLike, p1: ArrayLike, obstacles: Sequence[Obstacle]) -> Array:
    """Exact smallest signed distance to the obstacles along segments ``[p0, p1]`` (``(S, 2)`` each).

    For a disc: distance from the centre to the segment minus ``r``.  For a
    polygon: the segment-to-edges distance, or ``<= 0`` if the segment touches
    the inside (an endpoint inside, or an edge crossing).
    """
    a0 = np.atleast_2d(np.asarray(p0, dtype=float))
    a1 = np.atleast_2d(np.asarray(p1, dtype=float))
    out = np.full(len(a0), np.inf)
    for o in obstacles:
        if isinstance(o, Disc):
            c = np.array([[o.x, o.y]])
            d = _endpoint_to_segments(c, a0, a1)[:, 0] - o.r
        else:
            a, b = o.edges
            d = _segment_segment_distance(a0, a1, a, b).min(-1)
            if o.closed:
                # Not crossing any edge, so the segment is wholly inside or outside.
                inside = _inside(a0[:, None, :], a, b)
                d = np.where(inside, -d, d)
        out = np.minimum(out, d)
    return out


def path_clearance(points: ArrayLike, obstacles: Sequence[Obstacle]) -> float:
    """Exact smallest signed obstacle distance along a polyline ``(N, 2)``."""
    p = np.asarray(points, dtype=float)[:, :2]
    if len(p) == 1:
        return float(signed_distance(p, obstacles)[0])
    return float(segment_clearance(p[:-1], p[1:], obstacles).min())
