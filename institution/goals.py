"""Goal implementations: the Python classes a spec names with ``r:implementation="module:Class"``.

The GoalManager creates one per goal when the plan enables it and awaits
``achieve()``: returning achieves the goal, raising fails it. A goal with no
implementation is achieved by the agents whose mission holds it, which report
it to the GoalManager (``goal-report``).
"""

from __future__ import annotations

import asyncio
import importlib
from typing import TYPE_CHECKING

from institution.spec.model import Goal, Scheme

if TYPE_CHECKING:
    from agents import Agent


class GoalImplementation:
    """Subclass it and define ``async def achieve(self)``."""

    def __init__(self, goal: Goal, scheme: Scheme, manager: Agent):
        self.goal = goal
        self.scheme = scheme
        self.manager = manager

    async def achieve(self) -> None:
        raise NotImplementedError(f"{type(self).__name__} must define `async def achieve(self)`")


class Achieved(GoalImplementation):
    """Achieved as soon as it is enabled (structural goals such as a scheme's root steps)."""

    async def achieve(self) -> None:
        return None


class Wait(GoalImplementation):
    """Achieved after the goal's ``ttf`` in seconds (e.g. ``ttf="0.5"``), at once without one."""

    async def achieve(self) -> None:
        await asyncio.sleep(seconds(self.goal.ttf, 0.0))


def seconds(ttf: str | None, default: float) -> float:
    """A Moise ``ttf`` ("20", "20 seconds", "1.5 s") in seconds; ``default`` when absent."""
    return float(ttf.split()[0]) if ttf else default


def resolve(path: str) -> type[GoalImplementation]:
    """Import ``module:Class`` and check it is a :class:`GoalImplementation`."""
    module_name, sep, class_name = path.partition(":")
    if not sep:
        raise ValueError(f"implementation {path!r} must be written module:Class")
    try:
        cls = getattr(importlib.import_module(module_name), class_name)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"cannot load goal implementation {path!r}: {exc}") from None
    if not (isinstance(cls, type) and issubclass(cls, GoalImplementation)):
        raise ValueError(f"{path!r} is not a subclass of institution.goals.GoalImplementation")
    return cls


class CreateSupervisor(GoalImplementation):
    """``gRoot``-style goal: achieved once a Supervisor is present in the run (it created the institution)."""

    async def achieve(self) -> None:
        await self.manager.presence.wait_for("supervisor", timeout=seconds(self.goal.ttf, 60.0))


class WaitSupervisor(GoalImplementation):
    """A robot mission's first goal (``gWaitSupervisor``): achieved when the Supervisor is there to obey."""

    async def achieve(self) -> None:
        await self.manager.presence.wait_for("supervisor", timeout=seconds(self.goal.ttf, 60.0))
