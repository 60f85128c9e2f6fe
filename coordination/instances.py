"""Benchmark and test instances: maps (bounds, discs ``(K, 3)``, walls ``(M, 4)``) with starts and goals
``(N, 2)``.  Deterministic for a seed."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from control.geometry import Array, ObstacleSet, signed_distance


@dataclass(frozen=True)
class Instance:
    bounds: tuple[float, float, float, float]
    discs: Array
    walls: Array
    starts: Array
    goals: Array


def rectangle_walls(x0: float, y0: float, x1: float, y1: float) -> Array:
    """The four edges of an axis-aligned rectangle, as wall segments ``(4, 4)``."""
    return np.array([[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]], dtype=float)


def random_points(n: int, bounds: tuple[float, float, float, float], discs: Array, walls: Array, clearance: float,
                  spread: float, rng: np.random.Generator, inside: Array | None = None) -> Array:
    """``n`` uniform points with obstacle and border clearance ``>= clearance``, pairwise ``>= spread`` apart,
    outside the rectangles ``inside (R, 4)`` (``x0, y0, x1, y1``, e.g. racks)."""
    xmin, ymin, xmax, ymax = bounds
    m = len(walls)
    packed = ObstacleSet(discs.reshape(-1, 3), walls[:, :2].copy(), walls[:, 2:].copy(), np.arange(m),
                         np.zeros(m, dtype=bool))
    out: list[Array] = []
    while len(out) < n:
        c = rng.uniform([xmin + clearance, ymin + clearance], [xmax - clearance, ymax - clearance], (4 * n, 2))
        ok = signed_distance(c, packed) >= clearance
        if inside is not None and len(inside):
            r = inside
            within = ((c[:, None, 0] > r[:, 0]) & (c[:, None, 0] < r[:, 2]) & (c[:, None, 1] > r[:, 1])
                      & (c[:, None, 1] < r[:, 3])).any(axis=1)
            ok &= ~within
        for p in c[ok]:
            if len(out) == n:
                break
            if not out or np.min(np.hypot(*(np.asarray(out) - p).T)) >= spread:
                out.append(p)
    return np.asarray(out)


def warehouse(n: int, seed: int = 0, size: tuple[float, float] = (40.0, 30.0), rack: tuple[float, float] = (1.0, 6.0),
              aisle: float = 1.6, cross_aisle: float = 2.0, spread: float = 0.9, clearance: float = 0.3) -> Instance:
    """Racks ``rack`` (w x h m) in columns separated by ``aisle`` and rows by ``cross_aisle`` (2 m margin to the
    walls); ``n`` robots with random distinct starts and goals in the aisles."""
    W, H = size
    rects = []
    x = 2.0
    while x + rack[0] <= W - 2.0:
        y = 2.0
        while y + rack[1] <= H - 2.0:
            rects.append((x, y, x + rack[0], y + rack[1]))
            y += rack[1] + cross_aisle
        x += rack[0] + aisle
    racks = np.asarray(rects, dtype=float)
    walls = np.concatenate([rectangle_walls(*r) for r in racks]) if len(racks) else np.zeros((0, 4))
    rng = np.random.default_rng(seed)
    bounds = (0.0, 0.0, W, H)
    discs = np.zeros((0, 3))
    s = random_points(n, bounds, discs, walls, clearance, spread, rng, racks)
    g = random_points(n, bounds, discs, walls, clearance, spread, rng, racks)
    return Instance(bounds, discs, walls, s, g)


def antipodal(n: int, spread: float = 0.9) -> Instance:
    """``n`` robots on a circle whose neighbours are ``spread`` apart (at least 1.5 m radius), each going to the
    opposite point (another robot's start)."""
    R = max(spread / (2.0 * np.sin(np.pi / n)), 1.5)
    ang = 2.0 * np.pi * np.arange(n) / n
    c = R + 1.0
    s = np.stack([c + R * np.cos(ang), c + R * np.sin(ang)], axis=1)
    return Instance((0.0, 0.0, 2 * c, 2 * c), np.zeros((0, 3)), np.zeros((0, 4)), s, np.roll(s, n // 2, axis=0))
