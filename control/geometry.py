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
class Circle:
    """A circular obstacle of a planner's map: the disc of centre ``(x, y)`` and radius ``r``."""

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


Obstacle = Circle | Polygon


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
        if isinstance(o, Circle):
            c = np.array([o.x, o.y])
            lo, hi = np.minimum(lo, c - o.r), np.maximum(hi, c + o.r)
        else:
            lo, hi = (
                np.minimum(lo, o.vertices.min(0)),
                np.maximum(hi, o.vertices.max(0)),
            )
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


# --------------------------------------------------------------------------- packed form


@dataclass(frozen=True)
class ObstacleSet:
    """All obstacles packed into arrays, so distances are computed for every obstacle at once.

    ``discs (K, 3)`` rows ``(x, y, r)``; polygon edges ``a, b (E, 2)``;
    polygon ``m`` owns edges ``starts[m] : starts[m + 1]``; ``closed (M,)``.
    Build it once with :func:`obstacle_set` when distances are queried many times.
    """

    discs: Array
    a: Array
    b: Array
    starts: NDArray[np.int64]
    closed: NDArray[np.bool_]


def obstacle_set(obstacles: Sequence[Obstacle] | ObstacleSet) -> ObstacleSet:
    """Pack obstacles (returned unchanged if already packed)."""
    if isinstance(obstacles, ObstacleSet):
        return obstacles
    discs = np.array(
        [[o.x, o.y, o.r] for o in obstacles if isinstance(o, Circle)], dtype=float
    ).reshape(-1, 3)
    polys = [o for o in obstacles if isinstance(o, Polygon)]
    edges = [o.edges for o in polys]
    a = np.concatenate([e[0] for e in edges]) if edges else np.zeros((0, 2))
    b = np.concatenate([e[1] for e in edges]) if edges else np.zeros((0, 2))
    counts = np.array([len(e[0]) for e in edges], dtype=np.int64)
    starts = (
        np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
        if edges
        else np.zeros(0, np.int64)
    )
    closed = np.array([o.closed for o in polys], dtype=bool)
    return ObstacleSet(discs, a, b, starts, closed)


Obstacles = Sequence[Obstacle] | ObstacleSet
_CHUNK = 1 << 19  # points x edges per block: bounds the temporary arrays to a few MB


# --------------------------------------------------------------------------- points


def nearest_on_segment(p: ArrayLike, a: ArrayLike, b: ArrayLike) -> Array:
    """The point of segment ``[a, b]`` nearest to ``p``; all ``(..., 2)``, broadcast against each other.

    ``a + u (b - a)`` with ``u = clip(((p - a)·(b - a)) / |b - a|², 0, 1)`` (``a`` for a zero-length segment).
    """
    p, a, b = (np.asarray(x, dtype=float) for x in (p, a, b))
    ab = b - a
    den = np.maximum(np.einsum("...i,...i->...", ab, ab), 1e-300)
    u = np.clip(np.einsum("...i,...i->...", p - a, ab) / den, 0.0, 1.0)
    return a + u[..., None] * ab


def point_segment_distance(p: ArrayLike, a: ArrayLike, b: ArrayLike) -> Array:
    """Distance ``|p - nearest_on_segment(p, a, b)|`` from points to segments, broadcast: e.g. points
    ``(P, 1, 2)`` and segments ``(E, 2)`` give ``(P, E)``; one point ``(2,)`` and one segment give a 0-d array."""
    p = np.asarray(p, dtype=float)
    return np.linalg.norm(p - nearest_on_segment(p, a, b), axis=-1)


