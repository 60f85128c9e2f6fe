"""Giving way to a person: a robot gets out of the way of someone walking at it.

People do not give way; the robot does. For a robot standing at ``r`` and a person at ``q`` walking at
``u``, the person passes closest at

    t* = -(r_q . u) / |u|^2,    d* = |r_q + t* u|,      r_q = q - r,

and is a threat when ``0 <= t* <= horizon`` and ``d* < R + R_q + margin`` (or when already that close
and coming nearer). The robot then steps sideways, perpendicular to the person's walk, forwards or
backwards, whichever its heading is nearer to: on the side it is already on (``n``, with
``n . (r - q) >= 0``) unless the other keeps everyone walking near further away over the next
seconds, within the room static things leave (:func:`escape`): a rack on its own side and the person
still far, it crosses; the person close, it does not cross in front of them. With no room on the side
chosen (pressed against a disc or a robot, a wall on the other side), it steps whichever of 16
directions keeps clearest (:data:`FALLBACK_DIRECTIONS`). :func:`threat` and
:func:`escape` are pure functions; :class:`SideStep` is the step aside and the way back to where it
stood, which both coordination schemes use. A robot that drives judges the threat with its own velocity
``v`` as well (``u - v`` replaces ``u``): it gives way only to someone who would reach it both ways
(:func:`driving_threat`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Protocol

import numpy as np

from control.unicycle import wrap_angle
from robot.guard import GUARD_GAP, GUARD_ROBOT_GAP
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


#: A robot that drives gives way to a person who will come too close within this many seconds [s] ...
DRIVING_HORIZON = 1.5
#: ... within this gap of it [m] (standing, it keeps the wider default of :func:`threat`).
DRIVING_MARGIN = 0.15


def driving_threat(x: float, y: float, theta: float, v: float, radius: float, people: Iterable[Seen]) -> Seen | None:
    """The person a robot driving at ``v`` along ``theta`` must give way to: one who would reach it
    (:data:`DRIVING_MARGIN` within :data:`DRIVING_HORIZON`) whether it drives on or stops. Anyone else
    is let past by driving on, or by the collision guard's braking."""
    people = [o for o in people if o.vx or o.vy]
    moving = (v * math.cos(theta), v * math.sin(theta))
    person = threat(x, y, radius, people, horizon=DRIVING_HORIZON, margin=DRIVING_MARGIN, velocity=moving)
    if person is None or threat(x, y, radius, people, horizon=DRIVING_HORIZON, margin=DRIVING_MARGIN) is None:
        return None
    return person


#: Stepping aside: how far ahead a side is judged [s], how far it steps at most [m] (a step aside, not a
#: run ahead of the person), the clearance from people that is enough [m] (more is no safer; a little more
#: than what makes a :func:`threat`), what it keeps from static things [m] (its turn on the way drifts).
ESCAPE_HORIZON = 3.0
ESCAPE_REACH = 1.0
ESCAPE_ENOUGH = 0.4
#: With less room than this [m] on the better side of the walk (pressed against something), the step
#: aside is chosen among this many directions.
FALLBACK_ROOM = 0.2
FALLBACK_DIRECTIONS = 16
#: While it steps aside, another of those directions replaces the one chosen when that one keeps less
#: clearance than this [m] (it runs into a wall or a robot, or the person turned) and another keeps this
#: much more [m] (enough not to dither between two as good). Only then: re-judged at every step, it could
#: run ahead of the person along the walk instead of stepping out of it.
REJUDGE_BELOW = 0.2
REJUDGE_MARGIN = 0.05
#: It slows to stop the guard's gap short of anything in the way it drives, or that it would skim closer
#: than that, reaching it in about this long [s].
STOP_GAP, STOP_TIME = GUARD_GAP, 0.25
STATIC_GAP = 0.15


