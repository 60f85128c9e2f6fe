"""A roadmap of the known map for disc robots: an 8-connected square grid over free space plus the
terminals (starts, goals, current positions) as vertices of their own.

Free space
----------
A robot centre ``q`` is free when ``d(q) >= m`` with ``m = radius + clearance``, ``d`` the exact obstacle
distance of :mod:`control.geometry` (discs; walls as open segments), and ``q`` is inside the bounds by
``m``.  A straight edge is free when every point of it is (exact segment clearance).

Grid and its offset
-------------------
Grid vertices are ``o + spacing·(j, i)``; with ``spacing >= separation`` two grid vertices are never closer
than the separation.  The origin phase ``o`` matters in narrow passages (a 1.2 m door leaves a band of
free centres only ~0.7 m wide, less than a spacing): it is chosen among ``6 x 6`` phases, multiples of
``h = spacing/6``.  The signed distance is evaluated once on the fine grid of cell size ``h``
(:func:`control.grid.occupancy_grid`, whose cell centres contain every candidate grid); each phase's grid is
a sub-lattice of it.  A grid edge of a phase is *certified* from the fine samples lying on it (spacing
``h`` on axis edges, ``h√2`` on diagonals; ``d`` is 1-Lipschitz): ``min d(samples) >= m + h/2`` (resp.
``m + h/√2``).  Phases are ranked by, in order, (1) how many terminals have a grid vertex of the largest
certified component within ``1.5·spacing`` that a Lipschitz bound certifies
(``min(d(t), d(v)) >= m + |t - v|/2``), (2) the size of that component (a door crossed by a grid line joins
two rooms), (3) the number of free vertices.  Unless ``spacing`` is given, the spacings
``separation + 0.05 k``, ``k = 1 .. 4`` are all ranked so, together: criterion (1) favours a grid
commensurate with the layout's period (the 3 m period of ``scenarios.generate``'s warehouse and a 1.0 m
spacing: two lanes in every 2 m aisle, the upper one free beside the parked robots) over a denser one
whose lines fall in the middle of some aisles (where a parked robot closes the only lane) and far from
the places in others.  The best phase is then built exactly (uncertified grid edges and terminal links by exact
segment clearance); if a terminal is not in the largest component, the next phases are tried (at most
``6 x 6``), and only if none links every terminal is a ``ValueError`` raised (for the best one).

Terminals
---------
Each terminal is a vertex at exactly its point (terminals closer than 1e-6 share one, as do a terminal and
a grid vertex), linked by free straight edges to the grid vertices and the terminals within
``1.5·spacing``.  Terminals may be closer than the separation to other vertices: the conflict rule
(:mod:`coordination.conflicts`) is geometric, so a robot standing there simply blocks those vertices.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from control.geometry import Array, Circle, ObstacleSet, segment_clearance, signed_distance, wall
from control.grid import OccupancyGrid, occupancy_grid

PHASES = 6  #: candidate grid phases per axis
LINK_REACH = 1.5  #: terminals are linked to vertices within this many spacings
MERGE = 1e-6  #: terminals closer than this are one vertex
_SQRT2 = float(np.sqrt(2.0))
SPACINGS, SPACING_STEP = 4, 0.05  #: default spacings tried: ``separation + 0.05 k``, ``k = 1 .. SPACINGS``


@dataclass(frozen=True)
class Roadmap:
    """Vertices ``xy (V, 2)``; the grid vertices come first (``0 .. n_grid-1``), then the terminals.

    Adjacency in CSR form: the neighbours of ``v`` are ``indices[indptr[v]:indptr[v+1]]`` (sorted, symmetric,
    no self-loops); edge lengths are Euclidean.
    """

    xy: Array
    indptr: NDArray[np.int64]
    indices: NDArray[np.int64]
    separation: float
    spacing: float
    n_grid: int

    @property
    def n_vertices(self) -> int:
        return len(self.xy)

    def neighbours(self, v: int) -> NDArray[np.int64]:
        return self.indices[self.indptr[v]: self.indptr[v + 1]]

    def has_edge(self, u: int, v: int) -> bool:
        nb = self.neighbours(u)
        k = int(np.searchsorted(nb, v))
        return k < len(nb) and int(nb[k]) == v

    @property
    def edges(self) -> NDArray[np.int64]:
        """Undirected edges ``(E, 2)``, ``u < v``."""
        u = np.repeat(np.arange(self.n_vertices), np.diff(self.indptr))
        keep = u < self.indices
        return np.stack([u[keep], self.indices[keep]], axis=1)

    @property
    def longest_edge(self) -> float:
        e = self.edges
        return float(np.hypot(*(self.xy[e[:, 1]] - self.xy[e[:, 0]]).T).max()) if len(e) else 0.0


def _obstacles(discs: Array, walls: Array) -> tuple[list[Circle | object], ObstacleSet]:
    obstacles: list[Circle | object] = [Circle(float(x), float(y), float(r)) for x, y, r in discs]
    obstacles += [wall(*map(float, w)) for w in walls if np.hypot(w[2] - w[0], w[3] - w[1]) > 0]
    m = len(walls)
    packed = ObstacleSet(discs, walls[:, :2].copy(), walls[:, 2:].copy(), np.arange(m, dtype=np.int64),
                         np.zeros(m, dtype=bool))
    return obstacles, packed


def _sliding_min(a: Array, n: int, axis: int) -> Array:
    return np.lib.stride_tricks.sliding_window_view(a, n, axis=axis).min(-1)


@dataclass(frozen=True)
class _Phase:
    """One candidate grid: vertex rows/cols of the fine grid, free mask, certified edges (lattice ids)."""

    rows: NDArray[np.int64]
    cols: NDArray[np.int64]
    free: NDArray[np.bool_]
    edges: NDArray[np.int64]  # (E, 2) certified
    candidates: NDArray[np.int64]  # (F, 2) both ends free, not certified


@dataclass(frozen=True)
class _EdgeMins:
    """Minima of the fine distance over the ``PHASES + 1`` fine cells of a grid edge starting at each fine
    cell, per direction: the same for every phase (each phase picks its sub-lattice), so computed once."""

    horizontal: Array | None
    vertical: Array | None
    diagonal: Array | None
    anti: Array | None


def _edge_mins(d: Array) -> _EdgeMins:
    R, C = d.shape
    n = PHASES + 1
    diag = anti = None
    if R > PHASES and C > PHASES:
        diag = np.minimum.reduce([d[k: R - PHASES + k, k: C - PHASES + k] for k in range(n)])
        anti = np.minimum.reduce([d[k: R - PHASES + k, PHASES - k: C - k] for k in range(n)])
    return _EdgeMins(_sliding_min(d, n, 1) if C >= n else None, _sliding_min(d, n, 0) if R >= n else None,
                     diag, anti)


def _phase(fine: OccupancyGrid, mins: _EdgeMins, ok: NDArray[np.bool_], pi: int, pj: int, m: float) -> _Phase:
    h = fine.resolution
    R, C = fine.distance.shape
    rows = np.arange(pi, R, PHASES)
    cols = np.arange(pj, C, PHASES)
    free = ok[np.ix_(rows, cols)]
    nr, nc = free.shape
    ids = np.arange(nr * nc).reshape(nr, nc)
    out: list[NDArray[np.int64]] = []
    cand: list[NDArray[np.int64]] = []

    def add(a: NDArray[np.int64], b: NDArray[np.int64], smin: Array, margin: float) -> None:
        both = free.ravel()[a] & free.ravel()[b]
        good = both & (smin >= m + margin)
        out.append(np.stack([a[good], b[good]], axis=1))
        cand.append(np.stack([a[both & ~good], b[both & ~good]], axis=1))

    if nc > 1 and mins.horizontal is not None:  # horizontal: (i, j) -> (i, j+1)
        s = mins.horizontal[np.ix_(rows, cols[:-1])]
        add(ids[:, :-1].ravel(), ids[:, 1:].ravel(), s.ravel(), h / 2)
    if nr > 1 and mins.vertical is not None:  # vertical
        s = mins.vertical[np.ix_(rows[:-1], cols)]
        add(ids[:-1, :].ravel(), ids[1:, :].ravel(), s.ravel(), h / 2)
    if nr > 1 and nc > 1 and mins.diagonal is not None and mins.anti is not None:  # diagonals
        r0, c0 = np.ix_(rows[:-1], cols[:-1])
        add(ids[:-1, :-1].ravel(), ids[1:, 1:].ravel(), mins.diagonal[r0, c0].ravel(), h / _SQRT2)
        add(ids[:-1, 1:].ravel(), ids[1:, :-1].ravel(), mins.anti[r0, c0].ravel(), h / _SQRT2)
    cat = lambda parts: np.concatenate(parts) if parts else np.zeros((0, 2), np.int64)  # noqa: E731
    return _Phase(rows, cols, free, cat(out), cat(cand))


def _largest_component(n: int, edges: NDArray[np.int64], alive: NDArray[np.bool_]) -> NDArray[np.bool_]:
    g = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    _, label = connected_components(g, directed=False)
    counts = np.bincount(label[alive], minlength=label.max() + 1) if alive.any() else np.zeros(1, int)
    return alive & (label == int(np.argmax(counts)))


class TerminalInCollision(ValueError):
    """A start or goal closer to an obstacle than the robot's radius plus the clearance."""


