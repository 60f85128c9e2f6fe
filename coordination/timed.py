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

The search itself (:func:`search`) and the edges near a path (:func:`near_edges_of`) are plain loops over
arrays, compiled with Numba (:func:`kernel`; :func:`warm` compiles them ahead): in Python the search cost
about 125 us a state, and a plan of 32 robots expands some 400,000.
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


def search(s: int, g: int, sector0: int, heading0: float, bins: int, T: int, settle: int, expansions: int,
           out_of: NDArray[np.int64], u: NDArray[np.int64], w: NDArray[np.int64], xy: NDArray[np.float64],
           length: NDArray[np.float64], phi: NDArray[np.float64], edge_sector: NDArray[np.int64],
           ticks_left: NDArray[np.float64], first_of: NDArray[np.int64], vertex_of: NDArray[np.int64],
           begins: NDArray[np.int64], lasts: NDArray[np.int64], tick: float, v_max: float, omega_max: float,
           grace_ticks: int,
           people_near: NDArray[np.int64], walker_edge: NDArray[np.bool_], walkers: NDArray[np.float64],
           within: NDArray[np.float64], robots_near: NDArray[np.int64], robot_edge: NDArray[np.bool_],
           others: NDArray[np.float64], gaps: NDArray[np.float64], hold_ticks: int, waiting_near: NDArray[np.bool_],
           waiting: NDArray[np.float64], waiting_gap: NDArray[np.float64]
           ) -> tuple[int, int, NDArray[np.float64]]:
    """Safe-interval A* for one robot from vertex ``s`` (heading ``heading0``, in sector ``sector0``) to ``g``:
    ``(states expanded, arrival tick or -1, hops)``, the hops ``(edge, departure, arrival, turn, heading
    before)`` from the goal back. The safe intervals of vertex ``v`` are ``begins[first_of[v]:first_of[v + 1]]``
    to ``lasts[...]``, in order (``vertex_of``: each one's vertex); a state is (interval, sector), numbered
    ``interval * bins + sector``, which orders states as ``(vertex, interval's first tick, sector)`` do. A
    departure keeps ``within[i]`` from each person who comes near the edge (``walkers[i, k]``, NaN: not
    known; not looked at within ``grace_ticks`` of the start), ``gaps[q, k]`` from each robot planned before
    (``others[q, k]``), and during the first ``hold_ticks`` ``waiting_gap[m, k]`` from each robot waiting at
    ``waiting[m]``; ``people_near``, ``robots_near`` (running counts, a zero first) skip the departures
    nobody comes near. See :func:`plan`.

    Plain loops (compiled by :func:`kernel`): each check stops at the first point too close, which
    whole-array numpy cannot, and the search makes some hundreds of thousands of them per plan."""
    n_states = len(begins) * bins
    best = np.full(n_states, T + 1, np.int64)
    driven = np.full(n_states, np.inf)
    facing = np.zeros(n_states)
    parent = np.full(n_states, -1, np.int64)
    hop = np.zeros((n_states, 5))
    first = first_of[s] * bins + sector0  # its start's first interval: standing there at tick 0 is clear
    best[first], driven[first], facing[first] = 0, 0.0, heading0
    heap = [(ticks_left[s], 0.0, 0, first)]
    expanded, arrived, k_end = 0, -1, -1
    while len(heap) > 0 and expanded < expansions:
        _, far, negka, key = heapq.heappop(heap)
        ka = -negka
        if ka > best[key] or (ka == best[key] and far > driven[key]):
            continue
        expanded += 1
        interval = key // bins
        v, end = vertex_of[interval], lasts[interval]
        if v == g and max(ka, settle) <= max(end, ka):
            arrived, k_end = key, max(ka, settle)
            break
        theta = facing[key]
        for e in range(out_of[v], out_of[v + 1]):
            wv = w[e]
            if not math.isfinite(ticks_left[wv]):
                continue
            turn = abs((phi[e] - theta + math.pi) % (2 * math.pi) - math.pi) / omega_max
            n = int(math.ceil((turn + length[e] / v_max) / tick - 1e-9))
            ax, ay = xy[u[e], 0], xy[u[e], 1]
            dx, dy = xy[wv, 0] - ax, xy[wv, 1] - ay
            reach = max(length[e], 1e-9)
            kd = ka
            for j in range(first_of[wv], first_of[wv + 1]):
                b, last = begins[j], lasts[j]
                if last < kd + n:
                    continue
                kd = max(kd, b - n)
                hi = min(end, min(last, T) - n)
                found = -1
                for k0 in range(kd, hi + 1):
                    ok = True
                    if waiting_near[e] and k0 + 1 <= hold_ticks:
                        for i in range(n):
                            k = k0 + 1 + i
                            if k > hold_ticks:
                                break
                            f = min(max(((i + 1) * tick - turn) * v_max / reach, 0.0), 1.0)
                            x, y = ax + f * dx, ay + f * dy
                            for m in range(len(waiting)):
                                if math.hypot(x - waiting[m, 0], y - waiting[m, 1]) < waiting_gap[m, k]:
                                    ok = False
                                    break
                            if not ok:
                                break
                    if ok and not (v == s and k0 < grace_ticks) \
                            and people_near[e, k0 + n + 1] > people_near[e, k0 + 1]:
                        for p in range(len(walkers)):
                            if not walker_edge[p, e]:
                                continue
                            for i in range(n):
                                k = k0 + 1 + i
                                px = walkers[p, k, 0]
                                if px != px:  # NaN: not known then
                                    continue
                                f = min(max(((i + 1) * tick - turn) * v_max / reach, 0.0), 1.0)
                                if math.hypot(ax + f * dx - px, ay + f * dy - walkers[p, k, 1]) < within[p]:
                                    ok = False
                                    break
                            if not ok:
                                break
                    if ok and robots_near[e, k0 + n + 1] > robots_near[e, k0 + 1]:
                        for q in range(len(others)):
                            if not robot_edge[q, e]:
                                continue
                            for i in range(n):
                                k = k0 + 1 + i
                                f = min(max(((i + 1) * tick - turn) * v_max / reach, 0.0), 1.0)
                                x, y = ax + f * dx, ay + f * dy
                                if math.hypot(x - others[q, k, 0], y - others[q, k, 1]) < gaps[q, k]:
                                    ok = False
                                    break
                            if not ok:
                                break
                    if ok:
                        found = k0
                        break
                if found < 0:
                    if max(kd, hi + 1) > end:
                        break
                    continue
                kd = found
                state = j * bins + edge_sector[e]
                metres = driven[key] + length[e]
                if kd + n < best[state] or (kd + n == best[state] and metres < driven[state]):
                    best[state], facing[state], driven[state] = kd + n, phi[e], metres
                    parent[state] = key
                    hop[state, 0], hop[state, 1], hop[state, 2] = e, kd, kd + n
                    hop[state, 3], hop[state, 4] = turn, theta
                    heapq.heappush(heap, (kd + n + ticks_left[wv], metres, -(kd + n), state))
                kd = last - n + 1  # a later interval of w: depart later still
    hops = np.zeros((0, 5))
    if arrived >= 0:
        count, at = 0, arrived
        while parent[at] >= 0:
            count, at = count + 1, parent[at]
        hops = np.zeros((count, 5))
        at = arrived
        for c in range(count):
            hops[c] = hop[at]
            at = parent[at]
    return expanded, k_end, hops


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
    """``search`` or ``near_edges_of`` compiled with Numba, the first time it is asked for (importing
    Numba costs most of a second, which only a process that times paths should pay), cached on disk."""
    import numba

    return numba.njit(cache=True, nogil=True)(globals()[name])


