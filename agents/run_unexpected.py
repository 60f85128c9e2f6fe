"""When the scenario's unexpected obstacles appear (the runner publishes each one, once, when due).

An :class:`~scenarios.model.Unexpected` obstacle appears at simulated time ``appear_at``, or, with a
``trigger`` ``{robot, within}``, once that robot's centre is within ``within`` m of the obstacle's
centre. :class:`UnexpectedSchedule` is pure (no I/O): the runner gives it each poses message's time
and robot positions (:meth:`UnexpectedSchedule.due`), publishes :meth:`~scenarios.model.Unexpected.add`
of what it returns on ``world/obstacles/add`` and reports :meth:`UnexpectedSchedule.appeared`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any, Literal

from scenarios.model import Unexpected

Cause = Literal["appear_at", "trigger"]


class UnexpectedSchedule:
    def __init__(self, obstacles: Iterable[Unexpected]):
        self.pending = list(obstacles)
        self.done: list[dict[str, Any]] = []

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
            if cause is not None:
                self.pending.remove(u)
                now.append((u, cause))
                self.done.append({"id": u.id, "t": round(t, 6), "cause": cause, "x": u.x, "y": u.y, "radius": u.radius})
        return now

    def appeared(self) -> list[dict[str, Any]]:
        """``[{"id", "t", "cause", "x", "y", "radius"}]`` in the order they appeared."""
        return list(self.done)
