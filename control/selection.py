"""Hierarchical action selection: which elementary controller drives the wheels.

The organisation imposes a *navigation mode* (one of :data:`NAVIGATION_MODES`);
the sensors report a :class:`Situation`; the result is the *controller* that
drives (:attr:`Selection.controller`, what a robot publishes as its ``mode`` on
the wire). Priorities, highest first:

1. navigation mode ``"stop"`` -> ``stop``;
2. goal reached (``goal_distance <= goal_tolerance``, not in ``"follower"``) -> ``stop``;
3. avoidance (hysteresis band ``danger_distance < clear_distance``):

   * ``"tracking"``: only an *unexpected* obstacle (not in the known map, so not
     accounted for by the planner) pre-empts tracking.  It triggers when its
     clearance is ``<= danger_distance`` and its bearing is within
     ``+-field_of_view/2``: event ``"aON"`` (Avoid Obstacle N).  Avoidance is
     kept until the clearance exceeds ``clear_distance``, then event ``"oAN"``
     (Obstacle Avoided N) and back to ``tracking`` (the path is rejoined or
     re-planned by the caller).
   * ``"reactive"`` / ``"follower"``: any obstacle within the band switches to
     ``avoidance`` (no organisational event);
4. otherwise the navigation mode's nominal controller: ``tracking``, ``attraction``
   (reactive mode: attraction to the goal) or ``formation``.

Events are emitted only on transitions, so a reading oscillating inside the
band ``(danger_distance, clear_distance]`` produces none.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["NAVIGATION_MODES", "Situation", "SelectionParams", "Selection", "select", "ActionSelector"]

NAVIGATION_MODES = ("tracking", "reactive", "follower", "stop")
#: Navigation mode -> the controller it drives with when nothing pre-empts it.
NOMINAL = {"tracking": "tracking", "reactive": "attraction", "follower": "formation", "stop": "stop"}


@dataclass(frozen=True)
class Situation:
    """What selection looks at: the nearest obstacle's clearance [m] and bearing [rad, robot frame],
    whether it is unexpected (not on the map), and the distance to the goal [m]."""

    obstacle_distance: float = np.inf
    obstacle_bearing: float = 0.0
    unexpected: bool = False
    goal_distance: float = np.inf


@dataclass(frozen=True)
class SelectionParams:
    """Thresholds [m, rad]; ``danger_distance < clear_distance`` gives the hysteresis."""

    danger_distance: float = 0.8
    clear_distance: float = 1.2
    field_of_view: float = np.pi
    goal_tolerance: float = 0.05

    def __post_init__(self) -> None:
        if not self.danger_distance < self.clear_distance:
            raise ValueError("need danger_distance < clear_distance (hysteresis)")


@dataclass(frozen=True)
class Selection:
    """The chosen controller, why, and the organisational event if any (``"aON"``, ``"oAN"``)."""

    controller: str
    reason: str
    event: str | None = None


def select(
    navigation_mode: str,
    situation: Situation,
    avoiding: bool,
    params: SelectionParams = SelectionParams(),
) -> tuple[Selection, bool]:
    """Pure selection step: returns the :class:`Selection` and the new ``avoiding`` flag."""
    if navigation_mode not in NAVIGATION_MODES:
        raise ValueError(f"unknown navigation mode {navigation_mode!r}; expected one of {NAVIGATION_MODES}")
    if navigation_mode == "stop":
        return Selection("stop", "mode stop"), False
    relevant = situation.unexpected or navigation_mode != "tracking"
    d = situation.obstacle_distance
    ahead = abs(situation.obstacle_bearing) <= params.field_of_view / 2
    if avoiding:
        still = relevant and d <= params.clear_distance
    else:
        still = relevant and ahead and d <= params.danger_distance
    tracking = navigation_mode == "tracking"
    if still:
        event = "aON" if tracking and not avoiding else None
        return Selection("avoidance", f"obstacle at {d:.2f} m", event), True
    event = "oAN" if tracking and avoiding else None
    if navigation_mode != "follower" and situation.goal_distance <= params.goal_tolerance:
        return Selection("stop", "goal reached", event), False
    reason = "obstacle cleared" if avoiding else f"mode {navigation_mode}"
    return Selection(NOMINAL[navigation_mode], reason, event), False


class ActionSelector:
    """Stateful wrapper around :func:`select` (remembers whether it is avoiding)."""

    def __init__(self, params: SelectionParams = SelectionParams()) -> None:
        self.params = params
        self.avoiding = False

    def update(self, navigation_mode: str, situation: Situation) -> Selection:
        """Select the controller for this control period."""
        selection, self.avoiding = select(navigation_mode, situation, self.avoiding, self.params)
        return selection
