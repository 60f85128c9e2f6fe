"""The follower driver: the pure control core of a formation follower (thesis §5.4; Annex A).

No I/O: a :class:`world.models.Perception`, the follower's slot ``p_T`` and the slot's velocity ``v_T``
in, ``(v, omega)`` out. Followers "navigate in reactive mode towards their moving targets" (§5.4), so
this is the reactive driver (:class:`~robot.reactive.ReactiveDriver`) with a moving goal:

* **formation** (nominal): attraction with velocity feed-forward (:func:`control.potential.pursuit_command`)::

      u = v_T + k_att (p_T - p),    heading = atan2(u_y, u_x),    speed = min(|u|, v_max)

  at a slot moving at constant velocity the position error decays like ``exp(-k_att t)``;
* **avoidance** of perceived obstacles and wall points: the limit cycles of Annex A
  (:class:`~control.limit_cycle.LimitCycleAvoider`, the reactive driver's own avoider), entered and
  left with the :class:`~control.selection.ActionSelector` hysteresis (``danger_distance`` /
  ``clear_distance``) on the gap to the nearest *static* thing. Other robots are kept out of that
  selection: the leader and the other followers are always within ~1 m of a follower by design, so
  they would latch the avoidance for good;
* **avoidance** of a robot (leader or follower) that lies on the way to the slot, within
  ``danger_distance``: a clockwise limit cycle of radius ``R_I = r + r_o + robot_margin`` around it,
  the reactive driver's rule (two robots that meet both turn the same way and pass);
  A slot within ``R_I`` of that robot is not circled (it could never be reached so): the follower
  goes straight and the safety rule below makes it wait;
* **safety** (every controller): a robot is never approached closer than ``safety_margin`` (surface to
  surface, so centres stay ``r + r_o + safety_margin`` apart). The closing speed towards each robot
  (``bearing`` relative to the heading) is bounded::

      v cos(bearing) <= f v_max,    f = clip((gap - safety_margin) / (robot_margin - safety_margin), 0, 1)

  a unicycle moves along its heading only, so at ``f = 0`` it may turn or move away but not close in;
* **stop** once settled at a slot that does not move (``|v_T| <= still_speed`` and
  ``|p_T - p| <= settle_tolerance``), latched until the slot moves or drifts ``3 settle_tolerance`` away.
"""

from __future__ import annotations

import math

import numpy as np

from control.limit_cycle import cycle_radius, hindering, limit_cycle_field, obstacle_frame
from control.potential import pursuit_command
from control.selection import Situation
from control.unicycle import bearing, heading_control
from robot.reactive import WALL_POINT_RADIUS, ReactiveDriver
from world.models import Perception

__all__ = ["FollowerDriver"]