def room(x: float, y: float, radius: float, directions: np.ndarray,
         statics: Iterable[tuple[float, float, float]]) -> np.ndarray:
    """How far [m] a robot of ``radius`` at ``(x, y)`` can go along each unit row of ``directions`` ``(K, 2)``
    before it touches one of ``statics`` ``(x, y, r)`` (a wall's nearest point is ``r = 0``)::

        free_k = min_s  a_ks - sqrt((R + r_s)^2 - c_ks^2)   over a_ks > 0, |c_ks| < R + r_s

    with ``a`` the static's distance ahead along the direction and ``c`` across it."""
    s = np.asarray(list(statics), float).reshape(-1, 3)
    if not len(s):
        return np.full(len(directions), np.inf)
    rel = s[None, :, :2] - np.array([x, y])[None, None, :]
    ahead = rel[..., 0] * directions[:, None, 0] + rel[..., 1] * directions[:, None, 1]
    across = rel[..., 0] * directions[:, None, 1] - rel[..., 1] * directions[:, None, 0]
    reach = radius + s[None, :, 2]
    hit = (ahead > 0) & (np.abs(across) < reach)
    free = np.where(hit, ahead - np.sqrt(np.maximum(reach ** 2 - across ** 2, 0.0)), np.inf)
    return np.maximum(free.min(axis=1), 0.0)


def clearances(x: float, y: float, theta: float, radius: float, people: Iterable[Seen],
               statics: Iterable[tuple[float, float, float]], v_max: float, omega_max: float,
               directions: Iterable[float]) -> np.ndarray:
    """Of each of ``directions`` [rad], the least clearance from people walking near over
    :data:`ESCAPE_HORIZON` of a robot stepping along it, counted up to :data:`ESCAPE_ENOUGH`. Each direction
    ``phi`` is driven straight at ``v_max`` once the robot faces it (forwards or backwards, after turning
    ``|e| / omega_max``), as far as ``statics`` leave room (:func:`room`) and :data:`ESCAPE_REACH` at most;
    people keep their velocity::

        c(phi) = min_{t, j} |p_phi(t) - q_j - t u_j| - R - R_j"""
    walking = [o for o in people if o.vx or o.vy]
    phi = np.asarray(list(directions), float)
    if not walking:
        return np.full(len(phi), ESCAPE_ENOUGH)
    u = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    e = np.abs((phi - theta + math.pi) % (2 * math.pi) - math.pi)
    turn = np.minimum(e, math.pi - e) / omega_max
    t = np.linspace(0.0, ESCAPE_HORIZON, 31)
    # As wide as the guard keeps it from things: a way that skims a disc closer than that is a way it stops.
    far = np.clip(room(x, y, radius + STOP_GAP, u, statics) - STATIC_GAP, 0.0, ESCAPE_REACH)
    travel = np.clip((t[None, :] - turn[:, None]) * v_max, 0.0, far[:, None])  # (K, T)
    q = np.array([(o.x, o.y) for o in walking])
    w = np.array([(o.vx, o.vy) for o in walking])
    r = np.array([o.radius for o in walking])
    at = q[None, :, :] + t[:, None, None] * w[None, :, :]  # (T, J, 2)
    px = x + travel * u[:, None, 0]
    py = y + travel * u[:, None, 1]
    gap = np.hypot(px[:, :, None] - at[None, :, :, 0], py[:, :, None] - at[None, :, :, 1]) - radius - r
    return np.minimum(gap.min(axis=(1, 2)), ESCAPE_ENOUGH)


def escape(x: float, y: float, theta: float, radius: float, people: Iterable[Seen],
           statics: Iterable[tuple[float, float, float]], v_max: float, omega_max: float,
           directions: Iterable[float], prefer: float) -> float:
    """Of ``directions`` [rad], the one to step along out of the way of every person walking near: the most
    clearance (:func:`clearances`) wins; among equals, the direction nearest ``prefer``."""
    phi = np.asarray(list(directions), float)
    score = clearances(x, y, theta, radius, people, statics, v_max, omega_max, phi)
    key = np.cos(phi - prefer)
    key[score < score.max() - 0.01] = -np.inf
    return float(phi[np.argmax(key)])


