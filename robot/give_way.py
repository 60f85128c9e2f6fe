"""Giving way to a person: a robot that stands gets out of the way of someone walking at it.

People do not give way; the robot does. For a robot standing at ``r`` and a person at ``q`` walking at
``u``, the person passes closest at

    t* = -(r_q . u) / |u|^2,    d* = |r_q + t* u|,      r_q = q - r,

and is a threat when ``0 <= t* <= horizon`` and ``d* < R + R_q + margin`` (or when already that close
and coming nearer). The robot then steps sideways, perpendicular to the person's walk on the side it is
already on (``n``, with ``n . (r - q) >= 0``), forwards or backwards, whichever its heading is nearer
to, turning on the way (``omega = K sin(e) cos(e)`` sign-corrected). :func:`threat` and
:func:`step_aside` are pure functions; :class:`SideStep` is the step aside and the way back to where it
stood, which both coordination schemes use for a robot that stands.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Protocol

from control.unicycle import wrap_angle
from robot.route import RouteDriver
from world.models import Perception


class Seen(Protocol):
    id: str
    x: float
    y: float
    radius: float
    vx: float
    vy: float


def threat(x: float, y: float, radius: float, people: Iterable[Seen], *, horizon: float = 3.0,
           margin: float = 0.35, velocity: tuple[float, float] = (0.0, 0.0)) -> Seen | None:
    """The person (a moving obstacle) who will come within ``margin`` of the robot at ``(x, y)`` within
    ``horizon`` seconds, the soonest first; None if nobody does. ``velocity``: the robot's own, if it
    keeps going (the relative velocity ``u - v`` replaces ``u`` above)."""
    soonest, best = None, math.inf
    for o in people:
        if o.vx * o.vx + o.vy * o.vy < 1e-6:
            continue  # standing: an obstacle, not someone walking
        ux, uy = o.vx - velocity[0], o.vy - velocity[1]
        speed2 = ux * ux + uy * uy
        if speed2 < 1e-6:
            continue
        rx, ry = o.x - x, o.y - y
        t_star = -(rx * ux + ry * uy) / speed2
        reach = radius + o.radius + margin
        if t_star < 0:
            continue  # walking away
        t_star = min(t_star, horizon)
        d_star = math.hypot(rx + t_star * ux, ry + t_star * uy)
        if d_star < reach and t_star < best:
            soonest, best = o, t_star
    return soonest


def room(x: float, y: float, radius: float, nx: float, ny: float,
         statics: Iterable[tuple[float, float, float]]) -> float:
    """How far [m] a robot of ``radius`` at ``(x, y)`` can go along the unit ``(nx, ny)`` before it touches
    one of ``statics`` ``(x, y, r)`` (a wall's nearest point is ``r = 0``)."""
    free = math.inf
    for cx, cy, r in statics:
        ahead = (cx - x) * nx + (cy - y) * ny
        across = abs((cx - x) * ny - (cy - y) * nx)
        reach = radius + r
        if ahead > 0 and across < reach:
            free = min(free, ahead - math.sqrt(reach * reach - across * across))
    return max(free, 0.0)


def aside_side(x: float, y: float, radius: float, person: Seen, statics: Iterable[tuple[float, float, float]],
               enough: float = 0.6) -> float:
    """+1 or -1: which perpendicular of ``person``'s walk to step to. Its own side (away from the walk's
    line) unless there is less than ``enough`` room there and more on the other."""
    nx, ny = -person.vy, person.vx
    norm = math.hypot(nx, ny) or 1.0
    nx, ny = nx / norm, ny / norm
    own = 1.0 if nx * (x - person.x) + ny * (y - person.y) >= 0 else -1.0
    statics = list(statics)
    here = room(x, y, radius, own * nx, own * ny, statics)
    if here >= enough:
        return own
    there = room(x, y, radius, -own * nx, -own * ny, statics)
    return -own if there > here else own


def step_aside(x: float, y: float, theta: float, person: Seen, v_max: float, omega_max: float,
               k: float = 3.0, side: float | None = None) -> tuple[float, float]:
    """``(v, omega)`` that takes the robot sideways out of ``person``'s walk (see the module's docstring);
    ``side`` (+1 or -1, :func:`aside_side`) picks the perpendicular instead of the robot's own side."""
    nx, ny = -person.vy, person.vx
    if side is not None:
        nx, ny = side * nx, side * ny
    elif nx * (x - person.x) + ny * (y - person.y) < 0:
        nx, ny = -nx, -ny
    error = wrap_angle(math.atan2(ny, nx) - theta)
    forwards = math.cos(error)  # < 0: the side is behind it, reverse there
    v = v_max * forwards
    omega = max(-omega_max, min(omega_max, k * math.sin(error) * (1.0 if forwards >= 0 else -1.0)))
    return v, omega


class SideStep:
    """A standing robot out of a person's way and back: :meth:`away` steps aside while someone walks at it,
    :meth:`go_back` then :meth:`homeward` take it back to where it stood (:class:`RouteDriver`)."""

    def __init__(self, radius: float, v_max: float, omega_max: float):
        self.radius, self.v_max, self.omega_max = radius, v_max, omega_max
        self.back = RouteDriver(v_max, omega_max)
        self._side: tuple[str, float] | None = None  # (the person, the side chosen for it)

    def threat(self, x: float, y: float, obstacles: Iterable[Seen]) -> Seen | None:
        return threat(x, y, self.radius, [o for o in obstacles if o.vx or o.vy])

    def away(self, x: float, y: float, theta: float, obstacles: Iterable[Seen],
             statics: Iterable[tuple[float, float, float]] = ()) -> tuple[float, float] | None:
        """The step aside from whoever walks at it; None once nobody does. ``statics`` ``(x, y, r)``: what it
        must not step into (discs, walls' nearest points, other robots); the side is chosen once per person."""
        person = self.threat(x, y, obstacles)
        if person is None:
            self._side = None
            return None
        key = person.id
        if self._side is None or self._side[0] != key:
            self._side = (key, aside_side(x, y, self.radius, person, statics))
        return step_aside(x, y, theta, person, self.v_max, self.omega_max, side=self._side[1])

    def go_back(self, x: float, y: float, home: tuple[float, float]) -> None:
        self.back.start(-1, (x, y))
        self.back.extend(-1, 0, [home])

    def homeward(self, x: float, y: float, theta: float, obstacles: Iterable[Seen],
                 dt: float) -> tuple[tuple[float, float], bool] | None:
        """``((v, omega), home)`` on the way back (``home``: it stands where it stood); None: someone walks
        at it again (step aside)."""
        obstacles = list(obstacles)
        if self.threat(x, y, obstacles) is not None:
            return None
        v, omega = self.back.command((x, y, theta), dt)
        people = [o for o in obstacles if o.vx or o.vy]
        if threat(x, y, self.radius, people, velocity=(v * math.cos(theta), v * math.sin(theta))) is not None:
            return (0.0, 0.0), False  # going back now would catch up with someone walking away: not yet
        return (v, omega), self.back.at_end


#: A robot on its way back that has come no closer for this long [s] gives up going back.
BACK_PATIENCE = 4.0


class GiveWay:
    """The thesis' scheme's standing robot (waiting for a grant, delayed, parked): idle, ``aside`` while a
    person walks at it, ``back`` to where it stood; :meth:`control` is None while idle. A way back that gets
    no closer for ``patience`` seconds (another robot stands there, the guard holds it) is given up: the
    robot is idle again where it is, and its own mission (the Supervisor's grants, its re-plans) goes on."""

    def __init__(self, radius: float, v_max: float, omega_max: float, patience: float = BACK_PATIENCE):
        self.side = SideStep(radius, v_max, omega_max)
        self.state = "idle"
        self.home: tuple[float, float] = (0.0, 0.0)
        self.patience = patience
        self._t: float | None = None
        self._closest = (math.inf, 0.0)  # on the way back: the least distance home so far, and since when

    def control(self, t: float, x: float, y: float, theta: float, obstacles: Iterable[Seen],
                standing: bool, statics: Iterable[tuple[float, float, float]] = ()) -> tuple[float, float] | None:
        dt = 0.0 if self._t is None else max(t - self._t, 0.0)
        self._t = t
        obstacles = list(obstacles)
        if self.state == "idle":
            if not standing or self.side.threat(x, y, obstacles) is None:
                return None
            self.state, self.home = "aside", (x, y)
        statics = list(statics)
        if self.state == "aside":
            cmd = self.side.away(x, y, theta, obstacles, statics)
            if cmd is not None:
                return cmd
            self.state = "back"
            self.side.go_back(x, y, self.home)
            self._closest = (math.inf, t)
        left = math.dist((x, y), self.home)
        if left < self._closest[0] - 0.02:
            self._closest = (left, t)
        elif t - self._closest[1] > self.patience:
            # Its place is taken or the guard holds it: it resumes its own mission from here instead.
            self.state = "idle"
            return None
        out = self.side.homeward(x, y, theta, obstacles, dt)
        if out is None:
            self.state = "aside"
            return self.side.away(x, y, theta, obstacles, statics)
        (v, omega), home = out
        if home:
            self.state = "idle"
        return v, omega


def statics_of(p: Perception) -> list[tuple[float, float, float]]:
    """What a robot stepping aside must not step into, from its perception: static discs, walls' nearest
    points, other robots."""
    return ([(o.x, o.y, o.radius) for o in p.obstacles if not (o.vx or o.vy)] + [(w.x, w.y, 0.0) for w in p.walls]
            + [(r.x, r.y, r.radius) for r in p.robots])
