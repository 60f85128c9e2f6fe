"""The Supervisor: loads the spec, starts the managers, sends each its part, then enforces the norms.

Config (JSON, ``--config``): ``spec`` (path, required); ``spawn_managers``
(default true: start the three managers as separate processes joined to the
same router, else find them running); ``connect`` (router endpoints for the
spawned managers); ``plays`` (roles it wants, default ``["rSupervisor"]``);
``timeout`` (s, bound on every wait, default 30); ``obligation_timeout``; ``coordination`` (``fifo``
or ``mapf``); ``map_file``; ``lockstep`` (serve path requests in simulated-time order) and
``robots`` (the run's robots, ``{name: [x, y]}`` where each starts: who may ask at a step).

On every context change it computes the obligations in force (norms x
contexts x role distribution) and tells each agent concerned with a
FIPA-Request; a refusal, failure or silence is recorded as a violation.
``query-ref report-query`` returns the institution report.

**Supervision of paths** (thesis §7.1, goal gSupervise): a robot requests ``path-request`` (its
planned polyline, its v_max, the simulated time it asks at); requests are served one at a time,
first come first served (FIFO), by :func:`control.conflicts.authorise` against every path already authorised
(the robot's own previous one is replaced: it re-planned), and answered ``path-grant`` (speed,
delay, or refused). A path through a place where an authorised robot will stand for good (its goal)
is refused at once with ``blocked_by`` (:func:`control.conflicts.parked_on`): the robot plans around.
So is a path within ``2 contact_radius`` (0.9 m) of a robot with no authorised path, standing
where it is (the Supervisor follows ``world/poses``): e.g. one still waiting at its start. But
robots that stand in each other's way (A refused for B, B for A; or round a longer cycle) would
wait for ever: a robot standing there because it waits for the requester is not in its way, so
the first of them to ask again goes (the wait-for graph of the refusals is broken there).
Every answer is in the report's ``authorisations``; the conflicts found (the thesis' yellow zones)
are published on ``world/conflicts`` for the recording and the picture. In lock-step "first" is by
simulated time, then by name: the requests of one step are served in the order of the robots'
names once every other robot asks too or has answered that step (its ``world/cmd``), so a lock-step
run is the same on every run (:mod:`institution.step_order`); in real time, by arrival.

**Joint coordination** (``coordination: mapf`` in the config; the default for scenarios that do not
ask for the thesis' FIFO): the Supervisor reads the robots' map (``map_file``), every member robot asks
``move-request`` (where it is, its goal), and once all have (at most ``plan_wait`` wall seconds after
the first) one plan for the whole fleet is solved on a roadmap of the map
(:class:`coordination.coordinator.Coordinator`). Each robot then asks again at each stretch's end:
the answer (``move-release``) releases the moves of its plan whose requirements hold at the time it
asks, computed from the world's poses of exactly that simulated time: robots asking in any order at
the same step get the same answers, so a lock-step run is the same on every run. An obstacle a robot
met, a robot that left the plan to avoid something, a departure or a late member make it re-solve
from where everyone stands. The report's ``coordination`` says every solve, who waits for whom and
since when, and a cycle of waits if there is one.

**Joins**: a context whose nested scenes are all final is left by its transition as soon as that
is so (:func:`institution.scenes.joins_due`; e.g. ``allArrived`` once every robot has arrived): the
Supervisor asks the ContextManager for it, so a run ends without anyone outside the institution.

**Departures**: an agent playing a role whose presence vanishes (killed, crashed) is recorded in the
report's ``departures`` (and as a violation of the norms it was under) and subscribers are told.
"""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

import numpy as np

from agents import Agent, Message, OneShotBehaviour, Template, TickerBehaviour, ZenohOptions
from agents.processes import ProcessGroup
from agents.protocols import ProtocolError, Refuse, RequestResponder, request, subscribe
from control.conflicts import Grant, authorise, parked_on
from control.tracking import Trajectory
from coordination.coordinator import Coordinator, Person, Task
from coordination.timed import warm as warm_timed_paths
from institution.managers import Dispatch, Topic
from institution.norms import Obligation, changes, obligations
from institution.ontology import (
    MEMBER_SERVICE,
    Authorisation,
    ConflictZone,
    CurrentContexts,
    Departure,
    Distribution,
    InstitutionReport,
    LoadContextual,
    LoadFunctional,
    LoadStructural,
    MoveRelease,
    MoveRequest,
    ObligationOrder,
    PathGrant,
    PathRequest,
    ReportQuery,
    SentObligation,
    Solve,
    TransitionRequest,
    Violation,
    Wait,
    institution,
)
from institution.scenes import joins_due
from institution.spec.validate import validate
from institution.step_order import StepOrder
from world import keys as wkeys
from world.models import Conflict, Conflicts

