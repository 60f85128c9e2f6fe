"""A robot under joint coordination: its states, the events that move it between them, and what it does.

This is the whole behaviour of a robot whose Supervisor coordinates the fleet jointly
(``coordination: mapf``) while its missions put it in tracking mode (and once it has arrived). The
organisation still decides the mode: an obstacle on its route is the spec's ``blocked`` event (aON,
obstacleN ...), which takes it out of here into reactive avoidance or re-planning; back in tracking
mode (oAN, replanned) it comes back here and asks to rejoin the plan.

==============  ==============================  ==============  ==============================================
state           event                           next state      what it does
==============  ==============================  ==============  ==============================================
``asking``      ``go`` (moves released)         ``driving``     drives them (:class:`RouteDriver`)
``asking``      ``wait``                        ``holding``     stands; asks again ``poll`` s later
``asking``      ``done`` (at its goal)          ``parked``      arrives (the spec's transition), once
``driving``     ``last-leg``                    ``asking``      asks for what follows, driving on
``driving``     ``end`` (all released reached)  ``holding``     stands; asks at once
``driving``     ``stalled`` (1 s, no way on)    ``asking``      asks, driving on: the plan may be re-solved
``driving``     ``obstacle`` on its route       ``blocked``     the spec's ``blocked``; or re-solve
``holding``     ``poll``                        ``asking``
``parked``      ``poll`` (``parked_poll`` s)    ``asking``      a re-solved plan may move it aside
``holding``     ``person`` walking at it        ``giving-way``  steps aside (:mod:`robot.give_way`)
``parked``      ``person``                      ``giving-way``
``giving-way``  ``clear``                       ``returning``   back to where it stood
``returning``   ``back``                        ``holding``
``returning``   ``person``                      ``giving-way``
``driving``     ``person`` walking into it      ``giving-way``  leaves its leg for it, comes back to drive on
``asking``      ``follow`` (a timed path)       ``following``   tracks it in simulated time (Kanayama's law)
``following``   ``check`` (every ``check`` s)   ``asking``      asks, tracking on: the plan may be re-timed
``following``   ``end`` (time up, at its end)   ``holding``     stands; asks at once
``following``   ``obstacle`` on its way         ``blocked``     the spec's ``blocked``; or re-solve
``following``   ``person`` walking into it      ``giving-way``  as from ``driving``; back there, it asks
``returning``   ``resume`` (back on its leg)    ``driving``
``returning``   ``give-up`` (no closer in 4 s)  ``blocked``     its place is taken or walked through: rejoins
``blocked``     ``rejoin`` (tracking again)     ``holding``     asks at once with ``rejoin``: a plan from here
==============  ==============================  ==============  ==============================================

It gives up its way back (``give-up``) when that gets no closer for 4 s while it tries, or when people
keep it from its place for 10 s, though it may have got back in between (:class:`robot.give_way.SideStep`):
a place people walk through is no place to wait.

A timed path (where people walk, :mod:`coordination.timed`) says where the robot is to be at each
moment: it tracks it, and asks again every ``check`` s while it does (the answer is the same path, or
one timed again round what the Supervisor has seen since). Its way is the rest of the reference.

A robot held short of a *limit* (it follows a robot still on its move) is on its last leg: it asks
again every ``poll`` s, and each answer moves the limit on. A ``wait`` that takes back what it was
released (``stop``: the plan is about to be solved again) empties its route: it stands where it is.

Every ask carries the simulated time of the perception it answers, and is answered from the world's
poses of that time: a lock-step run takes the same path through this table on every run.
"""

from __future__ import annotations

import asyncio
import math
from typing import TYPE_CHECKING

from agents.protocols import ProtocolError, request
from control.geometry import point_segment_distance
from control.tracking import KanayamaGains, Trajectory, track
from control.unicycle import UnicycleLimits
from institution.ontology import MoveRelease, MoveRequest
from robot.give_way import SideStep, driving_threat, statics_of
from robot.route import RouteDriver
from world.models import Perception

