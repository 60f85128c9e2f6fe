"""Timed paths on the roadmap: robots planned one after another in space-time, driving as unicycles do.

The joint plan (:mod:`coordination.mapf`, :mod:`coordination.prioritised`) counts steps, and the
dependencies (:mod:`coordination.dependencies`) keep its order whatever the robots' timing: nothing in it
says *when* a robot is somewhere, which is what meeting people who walk on needs. Here time is counted in
ticks of ``tick`` seconds, and each robot in turn (by index first) either waits a tick at a
vertex or drives an edge ``u -> w``: it turns in place at ``omega_max`` to face it, then drives it at
``v_max``; ``k`` ticks after it set off its centre is at

    p(k) = u + clip((k tick - turn) v_max / |w - u|, 0, 1) (w - u),    turn = |wrap(phi_e - theta)| / omega_max,

with ``phi_e`` the edge's heading and ``theta`` the robot's. Every tick of the way is checked against

* the people: ``reach[i]`` [m] from person ``i``'s predicted centre at that tick (NaN: not known then,
  not avoided), and
* the robots planned before it: ``separation`` [m] from their centres at that tick (they stay at their
  goals once there); from one it starts closer to than that (packed at a door, back from giving way),
  ``min(separation, d0 - PART_SLACK + part max(k tick - pi / omega_max, 0))`` with ``d0`` their distance at
  the start: they part at ``part`` [m/s] at least once each has had the time to turn about, instead of
  being no plan at all (``part=None``: ``separation`` all the same).

The search is safe-interval path planning (SIPP, Phillips and Likhachev 2011) in ticks: a vertex's *safe
intervals* are the runs of ticks during which standing there keeps clear of both, a state is ``(vertex,
safe interval, heading sector)`` (headings kept in ``bins`` sectors, each state with the exact heading it
was reached with) and holds its earliest arrival, since a robot may wait anywhere in the interval; from
it each edge is driven at the earliest tick that keeps clear and ends in a safe interval of the next
vertex, one successor per such interval. A* orders the states by arrival plus the roadmap's shortest way
at ``v_max`` (turns left out: admissible), ties to the shorter way in metres, so the first state at the
goal from which the robot may stay there (no robot planned before comes closer than ``separation`` for
the rest of ``horizon``) is its earliest arrival in this order. Standing at the goal once there is left to
the robot's give-way where people walk through it, as in :class:`coordination.prioritised.Hazard`.

It is incomplete: robots not planned yet are not avoided, so a robot whose start a robot planned before
drives through must have left by then; with ``hold`` [s], every robot keeps ``separation`` from where the
robots after it stand for the first ``hold`` seconds, to give them that long (from one it already stands
closer to, it parts at ``part``, as that one will from it); with ``grace`` [s], a robot may stand at its
start, and set off from there, as if nobody walked for the first ``grace`` seconds (someone walking at a
robot that stands is its give-way's to meet, as at its goal). A robot that finds no path within
``horizon`` (or ``expansions`` states) goes to the front of the order and all are planned again,
``restarts`` times at most (as :mod:`coordination.prioritised` does; not when it was first already: no
order would help it); then :class:`NoTimedPath` names it, or, with ``stand``, it stands where it is (a
robot boxed in by people and robots for now: its give-way meets them, and it is planned again later) and
the others are planned round it. Each path comes as a :class:`control.tracking.Trajectory`, a reference
that Kanayama's law tracks, from ``t0``.
"""

from __future__ import annotations

import functools
import heapq
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from control.tracking import Trajectory
from coordination.roadmap import Roadmap

__all__ = ["NoTimedPath", "plan"]

EXPANSIONS = 200_000  #: A* states expanded per robot and order at most: a count, not a clock
#: Two robots that start closer than ``separation`` keep at least what they stand apart less this [m].
PART_SLACK = 0.05