#: The radius [m] taken for a moving obstacle whose poses do not say it.
PERSON_RADIUS = 0.3

MANAGERS = {
    "context-manager": "institution.context_manager:ContextManager",
    "role-manager": "institution.role_manager:RoleManager",
    "goal-manager": "institution.goal_manager:GoalManager",
}


class Supervisor(Agent):
    ontologies = (institution,)

    async def setup(self) -> None:
        path = self.config.get("spec")
        if not path:
            raise ValueError('the Supervisor needs a spec: --config \'{"spec": "specs/....xml"}\'')
        spec, problems = validate(Path(path))
        if problems or spec is None:
            raise ValueError("invalid organisational specification:\n" + "\n".join(map(str, problems)))
        self.spec = spec
        self.timeout = float(self.config.get("timeout", 30))
        self.report = InstitutionReport(spec=str(path))
        self.processes: ProcessGroup | None = None
        self.distribution: Distribution | None = None
        self.in_force: set[Obligation] = set()
        self.paths: dict[str, Trajectory] = {}  # agent -> its authorised trajectory, in simulated time
        self.safety_radius = float(self.config.get("safety_radius", 0.7))
        # A robot standing in the way (not supervised yet) blocks a path closer than twice this [m].
        self.contact_radius = float(self.config.get("contact_radius", 0.45))
        self.standing: dict[str, tuple[float, float]] = {}  # robot -> where it is (world/poses)
        self.waiting: dict[str, set[str]] = {}  # robot refused -> the standing robots that were in its way
        self.refused: dict[str, tuple[list[str], float]] = {}  # robot refused -> every robot in its way, since
        self.sim_time: float | None = None  # of the latest world/poses
        self._observed = asyncio.Event()  # set at every world/poses
        self.coordinator = self._coordinator() if self.config.get("coordination", "fifo") == "mapf" else None
        if self.coordinator is not None and self.coordinator.timed != "never":
            warm_timed_paths()  # before the run: a first compile takes seconds
        self.report.coordination.kind = "mapf" if self.coordinator else "fifo"
        self._asked: set[str] = set()  # members that asked for the first joint plan
        self._first_ask: float | None = None
        self.plan_wait = float(self.config.get("plan_wait", 10.0))
        self._poses = self.bus.subscribe(wkeys.poses(self.run_id), self._on_poses)
        self.directory.register(MEMBER_SERVICE, wants=list(self.config.get("plays", ["rSupervisor"])))
        asks = Template(content_type="path-request") | Template(content_type="move-request")
        self.add_behaviour(Dispatch({ReportQuery: self.answer_report}, template=~asks))
        # Lock-step: requests in (step, robot) order; the robots' commands say who is done with a step.
        self.lockstep = bool(self.config.get("lockstep", False))
        self.order: StepOrder[Message] = StepOrder()
        # The run's robots and where they start (else: those seen in the world): where they stand before the
        # first poses come (the world may have published them before this subscribed).
        starts = self.config.get("robots", {})
        self.robots: set[str] = set(starts)
        self.standing.update({name: (float(xy[0]), float(xy[1])) for name, xy in dict(starts).items()})
        self._commands = self.bus.subscribe(wkeys.command(self.run_id, None), self._on_commands) \
            if self.lockstep else None
        self.add_behaviour(_InStepOrder(self, Template(ontology=institution.name) & asks))
        self.topic = self.add_behaviour(Topic(lambda: self.report))
        # Subscribers see every enforcement, but coalesced: with many robots the report is large and
        # obligations change several times a second; phases, departures and the end go at once.
        self._report_changed = False
        self.add_behaviour(_Stream(self, period=float(self.config.get("report_period", 0.5))))
        self.institute = self.add_behaviour(_Institute(self))

    def _coordinator(self) -> Coordinator:
        path = self.config.get("map_file")
        if not path:
            raise ValueError("joint coordination (coordination: mapf) needs the robots' map: "
                             '--config \'{"map_file": "out/map.json", ...}\'')
        world_map = json.loads(Path(path).read_text(encoding="utf-8"))
        bounds = world_map.get("bounds") or (-50.0, -50.0, 50.0, 50.0)
        discs = np.array([(d["x"], d["y"], d["radius"]) for d in world_map.get("discs", [])], float).reshape(-1, 3)
        walls = np.array([(w["x0"], w["y0"], w["x1"], w["y1"]) for w in world_map.get("walls", [])],
                         float).reshape(-1, 4)
        timed = self.config.get("timed_paths", "auto")
        if timed not in ("auto", "always", "never"):
            raise ValueError(f"timed_paths: {timed!r} is not one of 'auto', 'always', 'never'")
        # The plan keeps the safety radius between centres plus what tracking may lose on either side.
        separation = float(self.config.get("separation", self.safety_radius + 0.1))
        return Coordinator(tuple(bounds), discs, walls, separation=separation,
                           seed=int(self.config.get("seed", 0)), speed=float(self.config.get("v_max", 1.0)),
                           turn_rate=float(self.config.get("omega_max", 2.0)), timed=timed)

    def _on_poses(self, batch: list[tuple[str, bytes]]) -> None:
        for _key, payload in batch:  # each in turn: progress is judged at every step
            try:
                poses = json.loads(payload)
                self.standing = {name: (float(p["x"]), float(p["y"])) for name, p in poses["robots"].items()}
                headings = {name: float(p.get("theta", 0.0)) for name, p in poses["robots"].items()}
                self.sim_time = float(poses["t"])
                # People as the world sees them (in a building: its cameras): where they walk, robots do not wait.
                people = {key: Person(float(o["x"]), float(o["y"]), float(o.get("radius", PERSON_RADIUS)),
                                      float(o["vx"]), float(o["vy"]))
                          for key, o in poses.get("obstacles", {}).items()}
            except (ValueError, KeyError, TypeError, AttributeError):
                continue  # the world reports malformed messages itself
            if self.coordinator is not None:
                # Not those of t = 0: whether it heard the first poses depends on when it listened (see
                # _caught_up), and its first answers must not.
                self.coordinator.observe(self.sim_time, self.standing, people if self.sim_time > 0 else None,
                                         headings)
        self._observed.set()

    def _on_commands(self, batch: list[tuple[str, bytes]]) -> None:
        for key, payload in batch:
            try:
                step = json.loads(payload).get("step")
            except (ValueError, AttributeError):
                continue  # the world reports malformed commands itself
            if isinstance(step, int):
                self.order.answer(key.rsplit("/", 1)[-1], step)

    async def _caught_up(self, t: float, timeout: float = 5.0) -> None:
        """Until the world's poses of simulated time ``t`` are in (a robot asks from its perception of
        then; the world cannot go further while it waits for the answer)."""
        deadline = asyncio.get_running_loop().time() + timeout
        # At t = 0 nothing has moved yet (the world may have published its first poses before the Supervisor
        # listened): every robot is where it says.
        while t > 0 and (self.sim_time is None or self.sim_time < t - 1e-9):
            self._observed.clear()
            left = deadline - asyncio.get_running_loop().time()
            if left <= 0:
                self.log.warning("answering a request of t=%.2f with poses of t=%s", t, self.sim_time)
                return
            try:
                await asyncio.wait_for(self._observed.wait(), left)
            except TimeoutError:
                pass

    def _members(self) -> set[str]:
        return {p.agent for p in self.distribution.assignment if p.agent != self.name} if self.distribution else set()

    async def release(self, content: MoveRequest, message: Message) -> MoveRelease:
        """Joint coordination: the moves of the fleet's plan this robot may drive now."""
        robot, c = message.sender, self.coordinator
        if c is None:
            raise Refuse("this run's coordination is fifo: send path-request")
        if robot not in self._members():
            raise Refuse(f"{robot} plays no role in the organisation: the Supervisor coordinates its members")
        await self._caught_up(content.t)
        for obstacle_id, x, y, radius in content.obstacles:
            c.learn(obstacle_id, x, y, radius)
        known = c.tasks.get(robot)
        if known is None or known.goal != content.goal:
            c.add(Task(robot, content.x, content.y, content.goal, content.radius))
        if content.rejoin:
            c.rejoin(robot, f"{robot} left the plan at ({content.x:.2f}, {content.y:.2f})")
        if not c.planned and content.t <= 0.0:
            # Its poses of t = 0 may have come before it listened (_caught_up), and people are seen walking only
            # in the world's poses: the first plan is made from those of the next step on, round the people.
            return MoveRelease(status="wait", plan=0, reason="the first plan waits for the world's first step")
        if not c.planned and not self._first_plan(robot):
            # Everyone's first plan is solved at once: the robots hold the clock and ask again at once.
            missing = sorted(self._members() - self._asked)
            return MoveRelease(status="wait", plan=0, again=True, waiting_for=missing,
                               reason=f"the first plan waits for {len(missing)} member(s) to ask")
        before = len(c.solves)
        answer = c.release(robot)
        if len(c.solves) > before:
            self._solved()
        self.report.coordination.releases += 1
        self.report.coordination.held_out_of_walks += answer.held
        return MoveRelease(status=answer.status, plan=answer.plan, first=answer.first, points=list(answer.points),
                           waiting_for=list(answer.waiting_for), reason=answer.reason,
                           limit=answer.limit, stop=answer.stop, trajectory=list(answer.trajectory))

    def _first_plan(self, robot: str) -> bool:
        """The first plan waits for every member (at most ``plan_wait`` wall seconds after the first asked):
        it is solved for all at once. True once it is."""
        self._asked.add(robot)
        now = asyncio.get_running_loop().time()
        if self._first_ask is None:
            self._first_ask = now
        if not self._members() <= self._asked:
            if now - self._first_ask < self.plan_wait:
                return False
            self.log.warning("planning without %s: no request within %.0f s",
                             sorted(self._members() - self._asked), self.plan_wait)
        self.coordinator.plan()
        self._solved()
        return True

    def _solved(self) -> None:
        last = self.coordinator.solves[-1]
        self.report.coordination.solves.append(Solve(**vars(last)))
        log = self.log.info if last.solved else self.log.warning
        log("joint plan %d at t=%.2f: %d robots, %s in %.3f s (%d steps, %d vertices)%s", last.plan, last.t,
            last.robots, "solved" if last.solved else "NOT solved", last.time_s, last.makespan, last.vertices,
            (f": {last.reason}" if last.reason else "") + (f" (re-solved: {last.why})" if last.why else ""))

    async def takedown(self) -> None:
        self._poses.undeclare()
        if self._commands is not None:
            self._commands.undeclare()
        if self.processes is not None:
            await asyncio.to_thread(self.processes.stop)

    async def answer_report(self, content: ReportQuery, message: Message) -> InstitutionReport:
        self.refresh_coordination()
        return self.report

    def refresh_coordination(self) -> None:
        """Who waits for whom now, in the report. The thesis' scheme: every robot whose last path was refused
        because robots stand (or will stand, at their goals) on it, since its first such refusal."""
        if self.coordinator is not None:
            self.report.coordination.waiting = [Wait(**w) for w in self.coordinator.waits()]
            self.report.coordination.deadlock = self.coordinator.cycle()
        else:
            self.report.coordination.waiting = [Wait(robot=r, waiting_for=names, since=since)
                                                for r, (names, since) in sorted(self.refused.items())]

    async def authorise(self, content: PathRequest, message: Message) -> PathGrant:
        """FIFO supervision of one path: the largest safe speed against every authorised path."""
        robot, t = message.sender, content.t
        if self.distribution is None or robot not in {p.agent for p in self.distribution.assignment}:
            raise Refuse(f"{robot} plays no role in the organisation: the Supervisor authorises its members' paths")
        others = [(name, _shifted(tr, -t)) for name, tr in self.paths.items() if name != robot]
        points = np.array(content.points)
        # Where robots will stand for good (authorised ones at their goals), and where robots with no
        # authorised path stand now (waiting at their start): no timing gets through; plan around.
        standing = [(name, _still(np.array(xy))) for name, xy in self.standing.items()
                    if name != robot and name not in self.paths]
        blockers = [(*others[k], False) for k in parked_on(points, [tr for _, tr in others], self.safety_radius)]
        # A robot that stands waiting (through others, maybe) for this one is not in its way: a cycle of
        # robots each standing in the next one's way waits for ever unless one goes first; this one does.
        blockers += [(*standing[k], True)
                     for k in parked_on(points, [tr for _, tr in standing], self.contact_radius)
                     if not self._waits_for(standing[k][0], robot)]
        if blockers:
            blocked = [ConflictZone(robot=name, x=float(tr.x[-1]), y=float(tr.y[-1]), standing=now)
                       for name, tr, now in blockers]
            grant = Grant(0, "refused", 0.0, 0.0, _still(points[0]))
        else:
            blocked = []
            grant = await asyncio.to_thread(authorise, points, content.v_max, [tr for _, tr in others],
                                            self.safety_radius)
        zones = [ConflictZone(robot=others[c.i][0], x=c.where[0], y=c.where[1]) for c in grant.conflicts]
        if grant.status == "refused":
            # It waits where it is, for now (not for good): from world/poses, as a robot standing there.
            self.paths.pop(robot, None)
            self.waiting[robot] = {b.robot for b in blocked if b.standing}
            names = sorted({b.robot for b in blocked})
            before = self.refused.get(robot)
            self.refused[robot] = (names, before[1] if before and before[0] == names else t)
        else:
            self.paths[robot] = _shifted(grant.trajectory, t)
            self.waiting.pop(robot, None)
            self.refused.pop(robot, None)
        self.report.authorisations.append(Authorisation(
            agent=robot, t=t, replan=content.replan, status=grant.status, speed=grant.speed, v_max=content.v_max,
            delay=grant.delay, conflicts=zones, blocked_by=blocked))
        if zones:
            self._publish_conflicts()
        self.log.info("%s path at t=%.2f: %s at %.3f m/s (delay %.2f s, %d conflicts at full speed)",
                      robot, t, grant.status, grant.speed, grant.delay, len(zones))
        # Not streamed to the report's subscribers each time: with many robots the report grows to
        # hundreds of kB and path requests come several a second (it is in every later report).
        return PathGrant(status=grant.status, speed=grant.speed, delay=grant.delay, conflicts=zones,
                         blocked_by=blocked)

    def _waits_for(self, robot: str, other: str) -> bool:
        """Whether ``robot`` was refused last because of robots standing in its way, ``other`` among them
        or one that waits for ``other`` in turn (the wait-for graph of refusals)."""
        seen, todo = set(), [robot]
        while todo:
            name = todo.pop()
            if name in seen:
                continue
            seen.add(name)
            waits = self.waiting.get(name, set())
            if other in waits:
                return True
            todo.extend(waits)
        return False

    def _publish_conflicts(self, recent: int = 50) -> None:
        """The conflict zones of the last ``recent`` authorisations (the key replaces the set each time)."""
        zones = [Conflict(robots=sorted({a.agent, z.robot}), x=z.x, y=z.y, radius=self.safety_radius)
                 for a in self.report.authorisations[-recent:] for z in a.conflicts]
        self.bus.put(wkeys.conflicts(self.run_id), Conflicts(conflicts=zones).model_dump_json().encode())

    async def join(self, contexts: CurrentContexts) -> None:
        """Ask for every transition that only waited for nested scenes to be final, at the simulated time
        the last of them became final (not when this hears of it: a lock-step run reports the same)."""
        done = [c.sim_time for c in self.report.transitions if c.sim_time is not None]
        for scene, transition in joins_due(self.spec.contextual, contexts.current):
            try:
                await request(self, "context-manager", TransitionRequest(
                    scene=scene, transition=transition, request_id=f"{self.name}-join-{scene}-{transition}",
                    sim_time=max(done) if done else self.sim_time), timeout=self.timeout)
            except ProtocolError as exc:  # a robot's transition may have raced it: the next update retries
                self.log.info("join %s/%s not applied: %s", scene, transition, exc)

    async def departed(self, agent: str) -> None:
        roles = sorted({p.role for p in self.distribution.assignment if p.agent == agent}) if self.distribution else []
        if not roles or self.report.finished or any(d.agent == agent for d in self.report.departures):
            return
        self.log.warning("%s (playing %s) left the run", agent, roles)
        self.report.departures.append(Departure(agent=agent, roles=roles))
        for o in sorted(o for o in self.in_force if o.agent == agent):
            self.report.violations.append(Violation(agent=agent, norm=o.norm, mission=o.mission,
                                                    reason=f"{agent} left the run (its presence vanished)"))
        self.paths.pop(agent, None)
        self.waiting.pop(agent, None)
        self.refused.pop(agent, None)
        if self.coordinator is not None:
            self.coordinator.leave(agent)
        await self.topic.notify(self.report)

    def start_managers(self) -> None:
        log_dir = self.config.get("log_dir")
        self.processes = ProcessGroup(log_dir=Path(log_dir) if log_dir else None, new_groups=False)
        options = ZenohOptions(connect=tuple(self.config.get("connect", ())))
        for name, cls in MANAGERS.items():
            self.processes.spawn_agent(name, cls, self.run_id, options)

    async def advance(self, phase: str) -> None:
        self.report.phase = phase
        self.log.info("phase: %s", phase)
        await self.topic.notify(self.report)

    async def enforce(self, contexts: CurrentContexts) -> None:
        """Tell every agent concerned what the norms in force now require of it."""
        players: dict[str, list[str]] = {}
        for played in self.distribution.assignment if self.distribution else []:
            players.setdefault(played.role, []).append(played.agent)
        now = obligations(self.spec.normative.norms, players, set(contexts.active))
        new, withdrawn = changes(self.in_force, now)
        self.in_force = now
        orders = [(o, True) for o in new] + [(o, False) for o in withdrawn]
        await asyncio.gather(*(self._order(o, active) for o, active in orders))
        if orders:
            self._report_changed = True  # streamed by _Stream, at most twice a second

    async def _order(self, obligation: Obligation, active: bool) -> None:
        order = ObligationOrder(norm=obligation.norm, type=obligation.type, role=obligation.role,
                                mission=obligation.mission, active=active)
        self.report.obligations_sent.append(SentObligation(agent=obligation.agent, order=order))
        if obligation.agent == self.name:
            return  # the Supervisor's own missions are what it is doing
        try:
            await request(self, obligation.agent, order, timeout=float(self.config.get("obligation_timeout", 10)))
        except ProtocolError as exc:
            self.report.violations.append(Violation(agent=obligation.agent, norm=obligation.norm,
                                                    mission=obligation.mission, reason=str(exc)))


