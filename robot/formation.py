"""A robot's part in its formation: the leader publishes the slots, all allocate them over ACL.

Thesis §3.3, §5.4 (DESIGN.md §4, *Formation*). One :class:`FormationMember` per robot agent of a group
(config ``group``, ``members``, ``rank``, ``leader``, ``shape``, ``side``, a :class:`FormationConfig`;
:func:`scenarios.robots.formation_of` derives them from a scenario). Several groups share a world (Annex C): everything
is per group.

**Slots.** The leader, at every perception but at most once every ``period`` s of sim time, computes
the follower slots from its pose, ``s_k = p_L + R(θ_L) o_k`` (:func:`control.formation.slots`), and
puts on ``world.keys.formation_slots(run, group)`` (:class:`world.models.FormationSlots`)::

    {"t", "leader", "group", "slots": [[x, y], ...], "assignment": {robot: slot index},
     "velocity": [vx, vy], "slot_velocities": [[vx, vy], ...], "pose": [x, y, θ], "arrived"}

with velocities by finite differences between publications, ``ṡ_k ≈ (s_k(t) - s_k(t')) / (t - t')``
(so the leader's turning, ``ω R(θ) J o_k``, is in them; zero once it has arrived).

**Dynamic allocation by hierarchy, in rounds.** A slots message of time ``t`` opens round ``t``. Every
follower answers it with an ACL ``inform`` to the other members (ontology ``robotopia.formation``,
content ``slot-distances``, :class:`SlotDistances`): its distances ``d_k = |s_k - p|`` to every slot
and its rank. Round ``t`` is decided once the distances of *every* follower for it are known::

    D'_{rk} = d_{rk} - h [k = A_t(r)]          (hysteresis: a robot's current slot looks h closer)
    A = control.formation.allocate(D', -rank)   (serial dictatorship: the higher rank chooses first)

where ``A_t`` is the assignment carried by the slots message ``t`` itself. Every member (the followers
and the leader, which then publishes ``A`` in its next message) decides the same rounds from the same
numbers, so all agree without any chaining of private state. A robot keeps its slot unless another is
nearer by more than ``h``; a contested slot goes to the higher rank (scenario files: the larger
``rank`` wins, hence ``-rank`` for :func:`~control.formation.allocate`, whose rank 0 is the top).

If no round could be decided for ``stale_after`` s (a member is silent or dead), the newest round is
decided with what is known: a missing member's latest distances, or "far" (``FAR``) and the lowest rank.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from agents.acl import Message, Performative
from agents.behaviours import CyclicBehaviour
from agents.ontology import Ontology
from agents.template import Template
from control.formation import Shape, allocate, slots
from world import keys as wkeys
from world.models import FormationSlots, Name, Perception

if TYPE_CHECKING:
    from agents.agent import Agent

__all__ = ["FAR", "FormationConfig", "FormationMember", "Rounds", "SlotDistances",
           "allocate_stable", "formation"]

formation = Ontology("robotopia.formation")

#: The distance assumed to every slot for a member whose distances are unknown [m].
FAR = 1e6


@formation.content("slot-distances")
class SlotDistances(BaseModel):
    """A follower's answer to the slots message ``t`` of its group: ``|s_k - p|`` for every slot ``k``."""

    group: Name
    robot: Name
    rank: int
    t: float  # the slots message (the round) these distances answer
    distances: list[float]


def allocate_stable(distances: np.ndarray, ranks: Iterable[float], current: Iterable[int],
                    hysteresis: float) -> list[int]:
    """Hierarchical allocation with hysteresis: ``slot_of[r]`` from ``distances (R, S)``.

    ``ranks``: larger wins (``None`` / ``-inf``: lowest); ``current[r]``: the slot robot ``r`` holds
    (``-1``: none), made to look ``hysteresis`` m nearer: ``D' = D - h [k = current(r)]``.
    """
    d = np.array(distances, dtype=float, copy=True)
    for r, k in enumerate(current):
        if 0 <= k < d.shape[1]:
            d[r, k] -= hysteresis
    priority = -np.asarray([(-math.inf if rank is None else rank) for rank in ranks], dtype=float)
    return [int(k) for k in allocate(d, priority)]


