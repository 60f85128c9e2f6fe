"""The simulator core: every robot, obstacle and reading of a world, as numpy arrays.

Pure and synchronous (no I/O, no asyncio): :meth:`World.step` is the whole tick
that the world process, the benchmark and the tests all run.

State, N robots in struct-of-arrays form (one row per robot)::

    pose   (N, 3)  x [m], y [m], theta [rad] in (-pi, pi]
    v, omega (N,)  the commands applied during the last step
    radius (N,)    body radius [m]

Obstacles are discs (static or moving: constant velocity, or a looped
polyline of waypoints at constant speed) and wall segments.

The *distance* from a robot to a thing is from the robot's centre to the
nearest point of the thing (another robot's disc, an obstacle's disc, a wall);
the robot perceives the thing when that distance is at most its
``sensor_range``. The core measures nothing else: separations, clearances and
contacts are the runner's, from the poses the world publishes
(:mod:`scenarios.metrics`).

Neighbour search is a uniform grid of cell size ``h >= sensor_range + max
radius`` (and ``>= 2 max radius``): cells are numbered column-major, robots are
sorted by cell, and one column of cells is a contiguous run of the sorted
array, so a query over a box of cells costs one ``searchsorted`` per column.
Everything within ``h`` of a robot is found; nothing farther is looked at.
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from control.geometry import nearest_on_segment
from control.unicycle import step as unicycle_step

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

__all__ = ["DiscBody", "WallBody", "Sensing", "World", "ragged_arange"]


# -- obstacles ---------------------------------------------------------------------


@dataclass
class DiscBody:
    """A disc obstacle as the simulator moves it: static, at constant velocity, or looping through waypoints
    (built from a scenario's :class:`world.models.Disc` or an ``obstacles/add``).

    With ``waypoints`` (at least two), the disc starts at the first one and runs
    the closed polyline through them at ``speed`` m/s, forever; ``x, y, vx, vy``
    then follow from the path.
    """

    id: str
    x: float
    y: float
    radius: float
    vx: float = 0.0
    vy: float = 0.0
    known: bool = True  # on the map beforehand (scenario) vs unexpected (added at run time)
    waypoints: list[tuple[float, float]] | None = None
    speed: float = 0.0
    give_way: float = 0.0  # > 0: it waits while its next step would bring it within this gap of a robot

    @property
    def moving(self) -> bool:
        return (self.waypoints is not None and len(self.waypoints) >= 2 and self.speed > 0) or \
            bool(self.vx or self.vy)


@dataclass(frozen=True)
class WallBody:
    """A wall as the simulator senses it: the segment from ``(x0, y0)`` to ``(x1, y1)`` (a scenario's
    :class:`world.models.Wall`)."""

    id: str
    x0: float
    y0: float
    x1: float
    y1: float


def _loop_position(waypoints: FloatArray, s: float) -> tuple[float, float, float, float]:
    """Position and velocity direction at arc length ``s`` along the closed polyline ``waypoints``."""
    ends = np.roll(waypoints, -1, axis=0)
    lengths = np.linalg.norm(ends - waypoints, axis=1)
    total = float(lengths.sum())
    if total <= 0.0:
        return float(waypoints[0, 0]), float(waypoints[0, 1]), 0.0, 0.0
    s = s % total
    cumulative = np.concatenate(([0.0], np.cumsum(lengths)))
    k = min(int(np.searchsorted(cumulative, s, side="right")) - 1, len(lengths) - 1)
    direction = (ends[k] - waypoints[k]) / max(lengths[k], 1e-12)
    point = waypoints[k] + direction * (s - cumulative[k])
    return float(point[0]), float(point[1]), float(direction[0]), float(direction[1])


class _LoopPath:
    """A closed polyline's geometry, computed once (as :func:`_loop_position` does) and read per step in plain floats.

    ``position(s)`` is ``_loop_position(waypoints, s)``, the same arithmetic
    without rebuilding the arrays each step.
    """

    def __init__(self, waypoints: FloatArray):
        ends = np.roll(waypoints, -1, axis=0)
        lengths = np.linalg.norm(ends - waypoints, axis=1)
        self.total = float(lengths.sum())
        self.first = (float(waypoints[0, 0]), float(waypoints[0, 1]))
        self.cumulative = np.concatenate(([0.0], np.cumsum(lengths))).tolist()
        direction = (ends - waypoints) / np.maximum(lengths, 1e-12)[:, None]
        self.segments = [(float(p[0]), float(p[1]), float(d[0]), float(d[1]), c)
                         for p, d, c in zip(waypoints, direction, self.cumulative)]

    def position(self, s: float) -> tuple[float, float, float, float]:
        if self.total <= 0.0:
            return self.first[0], self.first[1], 0.0, 0.0
        s = s % self.total
        k = min(bisect_right(self.cumulative, s) - 1, len(self.segments) - 1)
        px, py, dx, dy, c = self.segments[k]
        return px + dx * (s - c), py + dy * (s - c), dx, dy


def _loop_path(disc: DiscBody) -> _LoopPath:
    """The disc's cached :class:`_LoopPath`, rebuilt whenever its waypoints change."""
    key = tuple(map(tuple, disc.waypoints))  # type: ignore[arg-type]
    cached = getattr(disc, "_loop_path", None)
    if cached is None or cached[0] != key:
        cached = (key, _LoopPath(np.asarray(disc.waypoints, float)))
        disc._loop_path = cached  # type: ignore[attr-defined]
    return cached[1]


# -- results of a tick -------------------------------------------------------------


@dataclass
class Sensing:
    """What every robot perceives, as flat arrays sorted by observer then distance.

    ``robot_offsets[i]:robot_offsets[i+1]`` is the slice of robot ``i``'s
    readings in the ``robot_*`` arrays (CSR layout), and likewise for discs and
    walls. ``*_distance`` follows the module's convention (centre to nearest
    point); ``wall_point`` is the nearest point of the wall.
    """

    robot_observer: IntArray
    robot_other: IntArray
    robot_distance: FloatArray
    robot_offsets: IntArray
    disc_observer: IntArray
    disc_index: IntArray
    disc_distance: FloatArray
    disc_offsets: IntArray
    wall_observer: IntArray
    wall_index: IntArray
    wall_distance: FloatArray
    wall_point: FloatArray
    wall_offsets: IntArray


# -- helpers -----------------------------------------------------------------------


def ragged_arange(counts: IntArray) -> tuple[IntArray, IntArray]:
    """For ``counts = [2, 0, 3]``: owners ``[0, 0, 2, 2, 2]`` and offsets ``[0, 1, 0, 1, 2]``.

    The vectorised form of ``for q, c in enumerate(counts): for k in range(c)``.
    """
    counts = np.asarray(counts, dtype=np.int64)
    owners = np.repeat(np.arange(len(counts), dtype=np.int64), counts)
    starts = np.cumsum(counts) - counts
    offsets = np.arange(int(counts.sum()), dtype=np.int64) - np.repeat(starts, counts)
    return owners, offsets


def _by_observer(observer: IntArray, distance: FloatArray) -> IntArray:
    """The order that sorts readings by observer, then by distance.

    One float argsort on ``observer + squashed distance`` instead of a
    ``lexsort`` (several times faster); the squash maps any distance into
    ``[0, 1)`` monotonically, so ties between observers cannot mix.
    """
    squashed = 0.5 + np.arctan(distance) / np.pi * 0.999
    key = observer + squashed
    if not len(observer) or observer.max() > np.iinfo(np.uint16).max:
        return np.argsort(key, kind="stable")
    # The same order, cheaper: radix-sort by observer first (16-bit keys), then a stable
    # sort of the keys that are now in runs per observer. Equal keys have the same
    # observer (the squash keeps observers apart), so ties keep their input order as above.
    by_observer = np.argsort(observer.astype(np.uint16), kind="stable")
    return by_observer.take(np.argsort(key.take(by_observer), kind="stable"))


def _offsets(observer: IntArray, n: int) -> IntArray:
    """CSR offsets of a sorted ``observer`` array over ``n`` observers."""
    return np.searchsorted(observer, np.arange(n + 1)).astype(np.int64)


class _Grid:
    """Robots bucketed by cell; answers "which robots lie in this box of cells" in bulk.

    The grid is padded by one empty cell on every side, so a robot's 3 x 3 block
    never leaves it (:meth:`neighbours` needs no clamping). When the cells are
    not many more than the robots, a dense table ``start[key]`` (first sorted
    robot in cell ``key``) replaces the binary searches; otherwise (robots spread
    over a huge, mostly empty area) the lookups are ``searchsorted`` on the
    sorted keys. Both answer the same.
    """

    def __init__(self, xy: FloatArray, h: float):
        self.h = h
        cells = np.floor(xy / h).astype(np.int64)
        self.lo = cells.min(axis=0) - 1
        self.hi = cells.max(axis=0) + 1
        self.rows = int(self.hi[1] - self.lo[1] + 1)
        columns = int(self.hi[0] - self.lo[0] + 1)
        col = cells[:, 0] - self.lo[0]
        row = cells[:, 1] - self.lo[1]
        keys = col * self.rows + row
        # A stable sort either way; on keys that fit 16 bits numpy radix-sorts (several times faster).
        small = columns * self.rows <= np.iinfo(np.uint16).max
        self.order = np.argsort(keys.astype(np.uint16) if small else keys, kind="stable")
        self.keys = keys[self.order]
        self.cells = cells
        self._col, self._row = col, row
        n_cells = columns * self.rows
        if n_cells <= 4 * len(keys) + 4096:
            self.start: IntArray | None = np.zeros(n_cells + 1, np.int64)
            np.cumsum(np.bincount(keys, minlength=n_cells), out=self.start[1:])
        else:
            self.start = None

    def _first(self, key: IntArray) -> IntArray:
        """Index into the sorted robots of the first one whose key is ``>= key`` (``0 <= key <= cells``)."""
        if self.start is not None:
            return self.start[key]
        return np.searchsorted(self.keys, key, side="left")

    def _runs(self, first: IntArray, last: IntArray) -> tuple[IntArray, IntArray]:
        """For runs ``first[r]:last[r]`` of the sorted robots: each element's run and robot index."""
        length = last - first
        run = np.repeat(np.arange(len(length), dtype=np.int64), length)
        # Position in the sorted array: first[run] + (offset within the run).
        skip = first - (np.cumsum(length) - length)
        return run, self.order[np.arange(len(run), dtype=np.int64) + skip[run]]

    def query(self, box_lo: IntArray, box_hi: IntArray) -> tuple[IntArray, IntArray]:
        """``(query, robot)`` pairs: every robot whose cell lies in query ``q``'s box ``[lo, hi]`` (inclusive)."""
        lo = np.maximum(box_lo, self.lo)
        hi = np.minimum(box_hi, self.hi)
        columns = np.maximum(hi[:, 0] - lo[:, 0] + 1, 0) * (hi[:, 1] >= lo[:, 1])
        owner, k = ragged_arange(columns)
        column = (lo[owner, 0] + k - self.lo[0]) * self.rows
        first = self._first(column + (lo[owner, 1] - self.lo[1]))
        last = self._first(column + (hi[owner, 1] - self.lo[1] + 1))
        run, robot = self._runs(first, last)
        return owner[run], robot

    def neighbours(self) -> tuple[IntArray, IntArray]:
        """``(i, j)`` pairs: every robot ``j`` in the 3 x 3 block of cells around robot ``i`` (``j == i`` too).

        The same pairs in the same order as ``query(cells - 1, cells + 1)``.
        """
        base = (self._col[:, None] + np.arange(-1, 2)) * self.rows  # (N, 3): the three columns
        first = self._first(base + (self._row - 1)[:, None]).ravel()
        last = self._first(base + (self._row + 2)[:, None]).ravel()
        run, robot = self._runs(first, last)
        return run // 3, robot


# -- the world ---------------------------------------------------------------------


@dataclass
class World:
    """Robots, obstacles and walls; :meth:`step` advances them all by one tick."""

    sensor_range: float = 2.0
    v_max: float | None = None
    omega_max: float | None = None
    t: float = 0.0
    steps: int = 0
    names: list[str] = field(default_factory=list)
    pose: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    v: FloatArray = field(default_factory=lambda: np.zeros(0))
    omega: FloatArray = field(default_factory=lambda: np.zeros(0))
    radius: FloatArray = field(default_factory=lambda: np.zeros(0))
    discs: dict[str, DiscBody] = field(default_factory=dict)
    walls: list[WallBody] = field(default_factory=list)
    sensing: Sensing | None = None

    def __post_init__(self) -> None:
        self._index: dict[str, int] = {name: i for i, name in enumerate(self.names)}
        self._disc_arrays: tuple[list[str], FloatArray] | None = None

    # -- building ------------------------------------------------------------------

    def add_robot(self, name: str, x: float, y: float, theta: float = 0.0, radius: float = 0.2) -> int:
        """Add a robot (or place an existing one at a new pose); returns its index."""
        if name in self._index:
            i = self._index[name]
            self.pose[i] = (x, y, theta)
            self.radius[i] = radius
            return i
        self._index[name] = len(self.names)
        self.names.append(name)
        self.pose = np.vstack((self.pose, [[x, y, theta]]))
        self.v = np.append(self.v, 0.0)
        self.omega = np.append(self.omega, 0.0)
        self.radius = np.append(self.radius, radius)
        return self._index[name]

    def add_robots(self, names: list[str], pose: ArrayLike, radius: ArrayLike) -> None:
        """Add many robots at once (scenarios, benchmarks)."""
        pose = np.asarray(pose, dtype=float).reshape(-1, 3)
        radius = np.broadcast_to(np.asarray(radius, dtype=float), (len(names),))
        for name in names:
            self._index[name] = len(self.names)
            self.names.append(name)
        self.pose = np.vstack((self.pose, pose))
        self.v = np.concatenate((self.v, np.zeros(len(names))))
        self.omega = np.concatenate((self.omega, np.zeros(len(names))))
        self.radius = np.concatenate((self.radius, radius))

    def index(self, name: str) -> int:
        return self._index[name]

    def put_disc(self, disc: DiscBody) -> None:
        """Add a disc, or replace the one with the same id."""
        if disc.waypoints is not None:
            disc.x, disc.y, ux, uy = _loop_position(np.asarray(disc.waypoints, float), 0.0)
            disc._path_s = 0.0  # type: ignore[attr-defined]
            if disc.moving:  # seen walking from the first perception on, not standing until the first tick
                disc.vx, disc.vy = ux * disc.speed, uy * disc.speed
        self.discs[disc.id] = disc
        self._disc_arrays = None

    def remove_disc(self, disc_id: str) -> bool:
        self._disc_arrays = None
        return self.discs.pop(disc_id, None) is not None

    def disc_arrays(self) -> tuple[list[str], FloatArray]:
        """The discs as ``(ids, array (M, 3) of x, y, radius)``, cached until one changes."""
        if self._disc_arrays is None:
            ids = list(self.discs)
            rows = [(d.x, d.y, d.radius) for d in self.discs.values()]
            self._disc_arrays = (ids, np.asarray(rows, dtype=float).reshape(-1, 3))
        return self._disc_arrays

    # -- the tick ------------------------------------------------------------------

    def step(self, dt: float, v_cmd: ArrayLike, omega_cmd: ArrayLike) -> Sensing:
        """One tick: move obstacles and robots, then sense."""
        self._move_discs(dt)
        self.v, self.omega = (np.broadcast_to(np.asarray(c, dtype=float), (len(self.names),)).copy()
                              for c in (v_cmd, omega_cmd))
        if len(self.names):
            self.pose = unicycle_step(self.pose, self.v, self.omega, dt, v_max=self.v_max, omega_max=self.omega_max)
        self.t += dt
        self.steps += 1
        self.sensing = self.sense()
        return self.sensing

    def _move_discs(self, dt: float) -> None:
        moved = False
        for disc in self.discs.values():
            if disc.waypoints is not None and len(disc.waypoints) >= 2:
                s = disc._path_s + disc.speed * dt  # type: ignore[attr-defined]
                x, y, ux, uy = _loop_path(disc).position(s)
                if self._gives_way(disc, x, y):
                    disc.vx = disc.vy = 0.0  # waiting: seen standing
                    continue
                disc._path_s = s  # type: ignore[attr-defined]
                disc.x, disc.y = x, y
                disc.vx, disc.vy = ux * disc.speed, uy * disc.speed
                moved = True
            elif disc.vx or disc.vy:
                x, y = disc.x + disc.vx * dt, disc.y + disc.vy * dt
                if self._gives_way(disc, x, y):
                    continue
                disc.x, disc.y = x, y
                moved = True
        if moved:
            self._disc_arrays = None

    def _gives_way(self, disc: DiscBody, x: float, y: float) -> bool:
        """A disc that gives way (a person) does not step to ``(x, y)`` if that brings it closer to a robot
        it would then be within ``give_way`` of (disc to disc); stepping away is always allowed."""
        if disc.give_way <= 0.0 or not len(self.names):
            return False
        xy = self.pose[:, :2]
        after = np.hypot(xy[:, 0] - x, xy[:, 1] - y)
        before = np.hypot(xy[:, 0] - disc.x, xy[:, 1] - disc.y)
        return bool(np.any((after - self.radius - disc.radius < disc.give_way) & (after < before)))

    def cell_size(self) -> float:
        r_max = float(self.radius.max()) if len(self.radius) else 0.0
        return max(self.sensor_range + r_max, 2.0 * r_max, 1e-6)

    def sense(self) -> Sensing:
        """Readings for the current state (called by :meth:`step`)."""
        n = len(self.names)
        xy = self.pose[:, :2]
        empty_i, empty_f = np.zeros(0, np.int64), np.zeros(0)
        if n == 0:
            zero = np.zeros(1, np.int64)
            return Sensing(empty_i, empty_i, empty_f, zero, empty_i, empty_i, empty_f, zero,
                           empty_i, empty_i, empty_f, np.zeros((0, 2)), zero)
        h = self.cell_size()
        grid = _Grid(xy, h)

        # Robot-robot: each pair once (i < j), from the 3 x 3 block of cells around i.
        # (Filters are flatnonzero + take: about twice as fast as boolean masks on several arrays.)
        x, y = np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1])
        qi, qj = grid.neighbours()
        keep = np.flatnonzero(qi < qj)
        qi, qj = qi.take(keep), qj.take(keep)
        centre = np.hypot(x.take(qi) - x.take(qj), y.take(qi) - y.take(qj))
        near = np.flatnonzero(centre <= h)
        qi, qj, centre = qi.take(near), qj.take(near), centre.take(near)
        ri, rj = self.radius.take(qi), self.radius.take(qj)
        # Both directions, each with the distance to the *other* robot's nearest point.
        observer = np.concatenate((qi, qj))
        other = np.concatenate((qj, qi))
        distance = np.concatenate((centre - rj, centre - ri))
        seen = np.flatnonzero(distance <= self.sensor_range)
        observer, other, distance = observer.take(seen), other.take(seen), distance.take(seen)
        order = _by_observer(observer, distance)
        robot_observer = observer.take(order)
        disc_observer, disc_index, disc_distance = self._sense_discs(grid, h)
        wall_observer, wall_index, wall_distance, wall_point = self._sense_walls(grid, h)
        return Sensing(robot_observer, other.take(order), distance.take(order), _offsets(robot_observer, n),
                       disc_observer, disc_index, disc_distance, _offsets(disc_observer, n),
                       wall_observer, wall_index, wall_distance, wall_point, _offsets(wall_observer, n))

    def _sense_discs(self, grid: _Grid, h: float) -> tuple[IntArray, IntArray, FloatArray]:
        ids, rows = self.disc_arrays()
        xy = self.pose[:, :2]
        if not ids:
            return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
        reach = rows[:, 2] + h  # a robot farther than this from the disc's centre does not see it
        lo = np.floor((rows[:, :2] - reach[:, None]) / h).astype(np.int64)
        hi = np.floor((rows[:, :2] + reach[:, None]) / h).astype(np.int64)
        disc, robot = grid.query(lo, hi)
        gap_centre = np.linalg.norm(xy[robot] - rows[disc, :2], axis=1) - rows[disc, 2]
        seen = gap_centre <= self.sensor_range
        robot, disc, gap_centre = robot[seen], disc[seen], gap_centre[seen]
        order = _by_observer(robot, gap_centre)
        return robot[order], disc[order], gap_centre[order]

    def _sense_walls(self, grid: _Grid, h: float) -> tuple[IntArray, IntArray, FloatArray, FloatArray]:
        xy = self.pose[:, :2]
        if not self.walls:
            return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros((0, 2))
        seg = np.asarray([(w.x0, w.y0, w.x1, w.y1) for w in self.walls], dtype=float)
        lo = np.floor((np.minimum(seg[:, :2], seg[:, 2:]) - h) / h).astype(np.int64)
        hi = np.floor((np.maximum(seg[:, :2], seg[:, 2:]) + h) / h).astype(np.int64)
        wall, robot = grid.query(lo, hi)
        nearest = nearest_on_segment(xy[robot], seg[wall, :2], seg[wall, 2:])
        distance = np.linalg.norm(xy[robot] - nearest, axis=1)
        seen = distance <= self.sensor_range
        robot, wall, distance, nearest = robot[seen], wall[seen], distance[seen], nearest[seen]
        order = _by_observer(robot, distance)
        return robot[order], wall[order], distance[order], nearest[order]