if TYPE_CHECKING:
    from robot.agent import RobotAgent

#: A driving robot that has not got this far [m] on for this long [s] asks again (``stalled``).
STALL_MOVE, STALL = 0.05, 1.0
#: Tracking a timed path: the gains (stiffer than the route driver's: the path says *when*), and how close
#: [m] to its end it stands once its time is up.
FOLLOW_GAINS, FOLLOW_END = KanayamaGains(k_x=2.0, k_y=6.0, k_theta=3.0), 0.05

#: (state, event) -> next state: the table of the module's docstring, checked at every change.
TRANSITIONS: dict[tuple[str, str], str] = {
    ("asking", "go"): "driving",
    ("asking", "wait"): "holding",
    ("asking", "done"): "parked",
    ("driving", "last-leg"): "asking",
    ("driving", "end"): "holding",
    ("driving", "stalled"): "asking",
    ("driving", "obstacle"): "blocked",
    ("holding", "poll"): "asking",
    ("parked", "poll"): "asking",
    ("holding", "person"): "giving-way",
    ("parked", "person"): "giving-way",
    ("giving-way", "clear"): "returning",
    ("returning", "back"): "holding",
    ("returning", "person"): "giving-way",
    ("driving", "person"): "giving-way",
    ("returning", "resume"): "driving",
    ("returning", "give-up"): "blocked",
    ("blocked", "rejoin"): "holding",
    ("asking", "follow"): "following",
    ("following", "check"): "asking",
    ("following", "end"): "holding",
    ("following", "obstacle"): "blocked",
    ("following", "person"): "giving-way",
}