class Rounds:
    """The pure core of the allocation: rounds opened by slots messages, decided by distances.

    ``open(t, n_slots, assignment)`` for each slots message, ``report(distances)`` for each member's
    answer (its own too); both return True when :attr:`assignment` changed. No I/O, no clock: time is
    the sim time of the slots messages.
    """

    def __init__(self, followers: Iterable[str], *, hysteresis: float = 0.5, stale_after: float = 1.0,
                 keep: int = 16):
        self.followers = sorted(set(followers))
        self.hysteresis = hysteresis
        self.stale_after = stale_after
        self.keep = keep
        self.assignment: dict[str, int] = {}
        self.decided: float | None = None  # the round the assignment comes from
        self._opened: dict[float, tuple[int, dict[str, int]]] = {}  # t -> (n_slots, assignment carried)
        self._reports: dict[str, dict[float, SlotDistances]] = {f: {} for f in self.followers}
        self._ranks: dict[str, int] = {}
        self._first: float | None = None

    def open(self, t: float, n_slots: int, assignment: dict[str, int]) -> bool:
        if t in self._opened or (self.decided is not None and t <= self.decided):
            return False
        self._opened[t] = (n_slots, dict(assignment))
        self._first = t if self._first is None else self._first
        _trim(self._opened, self.keep)
        return self._advance()

    def report(self, d: SlotDistances) -> bool:
        history = self._reports.get(d.robot)
        if history is None:  # not a follower of this group
            return False
        self._ranks[d.robot] = d.rank
        history[d.t] = d
        _trim(history, self.keep)
        return self._advance()

    def _advance(self) -> bool:
        before = dict(self.assignment)
        # Every complete round newer than the decided one, in order (each member sees the same ones).
        for t in sorted(self._opened):
            if (self.decided is None or t > self.decided) and all(t in self._reports[f] for f in self.followers):
                self._decide(t, {f: self._reports[f][t] for f in self.followers})
        newest = max(self._opened, default=None)
        since = self.decided if self.decided is not None else self._first
        if newest is not None and since is not None and newest - since >= self.stale_after:
            known = {f: h[max(h)] for f, h in self._reports.items() if h}
            if known:
                self._decide(newest, known)
        return self.assignment != before

    def _decide(self, t: float, reports: dict[str, SlotDistances]) -> None:
        n, carried = self._opened[t]
        rows = [reports[f].distances if f in reports and len(reports[f].distances) == n else [FAR] * n
                for f in self.followers]
        ranks = [self._ranks.get(f) for f in self.followers]
        slot_of = allocate_stable(np.array(rows, dtype=float).reshape(len(self.followers), n), ranks,
                                  [carried.get(f, -1) for f in self.followers], self.hysteresis)
        self.assignment = {f: k for f, k in zip(self.followers, slot_of) if k >= 0}
        self.decided = t


def _trim(history: dict[float, Any], keep: int) -> None:
    for t in sorted(history)[:-keep]:
        del history[t]