def _still(xy: np.ndarray) -> Trajectory:
    """A robot standing at ``xy`` (from t = 0 on, in the request's frame)."""
    return Trajectory(np.array([0.0]), np.array([xy[0]]), np.array([xy[1]]), np.zeros(1), np.zeros(1), np.zeros(1))


def _shifted(tr: Trajectory, by: float) -> Trajectory:
    return Trajectory(tr.t + by, tr.x, tr.y, tr.theta, tr.v, tr.omega)


#: Lock-step FIFO: how often [wall s] a request waiting for its turn looks again, and how long at most
#: it waits for robots that neither ask nor answer the step (a robot stopped, a machine overloaded).
ORDER_POLL = 0.005
ORDER_PATIENCE = 5.0


class _InStepOrder(RequestResponder):
    """Path requests (FIFO) and move requests (joint coordination). In lock-step, those of a step in the
    order of the robots' names, once every other robot asks too or has answered the step
    (:class:`institution.step_order.StepOrder`): the same answers on every run, whoever asked first
    (a FIFO authorisation depends on those before it; a joint plan's re-solve on who was released
    what before it). Otherwise, as they come."""

    def __init__(self, supervisor: Supervisor, template: Template):
        super().__init__(template)
        self.sup = supervisor
        self._since: float | None = None  # wall time the head began to wait

    async def handle_request(self, request: Message) -> PathGrant | MoveRelease:
        if isinstance(request.content, MoveRequest):
            return await self.sup.release(request.content, request)
        return await self.sup.authorise(request.content, request)

    async def run(self) -> None:
        order, loop = self.sup.order, asyncio.get_running_loop()
        message = await self.receive(timeout=None if order.head() is None else ORDER_POLL)
        if message is not None:
            step = getattr(message.content, "step", None)
            # Before the first joint plan every answer is "ask again" until all have asked, whatever the
            # order; in order, a robot asking again would keep its place ahead of the others.
            gathering = isinstance(message.content, MoveRequest) and not (self.sup.coordinator and
                                                                          self.sup.coordinator.planned)
            if not self.sup.lockstep or step is None or message.sender is None or gathering:
                await self.answer(message)
                return
            order.add(step, message.sender, message)
        while (head := order.head()) is not None:
            gone = {d.agent for d in self.sup.report.departures}
            robots = self.sup.robots or set(self.sup.standing) | set(order.answered)
            others = (self.sup._members() & robots) - gone - {head[1]}
            if not order.ready(others):
                self._since = self._since or loop.time()
                if loop.time() - self._since < ORDER_PATIENCE:
                    return
                self.sup.log.warning("serving %s's request of step %d without %s, silent for %.0f s",
                                     head[1], head[0], order.blocking(others), ORDER_PATIENCE)
            self._since = None
            order.pop()
            await self.sup._caught_up(head[2].content.t)  # the poses the robot saw: who stands where
            await self.answer(head[2])


