"""When the scenario's unexpected obstacles appear: the world puts each down, once, when it is due.

An :class:`~world.models.Unexpected` obstacle appears at simulated time ``appear_at``, or, with a
``trigger`` ``{robot, within}``, once that robot's centre is within ``within`` m of the obstacle's
centre. :class:`UnexpectedSchedule` is pure (no I/O): the world process asks it after every step
(:meth:`UnexpectedSchedule.due`, with the step's time and the robots' positions), puts down what it
returns and publishes ``world/obstacles/add`` and ``world/unexpected`` for it. Deciding on the world's
own clock makes it exact and the same on every run: a trigger fires at the step the robot comes
within, whatever the load (decided by another process, it came steps late under load, and a pallet
meant for 3 m ahead was put down on the robot).

An obstacle is not put down on a robot: one that is due while a robot's disc is within ``clearance``
of its disc waits until the place is free (a pallet dropped on a robot is a broken scenario, not
something a robot could have avoided); ``t`` is when it did appear.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Literal

from world.models import Appeared, Unexpected

__all__ = ["UnexpectedSchedule"]


class UnexpectedSchedule:
    def __init__(self, obstacles: Iterable[Unexpected], radii: Mapping[str, float] | None = None,
                 clearance: float = 0.1):
        self.pending = list(obstacles)
        self.done: list[Appeared] = []
        self.radii = dict(radii or {})  # robot -> radius (a robot not named here counts as a point)
        self.clearance = clearance

    def due(self, t: float, positions: Mapping[str, tuple[float, float]]) -> list[tuple[Unexpected, Appeared]]:
        """The obstacles that appear now (each is returned once, ever), with their record."""
        now: list[tuple[Unexpected, Appeared]] = []
        for u in list(self.pending):
            cause: Literal["appear_at", "trigger"] | None = None
            if u.appear_at is not None and t >= u.appear_at - 1e-9:  # t accumulates dt: 2.9999999 is 3
                cause = "appear_at"
            elif u.trigger is not None and (p := positions.get(u.trigger.robot)) is not None and \
                    math.hypot(p[0] - u.x, p[1] - u.y) <= u.trigger.within:
                cause = "trigger"
            if cause is not None and not self._occupied(u, positions):
                self.pending.remove(u)
                record = Appeared(id=u.id, t=round(t, 6), cause=cause, x=u.x, y=u.y, radius=u.radius)
                self.done.append(record)
                now.append((u, record))
        return now

    def _occupied(self, u: Unexpected, positions: Mapping[str, tuple[float, float]]) -> bool:
        return any(math.hypot(x - u.x, y - u.y) < u.radius + self.radii.get(name, 0.0) + self.clearance
                   for name, (x, y) in positions.items())