class FormationMember:
    """A robot agent's part in formation ``group`` (create it in ``setup()``, :meth:`close` it in ``takedown()``).

    The leader (``agent.name == leader``) publishes the slots from :meth:`on_perception`; a follower
    subscribes to them, answers every slots message with its distances, and chases :meth:`target`.
    Both hear the followers' distances (an ACL behaviour) and decide the rounds (:class:`Rounds`).
    """

    def __init__(self, agent: Agent, *, group: str, members: Iterable[str], rank: int, leader: str,
                 shape: Shape = "triangle", side: float = 1.5, period: float = 0.2,
                 hysteresis: float | None = None, stale_after: float = 1.0):
        self.agent = agent
        self.group = group
        self.rank = rank
        self.leader = leader
        self.is_leader = agent.name == leader
        self.shape: Shape = shape
        self.side = side
        self.period = period
        members = set(members) | {agent.name, leader}
        self.followers = sorted(members - {leader})
        self.peers = sorted(members - {agent.name})
        # Half the side by default: the slots of a turning leader sweep fast, and a smaller margin let
        # followers swap back and forth during a U-turn (simulated: 3 swaps at 0.5 m, 1 at 0.75 m).
        h = side / 2 if hysteresis is None else hysteresis
        self.rounds = Rounds(self.followers, hysteresis=h, stale_after=stale_after)
        self.key = wkeys.formation_slots(agent.run_id, group)
        self.slots: FormationSlots | None = None  # the newest slots message (published or received)
        self.pose: Perception | None = None  # the newest own perception
        self._last_published: FormationSlots | None = None
        agent.registry.add(formation)  # so that the members' distances are understood
        agent.add_behaviour(_HearDistances(self), Template(ontology=formation.name, content_type="slot-distances"))
        self._subscription = None
        if not self.is_leader:
            self._incoming: asyncio.Queue[bytes] = asyncio.Queue()
            self._has_pose: asyncio.Event = asyncio.Event()
            self._subscription = agent.bus.subscribe(
                self.key, lambda batch: [self._incoming.put_nowait(payload) for _key, payload in batch])
            agent.add_behaviour(_FollowSlots(self))

    def close(self) -> None:
        if self._subscription is not None:
            self._subscription.undeclare()
            self._subscription = None

    # -- what the robot agent calls -----------------------------------------------------

    def on_perception(self, p: Perception, *, arrived: bool = False) -> None:
        """Every perception: the leader publishes its slots (``arrived``: it is at its goal); a follower
        remembers its pose (for its distances, :meth:`target` and :attr:`slot_error`)."""
        self.pose = p
        if self.is_leader:
            self._publish(p, arrived)
        else:
            self._has_pose.set()

    def target(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """A follower's slot and the slot's velocity, extrapolated to its newest perception; None without one.

        ``s(t) = s_k + ṡ_k (t - t_msg)``, with ``t - t_msg`` clipped to ``[0, 2 period]``: between two
        slots messages the target keeps moving instead of jumping every ``period``.
        """
        k = self.rounds.assignment.get(self.agent.name)
        m = self.slots
        if k is None or m is None or k >= len(m.slots):
            return None
        vel = m.slot_velocities[k] if m.slot_velocities and k < len(m.slot_velocities) else m.velocity
        dt = 0.0 if self.pose is None else min(max(self.pose.t - m.t, 0.0), 2 * self.period)
        x, y = m.slots[k]
        return (x + vel[0] * dt, y + vel[1] * dt), (float(vel[0]), float(vel[1]))

    @property
    def assignment(self) -> dict[str, int]:
        """The allocation this member decided last (robot -> slot index)."""
        return dict(self.rounds.assignment)

    @property
    def leader_arrived(self) -> bool:
        return self.slots is not None and self.slots.arrived

    @property
    def slot_error(self) -> float | None:
        """Distance from the newest own pose to the own slot [m] (None for the leader or without a slot)."""
        target = self.target()
        if target is None or self.pose is None:
            return None
        (x, y), _ = target
        return math.hypot(x - self.pose.x, y - self.pose.y)

    # -- the leader -------------------------------------------------------------------------

    def _publish(self, p: Perception, arrived: bool) -> None:
        last = self._last_published
        changed = last is not None and (last.arrived != arrived or last.assignment != self.rounds.assignment)
        if last is not None and (p.t <= last.t or (p.t - last.t < self.period - 1e-9 and not changed)):
            return  # at most one message per sim time, one per period unless something changed
        pts = slots([p.x, p.y, p.theta], self.shape, len(self.followers), self.side)[:, :2]
        dt = 0.0 if last is None else p.t - last.t
        if arrived or last is None or dt <= 0 or last.pose is None or len(last.slots) != len(pts):
            velocity, slot_velocities = np.zeros(2), np.zeros_like(pts)
        else:
            velocity = (np.array([p.x, p.y]) - np.array(last.pose[:2])) / dt
            slot_velocities = (pts - np.array(last.slots)) / dt
        message = FormationSlots(
            t=p.t, leader=self.agent.name, group=self.group, slots=[tuple(s) for s in pts.tolist()],
            assignment=dict(self.rounds.assignment), velocity=tuple(velocity.tolist()),
            slot_velocities=[tuple(v) for v in slot_velocities.tolist()], pose=(p.x, p.y, p.theta),
            arrived=arrived)
        self._last_published = self.slots = message
        self.agent.bus.put(self.key, message.model_dump_json().encode())
        self.rounds.open(message.t, len(message.slots), message.assignment)

    # -- a follower -------------------------------------------------------------------------

    def _distances(self, m: FormationSlots) -> SlotDistances:
        assert self.pose is not None
        d = [math.hypot(x - self.pose.x, y - self.pose.y) for x, y in m.slots]
        return SlotDistances(group=self.group, robot=self.agent.name, rank=self.rank, t=m.t, distances=d)


class _FollowSlots(CyclicBehaviour):
    """A follower: each slots message of its group opens a round and is answered with its distances."""

    def __init__(self, member: FormationMember):
        super().__init__()
        self.member = member

    async def run(self) -> None:
        member = self.member
        payload = await member._incoming.get()
        try:
            m = FormationSlots.model_validate_json(payload)
        except ValidationError as exc:
            member.agent.report_error("invalid-formation-slots", str(exc).splitlines()[0], key=member.key)
            return
        if m.leader != member.leader or (member.slots is not None and m.t <= member.slots.t):
            return  # another leader's (a stale publisher) or an old message
        member.slots = m
        await member._has_pose.wait()  # the first distances need the first perception
        mine = member._distances(m)
        member.rounds.open(m.t, len(m.slots), m.assignment)
        member.rounds.report(mine)
        await self.send(Message(performative=Performative.INFORM, receivers=member.peers, content=mine,
                                conversation_id=f"formation-{member.group}"))


class _HearDistances(CyclicBehaviour):
    """Every member: the distances of the group's followers, into the rounds."""

    def __init__(self, member: FormationMember):
        super().__init__()
        self.member = member

    async def run(self) -> None:
        message = await self.receive()
        d = message.content
        if isinstance(d, SlotDistances) and d.group == self.member.group and d.robot == message.sender:
            self.member.rounds.report(d)


class FormationConfig(BaseModel):
    """A robot's formation in its config (:class:`~robot.config.RobotConfig` ``formation``): the
    :class:`FormationMember` arguments, ``FormationMember(agent, **config.model_dump())``."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    group: Name
    members: list[Name] = Field(min_length=1, description="the whole group, file order")
    rank: int = Field(description="a contested slot goes to the larger rank")
    leader: Name
    shape: Shape = "triangle"
    side: float = Field(default=1.5, gt=0, description="the shape's edge [m]")
    period: float = Field(default=0.2, gt=0, description="the leader publishes slots at most this often [sim s]")
    hysteresis: float | None = Field(default=None, ge=0, description="[m]; None: half the side")
    stale_after: float = Field(default=1.0, gt=0, description="a round undecided this long is decided "
                                                              "with what is known [sim s]")
