"""The robot agent: an :class:`~institution.member.OrgMember` that drives one robot of the world.

Run it like any agent (``python -m agents run robot:RobotAgent --name robot-1 ...``); its
config (JSON, validated into :class:`robot.config.RobotConfig` at setup: an unknown field or a bad
value stops it with an error naming the field; :func:`scenarios.robots.robot_configs` makes it from a scenario):

* ``start`` / ``goal``: poses ``{"x", "y", "theta"?}`` (the world places the robot from its scenario);
  ``radius``, ``v_max``, ``omega_max``; ``goal_tolerance`` [m] (0.3);
* ``spec``: the organisational specification (XML) the run follows: the robot reads from it which
  transition to ask for (:mod:`robot.transitions`);
* ``map``: what its planner knows, ``{"bounds": [x_min, y_min, x_max, y_max], "discs": [{"id", "x",
  "y", "radius"}], "walls": [{"id", "x0", "y0", "x1", "y1"}]}`` (:class:`~robot.config.RobotMap`), or
  ``map_file``: a file holding it, read at setup (the runner's way: a large map would not fit on a command line);
* ``wants``: the roles it offers to play; ``role_manager``, ``context_manager``, ``supervisor``,
  ``world`` (agent names; ``setup()`` waits for the world's presence, ``world_timeout`` s);
* ``stuck_after`` [s] (3): braked to a standstill by robots in the way that long counts as blocked;
  ``min_reactive`` [s] (1): avoidance lasts at least that long before ``oAN``;
* ``lockstep`` (true): hold the world's clock while deliberating (see below); ``hold`` [s] (1.5),
  ``startup_hold`` [s] (30): how long it holds the clock, at most, waiting for its first mission;
* ``formation``: ``{"group", "members", "rank", "leader", "shape", "side"}`` or null
  (:class:`~robot.formation.FormationMember`: the leader publishes the slots, the followers
  agree on who takes which over ACL and chase theirs with :class:`~robot.follower.FollowerDriver`);
* ``danger_distance`` / ``clear_distance`` [m]: the avoidance hysteresis of :mod:`control.selection`;
  ``clearance`` [m]: the planner's margin ``c`` beyond the radius; ``planner_resolution`` [m] (0.1).

**The organisation decides, the control level executes.** The robot has no navigation mode of its
own: the missions the Supervisor orders give it one (:func:`navigation_mode_of`): ``mPlanification`` ->
``tracking`` (plan, have it authorised, follow), ``mReactif`` -> ``reactive`` (limit cycles,
attraction to the goal), ``mCalc`` -> ``replanning`` (stop and plan again), ``mFormation`` with
``mReactif`` for a robot that is not its formation's leader -> ``follower``. No mission: it stands.
What it *reports* is also the spec's: an unexpected obstacle ahead while tracking (the
:class:`~control.selection.ActionSelector`'s ``aON``) is the event ``blocked``, the obstacle left
behind (``oAN``) or a new plan ready is ``cleared``, the goal is ``arrived``; each becomes the
transition the spec has for it out of the robot's current context (``aON2``, ``obstacle2``,
``oAN2``, ``replanned2``, ``arrived2``, ``leaderArrived`` ...). Change the spec and the same robot
behaves differently.

**Supervised planning** (thesis §7.1): t1-t2 plan on its map (:class:`~robot.tracking.TrackingDriver`),
t3 send the path to the Supervisor (``path-request``), t4 the speed granted (``path-grant``), t5 track
it with Kanayama's law. After ``oAN`` / ``replanned`` it plans again from where it is, the obstacle now
on its map, and asks again (t7; ``replan: true``).

**Joint coordination** (``coordination: mapf``, the default; :mod:`robot.coordinated` has its states,
events and transitions in one table): in tracking mode the robot does not plan itself. It asks the
Supervisor which moves of the fleet's joint plan it may drive (``move-request``), drives the vertices
released (:class:`~robot.route.RouteDriver`: turn in place, straight legs, Kanayama), asks again on
its last leg, stands and asks again when told to wait, and once its plan is done at its goal it has
arrived, and stays parked, asking now and then: a re-solved plan may ask it to step aside and come
back. An unexpected static obstacle on its route is the spec's ``blocked`` event (or, without one, a
request to re-solve with the obstacle). A person walking at it while it stands makes it step aside
(:mod:`robot.give_way`) and come back. None of the FIFO path's watchdogs (``stuck_after``,
``held_for``, retries, parked keep-outs) is used there: the plan's order replaces them.

**Collision guard.** Whatever controller drives, the speed it commands last passes
:mod:`robot.guard` against what the robot perceives: it is lowered (never steered) so
that the robot ends no closer than a few centimetres to a wall, an obstacle or a person (their
velocity extrapolated), 0.12 m to another robot, unless it moves away; on a path the Supervisor
authorised, the safety radius between its centre and any other robot's (one that fell behind its
schedule is waited for). The organisation's plans and the reactive controllers keep far wider
margins; the guard is for what they cannot see coming (a limit cycle round a person, with a rack
behind).

**Lock-step.** The world publishes ``world/perception/<robot>`` after every step; the robot answers
each with exactly one command ``{"v", "omega", "step"}`` on ``world/cmd/<robot>``. While it deliberates
(plans, waits for its authorisation or for the missions a transition brings) it holds its answer
for up to ``hold`` wall seconds (1.5, under the world's deadline), so simulated time does not run
while the organisation talks — the thesis' robots stop and wait for the supervisor. Likewise before
its first mission (the institution is still starting), for at most ``startup_hold``. Without
``lockstep`` it answers zero at once instead. When it goes live the world sends it the perception of
the current step, and waits for its answer to it like any other (a robot that starts late joins at a
well-defined step); without lock-step it sends one step-less zero command in ``setup()`` instead.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Awaitable, Callable

import numpy as np

from agents.behaviours import CyclicBehaviour, OneShotBehaviour
from agents.protocols import ProtocolError, request
from control.planning import NoPath
from institution.member import OrgMember
from institution.ontology import (
    ObligationOrder,
    PathGrant,
    PathRequest,
    TransitionRequest,
)
from institution.spec.loader import load_spec
from robot.config import ConfigError, RobotConfig
from robot.coordinated import Coordinated
from robot.follower import FollowerDriver
from robot.formation import FormationMember
from robot.give_way import GiveWay, statics_of
from robot.guard import guarded_speed
from robot.reactive import ReactiveDriver
from robot.tracking import Map, TrackingDriver
from robot.transitions import Transitions, navigation_mode_of
from world import keys as wkeys
from world.models import Command, Mode, Perception, PlannedPath

#: Simulated seconds before a failed plan or a refused / unanswered path request is tried again.
RETRY_S = 2.0


class RobotAgent(OrgMember):
    async def setup(self) -> None:
        # Validated before the robot subscribes or registers anything: a typo or a bad value stops it, naming the field.
        try:
            c = self.robot_config = RobotConfig.parse(self.config, self.name)
            world_map = c.load_map()
        except ConfigError as exc:
            self.report_error("invalid-config", str(exc))
            raise
        await super().setup()
        goal_xy = None if c.goal is None else (c.goal.x, c.goal.y)
        self.context_manager = c.context_manager
        self.supervisor = c.supervisor
        self.world = c.world
        formation = c.formation
        self.leader = formation is not None and formation.leader == self.name
        self.lockstep = c.lockstep
        self.hold = c.hold
        self.stuck_after = c.stuck_after
        self.min_reactive = c.min_reactive  # [s] of avoidance at least before oAN
        self.reactive_since: float | None = None
        self.mode_timeout = c.mode_timeout  # wall s for the missions a transition brings
        self.v_max = c.v_max
        self.safety_radius = c.safety_radius
        radius, omega_max, tolerance = c.radius, c.omega_max, c.goal_tolerance
        avoid = c.avoidance()
        cycles = {k: v for k in ("margin", "xi", "robot_margin") if (v := getattr(c, k)) is not None}
        self.reactive = ReactiveDriver(goal_xy, radius=radius, v_max=self.v_max, omega_max=omega_max,
                                       goal_tolerance=tolerance, **avoid, **cycles)
        self.tracking = TrackingDriver(goal_xy, Map.from_config(world_map.model_dump()), radius=radius,
                                       v_max=self.v_max, omega_max=omega_max, goal_tolerance=tolerance,
                                       resolution=c.planner_resolution,
                                       **({} if c.clearance is None else {"clearance": c.clearance}), **avoid)
        self.log.info("map: %d walls, %d discs%s", len(world_map.walls), len(world_map.discs),
                      f" from {c.map_file}" if c.map_file else "")
        self.formation = FormationMember(self, **formation.model_dump()) if formation else None
        self.follower = FollowerDriver(radius, self.v_max, omega_max, **avoid) \
            if formation and not self.leader else None
        self.transitions = Transitions(load_spec(c.spec)) if c.spec else None
        self.coordinated = Coordinated(self) if c.coordination == "mapf" else None
        # The thesis' scheme: a robot standing (for a grant, a delayed start, parked) gives way to people;
        # not in a formation, whose followers hold their slots round the leader.
        self.give_way = GiveWay(radius, self.v_max, omega_max) \
            if self.coordinated is None and self.formation is None else None
        self.navigation_mode = "stop"
        self.controller = "stop"
        self.sim_time: float | None = None  # of the last perception
        self.arrived = False
        self.answered = -1  # the last step a command was sent for
        self.steps_driven = 0
        self.held_for = 0.0  # sim seconds the guard has held it still (see _held)
        self._v = 0.0  # the forward speed it last drove at (a person's threat is judged with it)
        self._progress: tuple[float, float, float] | None = None  # where and since when it stands (_no_progress)
        self._guard_t: float | None = None
        self.requests = 0  # path requests sent (the first is a plan, the others re-plans)
        self.asked: list[str] = []  # transitions asked for, in order
        self.plan: np.ndarray | None = None  # the latest plan, not yet authorised
        self.retry_at = -math.inf  # simulated time before which a refused / failed plan is not retried
        self._no_path_said: set[str] = set()  # the reasons a plan failed already reported
        self.replanned = False  # in ReplanningMode: the new plan is made (once per stint)
        self.avoiding = False  # reactive because of an unexpected obstacle (aON): ask oAN once it is behind
        self.deliberation: OneShotBehaviour | None = None
        self._missions_changed = asyncio.Event()
        self._first_mission_seen = False
        self._startup_deadline = asyncio.get_running_loop().time() + c.startup_hold
        self._published_controller: str | None = None
        self._perceptions: asyncio.Queue[bytes] = asyncio.Queue()
        self._cmd_key = wkeys.command(self.run_id, self.name)
        self._subscription = self.bus.subscribe(
            wkeys.perception(self.run_id, self.name),
            lambda batch: [self._perceptions.put_nowait(payload) for _key, payload in batch])
        self.add_behaviour(_Drive(self))
        # The world's presence means it is subscribed to the commands: only then can a command be heard.
        await self.presence.wait_for(self.world, timeout=c.world_timeout)
        if not self.lockstep:  # in lock-step the world sends it the current step's perception when it goes live
            self._command(0.0, 0.0, None)
        self._publish_controller()

    async def takedown(self) -> None:
        # Also after a setup() that failed part way (a bad config): its error, not an AttributeError, is raised.
        if getattr(self, "formation", None) is not None:
            self.formation.close()
        if getattr(self, "_subscription", None) is not None:
            self._subscription.undeclare()
        await super().takedown()

    # -- the organisation ------------------------------------------------------------

    async def on_mission(self, order: ObligationOrder) -> None:
        navigation_mode = navigation_mode_of(set(self.missions), self.leader)
        if navigation_mode != self.navigation_mode:
            self.log.info("missions %s -> mode %s", sorted(self.missions), navigation_mode)
            self.replanned = False
            self._progress = None  # the watchdog starts afresh in every mode
            if navigation_mode == "tracking":
                self.tracking.trajectory = None  # a new stint of planning: plan (or send the new plan) first
                self.tracking.stuck_for = 0.0
            if navigation_mode == "reactive":
                self.reactive.selector.avoiding = False
                self.reactive_since = None  # set at its first perception
            self.navigation_mode = navigation_mode
        self._first_mission_seen = True
        self._missions_changed.set()

    @property
    def norms(self) -> set[str]:
        return {o.norm for o in self.missions.values()}

    @property
    def roles(self) -> set[str]:
        return {o.role for o in self.missions.values()}

    async def ask(self, event: str) -> bool:
        """Ask for the spec's transition for ``event`` and wait (bounded) for the missions it brings;
        False when the spec has none from where the robot is."""
        choice = self.transitions.choose(event, self.norms, self.roles, self.leader) if self.transitions else None
        if choice is None:
            return False
        self.asked.append(choice.transition)
        # Named after the scene, not the robot: robots sharing a scene (followers) ask once between them.
        request_id = f"{choice.scene}-{choice.transition}-{self.asked.count(choice.transition)}"
        try:
            await request(self, self.context_manager, TransitionRequest(
                scene=choice.scene, transition=choice.transition, request_id=request_id, sim_time=self.sim_time),
                timeout=10)
        except ProtocolError as exc:
            self.report_error("transition-refused", f"{choice.transition} in {choice.scene}: {exc}")
            return False
        # The Supervisor's orders follow the transition (a mission given, another withdrawn, in any
        # order): wait until they add up to the mode the spec gives there.
        deadline = asyncio.get_running_loop().time() + self.mode_timeout
        while choice.navigation_mode is not None and self.navigation_mode != choice.navigation_mode:
            self._missions_changed.clear()
            try:
                await asyncio.wait_for(self._missions_changed.wait(), deadline - asyncio.get_running_loop().time())
            except TimeoutError:
                self.log.warning("not in mode %s %.0f s after %s (missions %s)", choice.navigation_mode,
                                 self.mode_timeout, choice.transition, sorted(self.missions))
                break
        return True

    def deliberate(self, what: Callable[[], Awaitable[None]]) -> bool:
        """Start ``what`` (asking, planning) unless a deliberation is running (False then); the drive loop
        holds for it."""
        if self.deliberation is None or self.deliberation.is_done():
            self.deliberation = self.add_behaviour(_Deliberation(what))
            return True
        return False

    # -- supervised planning -----------------------------------------------------------------

    async def plan_and_authorise(self, p: Perception) -> None:
        """t1-t4: plan from here (unless a fresh plan is ready), send it, take the speed granted."""
        if self.plan is None and not await self._plan_from(p):
            return
        points = self.plan
        drawn = PlannedPath(points=[(round(x, 4), round(y, 4)) for x, y in points.tolist()])
        self.bus.put(wkeys.paths(self.run_id, self.name), drawn.model_dump_json().encode())
        try:
            answer = await request(self, self.supervisor, PathRequest(
                points=[(float(x), float(y)) for x, y in points], v_max=self.v_max, t=p.t,
                replan=self.requests > 0, step=p.step if self.lockstep else None), timeout=10)
        except ProtocolError as exc:
            self.report_error("path-not-authorised", f"the Supervisor did not authorise the path: {exc}")
            self.retry_at = p.t + RETRY_S
            return
        finally:
            self.requests += 1
        grant: PathGrant = answer.content
        if grant.status == "refused":
            new = self.tracking.avoid_parked([(z.robot, z.x, z.y, z.standing) for z in grant.blocked_by])
            if new:  # robots will stand on this path for good: plan around them at once
                self.log.info("path refused at t=%.2f: %s will stand on it; planning around", p.t, new)
                self.plan = None
            else:
                self.log.info("path refused at t=%.2f: retrying in %.0f s", p.t, RETRY_S)
                self.retry_at = p.t + RETRY_S
            return
        self.tracking.authorised(points, grant.speed, p.t + grant.delay)
        self.tracking.forget_parked()
        self.plan = None
        self.log.info("path authorised at t=%.2f: %s, %.3f m/s from t=%.2f", p.t, grant.status, grant.speed,
                      p.t + grant.delay)

    async def _plan_from(self, p: Perception) -> bool:
        """t1-t2 in a thread (the drive loop goes on); no path: said on the errors key, retried later."""
        try:
            self.plan = await asyncio.to_thread(self.tracking.plan, (p.x, p.y, p.theta))
        except NoPath as exc:
            if str(exc) not in self._no_path_said:  # once per reason: it retries every RETRY_S
                self._no_path_said.add(str(exc))
                self.report_error("no-path", f"no path from ({p.x:.2f}, {p.y:.2f}) to the goal: {exc} "
                                             f"(retrying every {RETRY_S:g} s; said once)")
            self.retry_at = p.t + RETRY_S
            return False
        return True

    async def replan(self, p: Perception) -> None:
        """ReplanningMode (mCalc, centralised t6): plan from here with what was met, then say it is done
        (joint coordination: the Supervisor re-solves for everyone when it next asks)."""
        self.tracking.learn(p)
        if self.coordinated is not None:
            self.coordinated.left_plan()
            self.replanned = True
            await self.ask("cleared")
            return
        if not await self._plan_from(p):
            return
        self.replanned = True
        await self.ask("cleared")

    async def arrive(self) -> None:
        """At the goal: the spec's arrival transition; from a context that has none (reactive mode in the
        PRP spec), back to the one that has first (oAN, then arrived)."""
        self.log.info("arrived at the goal")
        if not await self.ask("arrived") and await self.ask("cleared"):
            await self.ask("arrived")

    # -- the control loop ------------------------------------------------------------

    def _command(self, v: float, omega: float, step: int | None) -> None:
        # From the model: as fast as json.dumps on a dict, within the noise (bench/wire.py, "command").
        command = Command(v=v, omega=omega, step=step, mode=self._published_controller)
        self.bus.put(self._cmd_key, command.model_dump_json(exclude_none=True).encode())

    def _publish_controller(self, p: Perception | None = None) -> None:
        shown = "arrived" if self.arrived else (self.controller if self.navigation_mode != "stop" else "waiting")
        if self.arrived and self.controller == "giving-way":
            shown = "giving-way"
        if shown != self._published_controller:
            self._published_controller = shown
            mode = Mode(mode=shown) if p is None else Mode(mode=shown, t=p.t, x=round(p.x, 4), y=round(p.y, 4))
            self.bus.put(wkeys.mode(self.run_id, self.name), mode.model_dump_json().encode())

    def waiting_for_first_mission(self) -> bool:
        """True until the first mission, for at most ``startup_hold`` wall seconds after setup."""
        if self._first_mission_seen or asyncio.get_running_loop().time() > self._startup_deadline:
            return False
        return True

    @property
    def deliberating(self) -> bool:
        return self.deliberation is not None and not self.deliberation.is_done()

    def control(self, p: Perception) -> tuple[float, float]:
        """One control period: the command of the controller the mode and the perception select; a
        formation's leader then publishes the slots from where it is (:class:`FormationMember`)."""
        self.sim_time = p.t
        v, omega = self._control(p)
        safe = self._guard(p, v)
        self._held(p, v, safe)
        v = self._v = safe
        if self.formation is not None and self.leader:
            self.formation.on_perception(p, arrived=self.arrived)
        return v, omega

    def _guard(self, p: Perception, v: float) -> float:
        """The collision guard's speed (:mod:`robot.guard`): on an authorised path, the safety radius
        to other robots; else the guard's small gaps."""
        margin = {} if self.coordinated is None else {"supervised_margin": 0.0}
        return guarded_speed(p, v, radius=self.tracking.radius, supervised=self.supervised,
                             safety_radius=self.safety_radius, **margin)

    @property
    def supervised(self) -> bool:
        """Driving a path the Supervisor authorised (tracking mode, a granted trajectory or released moves)."""
        if self.coordinated is not None:
            return self.coordinated.supervised
        if self.give_way is not None and self.give_way.state != "idle":
            return False  # off its path for a person: the guard must not pin it to the safety radius
        return self.navigation_mode == "tracking" and self.tracking.trajectory is not None

    def _held(self, p: Perception, v: float, safe: float) -> None:
        """How long [s sim] the guard has held the robot to (almost) nothing of the speed it was asked for."""
        dt = 0.0 if self._guard_t is None else max(p.t - self._guard_t, 0.0)
        self._guard_t = p.t
        held = abs(v) > 0.05 and abs(safe) < 0.05 * abs(v)
        self.held_for = self.held_for + dt if held else 0.0

    def _control(self, p: Perception) -> tuple[float, float]:
        if self.coordinated is not None and not self.deliberating and \
                (self.navigation_mode in ("tracking", "stop") or self.arrived):
            return self.coordinated.control(p)
        if self.give_way is not None:
            # What it must not step into, only while it may step aside (sampling the map's walls costs).
            near = self.give_way.state != "idle" or any(o.vx or o.vy for o in p.obstacles)
            statics = statics_of(p, self.tracking.map.walls.values()) if near else []
            cmd = self.give_way.control(p.t, p.x, p.y, p.theta, p.obstacles, standing=self._standing(),
                                        statics=statics, speed=self._v, settled=self.arrived)
            if cmd is not None:
                self.controller = "giving-way"
                return cmd
        if self.arrived or self.navigation_mode == "stop" or self.deliberating:
            self.controller = "stop" if not self.deliberating else self.controller
            return 0.0, 0.0
        if self.navigation_mode == "tracking":
            return self._tracking(p)
        if self.navigation_mode == "replanning":
            self.controller = "planning"
            if not self.replanned and p.t >= self.retry_at:
                self.deliberate(lambda: self.replan(p))
            return 0.0, 0.0
        if self.navigation_mode == "reactive":
            return self._reactive(p)
        if self.navigation_mode == "follower":
            return self._follow(p)
        self.controller = "stop"
        return 0.0, 0.0

    def _standing(self) -> bool:
        """Standing still on purpose (FIFO): parked, stopped, waiting for a plan or a grant, or a delayed start."""
        if self.arrived or self.navigation_mode == "stop":
            return True
        return self.navigation_mode in ("tracking", "replanning") and (
            self.deliberating or self.tracking.trajectory is None or self.tracking.controller == "waiting")

    def _follow(self, p: Perception) -> tuple[float, float]:
        """A follower chases its slot reactively; once its leader has arrived and it holds its slot, it has arrived."""
        if self.formation is None or self.follower is None:
            self.controller = "stop"  # a follower mission outside a formation: nothing to follow
            return 0.0, 0.0
        self.formation.on_perception(p)
        target = self.formation.target()
        if target is None:
            self.controller = "waiting"
            return 0.0, 0.0
        v, omega = self.follower.command(p, *target)
        self.controller = self.follower.controller
        if self.formation.leader_arrived and self.follower.settled:
            self._arrived()
            return 0.0, 0.0
        return v, omega

    def _tracking(self, p: Perception) -> tuple[float, float]:
        if self.tracking.goal_distance((p.x, p.y, p.theta)) <= self.tracking.goal_tolerance:
            self._arrived()
            return 0.0, 0.0
        selection = self.tracking.unexpected_ahead(p)
        # Braked to a standstill by robots in the way for a while (two meeting head on wait for each
        # other for ever), or held by the collision guard (the reference behind a rack's corner it was
        # pushed against): that is an unexpected obstacle too.
        stuck = self.tracking.trajectory is not None and \
            (max(self.tracking.stuck_for, self.held_for) > self.stuck_after or
             self._no_progress(p, waiting=self.tracking.controller == "waiting"))
        if selection.event == "aON" or stuck:
            self.tracking.learn(p)
            self.tracking.trajectory = None
            self.controller = "avoidance"
            self.deliberate(self._blocked(p))
            return 0.0, 0.0
        if self.tracking.trajectory is None:
            self._progress = None
            self.controller = "planning"
            if p.t >= self.retry_at:
                self.deliberate(lambda: self.plan_and_authorise(p))
            return 0.0, 0.0
        v, omega = self.tracking.command(p)
        self.controller = self.tracking.controller
        return v, omega

    def _no_progress(self, p: Perception, waiting: bool = False) -> bool:
        """The watchdog under the rules above: driving (not ``waiting``, e.g. for a delayed start) and not
        10 cm further for twice ``stuck_after``, whatever the reason, is being stuck."""
        anchor = self._progress
        if anchor is None or waiting or \
                math.hypot(p.x - anchor[0], p.y - anchor[1]) > 0.1:
            self._progress = (p.x, p.y, p.t)
            return False
        return p.t - anchor[2] > 2 * self.stuck_after

    def _blocked(self, p: Perception) -> Callable[[], Awaitable[None]]:
        async def blocked() -> None:
            spec_has_it = self.transitions is not None and \
                self.transitions.choose("blocked", self.norms, self.roles, self.leader) is not None
            if not spec_has_it:  # re-plan at once, the obstacle on the map (t6)
                self.plan = None
                await self.plan_and_authorise(p)
            elif await self.ask("blocked"):
                self.avoiding = self.navigation_mode == "reactive"
        return blocked

    def _reactive(self, p: Perception) -> tuple[float, float]:
        v, omega = self.reactive.command(p, "reactive")
        self.controller = self.reactive.controller
        # oAN as soon as what was unexpected is behind or clear: known walls and racks are the planner's
        # business (a reactive robot in an aisle would otherwise hug the racks all along it).
        if self.reactive_since is None:
            self.reactive_since = p.t
        # At least min_reactive s of avoidance before oAN: no aON / oAN chatter at message speed. Held
        # still by the guard (a limit cycle round a person who waits for it, a rack behind) is over too:
        # re-plan round what it met rather than stand there.
        stuck = self.held_for > self.stuck_after or self._no_progress(p)
        if self.avoiding and p.t - self.reactive_since >= self.min_reactive and (self._unexpected_behind(p) or stuck):
            self.tracking.learn(p)
            self.avoiding = False
            self.plan = None
            if self.coordinated is not None:
                self.coordinated.left_plan()
            self.deliberate(lambda: self.ask("cleared"))
            return 0.0, 0.0
        if self.reactive.arrived:
            self.avoiding = False
            self._arrived()
            return 0.0, 0.0
        return v, omega

    def _unexpected_behind(self, p: Perception) -> bool:
        """oAN: no obstacle off the map, nor robot, between the robot and its goal within the clear
        distance (the goal's direction, not the heading: going round, the robot faces away from it)."""
        clear = self.tracking.selector.params.clear_distance
        goal = self.tracking.goal
        things = [o for o in p.obstacles if not self.tracking.map.knows(o.id)] + list(p.robots)
        for o in things:
            if o.distance - self.tracking.radius > clear:
                continue
            if goal is None or (o.x - p.x) * (goal[0] - p.x) + (o.y - p.y) * (goal[1] - p.y) > 0:
                return False
        return True

    def _arrived(self) -> None:
        self.arrived = True
        self.controller = "stop"
        self.add_behaviour(_Deliberation(self.arrive))