class Coordinated:
    """The robot's side of joint coordination (see the module's docstring); ``robot`` is the agent."""

    def __init__(self, robot: RobotAgent, *, poll: float = 0.1, parked_poll: float = 1.0, check: float = 0.5):
        self.robot = robot
        c = robot.robot_config
        self.route = RouteDriver(c.v_max, c.omega_max)
        self.side = SideStep(robot.tracking.radius, c.v_max, c.omega_max)  # giving way and the way back
        self.state = "holding"
        self.poll, self.parked_poll, self.check = poll, parked_poll, check
        self.limits = UnicycleLimits(v_max=c.v_max, omega_max=c.omega_max)
        self.reference: Trajectory | None = None  # a timed path to track (``following``)
        self.next_ask = -math.inf  # simulated time of the next poll
        self.driving_on = False  # asking while driving (on its last leg)
        self.asked_for = -1  # the released count it last asked for more of, while driving
        self.rejoin = False
        self.sent: set[str] = set()  # obstacles already told to the Supervisor
        # What the map showed from the start: anything else it perceives standing is news to the Supervisor,
        # also once the robot has put it on its own map (blocked by it, or round it reactively).
        self.surveyed = set(robot.tracking.map.discs) | set(robot.tracking.map.walls)
        self.said: set[str] = set()  # reasons to wait already logged (each once)
        self.standing_at: tuple[float, float] | None = None
        self.resume = False  # it left its leg for a person: back there, it drives on
        self.settled = False  # it gave way from its goal (parked): it goes back there however long it takes
        self._v = 0.0  # the speed it drives at, measured along its heading (a person's threat is judged with it)
        self._was: tuple[float, float, float] | None = None  # (t, x, y) of the last perception
        self._moved = (0.0, (math.nan, math.nan))  # while driving: when it last got STALL_MOVE on, from where

    # -- the table -----------------------------------------------------------------------------

    def on(self, event: str) -> None:
        nxt = TRANSITIONS.get((self.state, event))
        if nxt is None:
            raise RuntimeError(f"{self.robot.name}: no transition from {self.state!r} on {event!r}")
        self.robot.log.debug("%s --%s--> %s", self.state, event, nxt)
        self.state = nxt

    @property
    def supervised(self) -> bool:
        """On released legs of the joint plan (what the collision guard keeps the safety radius on)."""
        return self.state in ("driving", "following") or (self.state == "asking" and self.driving_on)

    def left_plan(self) -> None:
        """It avoided or re-planned (it left its legs): the next ask asks for a plan from where it is."""
        self.rejoin = True
        self.state = "blocked"
        self.reference = None

    # -- one control period --------------------------------------------------------------------

    def control(self, p: Perception) -> tuple[float, float]:
        robot = self.robot
        # Measured, not commanded: held by the guard, a robot told to drive stands, and must be judged so.
        was, self._was = self._was, (p.t, p.x, p.y)
        dt = 0.0 if was is None else max(p.t - was[0], 0.0)
        if was is not None and dt > 0:
            self._v = ((p.x - was[1]) * math.cos(p.theta) + (p.y - was[2]) * math.sin(p.theta)) / (p.t - was[0])
        if self.state != "driving" or not math.dist((p.x, p.y), self._moved[1]) <= STALL_MOVE:
            self._moved = (p.t, (p.x, p.y))
        if self.state == "blocked":
            self.on("rejoin")
            self.next_ask = p.t
        if self.state in ("holding", "parked") or (self.state == "asking" and not self.driving_on):
            person = self.side.threat(p.x, p.y, p.obstacles)
            if person is not None and self.state != "asking":
                # It stands here now (perhaps its timed path ended here a step ago): back here, and always back
                # to its goal.
                self.standing_at = (p.x, p.y)
                self.settled = self.state == "parked" or robot.tracking.goal_distance(
                    (p.x, p.y, p.theta)) <= robot.tracking.goal_tolerance
                self.on("person")
        if self.state == "giving-way":
            return self._give_way(p, dt)
        if self.state == "returning":
            return self._return(p, dt)
        if self.state in ("holding", "parked"):
            self.standing_at = (p.x, p.y)
            robot.controller = "stop" if self.state == "parked" else "waiting"
            # Asks only with a mission to track (or once arrived): before its first, it only gives way.
            if p.t >= self.next_ask and (robot.navigation_mode == "tracking" or robot.arrived):
                self.on("poll")
                self._ask(p, driving=False)
            return 0.0, 0.0
        if self.state == "asking" and not self.driving_on:
            return 0.0, 0.0
        # driving (or asking for more while driving its last leg)
        if self._obstacle_on_route(p):
            return self._blocked(p)
        if self.state in ("driving", "following"):
            # The guard would stop it in a person's way, and people who do not give way walk on: leave the leg.
            # Only someone who would reach it whether it drives on or stops: else driving on (or the guard's
            # braking) lets the person pass. A timed path is late once left: back there, it asks.
            if driving_threat(p.x, p.y, p.theta, self._v, robot.tracking.radius, p.obstacles) is not None:
                self.standing_at, self.resume, self.settled = (p.x, p.y), self.state == "driving", False
                self.on("person")
                return self._give_way(p, dt)
        if self.reference is not None:
            return self._follow(p, dt)
        v, omega = self.route.command((p.x, p.y, p.theta), dt)
        robot.controller = "tracking"
        if self.state == "driving" and self.route.at_end:
            self.on("end")
            self.next_ask = p.t
            return 0.0, 0.0
        if self.state == "driving" and self.route.last_leg and (
                self.asked_for != self.route.released or (self.route.limited and p.t >= self.next_ask)):
            # Once per stretch (then it stands at the end and polls), and every poll while held short of a limit.
            self.asked_for = self.route.released
            self.next_ask = p.t + self.poll
            self.on("last-leg")
            self._ask(p, driving=True)
        elif self.state == "driving" and p.t - self._moved[0] > STALL and p.t >= self.next_ask:
            # Held where it is (the guard, a robot of a plan re-solved since): the answer may be a new plan.
            self.next_ask = p.t + STALL
            self.on("stalled")
            self._ask(p, driving=True)
        return v, omega

    def _follow(self, p: Perception, dt: float) -> tuple[float, float]:
        """Track the timed path; once its time is up, the last centimetres to its end as a route."""
        reference = self.reference
        assert reference is not None
        self.robot.controller = "tracking"
        if p.t < reference.t[-1]:
            v, omega = track(reference, p.t, (p.x, p.y, p.theta), FOLLOW_GAINS, self.limits)
            v, omega = float(v), float(omega)
        else:
            v, omega = self.route.command((p.x, p.y, p.theta), dt)
            if self.state == "following" and (self.route.at_end or math.dist(
                    (p.x, p.y), (reference.x[-1], reference.y[-1])) <= FOLLOW_END):
                self.on("end")
                self.reference = None
                self.next_ask = p.t
                return 0.0, 0.0
        if self.state == "following" and p.t >= self.next_ask:
            self.next_ask = p.t + self.check
            self.on("check")
            self._ask(p, driving=True)
        return v, omega

    def _ask(self, p: Perception, driving: bool) -> None:
        self.driving_on = driving
        if not self.robot.deliberate(lambda: self._request(p)):
            # Something else is being decided (a transition): ask at the next step instead.
            self.state = "driving" if driving else "holding"
            self.driving_on = False
            self.next_ask = p.t
            if driving:
                self.asked_for = -1
                if self.reference is not None:
                    self.state = "following"

    async def _request(self, p: Perception) -> None:
        robot = self.robot
        c = robot.robot_config
        # Put on its own map since (perhaps no longer in sight): as it was learned, with the learning margin.
        news = {i: d for i, d in robot.tracking.map.discs.items() if i not in self.surveyed}
        news.update({o.id: (o.x, o.y, o.radius) for o in p.obstacles
                     if o.id not in self.surveyed and not (o.vx or o.vy)})
        new = [(i, x, y, r) for i, (x, y, r) in sorted(news.items()) if i not in self.sent]
        goal = None if c.goal is None else (c.goal.x, c.goal.y)
        ask = MoveRequest(t=p.t, x=p.x, y=p.y, goal=goal, radius=c.radius, rejoin=self.rejoin,
                          step=p.step if robot.lockstep else None, obstacles=new)
        deadline = asyncio.get_running_loop().time() + c.hold
        try:
            while True:
                release: MoveRelease = (await request(robot, robot.supervisor, ask, timeout=c.hold)).content
                if not release.again or asyncio.get_running_loop().time() > deadline:
                    break
                self._say(release.reason)
                await asyncio.sleep(0.05)  # the clock is held: the answer is the same whenever it comes
        except ProtocolError as exc:
            self._say(f"move-request: {exc}", error=True)
            self._settle("wait", p)
            return
        self.sent.update(o[0] for o in new)
        self.rejoin = False  # the Supervisor knows: it re-solves once
        if release.plan != self.route.plan or release.stop:
            self.route.start(release.plan, (p.x, p.y))
        if release.status == "go" or release.points:  # a wait may keep a limit on the leg it is on
            self.route.extend(release.plan, release.first, release.points, release.limit)
        if release.status == "wait":
            self._say(release.reason)
        self.reference = _reference(release.trajectory) if release.status == "go" else None
        self._settle(release.status, p)

    def _settle(self, status: str, p: Perception) -> None:
        """The answer's event, from ``asking``."""
        driving, self.driving_on = self.driving_on, False
        if self.state != "asking":
            return
        if self.reference is not None:
            self.on("follow")
            return
        if status == "go" or (driving and not self.route.at_end):
            self.on("go")
            return
        if status == "done":
            self.on("done")
            self.next_ask = p.t + self.parked_poll
            robot = self.robot
            at_goal = robot.tracking.goal_distance((p.x, p.y, p.theta)) <= robot.tracking.goal_tolerance
            if at_goal and not robot.arrived:
                robot._arrived()
            elif not at_goal:
                self._say("its plan ends away from its goal: the goal cannot be reached", error=True)
            return
        self.on("wait")
        self.next_ask = p.t + self.poll

    def _say(self, reason: str, error: bool = False) -> None:
        """Each reason once (a robot that waits long asks many times)."""
        if not reason or reason in self.said:
            return
        self.said.add(reason)
        if error:
            self.robot.report_error("coordination", reason)
        else:
            self.robot.log.info("waiting: %s", reason)

    # -- what the plan did not foresee -----------------------------------------------------------------

    def _obstacle_on_route(self, p: Perception) -> bool:
        """An unexpected static obstacle within reach of the legs still to drive (of a timed path: its knots
        from now on)."""
        robot = self.robot
        if self.reference is not None:
            ahead = self.reference.t > p.t
            legs = [(p.x, p.y)] + list(zip(self.reference.x[ahead].tolist(), self.reference.y[ahead].tolist()))
        else:
            legs = [(p.x, p.y)] + self.route.points[self.route.leg:]
        if len(legs) < 2:
            return False
        a, b = legs[:-1], legs[1:]
        for o in p.obstacles:
            if o.vx or o.vy or robot.tracking.map.knows(o.id):
                continue
            gap = min(float(point_segment_distance((o.x, o.y), s, e)) for s, e in zip(a, b))
            if gap < o.radius + robot.tracking.radius + 0.1:
                return True
        return False

    def _blocked(self, p: Perception) -> tuple[float, float]:
        robot = self.robot
        self.on("obstacle")
        self.reference = None
        self.rejoin = True
        robot.tracking.learn(p)
        spec_has_it = robot.transitions is not None and \
            robot.transitions.choose("blocked", robot.norms, robot.roles, robot.leader) is not None
        if spec_has_it:  # the organisation decides what comes next (reactive avoidance, re-planning)
            robot.deliberate(self._ask_blocked)
        robot.controller = "avoidance"
        return 0.0, 0.0

    async def _ask_blocked(self) -> None:
        """The spec's ``blocked`` transition; in reactive mode once it is taken, the robot avoids until what it
        met is behind it (``oAN``, :meth:`robot.agent.RobotAgent._reactive`) and then rejoins the plan."""
        robot = self.robot
        if await robot.ask("blocked"):
            robot.avoiding = robot.navigation_mode == "reactive"

    def _give_way(self, p: Perception, dt: float) -> tuple[float, float]:
        self.robot.controller = "giving-way"
        cmd = self.side.away(p.x, p.y, p.theta, p.obstacles,
                              statics_of(p, self.robot.tracking.map.walls.values()))
        if cmd is None:
            self.on("clear")
            self.side.go_back(p.x, p.y, self.standing_at or (p.x, p.y), p.t, self.settled)
            return self._return(p, dt)
        return cmd

    def _return(self, p: Perception, dt: float) -> tuple[float, float]:
        home = self.side.home
        out = self.side.homeward(p.x, p.y, p.theta, p.obstacles, dt, p.t)
        if out is None:
            self.on("person")
            return self._give_way(p, dt)
        (v, omega), how = out
        if how == "stuck":
            # Another robot or a disc is in the way back, or people keep walking through it: a plan from here.
            self.robot.log.info("gave up going back to (%.2f, %.2f) at t=%.2f: rejoining from here",
                                *(home or (p.x, p.y)), p.t)
            self.on("give-up")
            self.rejoin, self.standing_at, self.resume = True, None, False
            self.robot.controller = "waiting"
            return 0.0, 0.0
        self.robot.controller = "giving-way"
        if how == "home":
            self.on("resume" if self.resume else "back")
            self.next_ask = p.t
            self.standing_at, self.resume = None, False
        return v, omega


def _reference(knots: list[tuple[float, float, float, float, float, float]]) -> Trajectory | None:
    """A release's timed path (:attr:`institution.ontology.MoveRelease.trajectory`), None if it has none."""
    if not knots:
        return None
    t, x, y, theta, v, omega = (list(column) for column in zip(*knots))
    return Trajectory(t, x, y, theta, v, omega)
