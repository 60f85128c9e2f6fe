"""The tracking driver: plan on the robot's map, then follow the authorised trajectory (thesis §7.1, t1-t5).

No I/O. The robot's *map* is what its planner knows: the scenario's static obstacles and walls, plus
the unexpected obstacles it has met (:meth:`TrackingDriver.learn`). Anything perceived that is not
on the map is *unexpected* to it (including moving people: the planner cannot account for them).

* :meth:`TrackingDriver.plan` (t1-t2): a path from the robot's pose to its goal on the map, with
  :func:`control.planning.plan_navigation_function` (no local minima), clearance ``R + c``;
* :meth:`TrackingDriver.authorised` (t4): the trajectory the Supervisor granted: the path at the
  granted constant speed from ``start`` (simulated time), exactly the Supervisor's model
  (:func:`control.planning.time_parameterise` at constant speed is linear along the polyline);
* :meth:`TrackingDriver.command` (t5): Kanayama's law (eq. 3.11) on that reference; once the reference
  has ended, pursuit of the goal point (Kanayama with ``v_r = 0`` cannot correct a lateral error).
  A robot perceived close ahead brakes it (the supervised paths keep 1.4 m between centres; the
  brake only covers tracking lag and unsupervised robots). The :class:`~control.selection.ActionSelector`
  raises ``aON`` when an unexpected obstacle ahead (or coming at the robot, from any side) comes
  within the danger distance.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from control.geometry import Circle, Obstacle, wall
from control.planning import NoPath, plan_navigation_function, time_parameterise
from control.potential import pursuit_command
from control.selection import ActionSelector, Selection, SelectionParams, Situation
from control.tracking import KanayamaGains, Trajectory, kanayama
from control.unicycle import UnicycleLimits, bearing
from world.models import Perception


@dataclass
class Map:
    """What the robot's planner knows: bounds ``(x_min, y_min, x_max, y_max)``, static discs and walls by id."""

    bounds: tuple[float, float, float, float] | None
    discs: dict[str, tuple[float, float, float]]
    walls: dict[str, tuple[float, float, float, float]]

    @classmethod
    def from_config(cls, config: dict | None) -> Map:
        config = config or {}
        bounds = config.get("bounds")
        return cls(None if bounds is None else tuple(map(float, bounds)),  # type: ignore[arg-type]
                   {d["id"]: (float(d["x"]), float(d["y"]), float(d["radius"])) for d in config.get("discs", [])},
                   {w["id"]: (float(w["x0"]), float(w["y0"]), float(w["x1"]), float(w["y1"]))
                    for w in config.get("walls", [])})

    def obstacles(self, around: tuple[float, float] | None = None, keep_out: float = 0.0,
                  extra: Iterable[tuple[float, float, float]] = ()) -> list[Obstacle]:
        """The map's obstacles and the ``extra`` discs; a disc within ``keep_out`` of the point ``around``
        (the robot, its radius plus the planner's clearance) is shrunk to leave it just outside: a robot
        that avoided a pallet stands closer to it than the margin it was learnt with, and could not plan
        out of it (the plan then leads away from it, never closer)."""
        discs = []
        for x, y, r in [*self.discs.values(), *extra]:
            if around is not None:
                r = min(r, max(math.hypot(around[0] - x, around[1] - y) - keep_out - 0.01, 0.01))
            discs.append(Circle(x, y, r))
        return discs + [wall(*w) for w in self.walls.values()]

    def knows(self, obstacle_id: str) -> bool:
        return obstacle_id in self.discs or obstacle_id in self.walls