def build_roadmap(
    bounds: tuple[float, float, float, float],
    discs: ArrayLike,
    walls: ArrayLike,
    radius: float,
    clearance: float = 0.05,
    separation: float = 0.7,
    spacing: float | None = None,
    terminals: ArrayLike | None = None,
    isolated: Literal["raise", "keep"] = "raise",
) -> tuple[Roadmap, NDArray[np.int64]]:
    """The roadmap of the map and, for each terminal ``(P, 2)``, its vertex id (see the module docstring).

    ``discs (K, 3)`` rows ``(x, y, r)``; ``walls (M, 4)`` rows ``(x0, y0, x1, y1)`` (polygons as their edges);
    ``spacing`` defaults to the best of ``separation + 0.05 k``, ``k = 1 .. 4`` (at least a tracking margin;
module docstring).  Raises ``ValueError`` naming the
    terminal when one is in collision or cannot be linked to the roadmap's main component; with
    ``isolated="keep"`` such a terminal is kept (in its own component: :func:`coordination.mapf.solve`'s
    ``on_unreachable`` then decides) and the best-ranked phase is used.
    """
    disc_a = np.asarray(discs, dtype=float).reshape(-1, 3)
    wall_a = np.asarray(walls, dtype=float).reshape(-1, 4)
    term = np.asarray(terminals if terminals is not None else np.zeros((0, 2)), dtype=float).reshape(-1, 2)
    s = float(spacing) if spacing is not None else float(separation) + 0.05
    m = float(radius) + float(clearance)
    xmin, ymin, xmax, ymax = map(float, bounds)
    obstacles, packed = _obstacles(disc_a, wall_a)

    def clearance_of(p: Array) -> Array:
        inside = np.minimum.reduce([p[:, 0] - xmin, xmax - p[:, 0], p[:, 1] - ymin, ymax - p[:, 1]])
        return np.minimum(signed_distance(p, packed), inside) if len(p) else np.zeros(0)

    # Terminals: in free space, merged when (nearly) equal.
    d_term = clearance_of(term)
    for k in np.flatnonzero(d_term < m):
        x, y = term[k]
        raise TerminalInCollision(f"terminal {k} at ({x:.3f}, {y:.3f}) is in collision: clearance {d_term[k]:.3f} "
                                  f"< {m:.3f}")
    rep = np.arange(len(term))
    if len(term):
        for a, b in sorted(cKDTree(term).query_pairs(MERGE)):
            rep[b] = min(rep[a], rep[b])
        rep = rep[rep]
    uniq = np.unique(rep)

    spacings = [s] if spacing is not None else [s + SPACING_STEP * k for k in range(SPACINGS)]
    scored = []
    for sp in spacings:
        scored += _score_phases(obstacles, (xmin, ymin, xmax, ymax), sp, m, term[uniq], d_term[uniq],
                                float(separation))
    scored.sort(key=lambda e: e[0], reverse=True)

    first_error: ValueError | None = None
    for _, sp, ph, gxy in scored[: PHASES * PHASES]:  # (as many attempts as one spacing has phases)
        try:
            return _assemble(ph, gxy, term, rep, uniq, d_term, packed, m, sp, float(separation))
        except ValueError as e:
            first_error = first_error or e
    assert first_error is not None
    if isolated == "keep":
        _, sp, ph, gxy = scored[0]
        return _assemble(ph, gxy, term, rep, uniq, d_term, packed, m, sp, float(separation), strict=False)
    raise first_error


