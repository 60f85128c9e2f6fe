"""The institution's vocabulary: the content of every message between managers, supervisor and members."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, Field, field_validator

from agents import Ontology
from institution.spec.model import ContextualSpec, FunctionalSpec, StructuralSpec

institution = Ontology("robotopia.institution")

#: Directory service type of an agent that offers to play roles.
MEMBER_SERVICE = "org-member"


@institution.content("load-structural")
class LoadStructural(BaseModel):
    spec: StructuralSpec
    compatibility: Literal["group", "global"] | None = None


@institution.content("load-contextual")
class LoadContextual(BaseModel):
    spec: ContextualSpec


@institution.content("load-functional")
class LoadFunctional(BaseModel):
    spec: FunctionalSpec


@institution.content("loaded")
class Loaded(BaseModel):
    part: str
    summary: str = ""


# -- contexts --------------------------------------------------------------------------------


@institution.content("transition")
class TransitionRequest(BaseModel):
    scene: str
    transition: str
    request_id: str | None = None  # the same id is applied once, however often it is sent
    sim_time: float | None = None  # the requester's simulated time, when there is a simulation


class ContextChange(BaseModel):
    time: float  # seconds since the ContextManager loaded the SC (its own clock)
    scene: str
    source: str | None
    target: str | None
    transition: str | None
    sim_time: float | None = None  # the simulated time the transition was asked at, if given


@institution.content("transition-done")
class TransitionDone(BaseModel):
    applied: bool
    duplicate: bool = False
    changes: list[ContextChange] = Field(default_factory=list)


@institution.content("contexts-query")
class ContextsQuery(BaseModel):
    pass


@institution.content("contexts")
class CurrentContexts(BaseModel):
    """The state of every running scene; sent on each change to subscribers, and on query."""

    current: dict[str, str]
    active: list[str]
    finished: bool
    changes: list[ContextChange] = Field(default_factory=list)  # what just changed (empty on query)
    log: list[ContextChange] = Field(default_factory=list)  # the whole log once finished


# -- roles ---------------------------------------------------------------------------------------


class RolePlayed(BaseModel):
    agent: str
    role: str
    group: str


@institution.content("roles-query")
class RolesQuery(BaseModel):
    agent: str


@institution.content("roles")
class RolesAnswer(BaseModel):
    agent: str
    roles: list[RolePlayed]


@institution.content("distribution-query")
class DistributionQuery(BaseModel):
    pass


@institution.content("distribution")
class Distribution(BaseModel):
    complete: bool  # every required role is played
    agents_used: int = 0
    assignment: list[RolePlayed] = Field(default_factory=list)
    candidates: list[str] = Field(default_factory=list)
    explanation: str | None = None  # why it is incomplete


@institution.content("authority-query")
class AuthorityQuery(BaseModel):
    sender: str
    receiver: str


@institution.content("authority")
class AuthorityAnswer(BaseModel):
    sender: str
    receiver: str
    allowed: bool
    reason: str


# -- goals and norms -----------------------------------------------------------------------------


@institution.content("goal-report")
class GoalReport(BaseModel):
    scheme: str
    goal: str
    state: Literal["achieved", "failed", "active"]


@institution.content("goal-progress")
class GoalProgress(BaseModel):
    scheme: str
    states: dict[str, str]
    finished: bool


@institution.content("obligation")
class ObligationOrder(BaseModel):
    """From the Supervisor: the agent playing ``role`` must (or may) execute ``mission`` now."""

    norm: str
    type: Literal["obligation", "permission"]
    role: str
    mission: str
    active: bool = True  # False: the norm no longer holds, the mission is withdrawn


@institution.content("report-query")
class ReportQuery(BaseModel):
    pass


class Violation(BaseModel):
    agent: str
    norm: str
    mission: str
    reason: str


class SentObligation(BaseModel):
    agent: str
    order: ObligationOrder


# -- supervised paths (thesis §7.1: t3 "send the trajectory", t4 "authorisation with a speed") ------------


@institution.content("path-request")
class PathRequest(BaseModel):
    """A robot asks the Supervisor to authorise the path it planned (a polyline from where it is).

    ``t`` is the simulated time of the robot's perception when it asks: the Supervisor's answer is
    relative to it (the robot starts at ``t + delay``). ``replan`` is true from the second request on.
    ``step`` is the world's step of that perception in a lock-step run: the Supervisor then serves the
    requests of a step in the order of the robots' names, whatever order they arrive in.
    """

    points: list[tuple[float, float]] = Field(min_length=2)
    v_max: float = Field(gt=0)
    t: float = Field(ge=0)
    replan: bool = False
    step: int | None = Field(default=None, ge=0)


class ConflictZone(BaseModel):
    """Where this robot's path at full speed met an already authorised one (the thesis' yellow zones);
    in ``blocked_by``: where a robot stands, for good (at its goal) or for now (``standing``: no
    authorised path yet, e.g. waiting at its start)."""

    robot: str
    x: float
    y: float
    standing: bool = False


@institution.content("path-grant")
class PathGrant(BaseModel):
    """The Supervisor's authorisation: follow the path at ``speed`` from ``t + delay`` (or ``refused``)."""

    status: Literal["granted", "slowed", "delayed", "refused"]
    speed: float
    delay: float = 0.0
    conflicts: list[ConflictZone] = Field(default_factory=list)
    # refused because authorised robots will stand there for good: plan around these places
    blocked_by: list[ConflictZone] = Field(default_factory=list)