def first_clear_from(points: NDArray[np.float64], lo: int, hi: int, people_from: int, people_near: NDArray[np.int64],
                     who: NDArray[np.int64], walkers: NDArray[np.float64], within: NDArray[np.float64],
                     robots_near: NDArray[np.int64], robots: NDArray[np.int64], others: NDArray[np.float64],
                     gaps: NDArray[np.float64], hold_ticks: int, waiting: NDArray[np.float64],
                     waiting_gap: NDArray[np.float64]) -> int:
    """The first departure tick ``kd`` in ``lo..hi`` from which driving through ``points`` ``(n, 2)`` (the centre
    at ticks ``kd + 1 .. kd + n``) keeps ``within[i]`` from each person ``i`` of ``who`` (``walkers[i, k]``; NaN:
    not known, not avoided; not looked at before ``people_from``), ``gaps[q, k]`` from each robot ``q`` of
    ``robots`` (``others[q, k]``), and during the first ``hold_ticks`` ``waiting_gap[m, k]`` from each robot
    ``m`` waiting at ``waiting[m]``; -1 if none. ``people_near``, ``robots_near``: running counts of ticks at
    which someone comes near the edge at all (a zero first), to skip the departures nobody comes near.

    Plain loops, each stopping at the first point too close: :func:`kernel` compiles it (Numba), since
    the search asks this for each edge out of each state and most answers are found in a few points."""
    n = len(points)
    for kd in range(lo, hi + 1):
        ok = True
        if kd + 1 <= hold_ticks:
            for j in range(n):
                k = kd + 1 + j
                if k > hold_ticks:
                    break
                for m in range(len(waiting)):
                    if math.hypot(points[j, 0] - waiting[m, 0], points[j, 1] - waiting[m, 1]) < waiting_gap[m, k]:
                        ok = False
                        break
                if not ok:
                    break
        if ok and kd >= people_from and people_near[kd + n + 1] > people_near[kd + 1]:
            for i in who:
                for j in range(n):
                    x = walkers[i, kd + 1 + j, 0]
                    if x == x and math.hypot(points[j, 0] - x, points[j, 1] - walkers[i, kd + 1 + j, 1]) < within[i]:
                        ok = False
                        break
                if not ok:
                    break
        if ok and robots_near[kd + n + 1] > robots_near[kd + 1]:
            for q in robots:
                for j in range(n):
                    k = kd + 1 + j
                    if math.hypot(points[j, 0] - others[q, k, 0], points[j, 1] - others[q, k, 1]) < gaps[q, k]:
                        ok = False
                        break
                if not ok:
                    break
        if ok:
            return kd
    return -1


def near_edges_of(a: NDArray[np.float64], b: NDArray[np.float64], q: NDArray[np.float64], r: float
                  ) -> NDArray[np.bool_]:
    """Whether each point ``q[k]`` ``(K, 2)`` is closer than ``r`` to each segment ``a[e] b[e]`` ``(E, 2)``:
    ``(E, K)``; NaN points are near nothing. Each segment's box widened by ``r`` rejects most points at once."""
    out = np.zeros((len(a), len(q)), np.bool_)
    for e in range(len(a)):
        ax, ay, bx, by = a[e, 0], a[e, 1], b[e, 0], b[e, 1]
        dx, dy = bx - ax, by - ay
        ll = max(dx * dx + dy * dy, 1e-12)
        x0, x1, y0, y1 = min(ax, bx) - r, max(ax, bx) + r, min(ay, by) - r, max(ay, by) + r
        for k in range(len(q)):
            x, y = q[k, 0], q[k, 1]
            if not (x0 < x < x1 and y0 < y < y1):  # also False for NaN
                continue
            f = min(max(((x - ax) * dx + (y - ay) * dy) / ll, 0.0), 1.0)
            out[e, k] = math.hypot(ax + f * dx - x, ay + f * dy - y) < r
    return out