def _score_phases(obstacles: list[Circle | object], bounds: tuple[float, float, float, float], s: float, m: float,
                  term: Array, d_term: Array, D: float) -> list[tuple[tuple[int, ...], float, _Phase, Array]]:
    """The ``PHASES x PHASES`` grids of spacing ``s``, each with its rank key (module docstring)."""
    xmin, ymin, xmax, ymax = bounds
    fine = occupancy_grid(obstacles, bounds, s / PHASES, inflation=m)  # type: ignore[arg-type]
    centres_x = xmin + (np.arange(fine.shape[1]) + 0.5) * fine.resolution
    centres_y = ymin + (np.arange(fine.shape[0]) + 0.5) * fine.resolution
    X, Y = np.meshgrid(centres_x, centres_y)
    to_border = np.minimum.reduce([X - xmin, xmax - X, Y - ymin, ymax - Y])
    ok = (fine.distance >= m) & (to_border >= m)
    mins = _edge_mins(fine.distance)
    phases = []
    for pi in range(PHASES):
        for pj in range(PHASES):
            ph = _phase(fine, mins, ok, pi, pj, m)
            main = _largest_component(ph.free.size, ph.edges, ph.free.ravel())
            gx, gy = np.meshgrid(centres_x[ph.cols], centres_y[ph.rows])
            gxy = np.stack([gx.ravel(), gy.ravel()], axis=1)
            linked = 0
            if len(term) and main.any():
                mid = np.flatnonzero(main)
                dd, kk = cKDTree(gxy[mid]).query(term, k=9, distance_upper_bound=LINK_REACH * s)
                lattice = mid[np.minimum(kk, len(mid) - 1)]
                dv = fine.distance[ph.rows[lattice // len(ph.cols)], ph.cols[lattice % len(ph.cols)]]
                good = np.isfinite(dd) & (np.minimum(dv, d_term[:, None]) >= m + 0.5 * dd)
                linked = int(good.any(axis=1).sum())
            phases.append(((linked, int(main.sum()), int(ph.free.sum())), ph, gxy))
    return [(key, s, ph, gxy) for key, ph, gxy in phases]


def _assemble(ph: _Phase, gxy: Array, term: Array, rep: NDArray[np.int64], uniq: NDArray[np.int64],
              d_term: Array, packed: ObstacleSet, m: float, s: float, separation: float, strict: bool = True
              ) -> tuple[Roadmap, NDArray[np.int64]]:
    free_ids = np.flatnonzero(ph.free.ravel())
    renum = np.full(ph.free.size, -1, dtype=np.int64)
    renum[free_ids] = np.arange(len(free_ids))
    grid_xy = gxy[free_ids]
    cand = ph.candidates
    if len(cand):
        good = segment_clearance(gxy[cand[:, 0]], gxy[cand[:, 1]], packed) >= m
        cand = cand[good]
    grid_edges = renum[np.concatenate([ph.edges, cand])]
    ng = len(grid_xy)

    # Terminal vertices: reuse a grid vertex at the same point, else a new vertex.
    vid = np.full(len(term), -1, dtype=np.int64)
    new: list[int] = []
    tree = cKDTree(grid_xy) if ng else None
    for t in uniq:
        if tree is not None:
            dd, kk = tree.query(term[t])
            if dd < MERGE:
                vid[t] = int(kk)
                continue
        vid[t] = ng + len(new)
        new.append(int(t))
    vid = vid[rep]
    xy = np.concatenate([grid_xy, term[new].reshape(-1, 2)])
    d_all = np.concatenate([signed_distance(grid_xy, packed) if ng else np.zeros(0), d_term[new]])
    # Links of the new terminal vertices to every vertex within reach (each pair once).
    link_a = np.zeros((0, 2), dtype=np.int64)
    if len(xy) > ng:
        pairs = cKDTree(xy).query_pairs(LINK_REACH * s, output_type="ndarray").astype(np.int64)
        link_a = pairs[pairs.max(axis=1) >= ng]
    if len(link_a):
        length = np.hypot(*(xy[link_a[:, 1]] - xy[link_a[:, 0]]).T)
        sure = np.minimum(d_all[link_a[:, 0]], d_all[link_a[:, 1]]) >= m + 0.5 * length
        check = ~sure
        if check.any():
            sure[check] = segment_clearance(xy[link_a[check, 0]], xy[link_a[check, 1]], packed) >= m
        link_a = link_a[sure]
    edges = np.concatenate([grid_edges.reshape(-1, 2), link_a])
    n = len(xy)
    both = np.concatenate([edges, edges[:, ::-1]])
    g = coo_matrix((np.ones(len(both)), (both[:, 0], both[:, 1])), shape=(n, n)).tocsr()
    g.sum_duplicates()
    g.sort_indices()
    main = _largest_component(n, edges, np.ones(n, dtype=bool))
    for k in range(len(term) if strict else 0):
        if not main[vid[k]]:
            x, y = term[k]
            raise ValueError(f"terminal {k} at ({x:.3f}, {y:.3f}) cannot be linked to the roadmap's main component")
    road = Roadmap(xy, g.indptr.astype(np.int64), g.indices.astype(np.int64), separation, s, ng)
    return road, vid