class TrackingDriver:
    """Plan, follow an authorised trajectory, and say when an unexpected obstacle calls for ``aON``."""

    def __init__(self, goal: tuple[float, float] | None, world_map: Map, *, radius: float = 0.2,
                 v_max: float = 1.0, omega_max: float = 2.0, goal_tolerance: float = 0.3,
                 clearance: float = 0.3, resolution: float = 0.1, danger_distance: float = 1.0,
                 clear_distance: float = 1.5, gains: KanayamaGains = KanayamaGains(), lag: float = 0.4,
                 obstacle_weight: float = 0.0, learn_margin: float = 0.15):
        self.goal = None if goal is None else np.asarray(goal, dtype=float)
        self.map = world_map
        self.radius = radius
        self.limits = UnicycleLimits(v_max, omega_max)
        self.goal_tolerance = goal_tolerance
        self.clearance = clearance
        self.resolution = resolution
        self.gains = gains
        self.selector = ActionSelector(SelectionParams(danger_distance=danger_distance,
                                                       clear_distance=clear_distance, goal_tolerance=goal_tolerance))
        self.trajectory: Trajectory | None = None
        self.tau: float | None = None
        self._last_t: float | None = None
        self.lag = lag
        self.obstacle_weight = obstacle_weight
        self.learn_margin = learn_margin
        self.stuck_for = 0.0  # [s] of simulated time braked to a standstill by robots in the way
        self.parked: dict[str, tuple[float, float, float]] = {}  # robot -> x, y, centres kept apart (avoid_parked)
        self.controller = "stop"

    # -- t1, t2: planning ------------------------------------------------------------------------

    def plan(self, pose: tuple[float, float, float]) -> np.ndarray:
        """A collision-free polyline ``(N, 2)`` from ``pose`` to the goal on the map; :class:`NoPath` if none.

        Clearance ``c`` is tried as configured, then smaller (a robot that just avoided an obstacle
        may be closer to it than ``R + c``)."""
        if self.goal is None:
            raise NoPath("the robot has no goal")
        start = np.array([pose[0], pose[1], pose[2]])
        goal = np.array([self.goal[0], self.goal[1], 0.0])
        reason = ""
        for c in (self.clearance, self.clearance / 3, 0.02):
            try:
                # obstacle_weight > 0 keeps paths mid-aisle, but then they pass by the docks where robots
                # wait, and the Supervisor refuses them (measured in the warehouse): off by default.
                # Robots standing in the way keep their centre distance whatever the clearance tried.
                parked = [(x, y, max(0.05, keep - self.radius - c)) for x, y, keep in self.parked.values()]
                obstacles = self.map.obstacles(around=(pose[0], pose[1]), keep_out=self.radius + c, extra=parked)
                result = plan_navigation_function(start, goal, obstacles, self.radius, c,
                                                  resolution=self.resolution, bounds=self.map.bounds,
                                                  obstacle_weight=self.obstacle_weight, influence=1.0)
            except NoPath as exc:
                reason = str(exc)
                continue
            if result.ok:
                return result.unwrap()[:, :2]
            reason = result.reason
        raise NoPath(reason)

    def learn(self, p: Perception) -> list[str]:
        """Put the static unexpected obstacles perceived now on the map; returns their ids."""
        new = [o for o in p.obstacles if not self.map.knows(o.id) and o.vx == 0 and o.vy == 0]
        for o in new:  # as seen, plus a margin: it was perceived, not surveyed
            self.map.discs[o.id] = (o.x, o.y, o.radius + self.learn_margin)
        return [o.id for o in new]

    def avoid_parked(self, parked: list[tuple[str, float, float, bool]], safety_radius: float = 0.7,
                     contact_radius: float = 0.45) -> list[str]:
        """Plan round robots that stand in the way (the Supervisor's ``blocked_by``): every plan keeps its
        centre ``2 r`` from theirs (``2 contact_radius`` from one only standing for now, e.g. at its
        start), whatever clearance the planner falls back to; returns the robots new to it or somewhere
        new (the one that stood in the way on its way now stands at its goal: the old plan goes round
        where it was). One the robot already stands too close to is shrunk for the plan to leave it just
        outside (:meth:`Map.obstacles`): the plan leads away from it, as the Supervisor asks."""
        new = []
        for robot, x, y, standing in parked:
            # more than the Supervisor's certification margin (0.05 r) beyond 2 r
            keep = 2 * (contact_radius if standing else safety_radius) + 0.1
            if self.parked.get(robot) != (x, y, keep):
                new.append(robot)
            self.parked[robot] = (x, y, keep)
        return new

    def forget_parked(self) -> None:
        """Forget where robots stood: they matter for one plan (they move on; the Supervisor says again)."""
        self.parked.clear()

    # -- t4, t5: the authorised trajectory ------------------------------------------------------------

    def authorised(self, points: np.ndarray, speed: float, start: float) -> Trajectory:
        """The granted trajectory: ``points`` at constant ``speed`` from simulated time ``start``."""
        length = float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
        self.trajectory = time_parameterise(points, speed, t0=start, ds=min(0.05, max(length, 1e-3)))
        self.tau: float | None = None  # the reference's own clock (see command)
        self._last_t: float | None = None
        self.stuck_for = 0.0
        return self.trajectory

    def unexpected_ahead(self, p: Perception) -> Selection:
        """Selection in tracking mode: ``event == "aON"`` when an unexpected obstacle ahead is too close."""
        pose = (p.x, p.y, p.theta)
        seen = Situation(goal_distance=self.goal_distance(pose))
        unknown = [o for o in p.obstacles if not self.map.knows(o.id)]
        if unknown:
            o = min(unknown, key=lambda o: o.distance)
            # Something coming at the robot counts as ahead whatever its side: a person walking into a
            # robot that waits (for its start, for a plan) must be avoided too.
            coming = (o.vx * (p.x - o.x) + o.vy * (p.y - o.y)) > 0
            seen = Situation(obstacle_distance=o.distance - self.radius,
                              obstacle_bearing=0.0 if coming else bearing(p.x, p.y, p.theta, o.x, o.y),
                              unexpected=True, goal_distance=seen.goal_distance)
        return self.selector.update("tracking", seen)

    def goal_distance(self, pose: tuple[float, float, float]) -> float:
        return math.inf if self.goal is None else float(np.hypot(self.goal[0] - pose[0], self.goal[1] - pose[1]))

    def command(self, p: Perception) -> tuple[float, float]:
        """Kanayama on the authorised trajectory, braked by robots close ahead.

        The reference runs on its own clock ``tau``, which follows simulated time at the rate
        ``s = brake * catch-up`` in ``[0, 1]``: a robot that brakes, or lags more than ``lag`` behind
        its reference, has it wait for it (``v_r``, ``omega_r`` scaled by ``s``), instead of chasing a
        reference far ahead straight across the corners it cuts (racks, in a warehouse)::

            tau_{k+1} = tau_k + s_k (t_{k+1} - t_k),  s = b (1 - clip((|p_r(tau) - p| - lag) / lag, 0, 1))
        """
        pose = np.array([p.x, p.y, p.theta])
        if self.trajectory is None or self.goal is None:
            self.controller = "stop"
            return 0.0, 0.0
        self.controller = "tracking"
        brake = _brake(p, self.radius)
        tau = p.t if self.tau is None else self.tau
        if self._last_t is not None:
            pose_r = self.trajectory.at(tau)[0]
            lag = float(np.hypot(pose_r[0] - p.x, pose_r[1] - p.y))
            rate = brake * (1.0 - float(np.clip((lag - self.lag) / self.lag, 0.0, 1.0)))
            # Waiting for a delayed start, the clock runs whatever is near: the reference stands still
            # anyway, and a robot braked then would wait for ever (its start never comes).
            tau += (1.0 if tau < self.trajectory.t[0] else rate) * max(p.t - self._last_t, 0.0)
        else:
            rate = brake
        dt = 0.0 if self._last_t is None else max(p.t - self._last_t, 0.0)
        self.tau, self._last_t = tau, p.t
        # Stopped by a robot in the way (e.g. two meeting head on, each braking for the other).
        self.stuck_for = self.stuck_for + dt if brake < 0.05 else 0.0
        if tau >= self.trajectory.t[-1]:
            v, w = pursuit_command(pose, self.goal, np.zeros(2), self.limits)
        else:
            pose_r, v_r, omega_r = self.trajectory.at(tau)
            if tau < self.trajectory.t[0]:
                self.controller = "waiting"  # a delayed start: hold the start pose
                v, w = kanayama(pose, pose_r, v_r * rate, omega_r * rate, self.gains, self.limits)
            elif rate < 0.5 and brake > 0.5:
                # Far behind a reference that waits for it: with v_r ~ 0 Kanayama's omega is ~ 0, and a
                # reference abeam gives e_x ~ 0 too, so it would stand for ever; go to the point instead.
                v, w = pursuit_command(pose, pose_r[:2], np.zeros(2), self.limits)
            else:
                v, w = kanayama(pose, pose_r, v_r * rate, omega_r * rate, self.gains, self.limits)
        return float(v) * brake, float(w)

    @property
    def late(self) -> float:
        """How far [s] the reference's clock is behind simulated time (braking, lagging)."""
        return 0.0 if self.tau is None or self._last_t is None else self._last_t - self.tau


def _brake(p: Perception, radius: float, distance: float = 0.5) -> float:
    """Speed factor in ``[0, 1]``: 0 when another robot ahead is within 0.1 m (gap), 1 beyond ``distance``."""
    factor = 1.0
    for r in p.robots:
        if abs(bearing(p.x, p.y, p.theta, r.x, r.y)) < math.pi / 2:
            gap = r.distance - radius
            factor = min(factor, float(np.clip((gap - 0.1) / (distance - 0.1), 0.0, 1.0)))
    return factor