@institution.content("move-request")
class MoveRequest(BaseModel):
    """Joint coordination (``coordination: mapf``): a robot asks which moves of the fleet's plan it may
    drive now. ``t`` is the simulated time of its perception (the Supervisor answers from the world's
    poses of that time); ``x``, ``y`` where it is; ``goal`` where it goes (None: it stays);
    ``obstacles`` what it met that the map did not show (``[id, x, y, radius]``); ``rejoin`` true
    when it left the plan (it avoided something) and needs a plan from where it is. ``step``: the
    lock-step step of its perception; the requests of a step are served in the order of the robots'
    names, as path requests are (:class:`institution.step_order.StepOrder`)."""

    t: float = Field(ge=0)
    x: float
    y: float
    goal: tuple[float, float] | None = None
    radius: float = Field(default=0.2, gt=0)
    obstacles: list[tuple[str, float, float, float]] = Field(default_factory=list)
    rejoin: bool = False
    step: int | None = None


@institution.content("move-release")
class MoveRelease(BaseModel):
    """The Supervisor's answer: drive to ``points`` in order (moves ``first``, ``first + 1`` ... of plan
    ``plan``; no further than ``limit`` when given), or ``wait`` (for ``waiting_for``, ``reason`` says
    why; ``points`` and ``limit``, when given, are where it may stand meanwhile), or ``done`` (at the goal,
    nothing more to do until the plan changes)."""

    status: Literal["go", "wait", "done"]
    plan: int = Field(ge=0)
    first: int = Field(default=0, ge=0)
    points: list[tuple[float, float]] = Field(default_factory=list)
    waiting_for: list[str] = Field(default_factory=list)
    reason: str = ""
    again: bool = False  # ask again at once, holding the clock (the first plan waits for every member)
    #: A point on the way to the last of ``points`` not to go beyond yet: it follows a robot still on its
    #: move (ask again, every poll, for more). None: the whole way.
    limit: tuple[float, float] | None = None
    #: With ``wait``: what it was released and has not driven is taken back (the plan is about to be
    #: solved again from where everyone stands): stand where it is.
    stop: bool = False
    #: With ``go``, in a timed plan (:mod:`coordination.timed`): the reference to track in simulated time
    #: instead of driving ``points``, as ``(t, x, y, theta, v, omega)`` knots (SI units) between which it
    #: is linear (:meth:`control.tracking.Trajectory.knots`); empty: drive ``points``.
    trajectory: list[tuple[float, float, float, float, float, float]] = Field(default_factory=list)

    @field_validator("trajectory")
    @classmethod
    def _a_reference(cls, knots: list[tuple[float, ...]]) -> list[tuple[float, ...]]:
        if not all(map(math.isfinite, (v for knot in knots for v in knot))):
            raise ValueError("every (t, x, y, theta, v, omega) must be finite")
        if any(b[0] <= a[0] for a, b in zip(knots, knots[1:])):
            raise ValueError("the knots' times must increase strictly")
        return knots


class Wait(BaseModel):
    """A robot held back when the report was made: by whom, since when (simulated time)."""

    robot: str
    waiting_for: list[str]
    since: float


class Solve(BaseModel):
    """One solve of the joint problem."""

    plan: int
    t: float
    robots: int
    solved: bool
    time_s: float
    makespan: int  # plan steps
    vertices: int
    reason: str = ""
    planner: str = ""  # whose plan was kept: "lacam", "prioritised" or "straight"
    estimate_s: float = 0.0  # its expected makespan [simulated s] (coordination.dependencies.makespan_estimate)
    why: str = ""  # what made a re-solve due (empty: the first plan)
    due: float = 0.0  # since when it was due [simulated s]: no releases from then until ``t``


class CoordinationReport(BaseModel):
    """Joint coordination in the institution's report: every solve, who waits (``waiting``) and, if
    they wait for each other round a cycle, that cycle (``deadlock``)."""

    kind: Literal["fifo", "mapf"] = "fifo"
    solves: list[Solve] = Field(default_factory=list)
    releases: int = 0
    held_out_of_walks: int = 0  # answers that held a robot back out of people's walks until it could cross
    waiting: list[Wait] = Field(default_factory=list)
    deadlock: list[str] = Field(default_factory=list)


class Authorisation(BaseModel):
    """One answered path request, as the Supervisor's report keeps it."""

    agent: str
    t: float
    replan: bool
    status: Literal["granted", "slowed", "delayed", "refused"]
    speed: float
    v_max: float
    delay: float
    conflicts: list[ConflictZone] = Field(default_factory=list)
    blocked_by: list[ConflictZone] = Field(default_factory=list)


class Departure(BaseModel):
    """An agent that played roles and left the run (its presence token vanished)."""

    agent: str
    roles: list[str]


@institution.content("report")
class InstitutionReport(BaseModel):
    spec: str
    phase: Literal["starting", "loading", "instantiating", "enforcing", "finished"] = "starting"
    distribution: Distribution | None = None
    obligations_sent: list[SentObligation] = Field(default_factory=list)
    violations: list[Violation] = Field(default_factory=list)
    transitions: list[ContextChange] = Field(default_factory=list)
    goals: dict[str, GoalProgress] = Field(default_factory=dict)  # scheme -> latest progress
    authorisations: list[Authorisation] = Field(default_factory=list)  # every path request answered, in order
    departures: list[Departure] = Field(default_factory=list)  # role players that left during the run
    coordination: CoordinationReport = Field(default_factory=CoordinationReport)
    finished: bool = False


