"""Giving way to a person: a robot that stands gets out of the way of someone walking at it.

People do not give way; the robot does. For a robot standing at ``r`` and a person at ``q`` walking at
``u``, the person passes closest at

    t* = -(r_q . u) / |u|^2,    d* = |r_q + t* u|,      r_q = q - r,

and is a threat when ``0 <= t* <= horizon`` and ``d* < R + R_q + margin`` (or when already that close
and coming nearer). The robot then steps sideways, perpendicular to the person's walk on the side it is
already on (``n``, with ``n . (r - q) >= 0``), forwards or backwards, whichever its heading is nearer
to, turning on the way (``omega = K sin(e) cos(e)`` sign-corrected). Pure functions; the agent
decides when.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Protocol

from control.unicycle import wrap_angle


class Seen(Protocol):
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


def step_aside(x: float, y: float, theta: float, person: Seen, v_max: float, omega_max: float,
               k: float = 3.0) -> tuple[float, float]:
    """``(v, omega)`` that takes the robot sideways out of ``person``'s walk (see the module's docstring)."""
    nx, ny = -person.vy, person.vx
    if nx * (x - person.x) + ny * (y - person.y) < 0:
        nx, ny = -nx, -ny
    error = wrap_angle(math.atan2(ny, nx) - theta)
    forwards = math.cos(error)  # < 0: the side is behind it, reverse there
    v = v_max * forwards
    omega = max(-omega_max, min(omega_max, k * math.sin(error) * (1.0 if forwards >= 0 else -1.0)))
    return v, omega
