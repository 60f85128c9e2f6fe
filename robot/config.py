"""A robot agent's config: :class:`RobotConfig` (what :class:`robot.agent.RobotAgent` reads), and
:func:`robot_configs`, what :func:`scenarios.run.run_scenario` hands each robot of a scenario.

The map (:class:`RobotMap`) travels inline (``map``, tests and in-process robots) or as a file
(``map_file``, what the runner does: a warehouse's every wall on each robot's command line would
pass Linux's 128 KiB limit on one argument, ``MAX_ARG_STRLEN``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from control.conflicts import SAFETY_RADIUS
from robot.formation import FormationConfig, formation_of
from scenarios.model import GoalPose, Pose
from world.models import Name, Wall

if TYPE_CHECKING:
    from institution.spec.model import OrganisationSpec
    from scenarios import Entry
    from scenarios.model import ScenarioFile

__all__ = ["ConfigError", "MapDisc", "RobotConfig", "RobotMap", "planner_resolution", "robot_configs",
           "robot_map"]

_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)
Positive = Annotated[float, Field(gt=0)]


class ConfigError(ValueError):
    """A robot config that does not validate; the message names every field at fault."""


class MapDisc(BaseModel):
    """A static disc obstacle the planner knows [m]."""

    model_config = _STRICT
    id: Name
    x: float
    y: float
    radius: Positive


class RobotMap(BaseModel):
    """What a robot's planner knows beforehand: the map's bounds, its static discs and every wall
    (polygon edges and borders included). Moving obstacles are not on it (avoided, not planned for)."""

    model_config = _STRICT
    bounds: tuple[float, float, float, float] | None = Field(
        default=None, description="x_min, y_min, x_max, y_max [m]; None: unbounded")
    discs: list[MapDisc] = Field(default_factory=list)
    walls: list[Wall] = Field(default_factory=list, description="segments (x0, y0)-(x1, y1) [m]")

    @model_validator(mode="after")
    def _ordered(self) -> RobotMap:
        if self.bounds is not None and not (self.bounds[2] > self.bounds[0] and self.bounds[3] > self.bounds[1]):
            raise ValueError(f"bounds {list(self.bounds)}: x_max must exceed x_min and y_max exceed y_min")
        return self


class RobotConfig(BaseModel):
    """The config of one :class:`~robot.agent.RobotAgent` (``--config`` JSON); see that module's docstring
    for what each part does. Unknown fields are an error: a typo must not fall back to a default."""

    model_config = _STRICT
    # -- the robot
    start: Pose | None = Field(default=None, description="where it starts [m, rad] (the world places it from the "
                                                      "scenario; kept for the record)")
    goal: GoalPose | None = Field(default=None, description="where it must arrive [m]; None: no goal of its own")
    radius: Positive = Field(default=0.2, description="body radius [m]")
    v_max: Positive = Field(default=1.0, description="speed limit [m/s]")
    omega_max: Positive = Field(default=2.0, description="turn rate limit [rad/s]")
    goal_tolerance: Positive = Field(default=0.3, description="arrived within this distance of the goal [m]")
    # -- the organisation
    spec: Path | None = Field(default=None, description="the organisational specification (XML) it reads its "
                                                        "transitions from; None: it asks for none")
    wants: list[str] = Field(default_factory=list, description="roles it offers to play")
    role_manager: Name = "role-manager"
    context_manager: Name = "context-manager"
    supervisor: Name = "supervisor"
    world: Name = "world"
    world_timeout: Positive = Field(default=30.0, description="setup waits this long for the world's presence [s]")
    mode_timeout: Positive = Field(default=15.0, description="wait for the missions a transition brings [wall s]")
    formation: FormationConfig | None = Field(default=None, description="its formation; None: none")
    # -- the clock
    lockstep: bool = Field(default=True, description="hold the world's clock while deliberating")
    hold: Positive = Field(default=1.5, description="hold the clock at most this long per step [wall s]")
    startup_hold: float = Field(default=30.0, ge=0, description="hold it this long at most for the first "
                                                                 "mission [wall s]")
    # -- navigation
    map: RobotMap | None = Field(default=None, description="the map inline (give map or map_file, not both)")
    map_file: Path | None = Field(default=None, description="a JSON file holding the RobotMap (absolute path)")
    planner_resolution: Positive = Field(default=0.1, description="the planning grid's cell [m]")
    clearance: Positive | None = Field(default=None, description="the planner's margin beyond the radius [m]; "
                                                                 "None: the driver's (0.3)")
    safety_radius: Positive = Field(default=SAFETY_RADIUS, description="centre distance kept to other robots on "
                                                                       "an authorised path [m]")
    stuck_after: Positive = Field(default=3.0, description="braked to a standstill this long is blocked [sim s]")
    min_reactive: float = Field(default=1.0, ge=0, description="avoidance lasts at least this long before oAN "
                                                               "[sim s]")
    danger_distance: Positive | None = Field(default=None, description="avoidance starts this near [m]; "
                                                                       "None: control.selection's")
    clear_distance: Positive | None = Field(default=None, description="avoidance ends this far [m]; None: "
                                                                      "control.selection's")
    margin: Positive | None = Field(default=None, description="the limit cycles' margin [m]; None: the driver's")
    xi: Positive | None = Field(default=None, description="the limit cycles' attraction; None: the driver's")
    robot_margin: Positive | None = Field(default=None, description="the limit cycles' margin round robots [m]; "
                                                                    "None: the driver's")

    @model_validator(mode="after")
    def _one_map(self) -> RobotConfig:
        if self.map is not None and self.map_file is not None:
            raise ValueError("map, map_file: give one of them (the map inline or its file), not both")
        return self

    @classmethod
    def parse(cls, config: object, who: str = "robot") -> RobotConfig:
        """``config`` (a dict, JSON text or a RobotConfig) validated; :class:`ConfigError` naming each bad field."""
        try:
            if isinstance(config, (str, bytes)):
                return cls.model_validate_json(config)
            return cls.model_validate(config)
        except ValidationError as exc:
            raise ConfigError(f"{who}: invalid config: {_problems(exc)}") from None

    def load_map(self) -> RobotMap:
        """The map, inline or read from ``map_file`` (an empty one without either); :class:`ConfigError`
        naming ``map_file`` when it cannot be read or is not a map."""
        if self.map_file is None:
            return self.map or RobotMap()
        try:
            return RobotMap.model_validate_json(self.map_file.read_bytes())
        except OSError as exc:
            raise ConfigError(f"map_file: cannot read {self.map_file}: {exc.strerror or exc}") from None
        except ValidationError as exc:
            raise ConfigError(f"map_file: {self.map_file} is not a map: {_problems(exc)}") from None

    def avoidance(self) -> dict[str, float]:
        """The avoidance hysteresis the drivers take, where given (their defaults otherwise)."""
        return {k: v for k in ("danger_distance", "clear_distance") if (v := getattr(self, k)) is not None}


def _problems(exc: ValidationError) -> str:
    """``field.sub: message; ...`` (a check across fields names them in its message)."""
    def one(e: dict) -> str:
        where = ".".join(str(p) for p in e["loc"])
        message = e["msg"].removeprefix("Value error, ")
        return f"{where}: {message}" if where else message
    return "; ".join(one(e) for e in exc.errors())


def robot_map(s: ScenarioFile) -> RobotMap:
    """The scenario's :class:`RobotMap`: its bounds, static discs and every wall (polygon edges and borders)."""
    b = s.bounds
    return RobotMap(bounds=(b.x_min, b.y_min, b.x_max, b.y_max),
                    discs=[MapDisc(id=d.id, x=d.x, y=d.y, radius=d.radius) for d in s.obstacles],
                    walls=s.all_walls())


