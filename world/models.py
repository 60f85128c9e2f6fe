"""The world's messages at the bus boundary (pydantic); ``docs/wire.md`` section *World* shows their schemas.

Also the payload of the one key of :mod:`world.keys` that the world does not use,
:class:`FormationSlots`: a leader robot publishes it, its followers and the runner's
metrics read it, and here both reach it without the runner importing the robot (its
schema is in ``docs/wire.md`` with the formation's messages, :mod:`robotopia.wire_doc`).

Inbound models reject unknown fields and non-finite numbers: a typo or a NaN
must be reported, never half-applied to the simulation.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from agents.keys import NAME_PATTERN

Name = Annotated[str, Field(pattern=NAME_PATTERN)]

_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)


class Pose(BaseModel):
    """A robot's pose [m, rad] (where a scenario starts it)."""

    model_config = _STRICT
    x: float
    y: float
    theta: float = 0.0


class GoalPose(BaseModel):
    """Where a robot must arrive [m, rad]; ``theta`` ``None`` when any heading will do."""

    model_config = _STRICT
    x: float
    y: float
    theta: float | None = None


class ObstacleAdd(BaseModel):
    """``world/obstacles/add``: a disc obstacle, moving at constant velocity ``(vx, vy)``; an existing id is replaced."""  # noqa: E501 - the schema's description, as documented

    model_config = _STRICT
    id: Name
    x: float
    y: float
    radius: float = Field(gt=0)
    vx: float = 0.0
    vy: float = 0.0


class Trigger(BaseModel):
    """Appear once ``robot`` comes ``within`` metres (centre to obstacle centre) of the obstacle."""

    model_config = _STRICT
    robot: Name
    within: float = Field(gt=0)


class Unexpected(ObstacleAdd):
    """An obstacle not on the map: it appears at sim time ``appear_at`` or on ``trigger`` (exactly one).
    The world puts it down itself, on its own clock (:mod:`world.unexpected`)."""

    appear_at: float | None = Field(default=None, ge=0)
    trigger: Trigger | None = None

    @model_validator(mode="after")
    def _one_cause(self) -> Unexpected:
        if (self.appear_at is None) == (self.trigger is None):
            raise ValueError("give exactly one of appear_at (sim seconds) or trigger ({robot, within})")
        return self

    def add(self) -> ObstacleAdd:
        """The ``world/obstacles/add`` message that makes it appear."""
        return ObstacleAdd.model_validate(self.model_dump(include=set(ObstacleAdd.model_fields)))


class Appeared(BaseModel):
    """``world/unexpected``: one of the scenario's unexpected obstacles appeared, at simulated time ``t``,
    because it was due (``appear_at``) or its robot came near (``trigger``). The world also publishes
    its ``world/obstacles/add``, as any program could."""

    model_config = _STRICT
    id: Name
    t: float
    cause: Literal["appear_at", "trigger"]
    x: float
    y: float
    radius: float = Field(gt=0)


class ObstacleRemove(BaseModel):
    """``world/obstacles/remove``: take the obstacle ``id`` out of the world."""

    model_config = _STRICT
    id: Name


class Command(BaseModel):
    """``world/cmd/<robot>``: the speeds a robot wants until its next command; ``step`` for lock-step runs."""

    model_config = _STRICT
    v: float
    omega: float
    step: int | None = Field(default=None, ge=0)
    mode: str | None = None  # the controller the command comes from (world/poses says it with the motion)


class Join(BaseModel):
    """``world/join``: a robot not in the scenario places itself in the world (an existing name is moved)."""

    model_config = _STRICT
    name: Name
    x: float
    y: float
    theta: float = 0.0
    radius: float = Field(default=0.2, gt=0)


class RobotPose(BaseModel):
    x: float
    y: float
    theta: float
    v: float
    omega: float
    mode: str | None = None  # the controller of the command it moved with since the last poses, if it said


class ObstaclePose(BaseModel):
    x: float
    y: float
    vx: float
    vy: float
    radius: float | None = None  # [m]; absent from worlds older than this field


class Poses(BaseModel):
    """``world/poses``: every robot, and where the moving obstacles (people) are, one message per publication."""

    t: float
    robots: dict[str, RobotPose]
    obstacles: dict[str, ObstaclePose] = {}  # the moving ones only (static ones do not change)


class SeenRobot(BaseModel):
    name: str
    x: float
    y: float
    radius: float
    distance: float  # centre of the perceiving robot to the nearest point of this one
    v: float = 0.0  # its forward speed now (0: it stands)


class SeenObstacle(BaseModel):
    id: str
    x: float
    y: float
    radius: float
    vx: float
    vy: float
    known: bool  # on the scenario's map (true) or unexpected, added at run time (false)
    distance: float


class SeenWall(BaseModel):
    id: str
    x: float  # the nearest point of the wall
    y: float
    distance: float


