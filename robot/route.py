"""Driving a route of released vertices (joint coordination): turn in place, then straight along each leg.

The Supervisor releases a robot's moves a few at a time (:class:`coordination.coordinator.Coordinator`);
the plan keeps its separation only if the robot stays on the straight legs between those vertices. So
the reference never cuts a corner: at a vertex where the route turns it stops, the robot turns in
place towards the next leg (``omega = clip(K_turn e_theta)``), and the reference leaves along the leg
again. Legs in line are driven through without stopping.

Kanayama corrects a lateral error only while the reference moves: a robot left beside or beyond the
end of its route (pushed, or by its own tracking) creeps there, turning towards it first.

A robot further than ``rejoin`` beside its leg (it stepped aside for a person) heads for the leg first:
it turns towards the point ``lead`` ahead of where it is along the leg (the leg's start while it is
still short of it), and drives there. Left to Kanayama, the lateral error and the heading error can
cancel in the steering law (``omega = v_r (k_y e_y + k_theta sin e_theta)``), and a robot beside a door
post drove straight at the post, where the collision guard held it for good.

Along a leg the reference moves at

    v_r = min(v_max, sqrt(2 a d_stop)),      d_stop: distance to the next stop (a turn or the route's end),

(it brakes at ``a`` to stand at each stop) but never more than ``lead`` ahead of the robot's own
progress along the leg (a robot the collision guard slowed is waited for, not chased), and the robot
tracks it with Kanayama's law (:func:`control.tracking.kanayama`).

A release may end with a *limit*: a point on the last leg beyond which the robot may not go yet (it
follows a robot still on its way, :meth:`coordination.coordinator.Coordinator.release`). The limit is a
stop like the route's end; a later release moves it on or lifts it.
"""

from __future__ import annotations

import math

import numpy as np

from control.tracking import KanayamaGains, kanayama
from control.unicycle import UnicycleLimits, wrap_angle

#: A change of heading below this between two legs is driven through [rad].
IN_LINE = math.radians(4.0)


