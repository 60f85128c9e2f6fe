"""Occupancy grids of the configuration space, a numerical navigation function, grid A*.

Configuration space of a disc robot
-----------------------------------
A disc robot of radius ``R`` that must keep clearance ``c`` is a point in the
obstacles grown by ``R + c``.  A grid cell is *free* when its centre ``q``
satisfies

    d(q) >= R + c + δ,     δ = h / √2,

where ``d`` is the exact signed obstacle distance (:mod:`control.geometry`)
and ``h`` the cell size.  The margin ``δ`` is what makes grid paths safe for the
*true* geometry: every point of a segment joining two 8-neighbour centres is
within ``h/√2`` of one of its ends and ``d`` is 1-Lipschitz, so the whole
segment keeps ``d >= R + c``.  (The price: passages narrower than
``2(R + c + δ)`` are closed.)

Navigation function (Barraquand & Latombe 1992, "NF1" with the octile metric)
-----------------------------------------------------------------------------
``D(q)`` = cost of the shortest 8-connected path of free cells from ``q`` to
the goal cell (steps of ``h`` and ``h√2``), computed by Dijkstra from the goal
outwards (a wavefront).  ``D`` has a single minimum, the goal: every other
reachable cell has a neighbour with a smaller value (its Dijkstra
predecessor), so steepest descent on ``D`` always reaches the goal — no local
minima, whatever the obstacles (U traps, mazes).  ``D = inf`` marks cells from
which the goal cannot be reached.

A*
--
The same graph searched from the start with the admissible, consistent octile
heuristic ``h(q) = h·(max(|Δi|,|Δj|) + (√2 - 1)·min(|Δi|,|Δj|))``: optimal
on the grid, the reference of the benchmark.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from control.geometry import Array, Obstacle, bounds_of, signed_distance

SQRT2 = float(np.sqrt(2.0))
#: 8-neighbourhood: (di, dj, step length in cells).
NEIGHBOURS = tuple(
    (di, dj, SQRT2 if di and dj else 1.0)
    for di in (-1, 0, 1)
    for dj in (-1, 0, 1)
    if di or dj
)


@dataclass(frozen=True)
class OccupancyGrid:
    """Cells ``(i, j)`` of centre ``origin + h·(j + ½, i + ½)`` (row ``i`` along y, column ``j`` along x)."""

    origin: tuple[float, float]
    resolution: float
    free: NDArray[np.bool_]  # (rows, cols)
    distance: Array  # signed obstacle distance at each cell centre, capped (see occupancy_grid)

    @property
    def shape(self) -> tuple[int, int]:
        rows, cols = self.free.shape
        return rows, cols

    def centres(self, cells: NDArray[np.int64]) -> Array:
        """World coordinates of cell centres ``cells (..., 2)`` as ``(i, j)``."""
        c = np.asarray(cells)
        return np.stack(
            [
                self.origin[0] + (c[..., 1] + 0.5) * self.resolution,
                self.origin[1] + (c[..., 0] + 0.5) * self.resolution,
            ],
            axis=-1,
        )

    def cell_of(self, point: Array) -> tuple[int, int]:
        """The ``(i, j)`` cell containing ``point`` (clipped to the grid)."""
        j = int(np.floor((point[0] - self.origin[0]) / self.resolution))
        i = int(np.floor((point[1] - self.origin[1]) / self.resolution))
        return min(max(i, 0), self.shape[0] - 1), min(max(j, 0), self.shape[1] - 1)


def occupancy_grid(
    obstacles: Sequence[Obstacle],
    bounds: tuple[float, float, float, float],
    resolution: float,
    inflation: float,
    reach: float = 0.0,
) -> OccupancyGrid:
    """Grid over ``bounds = (xmin, ymin, xmax, ymax)``; free iff ``d(centre) >= inflation + h/√2``.

    Cells whose robot disc would leave the bounds are occupied too, so the
    bounds act as a wall.  Each obstacle is only evaluated on the cells of its
    bounding box grown by ``cap = inflation + h/√2 + reach``: ``distance`` is
    exact where it is below ``cap`` and ``cap`` elsewhere (all a planner needs,
    at a cost that grows with the obstacles' size, not with the grid's).
    """
    xmin, ymin, xmax, ymax = bounds
    h = resolution
    cols = max(1, int(np.ceil((xmax - xmin) / h)))
    rows = max(1, int(np.ceil((ymax - ymin) / h)))
    xs = xmin + (np.arange(cols) + 0.5) * h
    ys = ymin + (np.arange(rows) + 0.5) * h
    margin = inflation + h / SQRT2
    cap = margin + reach
    d = np.full((rows, cols), cap)
    for o in obstacles:
        lo_x, lo_y, hi_x, hi_y = bounds_of([o])
        j0, j1 = np.searchsorted(xs, [lo_x - cap, hi_x + cap])
        i0, i1 = np.searchsorted(ys, [lo_y - cap, hi_y + cap])
        if j0 < j1 and i0 < i1:
            X, Y = np.meshgrid(xs[j0:j1], ys[i0:i1])
            local = signed_distance(np.stack([X, Y], axis=-1), [o])
            d[i0:i1, j0:j1] = np.minimum(d[i0:i1, j0:j1], local)
    X, Y = np.meshgrid(xs, ys)
    to_border = np.minimum.reduce([X - xmin, xmax - X, Y - ymin, ymax - Y])
    free = (d >= margin) & (to_border >= inflation)
    return OccupancyGrid((xmin, ymin), h, free, d)


def navigation_function(
    grid: OccupancyGrid,
    goal: tuple[int, int],
    cell_cost: Array | None = None,
    stop_at: Sequence[tuple[int, int]] | None = None,
) -> Array:
    """Dijkstra wavefront ``D`` (in metres) from ``goal`` over free cells; ``inf`` where unreachable.

    ``cell_cost (rows, cols) >= 1`` optionally multiplies the length of a step
    entering a cell (e.g. to prefer cells far from obstacles); ``D`` stays
    free of local minima for any positive cost.

    ``stop_at``: stop the wavefront once these cells are settled (a single
    query needs no more).  ``D`` is then exact on every cell with
    ``D <= max D(stop_at)`` and an upper bound (or ``inf``) elsewhere, which
    keeps steepest descent from the ``stop_at`` cells exact: it only visits
    lower, settled cells.
    """
    rows, cols = grid.shape
    C = cols + 2  # one ring of occupied cells: no bounds checks in the loop
    freep = np.zeros((rows + 2, C), bool)
    freep[1:-1, 1:-1] = grid.free
    costp = np.ones((rows + 2, C))
    if cell_cost is not None:
        costp[1:-1, 1:-1] = np.asarray(cell_cost, dtype=float)
    N = (rows + 2) * C
    gk = (goal[0] + 1) * C + goal[1] + 1
    if not freep.ravel()[gk]:
        return np.full((rows, cols), np.inf)
    free_l, cost_l = freep.ravel().tolist(), costp.ravel().tolist()
    D_l = [np.inf] * N
    D_l[gk] = 0.0
    done = [False] * N
    nb = [(di * C + dj, step) for di, dj, step in NEIGHBOURS]
    pending = {(i + 1) * C + j + 1 for i, j in stop_at} if stop_at is not None else None
    heap = [(0.0, gk)]
    pop, push = heapq.heappop, heapq.heappush
    while heap:
        dk, k = pop(heap)
        if done[k]:
            continue
        done[k] = True
        if pending is not None:
            pending.discard(k)
            if not pending:
                break
        ck = cost_l[k]
        for off, step in nb:
            n = k + off
            nd = dk + step * ck
            if free_l[n] and nd < D_l[n]:
                D_l[n] = nd
                push(heap, (nd, n))
    return np.array(D_l).reshape(rows + 2, C)[1:-1, 1:-1] * grid.resolution


def descend(
    D: Array, start: tuple[int, int], max_steps: int | None = None
) -> NDArray[np.int64]:
    """Steepest descent on a navigation function: cells ``(K, 2)`` from ``start`` to the minimum.

    At each cell move to the 8-neighbour with the smallest ``D``; stops when
    no neighbour is lower (the goal, for a Dijkstra ``D``).  ``start`` must
    have a finite ``D``.
    """
    rows, cols = D.shape
    pad = np.pad(D, 1, constant_values=np.inf)
    offs = np.array([(di, dj) for di, dj, _ in NEIGHBOURS])
    cell = np.array(start)
    path = [cell]
    for _ in range(max_steps or rows * cols):
        nb = cell + offs
        vals = pad[nb[:, 0] + 1, nb[:, 1] + 1]
        k = int(np.argmin(vals))
        if not vals[k] < pad[cell[0] + 1, cell[1] + 1]:
            break
        cell = nb[k]
        path.append(cell)
    return np.array(path)


def astar(
    grid: OccupancyGrid, start: tuple[int, int], goal: tuple[int, int]
) -> NDArray[np.int64] | None:
    """Optimal 8-connected path of free cells ``(K, 2)`` from ``start`` to ``goal``, or ``None``.

    ``f = g + h`` with the octile heuristic (admissible and consistent, so the
    first time the goal is popped its cost is optimal).
    """
    rows, cols = grid.shape
    free = grid.free.ravel().tolist()
    s, t = start[0] * cols + start[1], goal[0] * cols + goal[1]
    if not (free[s] and free[t]):
        return None
    gi, gj = goal
    g_cost = {s: 0.0}
    parent = {s: -1}
    closed: set[int] = set()

    def h(i: int, j: int) -> float:
        a, b = abs(i - gi), abs(j - gj)
        return max(a, b) + (SQRT2 - 1.0) * min(a, b)

    heap = [(h(*start), 0.0, s)]
    while heap:
        _, gk, k = heapq.heappop(heap)
        if k in closed:
            continue
        if k == t:
            out = []
            while k != -1:
                out.append(divmod(k, cols))
                k = parent[k]
            return np.array(out[::-1])
        closed.add(k)
        i, j = divmod(k, cols)
        for di, dj, step in NEIGHBOURS:
            ni, nj = i + di, j + dj
            if 0 <= ni < rows and 0 <= nj < cols:
                n = ni * cols + nj
                ng = gk + step
                if free[n] and ng < g_cost.get(n, np.inf):
                    g_cost[n] = ng
                    parent[n] = k
                    heapq.heappush(heap, (ng + h(ni, nj), ng, n))
    return None
