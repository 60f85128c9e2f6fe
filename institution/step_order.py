"""Serving requests in simulated-time order in lock-step: the same run, whatever the arrival order.

The thesis' FIFO supervision is order-dependent: the first path authorised is the one the later ones
yield to. In lock-step the world steps only once every robot has answered the step, and a robot that
asks something holds its answer until it is answered. So at step ``k`` the requests made there can be
put in a stable order, ``(k, robot)``, once every other robot is known to make none more at ``k``:
it either has a request waiting, or has answered step ``k`` (its command for ``k`` is its promise,
like a null message in conservative discrete-event simulation, Chandy and Misra 1979).

:class:`StepOrder` is that rule, pure: the Supervisor feeds it the requests it receives and the steps
the robots answered (``world/cmd``), and serves :meth:`StepOrder.head` when :meth:`StepOrder.ready`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Generic, TypeVar

T = TypeVar("T")


@dataclass
class StepOrder(Generic[T]):
    """Pending requests ``(step, robot, item)`` and, per robot, the last step it answered."""

    answered: dict[str, int] = field(default_factory=dict)
    pending: list[tuple[int, str, T]] = field(default_factory=list)

    def add(self, step: int, robot: str, item: T) -> None:
        self.pending.append((step, robot, item))
        self.pending.sort(key=lambda p: (p[0], p[1]))  # stable: one robot's requests keep their order

    def answer(self, robot: str, step: int) -> None:
        """``robot`` answered ``step`` (its command for it)."""
        if step > self.answered.get(robot, -1):
            self.answered[robot] = step

    def head(self) -> tuple[int, str, T] | None:
        return self.pending[0] if self.pending else None

    def blocking(self, robots: Iterable[str]) -> list[str]:
        """The ``robots`` the head still waits for: neither a request pending nor its step answered."""
        head = self.head()
        if head is None:
            return []
        asking = {r for _, r, _ in self.pending}
        return sorted(r for r in robots if r not in asking and self.answered.get(r, -1) < head[0])

    def ready(self, robots: Iterable[str]) -> bool:
        """Whether the head can be served: nobody of ``robots`` may still ask at a step before or at its own."""
        return self.head() is not None and not self.blocking(robots)

    def pop(self) -> tuple[int, str, T]:
        return self.pending.pop(0)