def _crossings(p: Array, a: Array, b: Array) -> NDArray[np.bool_]:
    """Whether the ray from ``p (P, 1, 2)`` towards +x crosses each edge -> ``(P, E)`` (even-odd rule)."""
    px, py = p[..., 0], p[..., 1]
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    straddles = (ay > py) != (by > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = ax + (py - ay) * (bx - ax) / (by - ay)
    return straddles & (px < x_cross)


def inside_polygon(points: ArrayLike, polygon: ArrayLike) -> NDArray[np.bool_]:
    """Whether each of ``points (..., 2)`` is inside the closed ``polygon (V, 2)`` (even-odd rule: a ray towards
    +x crosses its edges an odd number of times) -> ``(...)``."""
    q = np.asarray(points, dtype=float)
    a = np.asarray(polygon, dtype=float).reshape(-1, 2)
    flat = q.reshape(-1, 1, 2)
    odd = np.count_nonzero(_crossings(flat, a, np.roll(a, -1, axis=0)), axis=1) % 2 == 1
    return odd.reshape(q.shape[:-1])


def _polygon_signed(d_edges: Array, p: Array, s: ObstacleSet) -> Array:
    """Per-polygon signed distance ``(P, M)`` from edge distances ``(P, E)``: ``-d`` inside a closed polygon."""
    d = np.minimum.reduceat(d_edges, s.starts, axis=1)
    inside = (
        np.add.reduceat(_crossings(p, s.a, s.b).astype(np.int64), s.starts, axis=1) % 2
        == 1
    )
    return np.where(inside & s.closed, -d, d)


def signed_distance(points: ArrayLike, obstacles: Obstacles) -> Array:
    """Signed distance from ``points (..., 2)`` to the nearest obstacle (``inf`` if none).

    Negative inside an obstacle.  Exact for discs and polygons.
    """
    s = obstacle_set(obstacles)
    p = np.asarray(points, dtype=float)
    flat = p.reshape(-1, 2)
    out = np.full(len(flat), np.inf)
    if len(s.discs):
        out = (
            np.hypot(flat[:, None, 0] - s.discs[:, 0], flat[:, None, 1] - s.discs[:, 1])
            .__sub__(s.discs[:, 2])
            .min(1)
        )
    if len(s.a):
        step = max(1, _CHUNK // len(s.a))
        for k in range(0, len(flat), step):
            q = flat[k : k + step, None, :]
            d = _polygon_signed(point_segment_distance(q, s.a, s.b), q, s).min(1)
            out[k : k + step] = np.minimum(out[k : k + step], d)
    return out.reshape(p.shape[:-1])


def distance_gradient(
    points: ArrayLike, obstacles: Obstacles, h: float = 1e-5
) -> Array:
    """Gradient ``∇d`` of the signed distance at ``points (..., 2)`` (central differences).

    ``d`` is 1-Lipschitz and smooth away from the medial axis, where the
    central difference still gives a usable (bounded) direction.
    """
    s = obstacle_set(obstacles)
    p = np.asarray(points, dtype=float)
    e = np.array([[h, 0.0], [-h, 0.0], [0.0, h], [0.0, -h]])
    d = signed_distance(p[..., None, :] + e, s)
    return np.stack([d[..., 0] - d[..., 1], d[..., 2] - d[..., 3]], axis=-1) / (2.0 * h)


# --------------------------------------------------------------------------- segments


def _endpoint_to_segments(q: Array, p0: Array, p1: Array) -> Array:
    """Distance from each point ``q (E, 2)`` to each segment ``[p0, p1] (S, 2)`` -> ``(S, E)``."""
    return point_segment_distance(
        q[None, :, None, :], p0[:, None, None, :], p1[:, None, None, :]
    )[..., 0]


def _segment_segment_distance(p0: Array, p1: Array, a: Array, b: Array) -> Array:
    """Distance between segments ``[p0, p1] (S, 2)`` and ``[a, b] (E, 2)`` -> ``(S, E)``.

    Zero if they cross, else the smallest of the four endpoint-to-segment distances.
    """
    P0, P1 = p0[:, None, :], p1[:, None, :]
    d = np.minimum.reduce(
        [
            point_segment_distance(P0, a, b),
            point_segment_distance(P1, a, b),
            _endpoint_to_segments(a, p0, p1),
            _endpoint_to_segments(b, p0, p1),
        ]
    )

    def cross(u: Array, v: Array) -> Array:
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    r, sv = P1 - P0, (b - a)[None]
    den = cross(r, sv)
    qp = a[None] - P0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(qp, sv) / den
        u = cross(qp, r) / den
    crossing = (den != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    return np.where(crossing, 0.0, d)


def segment_segment_distance(p0: ArrayLike, p1: ArrayLike, a: ArrayLike, b: ArrayLike) -> Array:
    """Exact distance between every segment ``[p0, p1] (S, 2)`` and every segment ``[a, b] (E, 2)`` -> ``(S, E)``.

    Zero where two segments cross (or touch), else the least of the four endpoint-to-segment distances;
    a degenerate segment (``p0 == p1``) is a point.  The public form of the routine that
    :func:`segment_clearance` uses; :mod:`coordination.conflicts` uses it for the robots' sweeps.
    """
    def flat(x: ArrayLike) -> Array:
        return np.asarray(x, dtype=float).reshape(-1, 2)

    return _segment_segment_distance(flat(p0), flat(p1), flat(a), flat(b))


def segment_clearance(p0: ArrayLike, p1: ArrayLike, obstacles: Obstacles) -> Array:
    """Smallest signed obstacle distance along segments ``[p0, p1]`` (``(S, 2)`` each).

    Exact when the segment stays outside every obstacle (disc: distance from
    the centre to the segment minus ``r``; polygon: segment-to-edges
    distance).  A segment that touches or crosses an obstacle gets a value
    ``<= 0`` (``0`` when it crosses an edge, ``-depth`` of its start when it
    lies wholly inside a polygon) — enough to reject it, not its penetration.
    """
    s = obstacle_set(obstacles)
    a0 = np.atleast_2d(np.asarray(p0, dtype=float))
    a1 = np.atleast_2d(np.asarray(p1, dtype=float))
    out = np.full(len(a0), np.inf)
    if len(s.discs):
        out = (
            _endpoint_to_segments(s.discs[:, :2], a0, a1).__sub__(s.discs[:, 2]).min(1)
        )
    if len(s.a):
        step = max(1, _CHUNK // (4 * len(s.a)))
        for k in range(0, len(a0), step):
            q0, q1 = a0[k : k + step], a1[k : k + step]
            # A segment crossing no edge is wholly inside or outside: the sign of its start decides.
            d = _polygon_signed(
                _segment_segment_distance(q0, q1, s.a, s.b), q0[:, None, :], s
            ).min(1)
            out[k : k + step] = np.minimum(out[k : k + step], d)
    return out


def path_clearance(points: ArrayLike, obstacles: Obstacles) -> float:
    """Smallest signed obstacle distance along a polyline ``(N, 2+)`` (exact while positive)."""
    p = np.asarray(points, dtype=float)[:, :2]
    if len(p) == 1:
        return float(signed_distance(p, obstacles)[0])
    return float(segment_clearance(p[:-1], p[1:], obstacles).min())