@functools.cache
def kernel(name: str) -> Callable[..., Any]:
    """``first_clear_from`` or ``near_edges_of`` compiled with Numba, the first time it is asked for (importing
    Numba costs most of a second, which only a process that times paths should pay), cached on disk."""
    import numba

    return numba.njit(cache=True, nogil=True)(globals()[name])


class NoTimedPath(ValueError):
    """Robot ``index`` finds no timed path within the horizon, behind the robots planned before it."""

    def __init__(self, index: int, horizon: float):
        super().__init__(f"robot {index}: no timed path within {horizon:.0f} s behind the robots planned before it")
        self.index = index


def plan(roadmap: Roadmap, starts: Sequence[int], goals: Sequence[int], headings: Sequence[float], *,
         v_max: float, omega_max: float, separation: float, people: NDArray[np.float64] | None = None,
         reach: Sequence[float] = (), tick: float = 0.1, horizon: float = 90.0, t0: float = 0.0,
         bins: int = 16, restarts: int = 3, expansions: int = EXPANSIONS, hold: float = 0.0,
         grace: float = 0.0, part: float | None = 0.25, fixed: NDArray[np.float64] | None = None,
         budget: int | None = None, stand: set[int] | None = None) -> list[Trajectory]:
    """One :class:`Trajectory` per robot (``starts``, ``goals``: vertex ids; ``headings`` [rad] at the start),
    each from ``t0`` to its arrival; ``people`` ``(P, T + 1, 2)``: each person's predicted centre at every tick
    from ``t0`` (``T = round(horizon / tick)``), ``reach`` ``(P,)``; ``fixed`` ``(F, T + 1, 2)``: the centres of
    robots whose paths are kept, avoided by all as robots planned before them; ``budget``: A* states expanded
    at most over all robots and orders, then :class:`NoTimedPath`; ``stand`` (a set, given empty): a robot that
    still finds no path after the restarts stands where it is for the whole horizon, planned first so that
    the others keep clear of it, and its index is added to the set. See the module's docstring."""
    xy = np.asarray(roadmap.xy, float)
    T = int(round(horizon / tick))
    hold_ticks, grace_ticks = int(round(hold / tick)), int(round(grace / tick))
    walkers = np.zeros((0, T + 1, 2)) if people is None else np.ascontiguousarray(people, float)
    kept = np.zeros((0, T + 1, 2)) if fixed is None else np.asarray(fixed, float)
    if kept.shape[1:] != (T + 1, 2):
        raise ValueError(f"fixed: expected shape (F, {T + 1}, 2), got {kept.shape}")
    spent = [0]  # A* states expanded so far, against ``budget``
    standing: set[int] = set() if stand is None else stand  # the robots that stand where they are
    if walkers.shape[1:] != (T + 1, 2):
        raise ValueError(f"people: expected shape (P, {T + 1}, 2) for {horizon} s in ticks of {tick} s, "
                         f"got {walkers.shape}")
    within = np.asarray(reach, float).reshape(-1)
    if len(within) != len(walkers):
        raise ValueError(f"reach: one per person ({len(walkers)}), got {len(within)}")
    u = np.repeat(np.arange(roadmap.n_vertices), np.diff(roadmap.indptr))
    w = np.asarray(roadmap.indices)
    length = np.hypot(*(xy[w] - xy[u]).T)
    phi = np.arctan2(xy[w, 1] - xy[u, 1], xy[w, 0] - xy[u, 0])
    graph = csr_matrix((np.maximum(length, 1e-9), w, roadmap.indptr), shape=(roadmap.n_vertices,) * 2)
    with np.errstate(invalid="ignore"):  # NaN: not known then, not avoided
        # Whether standing at each vertex during each tick keeps clear of the people: (T + 1, V).
        d = np.hypot(xy[None, None, :, 0] - walkers[:, :, None, 0], xy[None, None, :, 1] - walkers[:, :, None, 1])
        clear_of_people = ~(d < within[:, None, None]).any(axis=0)
    planned: list[NDArray[np.float64]] = []  # centres (T + 1, 2) of the robots planned so far
    gaps: list[NDArray[np.float64]] = []  # what the robot being planned keeps from each of them, at each tick
    others_at, gaps_at = np.zeros((0, T + 1, 2)), np.zeros((0, T + 1))  # the two, as arrays

    def parting(d0: NDArray[np.float64], k: int) -> NDArray[np.float64]:
        """What two robots ``d0`` [m] apart at the start keep at each tick ``0..k`` (``(len(d0), k + 1)``): the
        separation, or from a little less than ``d0`` a gap that opens at ``part`` once they have had the time
        to turn about."""
        opens = (part or 0.0) * np.maximum(tick * np.arange(k + 1) - math.pi / omega_max, 0.0)
        return np.minimum(separation, np.maximum(np.asarray(d0, float)[:, None] - PART_SLACK, 0.0) + opens[None])

    # The roadmap's edges as lists, for the search's inner loop (numpy's scalars are slow one by one).
    out_of, to, metres_of, heading_of = (np.asarray(roadmap.indptr).tolist(), w.tolist(), length.tolist(),
                                         phi.tolist())

    def sector(theta: float) -> int:
        return int(round(theta % (2 * math.pi) / (2 * math.pi) * bins)) % bins

    edge_sector = [sector(h) for h in heading_of]

    def turn_of(e: int, theta: float) -> float:
        return abs((phi[e] - theta + math.pi) % (2 * math.pi) - math.pi) / omega_max

    def along(e: int, turn: float, ticks: NDArray[np.int64]) -> NDArray[np.float64]:
        f = np.clip((ticks * tick - turn) * v_max / max(length[e], 1e-9), 0.0, 1.0)
        return xy[u[e]][None] + f[:, None] * (xy[w[e]] - xy[u[e]])[None]

    drives: dict[tuple[int, float], tuple[float, int]] = {}
    centres_of: dict[tuple[int, float], NDArray[np.float64]] = {}

    def drive(e: int, theta: float) -> tuple[float, int]:
        """Driving edge ``e`` facing ``theta``: the turn [s] and the ticks it takes (headings are the edges' own
        and the starts': few, so each drive is worked out once)."""
        key = (e, theta)
        if key not in drives:
            turn = turn_of(e, theta)
            drives[key] = (turn, int(math.ceil((turn + metres_of[e] / v_max) / tick - 1e-9)))
        return drives[key]

    def centres(e: int, theta: float) -> NDArray[np.float64]:
        """That drive's centre at each of its ticks ``(n, 2)``, worked out once, when first looked at closely."""
        key = (e, theta)
        if key not in centres_of:
            turn, n = drive(e, theta)
            centres_of[key] = along(e, turn, np.arange(1, n + 1))
        return centres_of[key]

    ends_a, ends_b = np.ascontiguousarray(xy[u]), np.ascontiguousarray(xy[w])
    near_edges_kernel, first_clear_kernel = kernel("near_edges_of"), kernel("first_clear_from")

    def near_edges(q: NDArray[np.float64], r: float) -> NDArray[np.bool_]:
        """Whether each of the points ``q`` ``(K, 2)`` (a centre at each tick) is closer than ``r`` to each edge:
        ``(E, K)``."""
        return near_edges_kernel(ends_a, ends_b, np.ascontiguousarray(q, float), float(r))

    def window(near: NDArray[np.bool_]) -> NDArray[np.int64]:
        """Running counts of ``near`` along the ticks, a zero column first: any in ticks ``i..j`` is
        ``c[:, j + 1] > c[:, i]``."""
        return np.concatenate([np.zeros((len(near), 1), np.int64), np.cumsum(near, axis=1)], axis=1)

    # Edge by edge, the ticks at which someone is near enough to need a close look (most are not).
    near_each = [near_edges(q, r) for q, r in zip(walkers, within)]
    people_near = window(np.any(near_each, axis=0) if len(walkers) else np.zeros((len(u), T + 1), bool))
    walker_edge = np.array([near.any(axis=1) for near in near_each], bool).reshape(-1, len(u))  # (P, E) ever
    del near_each
    robots_near = window(np.zeros((len(u), T + 1), bool))
    robot_edge = np.zeros((0, len(u)), bool)  # (Q, E): whether each robot planned so far ever comes near each edge

    # Where robots not planned yet stand, kept clear of for the first ``hold`` seconds (they leave meanwhile):
    # the points, and which edges pass near them.
    waiting = np.zeros((0, 2))
    waiting_gap = np.zeros((0, hold_ticks + 1))  # what it keeps from each of them at each tick of the hold
    waiting_near = np.zeros(len(u), bool)

    no_waiting, no_gap = np.zeros((0, 2)), np.zeros((0, hold_ticks + 1))
    # Edge by edge, who may come near it: the people (for the whole plan), the robots planned so far.
    walkers_of = [np.flatnonzero(walker_edge[:, e]) for e in range(len(u))]
    robots_of: dict[int, NDArray[np.int64]] = {}

    def first_clear(e: int, theta: float, n: int, lo: int, hi: int, from_start: bool) -> int | None:
        """The first departure tick ``kd`` in ``lo..hi`` at which driving edge ``e`` facing ``theta`` (``n``
        ticks) keeps clear of everyone, or None (one that leaves its start within ``grace`` does not look at
        people)."""
        if lo > hi:
            return None
        held = waiting_near[e] and lo + 1 <= hold_ticks
        if not held and people_near[e, lo + n + 1] == people_near[e, lo + 1] \
                and robots_near[e, lo + n + 1] == robots_near[e, lo + 1]:
            return lo  # nobody comes near the edge while it drives it: most departures
        if e not in robots_of:
            robots_of[e] = np.flatnonzero(robot_edge[:, e])
        kd = first_clear_kernel(centres(e, theta), lo, hi, grace_ticks if from_start else 0, people_near[e],
                                walkers_of[e], walkers, within, robots_near[e], robots_of[e], others_at, gaps_at,
                                hold_ticks if held else 0, waiting if held else no_waiting,
                                waiting_gap if held else no_gap)
        return None if kd < 0 else int(kd)

    def runs(free: NDArray[np.bool_]) -> list[tuple[int, int]]:
        """The safe intervals of a vertex: the runs of ticks ``(first, last)`` during which standing there is clear."""
        edges = np.diff(np.concatenate([[0], free.astype(np.int8), [0]]))
        return list(zip(np.flatnonzero(edges == 1).tolist(), (np.flatnonzero(edges == -1) - 1).tolist()))

    def unroll(hops: list[tuple[int, int, int, float, float]], start: int, heading: float, k_end: int
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The path found, tick by tick, from its hops ``(edge, departure tick, arrival tick, turn, heading
        before)``: centres for the whole horizon (at the goal after the arrival) and headings (unwrapped) up
        to the arrival."""
        centres = np.tile(xy[start], (T + 1, 1))
        theta = np.full(k_end + 1, heading)
        for e, kd, ka, turn, before in hops:
            ticks = np.arange(1, ka - kd + 1)
            delta = (phi[e] - before + math.pi) % (2 * math.pi) - math.pi
            centres[kd + 1:ka + 1] = along(e, turn, ticks)
            centres[ka + 1:] = xy[w[e]]
            theta[kd + 1:ka + 1] = heading + np.sign(delta) * np.minimum(ticks * tick, turn) * omega_max
            heading += delta  # unwrapped: the trajectory's headings turn on, never jump
            theta[ka + 1:] = heading
        return centres, theta

    def in_order(order: list[int]) -> list[Trajectory]:
        """Every robot planned in ``order``, behind those before it; by index."""
        nonlocal robots_near, robot_edge, waiting, waiting_gap, waiting_near, others_at, gaps_at
        planned[:] = list(kept)
        near_kept = [near_edges(q, separation) for q in kept]
        robots_near = window(np.any(near_kept, axis=0) if len(kept) else np.zeros((len(u), T + 1), bool))
        robot_edge = np.array([near.any(axis=1) for near in near_kept], bool).reshape(-1, len(u))
        robots_of.clear()
        trajectories: dict[int, Trajectory] = {}

        def add(a: int, trajectory: Trajectory, centres: NDArray[np.float64]) -> None:
            """Robot ``a`` planned: those after it keep clear of its ``centres`` at every tick."""
            nonlocal robots_near, robot_edge
            trajectories[a] = trajectory
            planned.append(centres)
            near = near_edges(centres, separation)
            robots_near += window(near)
            robot_edge = np.vstack([robot_edge, np.asarray(near.any(axis=1))[None]])
            robots_of.clear()

        for i, a in enumerate(order):
            s, g = int(starts[a]), int(goals[a])
            if a in standing:
                add(a, Trajectory(t0 + np.array([0.0, horizon]), np.full(2, xy[s, 0]), np.full(2, xy[s, 1]),
                                  np.full(2, float(headings[a])), np.zeros(2), np.zeros(2)), np.tile(xy[s], (T + 1, 1)))
                continue
            # From each robot planned before, ``separation`` at every tick; from one it starts closer to, a gap
            # that opens from a little less than they stand apart (they part).
            gaps[:] = [np.full(T + 1, separation) if part is None else
                       parting(np.array([float(np.hypot(*(xy[s] - q[0])))]), T)[0] for q in planned]
            others_at = np.array(planned).reshape(-1, T + 1, 2)
            gaps_at = np.array(gaps).reshape(-1, T + 1)
            clear_of_robots = np.ones((T + 1, roadmap.n_vertices), bool)
            for q, gap in zip(planned, gaps):
                clear_of_robots &= np.hypot(xy[None, :, 0] - q[:, None, 0], xy[None, :, 1] - q[:, None, 1]) \
                    >= gap[:, None]
            free = clear_of_people & clear_of_robots
            # The robots after it, where they stand; from one it starts closer to than the separation, it parts at
            # ``part`` as they will from it (``part=None``: it is left out).
            later = xy[[int(starts[b]) for b in order[i + 1:]]].reshape(-1, 2)
            d0 = np.hypot(*(later - xy[s]).T)
            keep = d0 >= separation if part is None else np.ones(len(d0), bool)
            waiting, d0 = later[keep], d0[keep]
            waiting_gap = parting(d0, hold_ticks) if part is not None else \
                np.full((len(d0), hold_ticks + 1), separation)
            if hold_ticks > 0 and len(waiting):
                # (M, V): from each robot waiting, each vertex
                near = np.hypot(xy[None, :, 0] - waiting[:, None, 0], xy[None, :, 1] - waiting[:, None, 1])
                free[:hold_ticks + 1] &= ~(near[None] < waiting_gap.T[:, :, None]).any(axis=1)
                waiting_near = np.asarray(near_edges(waiting, separation).any(axis=1))
            else:
                waiting_near = np.zeros(len(u), bool)
            # Where it stands now, someone walking at it is its give-way's to meet (as at its goal), for a while.
            free[:grace_ticks + 1, s] = clear_of_robots[:grace_ticks + 1, s]
            free[0, s] = True
            safe: dict[int, list[tuple[int, int]]] = {}

            def intervals_of(vertex: int, safe: dict[int, list[tuple[int, int]]] = safe,
                             free: NDArray[np.bool_] = free) -> list[tuple[int, int]]:
                if vertex not in safe:
                    safe[vertex] = runs(free[:, vertex])
                return safe[vertex]
            # May it stay at its goal from tick k on (robots only: see the module's docstring)? From when:
            stays = np.flip(np.logical_and.accumulate(np.flip(clear_of_robots[:, g])))
            settle = int(np.argmax(stays)) if stays.any() else T + 1
            # Ticks left at least: the roadmap's shortest way at v_max (turns left out), the A* heuristic.
            ticks_left = (shortest_path(graph, indices=g) / v_max / tick).tolist()
            # Safe-interval A* (SIPP): a state is (vertex, its safe interval's first tick, heading sector), with
            # its earliest arrival tick, its exact heading and the hop that got it there.
            Key = tuple[int, int, int]
            first: Key = (s, 0, sector(headings[a]))
            best: dict[Key, int] = {first: 0}
            facing: dict[Key, float] = {first: float(headings[a])}
            came: dict[Key, tuple[Key, tuple[int, int, int, float, float]]] = {}
            driven: dict[Key, float] = {first: 0.0}  # metres, to break ties: the shorter way, then the later
            heap: list[tuple[float, float, int, Key]] = [(ticks_left[s], 0.0, 0, first)]
            expanded = 0
            arrived: tuple[Key, int] | None = None
            while heap and expanded < expansions and (budget is None or spent[0] < budget):
                _, far, negka, key = heapq.heappop(heap)
                ka = -negka
                if (ka, far) > (best[key], driven[key]):
                    continue
                expanded += 1
                spent[0] += 1
                v, begin, _ = key
                end = next(last for b, last in intervals_of(v) if b == begin)
                if v == g and max(ka, settle) <= max(end, ka):
                    arrived = (key, max(ka, settle))
                    break
                theta = facing[key]
                for e in range(out_of[v], out_of[v + 1]):
                    wv = to[e]
                    if not math.isfinite(ticks_left[wv]):
                        continue
                    turn, n = drive(e, theta)
                    intervals = intervals_of(wv)
                    kd = ka
                    for b, last in intervals:
                        if last < kd + n:
                            continue
                        kd = max(kd, b - n)
                        hi = min(end, min(last, T) - n)
                        found = first_clear(e, theta, n, kd, hi, v == s)
                        if found is None:
                            if max(kd, hi + 1) > end:
                                break
                            continue
                        kd = found
                        state = (wv, b, edge_sector[e])
                        metres = driven[key] + metres_of[e]
                        if (kd + n, metres) < (best.get(state, T + 1), driven.get(state, math.inf)):
                            best[state], facing[state], driven[state] = kd + n, heading_of[e], metres
                            came[state] = (key, (e, kd, kd + n, turn, theta))
                            heapq.heappush(heap, (kd + n + ticks_left[wv], metres, -(kd + n), state))
                        kd = last - n + 1  # a later interval of w: depart later still
            if arrived is None:
                raise NoTimedPath(a, horizon)
            key, k_end = arrived
            hops = []
            while key in came:
                key, hop = came[key]
                hops.append(hop)
            centres, heading_at = unroll(hops[::-1], s, float(headings[a]), k_end)
            # Speeds over each tick, from the samples: the reference's feed-forward (held at the last).
            speed = np.append(np.hypot(*np.diff(centres[:k_end + 1], axis=0).T) / tick, 0.0)
            rate = np.append(np.diff(heading_at) / tick, 0.0)
            trajectory = Trajectory(t0 + np.arange(k_end + 1) * tick, centres[:k_end + 1, 0], centres[:k_end + 1, 1],
                                    heading_at, speed, rate)
            add(a, trajectory, centres)
        return [trajectories[a] for a in range(len(starts))]

    order = list(range(len(starts)))
    restarted = 0
    while True:
        try:
            return in_order(order)
        except NoTimedPath as exc:
            if budget is not None and spent[0] >= budget:
                raise
            # Planned first (behind the kept paths and those standing only), another order would not help.
            if restarted < restarts and order[0] != exc.index:
                restarted += 1
            elif stand is None or exc.index in standing:
                raise
            else:
                standing.add(exc.index)
            order = [exc.index] + [a for a in order if a != exc.index]

