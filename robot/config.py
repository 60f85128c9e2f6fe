"""A robot agent's config from a scenario: what :func:`scenarios.run.run_scenario` hands each robot."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from robot.formation import formation_config
from scenarios import Entry
from scenarios.model import ScenarioFile


def robot_map(s: ScenarioFile) -> dict[str, Any]:
    """What a robot's planner knows beforehand: the map's bounds, its static discs and every wall
    (polygon edges and borders included). Moving obstacles are not on it (they are avoided, not planned for)."""
    b = s.bounds
    return {"bounds": [b.x_min, b.y_min, b.x_max, b.y_max],
            "discs": [{"id": d.id, "x": d.x, "y": d.y, "radius": d.radius} for d in s.obstacles],
            "walls": [w.model_dump() for w in s.all_walls()]}


def planner_resolution(s: ScenarioFile, cells: float = 30_000) -> float:
    """The planning grid's cell [m]: 0.1 m, coarser on large maps so that a plan keeps to about
    ``cells`` cells (the 40 x 30 m warehouse: 0.2 m, 0.12 s a plan instead of 0.7 s, same lengths)."""
    b = s.bounds
    return round(max(0.1, math.sqrt((b.x_max - b.x_min) * (b.y_max - b.y_min) / cells)), 2)


def robot_configs(entry: Entry, spec_text: str, run_id: str, *, spec_path: str | Path | None = None,
                  lockstep: bool = True) -> dict[str, dict[str, Any]]:
    """The config of each robot agent (see :mod:`robot.agent`): limits, goal, map, the spec it
    reads its transitions from (``spec_path``, default the scenario's organisation file), the role it
    offers (the scenario's ``role``, else ``rRobot-<i>`` when the spec has it), its formation
    (:func:`robot.formation.formation_config`: group, members, rank, leader, shape, side)."""
    s = entry.scenario
    spec = str(spec_path or s.organisation_path(entry.path))
    world_map = robot_map(s)
    configs = {}
    for i, r in enumerate(s.robots, start=1):
        role = r.role or f"rRobot-{i}"
        config: dict[str, Any] = {
            "start": r.start.model_dump(),
            "goal": None if r.goal is None else r.goal.model_dump(),
            "radius": r.radius,
            "v_max": r.v_max or s.v_max or 1.0,
            "omega_max": r.omega_max or s.omega_max or 2.0,
            "goal_tolerance": s.expected.goal_tolerance,
            "wants": [role] if f'id="{role}"' in spec_text else [],
            "spec": spec,
            "map": world_map,
            "lockstep": lockstep,
            "planner_resolution": planner_resolution(s),
        }
        config["formation"] = formation_config(s, r.name)  # None outside a formation
        configs[r.name] = config
    return configs
