"""A robot agent's config: :class:`RobotConfig` (what :class:`robot.agent.RobotAgent` reads); the runner makes
one per robot of a scenario (:func:`scenarios.robots.robot_configs`).

The map (:class:`RobotMap`) travels inline (``map``, tests and in-process robots) or as a file
(``map_file``, what the runner does: a warehouse's every wall on each robot's command line would
pass Linux's 128 KiB limit on one argument, ``MAX_ARG_STRLEN``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from control.conflicts import SAFETY_RADIUS
from robot.formation import FormationConfig
from world.models import GoalPose, Name, Pose, Wall

__all__ = ["ConfigError", "MapDisc", "RobotConfig", "RobotMap"]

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
    coordination: Literal["fifo", "mapf"] = Field(default="fifo", description="how the Supervisor coordinates: "
                                                  "fifo (path-request, the thesis') or mapf (move-request)")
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
