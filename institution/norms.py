"""Norms: which missions each agent must (or may) execute, given the contexts now active (SN).

A norm binds a role to a mission, optionally in a context ``scene/context``: it
is *in force* while that context is current. Combined with the role
distribution it gives the obligations to tell each agent; comparing two
moments gives what to announce (new) and what to withdraw (no longer in force).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from institution.spec.model import Norm


@dataclass(frozen=True, order=True)
class Obligation:
    agent: str
    role: str
    mission: str
    norm: str
    type: str = "obligation"  # or "permission"


def in_force(norms: Iterable[Norm], active_contexts: set[str]) -> list[Norm]:
    """The norms whose context is active now (a norm without context always holds)."""
    return [n for n in norms if n.context is None or n.context in active_contexts]


def obligations(norms: Iterable[Norm], players: dict[str, list[str]], active_contexts: set[str]) -> set[Obligation]:
    """Every (agent, mission) the norms in force impose; ``players`` maps a role to the agents playing it."""
    return {Obligation(agent, n.role, n.mission, n.id, n.type)
            for n in in_force(norms, active_contexts) for agent in players.get(n.role, [])}


def changes(before: set[Obligation], after: set[Obligation]) -> tuple[list[Obligation], list[Obligation]]:
    """(new obligations to announce, obligations withdrawn), each sorted for a stable order."""
    return sorted(after - before), sorted(before - after)