def along(theta: float, phi: float, v_max: float, omega_max: float, k: float = 3.0) -> tuple[float, float]:
    """``(v, omega)`` that drives along the direction ``phi``, forwards or backwards, whichever the heading
    is nearer to, turning on the way::

        e = phi - theta,    v = v_max cos(e),    omega = K sin(e) sign(cos e)   (clipped to omega_max)"""
    error = wrap_angle(phi - theta)
    forwards = math.cos(error)  # < 0: the direction is behind it, reverse there
    omega = max(-omega_max, min(omega_max, k * math.sin(error) * (1.0 if forwards >= 0 else -1.0)))
    return v_max * forwards, omega


def own_side(x: float, y: float, person: Seen) -> float:
    """The direction [rad] perpendicular to ``person``'s walk on the robot's own side of it."""
    nx, ny = -person.vy, person.vx
    if nx * (x - person.x) + ny * (y - person.y) < 0:
        nx, ny = -nx, -ny
    return math.atan2(ny, nx)


#: A robot on its way back that has come no closer for this long [s] while it tried gives up going back ...
BACK_PATIENCE = 4.0
#: ... and so does one kept from its place this long [s] since it first set off back there, however it
#: waited, and though it got back in between: people walk through where it stood (a place in a walk is no
#: place to wait).
AWAY_PATIENCE = 10.0
#: Homes closer than this [m] are one place (a robot back home stands within its way back's reach of it).
SAME_PLACE = 0.3