class FollowerDriver(ReactiveDriver):
    """A reactive driver whose goal is a moving slot: ``command(p, target, target_velocity) -> (v, omega)``.

    ``controller`` is ``"formation"`` (chasing the slot), ``"avoidance"`` (limit cycles around an
    obstacle, wall or robot) or ``"stop"`` (settled at a still slot). ``goal`` is the last target.
    A follower never *arrives* (``arrived`` stays False): the formation ends when its leader does.
    """

    def __init__(self, radius: float = 0.2, v_max: float = 1.0, omega_max: float = 2.0, *,
                 k_att: float = 1.0, settle_tolerance: float = 0.1, still_speed: float = 0.02,
                 safety_margin: float = 0.3, robot_margin: float = 0.6, danger_distance: float = 1.0,
                 clear_distance: float = 1.5, margin: float = 0.3, xi: float = 0.05):
        if not 0.0 <= safety_margin < robot_margin:
            raise ValueError("need 0 <= safety_margin < robot_margin (the slow-down band)")
        # goal_tolerance only feeds the selector's "goal reached", which mode "follower" never uses.
        super().__init__(None, radius=radius, v_max=v_max, omega_max=omega_max, goal_tolerance=settle_tolerance,
                         danger_distance=danger_distance, clear_distance=clear_distance, margin=margin, xi=xi,
                         robot_margin=robot_margin)
        self.k_att = k_att
        self.settle_tolerance = settle_tolerance
        self.still_speed = still_speed
        self.safety_margin = safety_margin
        self.settled = False

    def command(self, p: Perception, target: tuple[float, float],  # type: ignore[override]
                target_velocity: tuple[float, float] = (0.0, 0.0)) -> tuple[float, float]:
        pose = np.array([p.x, p.y, p.theta])
        goal = self.goal = np.asarray(target, dtype=float)
        vel = np.asarray(target_velocity, dtype=float)
        distance = float(np.hypot(*(goal - pose[:2])))
        still = float(np.hypot(*vel)) <= self.still_speed
        if self.settled and (not still or distance > 3 * self.settle_tolerance):
            self.settled = False
        if not self.settled and still and distance <= self.settle_tolerance:
            self.settled = True
        if self.settled:
            self.controller = "stop"
            self.avoider.reset()
            return 0.0, 0.0
        u = vel + self.k_att * (goal - pose[:2])  # the pursuit field, also the speed while avoiding
        speed = min(self.limits.v_max, float(np.hypot(*u)))

        # Static things only in the selection (see the module docstring); robots have their own rule.
        centres = [(o.x, o.y) for o in p.obstacles] + [(w.x, w.y) for w in p.walls]
        radii = [o.radius for o in p.obstacles] + [WALL_POINT_RADIUS] * len(p.walls)
        gaps = [o.distance - self.radius for o in p.obstacles] + [w.distance - self.radius for w in p.walls]
        if gaps:
            k = int(np.argmin(gaps))
            seen = Situation(obstacle_distance=gaps[k], obstacle_bearing=bearing(p.x, p.y, p.theta, *centres[k]),
                              goal_distance=distance)
        else:
            seen = Situation(goal_distance=distance)
        avoiding = self.selector.update("follower", seen).controller == "avoidance"
        heading = None
        if avoiding:
            heading = self.avoider.desired_heading(pose[:2], goal, np.array(centres).reshape(-1, 2), np.array(radii))
        else:
            self.avoider.reset()
        detour = self._robot_detour(pose, p, goal, min(gaps, default=math.inf))
        if detour is not None:
            heading, avoiding = detour, True
        self.controller = "avoidance" if avoiding else "formation"
        if heading is None:  # nothing in the way: the pursuit itself (velocity feed-forward)
            v, w = pursuit_command(pose, goal, vel, self.limits, k_att=self.k_att)
        else:
            v, w = heading_control(pose, heading, speed, self.limits)
        return self._safe_speed(float(v), p), float(w)

    def _robot_detour(self, pose: np.ndarray, p: Perception, goal: np.ndarray,
                      static_gap: float) -> float | None:
        """The heading of the clockwise limit cycle around the nearest robot in the way, if nearer than
        the nearest static thing and within ``danger_distance`` (the reactive driver's robot rule)."""
        if not p.robots:
            return None
        gaps = [r.distance - self.radius for r in p.robots]
        k = int(np.argmin(gaps))
        if gaps[k] > self.selector.params.danger_distance or gaps[k] >= static_gap:
            return None
        r = p.robots[k]
        c = np.array([r.x, r.y])
        r_i = r.radius + self.radius + self.robot_margin
        if not hindering(pose[:2], goal, c[None], np.array([r_i]))[0] or np.hypot(*(goal - c)) < r_i:
            return None
        x_o, _ = obstacle_frame(pose[:2], goal, c)
        rc = cycle_radius(x_o, r_i, self.avoider.params.xi)
        dx, dy = limit_cycle_field(pose[0] - c[0], pose[1] - c[1], rc, 1.0)
        return float(np.arctan2(dy, dx))

    def _safe_speed(self, v: float, p: Perception) -> float:
        """``v`` bounded so that the closing speed to every robot is at most ``f v_max`` (module docstring)."""
        band = self.robot_margin - self.safety_margin
        for r in p.robots:
            gap = r.distance - self.radius
            closing = math.cos(bearing(p.x, p.y, p.theta, r.x, r.y))
            if gap < self.robot_margin and closing > 0.0:
                f = float(np.clip((gap - self.safety_margin) / band, 0.0, 1.0))
                v = min(v, f * self.limits.v_max / closing)
        return v


