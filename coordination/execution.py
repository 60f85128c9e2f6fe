"""Checking a plan: the validator (edges, the conflict rule at every step, no rotation but a train's, goals)
and an asynchronous executor that runs the plan in continuous time at random speeds with random pauses,
releasing each move only when its dependencies (:mod:`coordination.dependencies`) are met -- or, as the
Supervisor does, the part of it that keeps the separation from what the robots it waits for have left to
drive until they have progressed far enough (a follower, a train) -- and measures the closest approach of
any two robot centres."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from scipy.spatial.distance import pdist, squareform

from coordination.conflicts import close_starts, exemption_ends, moves_conflict, prefix_clear, tight_rotation
from coordination.dependencies import Dependencies
from coordination.roadmap import Roadmap


def validate(roadmap: Roadmap, paths: NDArray[np.int64], goals: Sequence[int] | None = None) -> list[str]:
    """What is wrong with ``paths (N, T+1)``; empty when valid.  Starts closer than the separation are
    allowed, such a pair being held to its start distance until it is ``>= D`` apart once
    (:mod:`coordination.conflicts`); two starts on one vertex are not."""
    P = np.asarray(paths, dtype=np.int64)
    errors: list[str] = []
    N, T1 = P.shape
    D = roadmap.separation
    pts = [(float(x), float(y)) for x, y in roadmap.xy]
    for a in range(N):
        for t in range(1, T1):
            u, v = int(P[a, t - 1]), int(P[a, t])
            if u != v and not roadmap.has_edge(u, v):
                errors.append(f"agent {a} step {t}: {u} -> {v} is not an edge")
    X = roadmap.xy[P]
    _, first = np.unique(P[:, 0], return_index=True)
    for k in sorted(set(range(N)) - set(first.tolist())):
        other = int(np.flatnonzero(P[:, 0] == P[k, 0])[0])
        errors.append(f"agents {other} and {k} start on the same vertex")
    exempt = close_starts(roadmap.xy, P[:, 0], D)
    ends = exemption_ends(roadmap.xy, P, exempt, D)
    reach = D + roadmap.longest_edge
    for t in range(1, T1):
        now = {pair: d0 for pair, d0 in exempt.items() if t <= ends[pair]}
        mid = 0.5 * (X[:, t - 1] + X[:, t])
        for i, j in sorted(cKDTree(mid).query_pairs(reach)):
            if moves_conflict(pts, now.get((i, j), D), int(P[i, t - 1]), int(P[i, t]), int(P[j, t - 1]),
                              int(P[j, t])):
                errors.append(f"agents {i} and {j} conflict at step {t}")
        cyc = tight_rotation(roadmap.xy, D, P[:, t - 1], P[:, t], now)
        if cyc is not None:
            errors.append(f"agents {cyc} rotate at step {t}, too tight to drive as a train")
    if goals is not None:
        for g in np.flatnonzero(P[:, -1] != np.asarray(goals, dtype=np.int64)).tolist():
            errors.append(f"agent {g} ends at {P[g, -1]}, not at its goal {goals[g]}")
    return errors


@dataclass(frozen=True)
class ExecutionResult:
    min_distance: float  # least centre distance over the sampled times
    pair_min: NDArray[np.float64]  # (N, N): the least distance of each pair over the sampled times (inf diagonal)
    completed: bool  # every robot reached the end of its path (False: stalled or out of time)
    steps: int  # simulation ticks
    time: float  # simulated seconds


def execute(roadmap: Roadmap, paths: NDArray[np.int64], deps: Dependencies, rng: np.random.Generator,
            dt: float = 0.02, speed: float = 1.0, pause_rate: float = 0.5,
            max_time: float | None = None) -> ExecutionResult:
    """Run the plan asynchronously: each move, once released by its requirements, is driven at its own random
    speed in ``[0.2, 1.5]·speed`` with random pauses (``pause_rate`` per second, up to 2 s each) and
    random start delays; centre distances are sampled every ``dt``."""
    P = np.asarray(paths, dtype=np.int64)
    N, T1 = P.shape
    T = T1 - 1
    xy = roadmap.xy
    moves = [[(k, req, xy[P[j, k - 1]], xy[P[j, k]]) for k, req in deps[j]] for j in range(N)]
    nxt = np.zeros(N, dtype=np.int64)  # index of the first move not completed
    along = np.full(N, -1.0)  # metres done along the current move; -1 resting
    vel = np.zeros(N)
    hold = np.asarray(rng.uniform(0.0, 1.0, N), dtype=float)  # a pause or start delay still to elapse (s)
    pos = xy[P[:, 0]].astype(float).copy()
    cap = np.zeros(N)  # metres of the current move released so far
    refresh = max(1, round(0.1 / dt))  # ticks between limit updates (the robots' poll)
    D = roadmap.separation

    def prefix(j: int, a: NDArray[np.float64], b: NDArray[np.float64], unmet: list[tuple[int, int]]) -> float:
        """The fraction of ``j``'s move ``a -> b`` that keeps ``D`` from what each unmet ``(i, m)`` has left of
        its moves up to step ``m``: from where it is, through their ends."""
        u = 1.0
        for i, m in unmet:
            here = pos[i]
            for step, _, _, end in moves[i][nxt[i]:]:
                if step > m:
                    break
                u = min(u, prefix_clear((a[0], a[1]), (b[0], b[1]), (here[0], here[1]), (end[0], end[1]), D))
                here = end
                if u <= 0.0:
                    return 0.0
        return u

    if max_time is None:
        max_time = 20.0 + 4.0 * T * roadmap.longest_edge / (0.2 * speed)
    pair = pdist(pos) if N > 1 else np.zeros(0)

    def result(completed: bool) -> ExecutionResult:
        m = squareform(pair) if N > 1 else np.zeros((N, N))
        np.fill_diagonal(m, np.inf)
        return ExecutionResult(float(pair.min()) if N > 1 else np.inf, m, completed, ticks, t)

    ticks = 0
    t = 0.0
    while t < max_time:
        done = nxt >= np.array([len(m) for m in moves])
        if done.all():
            return result(True)
        progress = np.array([moves[j][nxt[j]][0] - 1 if not done[j] else T for j in range(N)])
        active = False
        for j in range(N):
            if done[j]:
                continue
            if hold[j] > 0.0:
                hold[j] -= dt
                active = True
                continue
            _, req, a, b = moves[j][nxt[j]]
            length = float(np.hypot(*(b - a)))
            unmet = [(i, m) for i, m in req.items() if progress[i] < m]
            if not unmet:
                allowed = length
            elif ticks % refresh == 0:
                allowed = length * prefix(j, a, b, unmet)
            else:  # taken from where the others stood a few ticks ago it is smaller: never unsafe
                allowed = cap[j]
            if along[j] < 0.0:
                if allowed <= 1e-9:
                    active = active or ticks % refresh != 0  # idle only once its limit is up to date
                    continue
                along[j] = 0.0
                vel[j] = speed * rng.uniform(0.2, 1.5)
            cap[j] = max(cap[j], allowed)  # what the others have left only shrinks
            # Standing at its limit it is idle only if that limit was just brought up to date.
            active = active or along[j] < cap[j] - 1e-12 or not unmet or ticks % refresh != 0
            along[j] = min(cap[j], along[j] + vel[j] * dt)
            pos[j] = a + (b - a) * (along[j] / length if length > 0 else 1.0)
            if along[j] >= length - 1e-12:
                along[j], cap[j] = -1.0, 0.0
                nxt[j] += 1
                if rng.random() < 0.3:
                    hold[j] = rng.uniform(0.0, 1.0)
            elif rng.random() < pause_rate * dt:
                hold[j] = rng.uniform(0.0, 2.0)
        if N > 1:
            np.minimum(pair, pdist(pos), out=pair)
        ticks += 1
        t += dt
        if not active:
            return result(False)
    return result(False)