class RouteDriver:
    """See the module's docstring. ``points`` are the vertices released so far, in order, from
    ``origin`` (where the route starts); :meth:`extend` adds the next ones."""

    def __init__(self, v_max: float, omega_max: float, *, accel: float = 2.0, lead: float = 0.25,
                 reached: float = 0.05, turn_tolerance: float = 0.08, k_turn: float = 8.0, rejoin: float = 0.1,
                 gains: KanayamaGains = KanayamaGains(k_x=2.0, k_y=6.0, k_theta=3.0)):
        self.v_max, self.omega_max, self.accel, self.lead, self.rejoin = v_max, omega_max, accel, lead, rejoin
        self.reached, self.turn_tolerance, self.k_turn, self.gains = reached, turn_tolerance, k_turn, gains
        self.limits = UnicycleLimits(v_max=v_max, omega_max=omega_max)
        self.plan = -1
        self.points: list[tuple[float, float]] = []
        self.first = 0  # the move index of points[0] in the plan
        self.leg = 0  # driving from points[leg - 1] (or origin) to points[leg]
        self.s_ref = 0.0  # the reference's arc length along the current leg
        self.v_ref = 0.0
        self.origin: tuple[float, float] = (0.0, 0.0)
        self.turning = True
        self.limit: float | None = None  # arc length on the last leg not to go beyond (None: to its vertex)
        self.controller = "waiting"

    def start(self, plan: int, origin: tuple[float, float]) -> None:
        """A new plan, from ``origin``: nothing released yet."""
        self.plan, self.origin, self.points, self.first, self.leg = plan, origin, [], 0, 0
        self.s_ref, self.v_ref, self.turning, self.limit = 0.0, 0.0, True, None

    def extend(self, plan: int, first: int, points: list[tuple[float, float]],
               limit: tuple[float, float] | None = None) -> None:
        """The vertices of moves ``first``, ``first + 1`` ... of ``plan``; those already known are kept.
        ``limit``: a point on the leg to the last of them not to go beyond yet (None: the whole leg)."""
        if plan != self.plan:
            raise ValueError(f"route of plan {self.plan} extended with plan {plan}: start() the new plan first")
        if not self.points:
            self.first = first
        known = self.first + len(self.points)
        self.points += [tuple(map(float, xy)) for k, xy in enumerate(points, start=first) if k >= known]  # type: ignore[misc]
        self.limit = None
        if limit is not None and self.points:
            a, b = self._from(len(self.points) - 1), self.points[-1]
            length = math.dist(a, b)
            ux, uy = (b[0] - a[0]) / max(length, 1e-9), (b[1] - a[1]) / max(length, 1e-9)
            self.limit = min(max((limit[0] - a[0]) * ux + (limit[1] - a[1]) * uy, 0.0), length)

    def _end_of(self, leg: int) -> float:
        """Where the route may stop on ``leg``: its length, or the limit on the last leg."""
        length = math.dist(self._from(leg), self.points[leg])
        return self.limit if self.limit is not None and leg == len(self.points) - 1 else length

    @property
    def done(self) -> int:
        """Moves of the plan done (the leg it is on is not)."""
        return self.first + self.leg

    @property
    def released(self) -> int:
        return self.first + len(self.points)

    @property
    def at_end(self) -> bool:
        """Every released vertex reached: it stands at the last one."""
        return self.leg >= len(self.points)

    @property
    def limited(self) -> bool:
        """Held short of its last released vertex (it asks again as the robot ahead moves on)."""
        return self.limit is not None

    @property
    def last_leg(self) -> bool:
        return self.leg >= len(self.points) - 1

    def _from(self, leg: int) -> tuple[float, float]:
        return self.points[leg - 1] if leg > 0 else self.origin

    def _stop_distance(self, leg: int, s: float) -> float:
        """From arc length ``s`` on ``leg`` to the next place the route stops (a turn or its end)."""
        a, b = self._from(leg), self.points[leg]
        d = self._end_of(leg) - s
        while leg + 1 < len(self.points):
            nxt = self.points[leg + 1]
            turn = abs(wrap_angle(math.atan2(nxt[1] - b[1], nxt[0] - b[0]) - math.atan2(b[1] - a[1], b[0] - a[0])))
            if turn > IN_LINE:
                break
            d += self._end_of(leg + 1)
            leg, a, b = leg + 1, b, nxt
        return max(d, 0.0)

    def command(self, pose: tuple[float, float, float], dt: float) -> tuple[float, float]:
        """``(v, omega)`` for the robot at ``pose`` (x, y, theta) for the next ``dt`` seconds."""
        x, y, theta = pose
        while not self.at_end:
            a, b = self._from(self.leg), self.points[self.leg]
            length = math.dist(a, b)
            if length < 1e-9 or (math.hypot(b[0] - x, b[1] - y) <= self.reached and self.s_ref >= length - 1e-9):
                self._next_leg()
                continue
            break
        if self.at_end:
            self.controller = "waiting"
            self.v_ref = 0.0
            return 0.0, 0.0
        a, b = self._from(self.leg), self.points[self.leg]
        length = math.dist(a, b)
        heading = math.atan2(b[1] - a[1], b[0] - a[0])
        ux, uy = math.cos(heading), math.sin(heading)
        s_robot = (x - a[0]) * ux + (y - a[1]) * uy  # the robot's own progress along the leg
        end = self._end_of(self.leg)
        if abs((x - a[0]) * uy - (y - a[1]) * ux) > self.rejoin:
            self.s_ref = min(max(s_robot, 0.0) + (self.lead if s_robot >= 0.0 else 0.0), end)
            self.v_ref = 0.0
            target = (a[0] + self.s_ref * ux, a[1] + self.s_ref * uy)
            speed = min(self.v_max, math.sqrt(2 * self.accel * math.dist(target, (x, y))))  # braking to stand there
            return self._head_for(x, y, theta, target, speed)
        if self.turning:
            error = wrap_angle(heading - theta)
            if abs(error) > self.turn_tolerance:
                self.controller = "turning"
                return 0.0, float(np.clip(self.k_turn * error, -self.omega_max, self.omega_max))
            self.turning = False
        # The reference waits for the robot's own progress along the leg.
        self.v_ref = min(self.v_max, self.v_ref + self.accel * dt,
                         math.sqrt(2 * self.accel * self._stop_distance(self.leg, self.s_ref)))
        self.s_ref = min(self.s_ref + self.v_ref * dt, s_robot + self.lead)
        if self.s_ref >= length and self.leg + 1 < len(self.points) and self._in_line(self.leg):
            self.s_ref -= length  # through the vertex onto the next leg in line
            self.leg += 1
            return self.command(pose, 0.0)
        self.s_ref = min(self.s_ref, end)
        if self.s_ref >= end:
            settle = self._settle(x, y, theta, (a[0] + end * ux, a[1] + end * uy), (ux, uy))
            if settle is not None:
                return settle
        ref = (a[0] + self.s_ref * ux, a[1] + self.s_ref * uy, heading)
        v_r = self.v_ref if self.s_ref < end else 0.0
        v, omega = kanayama(np.array([x, y, theta]), np.array(ref), v_r, 0.0, self.gains, self.limits)
        self.controller = "tracking"
        return max(float(v), 0.0), float(omega)

    def _settle(self, x: float, y: float, theta: float, goal: tuple[float, float],
                u: tuple[float, float]) -> tuple[float, float] | None:
        """The reference stands at ``goal`` but the robot is off the leg (direction ``u``) or beyond its end
        (Kanayama corrects a lateral error only while the reference moves): creep there, turning towards it
        first. None: Kanayama brings it in along the leg."""
        dx, dy = goal[0] - x, goal[1] - y
        d = math.hypot(dx, dy)
        across = abs(dx * u[1] - dy * u[0])
        along = dx * u[0] + dy * u[1]
        if d <= 0.8 * self.reached or (across <= 0.6 * self.reached and along >= -0.6 * self.reached):
            return None
        return self._head_for(x, y, theta, goal, min(2.0 * d, 0.3), back_up=True)

    def _head_for(self, x: float, y: float, theta: float, target: tuple[float, float], speed: float, *,
                  back_up: bool = False) -> tuple[float, float]:
        """Turn towards ``target`` in place, then drive there at ``speed``; ``back_up``: a target behind it is
        backed up to rather than turned round to."""
        error = wrap_angle(math.atan2(target[1] - y, target[0] - x) - theta)
        direction = 1.0
        if back_up and abs(error) > math.pi / 2:
            error, direction = wrap_angle(error - math.pi), -1.0
        omega = float(np.clip(self.k_turn * error, -self.omega_max, self.omega_max))
        v = 0.0 if abs(error) > 0.3 else direction * speed * math.cos(error)
        self.controller = "tracking"
        return v, omega

    def _in_line(self, leg: int) -> bool:
        a, b, c = self._from(leg), self.points[leg], self.points[leg + 1]
        turn = wrap_angle(math.atan2(c[1] - b[1], c[0] - b[0]) - math.atan2(b[1] - a[1], b[0] - a[0]))
        return abs(turn) <= IN_LINE

    def _next_leg(self) -> None:
        in_line = self.leg + 1 < len(self.points) and self._in_line(self.leg)
        self.leg += 1
        self.s_ref = 0.0
        self.turning = not in_line
        if not in_line:
            self.v_ref = 0.0
