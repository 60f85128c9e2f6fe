"""Leader–follower formations: slots from the leader's pose, hierarchical dynamic target allocation.

Slots (thesis ch. 3, fig. 3.12)
-------------------------------
The leader at pose ``(x_L, y_L, θ_L)`` generates follower slots from fixed
offsets ``o_k`` expressed in its own frame (x forward, y to the left):

    s_k = (x_L, y_L) + R(θ_L) o_k,      slot heading = θ_L.

* ``"triangle"`` — rows of a triangular lattice behind the leader: row
  ``m = 1, 2, …`` holds ``m + 1`` slots at ``x = -m·a·√3/2``,
  ``y = (j - m/2)·a`` — two followers and the leader form the thesis'
  equilateral triangle of side ``a``;
* ``"line"`` — abreast of the leader, alternately left and right: ``y = ±a, ±2a, …``;
* ``"column"`` — in single file behind it: ``x = -a, -2a, …``.

Dynamic target allocation by hierarchy ([Benzerrouk 10], thesis ch. 3)
-----------------------------------------------------------------------
Each robot knows its distance to every slot and its rank; **rank 0 is the
top of the hierarchy** (a smaller rank number wins).  Rounds:

1. every robot without a slot claims the nearest slot it has not lost yet;
2. a slot claimed by several robots (or held by one and claimed by others)
   goes to the best-ranked among them; the others lose it, and re-claim at
   the next round among the remaining slots.

This repeats until no robot can claim any more (each robot loses each slot
at most once, so at most ``R·S`` rounds).  It is deferred acceptance with
one common slot preference (the ranks), whose result equals the serial
dictatorship: in rank order, each robot takes its nearest still-free slot.
Hence no robot ever loses a slot it claimed to a lower-ranked one.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

Shape = Literal["triangle", "line", "column"]

__all__ = [
    "allocate",
    "allocate_serial",
    "formation_error",
    "offsets",
    "robots_of_slots",
    "slot_distances",
    "slot_to_robot",
    "slots",
]


def offsets(shape: Shape, n: int, spacing: float) -> NDArray[np.float64]:
    """Slot offsets ``(n, 2)`` in the leader's frame (x forward, y left)."""
    k = np.arange(n)
    if shape == "triangle":
        # Row m holds m + 1 slots, so row m starts at index (m - 1)(m + 2)/2.
        m = np.floor((np.sqrt(9 + 8 * k + 1e-9) - 3) / 2).astype(int) + 1
        j = k - (m - 1) * (m + 2) // 2
        return np.column_stack([-m * spacing * np.sqrt(3) / 2, (j - m / 2) * spacing])
    if shape == "line":
        side = np.where(k % 2 == 0, 1.0, -1.0)  # left, right, left, ...
        return np.column_stack([np.zeros(n), side * (k // 2 + 1) * spacing])
    if shape == "column":
        return np.column_stack([-(k + 1) * spacing, np.zeros(n)])
    raise ValueError(f"unknown formation shape {shape!r} (triangle, line or column)")


def slots(
    leader: ArrayLike, shape: Shape = "triangle", n: int = 2, spacing: float = 1.0
) -> NDArray[np.float64]:
    """Slot poses ``(..., n, 3)`` for leader poses ``(..., 3)``: ``s = p_L + R(θ_L) o``, heading ``θ_L``."""
    L = np.asarray(leader, dtype=float)
    o = offsets(shape, n, spacing)
    c, s = np.cos(L[..., 2])[..., None], np.sin(L[..., 2])[..., None]
    x = L[..., 0:1] + c * o[:, 0] - s * o[:, 1]
    y = L[..., 1:2] + s * o[:, 0] + c * o[:, 1]
    return np.stack([x, y, np.broadcast_to(L[..., 2:3], x.shape)], axis=-1)


def allocate(distances: ArrayLike, ranks: ArrayLike | None = None) -> NDArray[np.int64]:
    """Hierarchical allocation: ``slot_of[r]`` (``-1`` for none) from ``distances (R, S)`` and ``ranks (R,)``.

    Rounds of claims and rank arbitration as in the module docstring
    (ties in distance go to the lower slot index, ties in rank to the lower
    robot index).  Use ``robot_of = inverse(slot_of)`` via :func:`robots_of_slots`.
    """
    D = np.asarray(distances, dtype=float)
    R, S = D.shape
    rk = np.arange(R) if ranks is None else np.asarray(ranks)
    # Priority: best rank first, ties by robot index (lexsort's last key is primary).
    priority = np.empty(R, dtype=np.int64)
    priority[np.lexsort((np.arange(R), rk))] = np.arange(R)
    lost = np.zeros((R, S), dtype=bool)
    slot_of = np.full(R, -1)
    holder = np.full(S, -1)
    for _ in range(R * S + 1):
        seeking = np.flatnonzero((slot_of < 0) & ~lost.all(axis=1))
        if len(seeking) == 0:
            break
        # 1. Claims: nearest slot not lost yet.
        claim = np.argmin(np.where(lost[seeking], np.inf, D[seeking]), axis=1)
        # 2. Arbitration per slot among its holder and its claimants: best priority wins.
        cand_robot = np.concatenate([seeking, holder[holder >= 0]])
        cand_slot = np.concatenate([claim, np.flatnonzero(holder >= 0)])
        best = np.full(S, np.iinfo(np.int64).max)
        np.minimum.at(best, cand_slot, priority[cand_robot])
        won = priority[cand_robot] == best[cand_slot]
        loser_r, loser_s = cand_robot[~won], cand_slot[~won]
        lost[loser_r, loser_s] = True
        slot_of[loser_r] = -1
        slot_of[cand_robot[won]] = cand_slot[won]
        holder[:] = -1
        holder[cand_slot[won]] = cand_robot[won]
    return slot_of


def robots_of_slots(slot_of: ArrayLike, n_slots: int) -> NDArray[np.int64]:
    """Inverse map ``robot_of[s]`` (``-1`` for an empty slot)."""
    so = np.asarray(slot_of)
    robot_of = np.full(n_slots, -1)
    has = so >= 0
    robot_of[so[has]] = np.flatnonzero(has)
    return robot_of


def slot_to_robot(
    distances: ArrayLike, ranks: ArrayLike | None = None
) -> NDArray[np.int64]:
    """The allocation read per slot: ``robot_of[s]`` (``-1`` for an empty slot), see :func:`allocate`."""
    D = np.asarray(distances, dtype=float)
    return robots_of_slots(allocate(D, ranks), D.shape[1])


def allocate_serial(
    distances: ArrayLike, ranks: ArrayLike | None = None
) -> NDArray[np.int64]:
    """Reference: in rank order each robot takes its nearest free slot (same result as :func:`allocate`)."""
    D = np.asarray(distances, dtype=float)
    R, S = D.shape
    rk = np.arange(R) if ranks is None else np.asarray(ranks)
    slot_of = np.full(R, -1)
    taken = np.zeros(S, dtype=bool)
    for r in np.lexsort((np.arange(R), rk)):
        if taken.all():
            break
        s = int(np.argmin(np.where(taken, np.inf, D[r])))
        slot_of[r], taken[s] = s, True
    return slot_of


def slot_distances(positions: ArrayLike, slot_poses: ArrayLike) -> NDArray[np.float64]:
    """Distance vector of every robot ``(R, 2+)`` to every slot ``(S, 2+)``: ``(R, S)``."""
    p, s = np.asarray(positions, dtype=float), np.asarray(slot_poses, dtype=float)
    return np.linalg.norm(p[:, None, :2] - s[None, :, :2], axis=-1)


def formation_error(
    positions: ArrayLike, slot_poses: ArrayLike, slot_of: ArrayLike
) -> NDArray[np.float64]:
    """Per-robot distance to its allocated slot ``(R,)`` (``nan`` for a robot without one)."""
    p, s, so = (
        np.asarray(positions, dtype=float),
        np.asarray(slot_poses, dtype=float),
        np.asarray(slot_of),
    )
    err = np.full(len(p), np.nan)
    has = so >= 0
    err[has] = np.linalg.norm(p[has, :2] - s[so[has], :2], axis=-1)
    return err