class SideStep:
    """A standing robot out of a person's way and back: :meth:`away` steps aside while someone walks at it,
    :meth:`go_back` then :meth:`homeward` take it back to where it stood (:class:`RouteDriver`)."""

    def __init__(self, radius: float, v_max: float, omega_max: float, patience: float = BACK_PATIENCE,
                 away_patience: float = AWAY_PATIENCE):
        self.radius, self.v_max, self.omega_max, self.patience = radius, v_max, omega_max, patience
        self.away_patience = away_patience
        self.back = RouteDriver(v_max, omega_max)
        self.home: tuple[float, float] | None = None
        self._closest = (math.inf, 0.0)  # on the way back: the least distance home so far, and since when
        self._since = 0.0  # when it first set off back to this home
        self.settled = False  # home is its goal: no giving it up for the time away
        self._along: tuple[str, float] | None = None  # (the person, the direction it steps along [rad])

    def threat(self, x: float, y: float, obstacles: Iterable[Seen]) -> Seen | None:
        return threat(x, y, self.radius, [o for o in obstacles if o.vx or o.vy])

    def away(self, x: float, y: float, theta: float, obstacles: Iterable[Seen],
             statics: Iterable[tuple[float, float, float]] = ()) -> tuple[float, float] | None:
        """The step aside from whoever walks at it; None once nobody does. ``statics`` ``(x, y, r)``: what it
        must not step into (discs, walls' nearest points, other robots). It steps perpendicular to the walk
        of the person who threatens it: on its own side, unless the other side keeps everyone walking near
        further away (:func:`escape` between the two), e.g. a rack on its own side and the person still
        far; with no room that way, along any of :data:`FALLBACK_DIRECTIONS`; chosen once per person, so
        that it does not dither."""
        obstacles = list(obstacles)
        person = self.threat(x, y, obstacles)
        if person is None:
            self._along = None
            return None
        if self._along is None or self._along[0] != person.id:
            statics = list(statics)
            own = own_side(x, y, person)
            side = escape(x, y, theta, self.radius, obstacles, statics, self.v_max, self.omega_max,
                          directions=(own, own + math.pi), prefer=own)
            ahead = np.array([[math.cos(side), math.sin(side)]])
            if room(x, y, self.radius, ahead, statics)[0] - STATIC_GAP < FALLBACK_ROOM:
                # No room on the better side (a disc or robots beside it, a wall the other): any way out.
                side = escape(x, y, theta, self.radius, obstacles, statics, self.v_max, self.omega_max,
                              directions=own + 2 * math.pi * np.arange(FALLBACK_DIRECTIONS) / FALLBACK_DIRECTIONS,
                              prefer=own)
            self._along = (person.id, side)
        else:
            # Re-judged as it goes: the way it chose may have run into a wall or a robot, or the person turned.
            statics = list(statics)
            current = self._along[1]
            phi = np.concatenate([[current], current + 2 * math.pi * np.arange(1, FALLBACK_DIRECTIONS)
                                  / FALLBACK_DIRECTIONS])
            score = clearances(x, y, theta, self.radius, obstacles, statics, self.v_max, self.omega_max, phi)
            if score[0] < REJUDGE_BELOW and score[0] < score.max() - REJUDGE_MARGIN:
                self._along = (person.id, escape(x, y, theta, self.radius, obstacles, statics, self.v_max,
                                                 self.omega_max, directions=phi, prefer=current))
        v, omega = along(theta, self._along[1], self.v_max, self.omega_max)
        # Its turn on the way drifts: it stops short of whatever it would drive into (the guard's job too).
        heading = theta if v >= 0 else theta + math.pi
        free = room(x, y, self.radius + STOP_GAP, np.array([[math.cos(heading), math.sin(heading)]]), statics)[0]
        return math.copysign(min(abs(v), free / STOP_TIME), v), omega

    def go_back(self, x: float, y: float, home: tuple[float, float], t: float, settled: bool = False) -> None:
        """Set off back to ``home``. Back to the same place again soon (someone walked at it on the way, or
        once it was back), the time away counts on from the first time. ``settled``: home is where it must
        end (its goal): however long people keep it away, it goes back there."""
        self.back.start(-1, (x, y))
        self.back.extend(-1, 0, [home])
        self.settled = settled
        if self.home is None or math.dist(home, self.home) > SAME_PLACE or t - self._since > 2 * self.away_patience:
            self._since = t
        self.home, self._closest = home, (math.inf, t)

    def homeward(self, x: float, y: float, theta: float, obstacles: Iterable[Seen], dt: float,
                 t: float) -> tuple[tuple[float, float], str] | None:
        """``((v, omega), how)`` on the way back: ``how`` is ``"going"``, ``"home"`` (it stands where it stood)
        or ``"stuck"``: no closer for ``patience`` s while it tried (another robot stands there, a disc is in
        the way, the guard holds it), or away for ``away_patience`` s since it first set off back (people keep
        walking there); it gives up going back. None: someone walks at it again (step aside)."""
        obstacles = list(obstacles)
        if self.threat(x, y, obstacles) is not None:
            return None
        if not self.settled and t - self._since > self.away_patience:
            self.home = None  # given up: wherever it waits next is a new place
            return (0.0, 0.0), "stuck"
        v, omega = self.back.command((x, y, theta), dt)
        people = [o for o in obstacles if o.vx or o.vy]
        waiting = threat(x, y, self.radius, people, velocity=(v * math.cos(theta), v * math.sin(theta))) is not None
        assert self.home is not None, "go_back() first"
        left = math.dist((x, y), self.home)
        if waiting or left < self._closest[0] - 0.02:  # waiting on purpose, or closer: not stuck
            self._closest = (min(left, self._closest[0]), t)
        elif t - self._closest[1] > self.patience:
            self.home = None
            return (0.0, 0.0), "stuck"
        if waiting:
            return (0.0, 0.0), "going"  # going back now would catch up with someone walking away: not yet
        return (v, omega), "home" if self.back.at_end else "going"


