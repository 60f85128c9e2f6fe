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

import heapq
import math
from collections.abc import Sequence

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
    walkers = np.zeros((0, T + 1, 2)) if people is None else np.asarray(people, float)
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

    def sector(theta: float) -> int:
        return int(round(theta % (2 * math.pi) / (2 * math.pi) * bins)) % bins

    def turn_of(e: int, theta: float) -> float:
        return abs((phi[e] - theta + math.pi) % (2 * math.pi) - math.pi) / omega_max

    def along(e: int, turn: float, ticks: NDArray[np.int64]) -> NDArray[np.float64]:
        f = np.clip((ticks * tick - turn) * v_max / max(length[e], 1e-9), 0.0, 1.0)
        return xy[u[e]][None] + f[:, None] * (xy[w[e]] - xy[u[e]])[None]

    drives: dict[tuple[int, float], tuple[float, int, NDArray[np.int64], NDArray[np.float64]]] = {}

    def drive(e: int, theta: float) -> tuple[float, int, NDArray[np.int64], NDArray[np.float64]]:
        """Driving edge ``e`` facing ``theta``: the turn [s], the ticks it takes, those ticks and the centre at
        each (headings are the edges' own and the starts': few, so each drive is worked out once)."""
        key = (e, theta)
        if key not in drives:
            turn = turn_of(e, theta)
            n = int(math.ceil((turn + length[e] / v_max) / tick - 1e-9))
            ticks = np.arange(1, n + 1)
            drives[key] = (turn, n, ticks, along(e, turn, ticks))
        return drives[key]

    def near_edges(q: NDArray[np.float64], r: float) -> NDArray[np.bool_]:
        """Whether each of the points ``q`` ``(K, 2)`` (a centre at each tick) is closer than ``r`` to each edge:
        ``(E, K)``."""
        a, ab = xy[u], xy[w] - xy[u]
        with np.errstate(invalid="ignore"):
            f = np.clip(((q[None, :, 0] - a[:, None, 0]) * ab[:, None, 0] + (q[None, :, 1] - a[:, None, 1])
                         * ab[:, None, 1]) / np.maximum(length**2, 1e-12)[:, None], 0.0, 1.0)
            return np.hypot(a[:, None, 0] + f * ab[:, None, 0] - q[None, :, 0],
                            a[:, None, 1] + f * ab[:, None, 1] - q[None, :, 1]) < r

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

    def first_clear(e: int, points: NDArray[np.float64], ticks: NDArray[np.int64], lo: int, hi: int,
                    from_start: bool) -> int | None:
        """The first departure tick ``kd`` in ``lo..hi`` at which driving edge ``e`` (its centre at ``points``,
        ``ticks`` after departing) keeps clear of everyone, or None; judged for runs of departures at once
        (one that leaves its start within ``grace`` does not look at people)."""
        if lo <= hi and not (waiting_near[e] and lo + 1 <= hold_ticks) \
                and people_near[e, lo + ticks[-1] + 1] == people_near[e, lo + 1] \
                and robots_near[e, lo + ticks[-1] + 1] == robots_near[e, lo + 1]:
            return lo  # nobody comes near the edge while it drives it: most departures
        kd, size = lo, 8
        hold_near = None
        while kd <= hi:
            ks = np.arange(kd, min(hi, kd + size - 1) + 1)
            at = ks[:, None] + ticks[None, :]  # (K, n) the ticks each departure drives at
            first, last = at[:, 0], at[:, -1] + 1
            ok = np.ones(len(ks), bool)
            if waiting_near[e] and ks[0] + 1 <= hold_ticks:
                if hold_near is None:  # (M, n): from each robot waiting, each point of the way
                    hold_near = np.hypot(points[None, :, 0] - waiting[:, None, 0], points[None, :, 1]
                                         - waiting[:, None, 1])
                held = hold_near[:, None, :] < waiting_gap[:, np.minimum(at, hold_ticks)]  # (M, K, n)
                ok &= ~((at <= hold_ticks)[None] & held).any(axis=(0, 2))
            look = ok & (people_near[e, last] > people_near[e, first])
            if from_start:
                look &= ks >= grace_ticks
            if look.any():
                who = np.flatnonzero(walker_edge[:, e])[:, None, None]  # only those who ever come near this edge
                ats = at[look][None]
                with np.errstate(invalid="ignore"):  # NaN: not known then, not avoided
                    met = (np.hypot(points[:, 0] - walkers[who, ats, 0], points[:, 1] - walkers[who, ats, 1])
                           < within[who]).any(axis=(0, 2))
                ok[np.flatnonzero(look)[met]] = False
            look = ok & (robots_near[e, last] > robots_near[e, first])
            if look.any():
                who = np.flatnonzero(robot_edge[:, e])[:, None, None]
                ats = at[look][None]
                close = (np.hypot(points[:, 0] - others_at[who, ats, 0], points[:, 1] - others_at[who, ats, 1])
                         < gaps_at[who, ats]).any(axis=(0, 2))
                ok[np.flatnonzero(look)[close]] = False
            if ok.any():
                return int(ks[int(np.argmax(ok))])
            kd, size = int(ks[-1]) + 1, min(2 * size, 256)
        return None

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
        trajectories: dict[int, Trajectory] = {}

        def add(a: int, trajectory: Trajectory, centres: NDArray[np.float64]) -> None:
            """Robot ``a`` planned: those after it keep clear of its ``centres`` at every tick."""
            nonlocal robots_near, robot_edge
            trajectories[a] = trajectory
            planned.append(centres)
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
            clear_of_robots = np.ones((T + 1, roadmap.n_vertices), bool)
            for q, apart in zip(planned, gaps):
                clear_of_robots &= np.hypot(xy[None, :, 0] - q[:, None, 0], xy[None, :, 1] - q[:, None, 1]) \
                    >= apart[:, None]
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
            left = shortest_path(graph, indices=g) / v_max / tick
            # Safe-interval A* (SIPP): a state is (vertex, its safe interval's first tick, heading sector), with
            # its earliest arrival tick, its exact heading and the hop that got it there.
            Key = tuple[int, int, int]
            first: Key = (s, 0, sector(headings[a]))
            best: dict[Key, int] = {first: 0}
            facing: dict[Key, float] = {first: float(headings[a])}
            came: dict[Key, tuple[Key, tuple[int, int, int, float, float]]] = {}
            driven: dict[Key, float] = {first: 0.0}  # metres, to break ties: the shorter way, then the later
            heap: list[tuple[float, float, int, Key]] = [(float(left[s]), 0.0, 0, first)]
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
                for e in range(int(roadmap.indptr[v]), int(roadmap.indptr[v + 1])):
                    wv = int(w[e])
                    if not np.isfinite(left[wv]):
                        continue
                    turn, n, ticks, points = drive(e, theta)
                    intervals = intervals_of(wv)
                    kd = ka
                    for b, last in intervals:
                        if last < kd + n:
                            continue
                        kd = max(kd, b - n)
                        hi = min(end, min(last, T) - n)
                        found = first_clear(e, points, ticks, kd, hi, v == s)
                        if found is None:
                            if max(kd, hi + 1) > end:
                                break
                            continue
                        kd = found
                        state = (wv, b, sector(phi[e]))
                        metres = driven[key] + float(length[e])
                        if (kd + n, metres) < (best.get(state, T + 1), driven.get(state, math.inf)):
                            best[state], facing[state], driven[state] = kd + n, float(phi[e]), metres
                            came[state] = (key, (e, kd, kd + n, turn, theta))
                            heapq.heappush(heap, (kd + n + float(left[wv]), metres, -(kd + n), state))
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

