"""When the scenario's unexpected obstacles appear (the runner publishes each one, once, when due).

An :class:`~scenarios.model.Unexpected` obstacle appears at simulated time ``appear_at``, or, with a
``trigger`` ``{robot, within}``, once that robot's centre is within ``within`` m of the obstacle's
centre. :class:`UnexpectedSchedule` is pure (no I/O): the runner gives it each poses message's time
and robot positions (:meth:`UnexpectedSchedule.due`), publishes :meth:`~scenarios.model.Unexpected.add`
of what it returns on ``world/obstacles/add`` and reports :meth:`UnexpectedSchedule.appeared`.

An obstacle is not put down on a robot: one that is due while a robot's disc is within ``clearance``
of its disc waits until the place is free (a pallet dropped on a robot is a broken scenario, not
something a robot could have avoided); ``t`` in the report is when it did appear.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any, Literal

from scenarios.model import Unexpected

Cause = Literal["appear_at", "trigger"]


class UnexpectedSchedule:
    def __init__(self, obstacles: Iterable[Unexpected], radii: Mapping[str, float] | None = None,
                 clearance: float = 0.1):
        self.pending = list(obstacles)
        self.done: list[dict[str, Any]] = []
        self.radii = dict(radii or {})  # robot -> radius (a robot not named here counts as a point)
        self.clearance = clearance

    def due(self, t: float, positions: Mapping[str, tuple[float, float]]) -> list[tuple[Unexpected, Cause]]:
        """The obstacles that appear now (each is returned once, ever), recorded as published at ``t``."""
        now: list[tuple[Unexpected, Cause]] = []
        for u in list(self.pending):
            cause: Cause | None = None
            if u.appear_at is not None and t >= u.appear_at - 1e-9:  # t accumulates dt: 2.9999999 is 3
                cause = "appear_at"
            elif u.trigger is not None and (p := positions.get(u.trigger.robot)) is not None and \
                    math.hypot(p[0] - u.x, p[1] - u.y) <= u.trigger.within:
                cause = "trigger"
            if cause is not None and not self._occupied(u, positions):
                self.pending.remove(u)
                now.append((u, cause))
                self.done.append({"id": u.id, "t": round(t, 6), "cause": cause, "x": u.x, "y": u.y, "radius": u.radius})
        return now

    def _occupied(self, u: Unexpected, positions: Mapping[str, tuple[float, float]]) -> bool:
        return any(math.hypot(x - u.x, y - u.y) < u.radius + self.radii.get(name, 0.0) + self.clearance
                   for name, (x, y) in positions.items())

    def appeared(self) -> list[dict[str, Any]]:
        """``[{"id", "t", "cause", "x", "y", "radius"}]`` in the order they appeared."""
        return list(self.done)