class GiveWay:
    """The thesis' scheme's robot and people: idle, ``aside`` while a person walks at it, ``back`` to where it
    stood; :meth:`control` is None while idle. A standing robot (waiting for a grant, delayed, parked) steps
    aside from anyone walking at it (:func:`threat`) and goes back. A driving one (tracking a grant, avoiding
    reactively) steps aside from whoever would reach it whether it drives on or stops
    (:func:`driving_threat`) and then drives on from there: its controller takes it back to its way. A way
    back that gets no closer for ``patience`` seconds (another robot stands there, the guard holds it) is
    given up: the robot is idle again where it is, and its own mission (the Supervisor's grants, its
    re-plans) goes on."""

    def __init__(self, radius: float, v_max: float, omega_max: float, patience: float = BACK_PATIENCE):
        self.side = SideStep(radius, v_max, omega_max, patience)
        self.state = "idle"
        self.home: tuple[float, float] = (0.0, 0.0)
        self.returns = True  # it stood there: it goes back once the person has passed
        self.settled = False  # there is its goal
        self._t: float | None = None

    def control(self, t: float, x: float, y: float, theta: float, obstacles: Iterable[Seen],
                standing: bool, statics: Iterable[tuple[float, float, float]] = (),
                speed: float = 0.0, settled: bool = False) -> tuple[float, float] | None:
        """``(v, omega)`` while it gives way, None while idle; ``speed``: what it drives at when not ``standing``;
        ``settled``: it stands at its goal (it always goes back there, :meth:`SideStep.go_back`)."""
        dt = 0.0 if self._t is None else max(t - self._t, 0.0)
        self._t = t
        obstacles = list(obstacles)
        if self.state == "idle":
            if standing:
                if self.side.threat(x, y, obstacles) is None:
                    return None
            elif driving_threat(x, y, theta, speed, self.side.radius, obstacles) is None:
                return None
            self.state, self.home, self.returns, self.settled = "aside", (x, y), standing, settled
        statics = list(statics)
        if self.state == "aside":
            cmd = self.side.away(x, y, theta, obstacles, statics)
            if cmd is not None:
                return cmd
            if not self.returns:
                self.state = "idle"  # it was driving: its controller takes it on from here
                return None
            self.state = "back"
            self.side.go_back(x, y, self.home, t, self.settled)
        out = self.side.homeward(x, y, theta, obstacles, dt, t)
        if out is None:
            self.state = "aside"
            return self.side.away(x, y, theta, obstacles, statics)
        (v, omega), how = out
        if how == "stuck":
            # Its place is taken or the guard holds it: it resumes its own mission from here instead.
            self.state = "idle"
            return None
        if how == "home":
            self.state = "idle"
        return v, omega


#: Walls of the map go into :func:`room` as points this far apart [m] along them, within this reach [m].
WALL_STEP, WALL_REACH = 0.1, 2.5


Segment = tuple[float, float, float, float]


def wall_points(x: float, y: float, walls: Iterable[Segment]) -> list[tuple[float, float, float]]:
    """Points ``(x, y, 0)`` every :data:`WALL_STEP` along each wall ``(x0, y0, x1, y1)``, those within
    :data:`WALL_REACH` of ``(x, y)``. A perception shows only a wall's nearest point; a way aside along a
    wall (beside a door post) runs into the rest of it."""
    out: list[tuple[float, float, float]] = []
    for x0, y0, x1, y1 in walls:
        s = np.linspace(0.0, 1.0, max(1, math.ceil(math.hypot(x1 - x0, y1 - y0) / WALL_STEP)) + 1)
        px, py = x0 + s * (x1 - x0), y0 + s * (y1 - y0)
        near = np.hypot(px - x, py - y) <= WALL_REACH
        out += [(float(a), float(b), 0.0) for a, b in zip(px[near], py[near])]
    return out


def statics_of(p: Perception, walls: Iterable[Segment] = ()) -> list[tuple[float, float, float]]:
    """What a robot stepping aside must not step into, from its perception: static discs, walls' nearest
    points, other robots; and points along ``walls`` (its map's, :func:`wall_points`). A robot counts wider
    by what the guard keeps from robots beyond its gap to anything else (:data:`GUARD_ROBOT_GAP`): room
    that the guard would not let it drive is no room."""
    wider = GUARD_ROBOT_GAP - GUARD_GAP
    return ([(o.x, o.y, o.radius) for o in p.obstacles if not (o.vx or o.vy)] + [(w.x, w.y, 0.0) for w in p.walls]
            + wall_points(p.x, p.y, walls) + [(r.x, r.y, r.radius + wider) for r in p.robots])