def warm() -> None:
    """Compile the search (or load it from Numba's cache) now, with the argument types of a real plan: a
    first compile takes some seconds, which a process should spend before a run, not at its first plan."""
    from coordination.roadmap import build_roadmap

    road, ids = build_roadmap((0.0, 0.0, 3.0, 3.0), np.zeros((0, 3)), np.zeros((0, 4)), 0.2, clearance=0.05,
                              separation=0.8, terminals=np.array([[0.5, 0.5], [2.5, 2.5], [2.5, 0.5], [0.5, 2.5]]))
    tau = np.arange(31)[:, None] * 0.1
    person = np.hstack([0.5 + 0.5 * tau, np.full_like(tau, 1.5)])[None]
    plan(road, ids[:2].tolist(), ids[2:].tolist(), [0.0, 0.0], v_max=1.0, omega_max=2.0, separation=0.8,
         people=person, reach=[0.5], horizon=3.0, hold=1.0, grace=0.5, stand=set())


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
    u = np.repeat(np.arange(roadmap.n_vertices), np.diff(roadmap.indptr)).astype(np.int64)
    w = np.asarray(roadmap.indices, np.int64)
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

    def sector(theta: float) -> int:
        return int(round(theta % (2 * math.pi) / (2 * math.pi) * bins)) % bins

    edge_sector = np.array([sector(h) for h in phi.tolist()], np.int64)
    out_of = np.asarray(roadmap.indptr, np.int64)

    def along(e: int, turn: float, ticks: NDArray[np.int64]) -> NDArray[np.float64]:
        f = np.clip((ticks * tick - turn) * v_max / max(length[e], 1e-9), 0.0, 1.0)
        return xy[u[e]][None] + f[:, None] * (xy[w[e]] - xy[u[e]])[None]

    ends_a, ends_b = np.ascontiguousarray(xy[u]), np.ascontiguousarray(xy[w])
    near_edges_kernel, search_kernel = kernel("near_edges_of"), kernel("search")

    def near_edges(q: NDArray[np.float64], r: float) -> NDArray[np.bool_]:
        """Whether each of the points ``q`` ``(K, 2)`` (a centre at each tick) is closer than ``r`` to each edge:
        ``(E, K)``."""
        return near_edges_kernel(ends_a, ends_b, np.ascontiguousarray(q, float), float(r))

    def too_close(q: NDArray[np.float64], gap: float | NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether each vertex is closer than ``gap`` [m] (at each tick, or ``(T + 1,)``) to the centres ``q``
        ``(T + 1, 2)`` of a robot at each tick: ``(T + 1, V)``."""
        d = np.hypot(xy[None, :, 0] - q[:, None, 0], xy[None, :, 1] - q[:, None, 1])
        return d < (np.asarray(gap, float)[:, None] if np.ndim(gap) else gap)

    crowded = np.zeros((T + 1, roadmap.n_vertices), np.int16)  # how many robots planned are too close, and when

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
        nonlocal crowded
        planned[:] = list(kept)
        crowded = np.zeros((T + 1, roadmap.n_vertices), np.int16)
        for q in kept:
            crowded += too_close(q, separation)
        near_kept = [near_edges(q, separation) for q in kept]
        robots_near = window(np.any(near_kept, axis=0) if len(kept) else np.zeros((len(u), T + 1), bool))
        robot_edge = np.array([near.any(axis=1) for near in near_kept], bool).reshape(-1, len(u))
        trajectories: dict[int, Trajectory] = {}

        def add(a: int, trajectory: Trajectory, centres: NDArray[np.float64]) -> None:
            """Robot ``a`` planned: those after it keep clear of its ``centres`` at every tick."""
            nonlocal robots_near, robot_edge, crowded
            trajectories[a] = trajectory
            planned.append(centres)
            crowded += too_close(centres, separation)
            near = near_edges(centres, separation)
            robots_near += window(near)
            robot_edge = np.vstack([robot_edge, np.asarray(near.any(axis=1))[None]])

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
            # Counted: most keep the separation all along, and only those it parts from are looked at again.
            closer = crowded.copy()
            for q, gap in zip(planned, gaps):
                if gap[0] < separation:
                    closer -= too_close(q, separation)
                    closer += too_close(q, gap)
            clear_of_robots = closer == 0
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
            # Its safe intervals, vertex by vertex: the runs of ticks during which standing there is clear.
            change = np.diff(np.pad(free.T.astype(np.int8), ((0, 0), (1, 1))), axis=1)
            vertex_of, begins = np.nonzero(change == 1)
            lasts = np.nonzero(change == -1)[1] - 1
            first_of = np.concatenate([[0], np.cumsum(np.bincount(vertex_of, minlength=roadmap.n_vertices))])
            # May it stay at its goal from tick k on (robots only: see the module's docstring)? From when:
            stays = np.flip(np.logical_and.accumulate(np.flip(clear_of_robots[:, g])))
            settle = int(np.argmax(stays)) if stays.any() else T + 1
            # Ticks left at least: the roadmap's shortest way at v_max (turns left out), the A* heuristic.
            ticks_left = shortest_path(graph, indices=g) / v_max / tick
            allowed = expansions if budget is None else min(expansions, budget - spent[0])
            expanded, k_end, back = search_kernel(
                s, g, sector(headings[a]), float(headings[a]), bins, T, settle, allowed, out_of, u, w, xy, length,
                phi, edge_sector, ticks_left, first_of, vertex_of, begins, lasts, tick, v_max, omega_max,
                grace_ticks, people_near, walker_edge, walkers, within, robots_near, robot_edge, others_at, gaps_at,
                hold_ticks, waiting_near, waiting, waiting_gap)
            spent[0] += expanded
            if k_end < 0:
                raise NoTimedPath(a, horizon)
            hops = [(int(e), int(kd), int(ka), float(turn), float(before)) for e, kd, ka, turn, before in back]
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