class _Institute(OneShotBehaviour):
    """The Supervisor's life: managers up, parts sent, SS instantiated, then norms on every change."""

    def __init__(self, supervisor: Supervisor):
        super().__init__()
        self.sup = supervisor

    async def run(self) -> None:
        sup, timeout = self.sup, self.sup.timeout
        if sup.config.get("spawn_managers", True):
            sup.start_managers()
        await sup.presence.wait_for(*MANAGERS, timeout=timeout)
        await sup.advance("loading")
        spec = sup.spec
        await asyncio.gather(
            request(sup, "role-manager",
                    LoadStructural(spec=spec.structural, compatibility=sup.config.get("compatibility")),
                    timeout=timeout),
            request(sup, "context-manager", LoadContextual(spec=spec.contextual), timeout=timeout),
            request(sup, "goal-manager", LoadFunctional(spec=spec.functional), timeout=timeout),
        )
        sup.add_behaviour(_FollowGoals(sup))
        sup.add_behaviour(_Departures(sup))
        await sup.advance("instantiating")
        async with subscribe(sup, "role-manager", timeout=timeout) as distributions:
            while sup.distribution is None or not sup.distribution.complete:
                sup.distribution = (await distributions.next()).content
            sup.report.distribution = sup.distribution
            async with subscribe(sup, "context-manager", timeout=timeout) as updates:
                await sup.advance("enforcing")
                while True:
                    contexts: CurrentContexts = (await updates.next()).content
                    if (later := distributions.latest()) is not None:
                        sup.distribution = sup.report.distribution = later.content
                    sup.report.transitions += contexts.changes
                    await sup.enforce(contexts)
                    if not contexts.finished:
                        await sup.join(contexts)
                    if contexts.finished:
                        sup.report.transitions = contexts.log or sup.report.transitions
                        sup.report.finished = True
                        await sup.advance("finished")
                        return