def planner_resolution(s: ScenarioFile, cells: float = 30_000) -> float:
    """The planning grid's cell [m]: 0.1 m, coarser on large maps so that a plan keeps to about
    ``cells`` cells (the 40 x 30 m warehouse: 0.2 m, 0.12 s a plan instead of 0.7 s, same lengths)."""
    b = s.bounds
    return round(max(0.1, math.sqrt((b.x_max - b.x_min) * (b.y_max - b.y_min) / cells)), 2)


def robot_configs(entry: Entry, organisation: OrganisationSpec | None = None, run_id: str = "", *,
                  spec_path: str | Path | None = None, lockstep: bool = True,
                  map_file: str | Path | None = None) -> dict[str, RobotConfig]:
    """The config of each robot agent (see :mod:`robot.agent`): limits, goal, map, the spec it
    reads its transitions from (``spec_path``, default the scenario's organisation file), the role it
    offers (the scenario's ``role``, else ``rRobot-<i>``, when ``organisation``'s structural
    specification defines it; default the entry's parsed spec), its formation
    (:func:`robot.formation.formation_of`).

    ``map_file``: the robots read the map from there (absolute; the caller writes :func:`robot_map`
    to it); None: the map inline in every config."""
    s = entry.scenario
    organisation = organisation if organisation is not None else entry.spec
    playable = {r.id for r in organisation.structural.roles.values() if not r.abstract}
    spec = Path(spec_path or s.organisation_path(entry.path))
    world_map = robot_map(s) if map_file is None else None
    where = None if map_file is None else Path(map_file).resolve()
    resolution = planner_resolution(s)
    configs = {}
    for i, r in enumerate(s.robots, start=1):
        role = r.role or f"rRobot-{i}"
        configs[r.name] = RobotConfig(
            start=r.start, goal=r.goal, radius=r.radius, v_max=r.v_max or s.v_max or 1.0,
            omega_max=r.omega_max or s.omega_max or 2.0, goal_tolerance=s.expected.goal_tolerance,
            wants=[role] if role in playable else [], spec=spec, map=world_map, map_file=where,
            lockstep=lockstep, planner_resolution=resolution,
            formation=formation_of(s, r.name))  # None outside a formation
    return configs
