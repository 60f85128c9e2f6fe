"""What the runner hands each robot of a scenario: its :class:`~robot.config.RobotConfig`, the map its planner
knows (:class:`~robot.config.RobotMap`) and its formation (:class:`~robot.formation.FormationConfig`).

The robot's models live with the robot; reading them off a scenario file is the scenario's business, so that
the robot agent knows nothing of scenario files.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robot.config import MapDisc, RobotConfig, RobotMap
from robot.formation import FormationConfig
from scenarios.model import ScenarioFile

if TYPE_CHECKING:
    from institution.spec.model import OrganisationSpec
    from scenarios.catalogue import Entry

__all__ = ["formation_config", "formation_of", "planner_resolution", "robot_configs", "robot_map"]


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
    (:func:`formation_of`).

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
            lockstep=lockstep, planner_resolution=resolution, coordination=s.coordination,
            # The clock is held for the organisation's answers (the first joint plan included), however long a
            # loaded machine takes: a lock-step run is the same on every run, under either scheme.
            hold=30.0,
            formation=formation_of(s, r.name))  # None outside a formation
    return configs


def formation_of(scenario: ScenarioFile, robot: str) -> FormationConfig | None:
    """The formation of ``robot`` in ``scenario`` (None outside a formation)."""
    me = next((r for r in scenario.robots if r.name == robot), None)
    if me is None or me.group is None:
        return None
    group = [r for r in scenario.robots if r.group == me.group]
    leader = next((r.name for r in group if r.leader), None)
    shape = scenario.formations.get(me.group)
    if leader is None or shape is None:
        return None
    return FormationConfig(group=me.group, members=[r.name for r in group], rank=me.rank or 0, leader=leader,
                           shape=shape.shape, side=shape.side)


def formation_config(scenario: ScenarioFile, robot: str) -> dict[str, Any] | None:
    """:func:`formation_of` as the :class:`~robot.formation.FormationMember` arguments it sets (None outside a
    formation):
    ``{"group", "members", "rank", "leader", "shape", "side"}`` (``members``: the whole group, file order)."""
    config = formation_of(scenario, robot)
    return None if config is None else config.model_dump(exclude_unset=True)