class _FollowGoals(OneShotBehaviour):
    """Keeps the GoalManager's progress of every scheme in the report."""

    def __init__(self, supervisor: Supervisor):
        super().__init__()
        self.sup = supervisor

    async def run(self) -> None:
        async with subscribe(self.sup, "goal-manager", timeout=self.sup.timeout) as progress:
            async for update in progress:
                self.sup.report.goals[update.content.scheme] = update.content


class _Stream(TickerBehaviour):
    """Sends the report to its subscribers when it changed since the last tick."""

    def __init__(self, supervisor: Supervisor, period: float):
        super().__init__(period)
        self.sup = supervisor

    async def run(self) -> None:
        before = self.sup.report.coordination.waiting
        self.sup.refresh_coordination()
        self.sup._report_changed |= before != self.sup.report.coordination.waiting
        if self.sup._report_changed:
            self.sup._report_changed = False
            await self.sup.topic.notify(self.sup.report)


class _Departures(OneShotBehaviour):
    """Watches the presence of the role players: one that vanishes is a departure."""

    def __init__(self, supervisor: Supervisor):
        super().__init__()
        self.sup = supervisor

    async def run(self) -> None:
        async with self.sup.presence.watch(history=False) as events:
            async for event in events:
                if not event.alive:
                    await self.sup.departed(event.agent)