class _Deliberation(OneShotBehaviour):
    """Something the robot thinks about (asks, plans) while the drive loop holds the world."""

    def __init__(self, what: Callable[[], Awaitable[None]]):
        super().__init__()
        self.what = what

    async def run(self) -> None:
        await self.what()


class _Drive(CyclicBehaviour):
    """One command per perception (per lock-step step), in order; stale perceptions are skipped."""

    def __init__(self, robot: RobotAgent):
        super().__init__()
        self.robot = robot

    async def run(self) -> None:
        robot = self.robot
        payload = await robot._perceptions.get()
        while not robot._perceptions.empty():  # only the newest matters
            payload = robot._perceptions.get_nowait()
        p = Perception.model_validate_json(payload)
        if p.step <= robot.answered:
            return
        if robot.lockstep and not robot.arrived and robot.waiting_for_first_mission():
            # The organisation is not ready yet: the clock waits for it, however loaded the machine (a robot's
            # first step must not depend on it), up to ``startup_hold`` in all.
            left = robot._startup_deadline - asyncio.get_running_loop().time()
            try:
                await asyncio.wait_for(robot._missions_changed.wait(), timeout=max(left, 0.0))
            except TimeoutError:
                pass
        v, omega = robot.control(p)
        # Hold the world's clock while the organisation answers (bounded: under its deadline); an answer may
        # start another deliberation for the same step (a release that ends on its last leg asks for more),
        # which is waited for too: what happens at a step never depends on how fast answers come.
        for _ in range(4):
            if not (robot.deliberating and robot.lockstep):
                break
            try:
                await robot.deliberation.join(timeout=robot.hold)
                v, omega = robot.control(p)
            except TimeoutError:
                break
            except Exception:  # noqa: BLE001 - reported by the behaviour itself; the robot answers zero
                v, omega = 0.0, 0.0
                break
        robot.answered = p.step
        robot.steps_driven += 1
        # The mode first: it is then ahead of the world's next poses everywhere (same router, in order).
        robot._publish_controller(p)
        robot._command(v, omega, p.step)