class Perception(BaseModel):
    """``world/perception/<robot>``: what the robot perceives within its sensor range, nearest first."""

    t: float
    step: int
    robot: str
    x: float
    y: float
    theta: float
    range: float
    robots: list[SeenRobot]
    obstacles: list[SeenObstacle]
    walls: list[SeenWall]


class PlannedPath(BaseModel):
    """``world/paths/<robot>``: a robot's planned path, drawn in the recording (an empty list clears it)."""

    model_config = _STRICT
    points: list[tuple[float, float]]


class Mode(BaseModel):
    """``world/mode/<robot>``: what a robot drives with now. ``mode`` carries its *controller*
    (``tracking``, ``avoidance``, ``attraction``, ``formation``, ``planning``, ``stop``, ``waiting``:
    no navigation mission yet, or holding for its start or its slot) or ``arrived``; not its
    navigation mode (``tracking``, ``reactive``, ``follower``, ``replanning``, ``stop``: what its
    missions impose), nor the scenario's mode."""

    model_config = _STRICT
    mode: str
    # When and where it changed: the simulated time and pose of the perception it answered (None: not said).
    t: float | None = None
    x: float | None = None
    y: float | None = None


class Conflict(BaseModel):
    model_config = _STRICT
    robots: list[Name]
    x: float
    y: float
    radius: float = Field(default=0.7, gt=0)


class Conflicts(BaseModel):
    """``world/conflicts``: the conflicts found now (e.g. by the supervisor); replaces the previous set."""

    model_config = _STRICT
    conflicts: list[Conflict]


class Disc(BaseModel):
    """A disc obstacle of a scenario file: static, constant velocity, or looping through ``waypoints``."""

    model_config = _STRICT
    id: Name
    x: float = 0.0
    y: float = 0.0
    radius: float = Field(gt=0)
    vx: float = 0.0
    vy: float = 0.0
    waypoints: list[tuple[float, float]] | None = Field(default=None, min_length=2)
    speed: float = Field(default=0.0, ge=0)
    give_way: float = Field(default=0.0, ge=0)  # > 0: it waits rather than come within this gap of a robot

    @property
    def moving(self) -> bool:
        """At a constant velocity or round its waypoints (a scenario's ``moving`` ones), not standing."""
        return self.vx != 0 or self.vy != 0 or (self.waypoints is not None and self.speed > 0)


class Wall(BaseModel):
    model_config = _STRICT
    id: Name
    x0: float
    y0: float
    x1: float
    y1: float


class FormationSlots(BaseModel):
    """``formation/<group>/slots``: the slots a formation's leader publishes as it moves
    (:mod:`robot.formation`): slot ``k`` at ``slots[k]`` moving at ``slot_velocities[k]`` (``velocity``,
    the leader's, when absent), ``assignment`` robot -> slot index, the leader's ``pose`` and whether
    it has ``arrived``. An assignment naming a slot that does not exist is rejected."""

    t: float
    leader: Name
    group: Name | None = None
    slots: list[tuple[float, float]]
    assignment: dict[str, int] = Field(default_factory=dict)
    velocity: tuple[float, float] = (0.0, 0.0)
    slot_velocities: list[tuple[float, float]] | None = None
    pose: tuple[float, float, float] | None = None
    arrived: bool = False

    @model_validator(mode="after")
    def _indices(self) -> FormationSlots:
        bad = {r: i for r, i in self.assignment.items() if not 0 <= i < len(self.slots)}
        if bad:
            raise ValueError(f"assignment {bad} names slots that do not exist ({len(self.slots)} slots)")
        return self


class Scenario(BaseModel):
    """``--scenario FILE``: the robots, obstacles and walls a world starts with."""

    model_config = _STRICT
    sensor_range: float = Field(default=2.0, gt=0)
    v_max: float | None = Field(default=None, gt=0)
    omega_max: float | None = Field(default=None, gt=0)
    robots: list[Join] = Field(default_factory=list)
    obstacles: list[Disc] = Field(default_factory=list)
    walls: list[Wall] = Field(default_factory=list)
    unexpected: list[Unexpected] = Field(default_factory=list)


#: The models whose JSON schema ``docs/wire.md`` (section World) shows, by heading.
DOCUMENTED: dict[str, type[BaseModel]] = {
    "Command (robotopia/<run>/world/cmd/<robot>)": Command,
    "Join (robotopia/<run>/world/join)": Join,
    "Poses (robotopia/<run>/world/poses)": Poses,
    "Perception (robotopia/<run>/world/perception/<robot>)": Perception,
    "Obstacle add (robotopia/<run>/world/obstacles/add)": ObstacleAdd,
    "Obstacle remove (robotopia/<run>/world/obstacles/remove)": ObstacleRemove,
    "Unexpected obstacle appeared (robotopia/<run>/world/unexpected)": Appeared,
    "Planned path (robotopia/<run>/world/paths/<robot>)": PlannedPath,
    "Mode (robotopia/<run>/world/mode/<robot>)": Mode,
    "Conflicts (robotopia/<run>/world/conflicts)": Conflicts,
    "Scenario file (--scenario FILE)": Scenario,
}
