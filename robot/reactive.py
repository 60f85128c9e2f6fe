"""The reactive driver: the pure control core of a robot in reactive mode (thesis §5.3; Annex A).

No I/O: a :class:`world.models.Perception` in, ``(v, omega)`` out.
"""

from __future__ import annotations

import math

import numpy as np

from control.limit_cycle import (
    LimitCycleAvoider,
    LimitCycleParams,
    cycle_radius,
    hindering,
    limit_cycle_field,
    obstacle_frame,
)
from control.potential import pursuit_command
from control.selection import ActionSelector, SelectionParams, Situation
from control.unicycle import UnicycleLimits, heading_control, wrap_angle
from world.models import Perception

#: Walls are avoided as small discs at their nearest point.
WALL_POINT_RADIUS = 0.05


class ReactiveDriver:
    """The pure control core of a robot in reactive mode (no I/O): a perception in, ``(v, omega)`` out.

    :class:`control.selection.ActionSelector` chooses ``attraction`` (potential-field attraction to the
    goal) or ``avoidance`` (limit cycles around the perceived obstacles, robots and wall points); at
    the goal it stops for good (``arrived``).
    """

    def __init__(self, goal: tuple[float, float] | None, *, radius: float = 0.2, v_max: float = 1.0,
                 omega_max: float = 2.0, goal_tolerance: float = 0.3, danger_distance: float = 1.0,
                 clear_distance: float = 1.5, margin: float = 0.3, xi: float = 0.05,
                 robot_margin: float = 0.5):
        self.goal = None if goal is None else np.asarray(goal, dtype=float)
        self.radius = radius
        self.limits = UnicycleLimits(v_max, omega_max)
        self.goal_tolerance = goal_tolerance
        self.selector = ActionSelector(SelectionParams(danger_distance=danger_distance,
                                                       clear_distance=clear_distance, goal_tolerance=goal_tolerance))
        self.avoider = LimitCycleAvoider(LimitCycleParams(robot_radius=radius, margin=margin, xi=xi))
        self.robot_margin = robot_margin
        self.controller = "stop"
        self.arrived = False

    def command(self, p: Perception, navigation_mode: str = "reactive") -> tuple[float, float]:
        pose = np.array([p.x, p.y, p.theta])
        if self.goal is None or self.arrived or navigation_mode == "stop":
            self.controller = "stop"
            return 0.0, 0.0
        goal_distance = float(np.hypot(*(self.goal - pose[:2])))
        if goal_distance <= self.goal_tolerance:
            self.arrived = True
            self.controller = "stop"
            return 0.0, 0.0
        # Static things (discs, wall points) go to the limit-cycle avoider; robots get their own rule.
        centres = [(o.x, o.y) for o in p.obstacles] + [(w.x, w.y) for w in p.walls]
        radii = [o.radius for o in p.obstacles] + [WALL_POINT_RADIUS] * len(p.walls)
        gaps = [o.distance - self.radius for o in p.obstacles] + [w.distance - self.radius for w in p.walls]
        robot_gaps = [r.distance - self.radius for r in p.robots]
        nearest = [(g, c) for g, c in zip(gaps + robot_gaps, centres + [(r.x, r.y) for r in p.robots])]
        if nearest:
            gap, (cx, cy) = min(nearest)
            bearing = wrap_angle(math.atan2(cy - p.y, cx - p.x) - p.theta)
            seen = Situation(obstacle_distance=gap, obstacle_bearing=bearing, goal_distance=goal_distance)
        else:
            seen = Situation(goal_distance=goal_distance)
        selection = self.selector.update(navigation_mode, seen)
        self.controller = selection.controller
        if selection.controller == "avoidance":
            return self._avoid(pose, p, centres, radii, gaps, robot_gaps, goal_distance)
        self.avoider.reset()
        if selection.controller == "attraction":
            v, w = pursuit_command(pose, self.goal, np.zeros(2), self.limits)
            return float(v), float(w)
        return 0.0, 0.0

    def _avoid(self, pose: np.ndarray, p: Perception, centres: list, radii: list, gaps: list,
               robot_gaps: list, goal_distance: float) -> tuple[float, float]:
        """Limit cycles: around the nearest robot that hinders (always clockwise, so two robots that meet
        both turn the same way around each other and pass, however symmetric their approach), else
        around the static obstacles (:class:`~control.limit_cycle.LimitCycleAvoider`, algorithm 3)."""
        xy = pose[:2]
        speed = min(self.limits.v_max, goal_distance)
        other = None
        if p.robots:
            k = int(np.argmin(robot_gaps))
            r = p.robots[k]
            c = np.array([[r.x, r.y]])
            r_i = np.array([r.radius + self.radius + self.robot_margin])
            static_first = bool(gaps) and min(gaps) < robot_gaps[k]
            if not static_first and robot_gaps[k] <= self.selector.params.danger_distance \
                    and hindering(xy, self.goal, c, r_i)[0]:
                other = (c[0], r_i[0], robot_gaps[k])
        if other is not None:
            c, r_i, gap = other
            x_o, _ = obstacle_frame(xy, self.goal, c)
            rc = cycle_radius(x_o, r_i, self.avoider.params.xi)
            dx, dy = limit_cycle_field(xy[0] - c[0], xy[1] - c[1], rc, 1.0)
            heading = float(np.arctan2(dy, dx))
            speed *= float(np.clip(gap / self.robot_margin, 0.3, 1.0))  # slower when close
            v, w = heading_control(pose, heading, speed, self.limits)
            return float(v), float(w)
        if centres:
            return self.avoider.command(pose, self.goal, np.array(centres), np.array(radii), self.limits,
                                        goal_tolerance=self.goal_tolerance)
        v, w = pursuit_command(pose, self.goal, np.zeros(2), self.limits)
        return float(v), float(w)
