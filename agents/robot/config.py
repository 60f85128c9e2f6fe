"""A robot agent's config from a scenario: what :func:`agents.scenario_run.run_scenario` hands each robot."""

from __future__ import annotations

from typing import Any

from scenarios import Entry


def _transition_scenes(entry: Entry) -> dict[str, str]:
    """Transition id -> the id of the scene it belongs to (scenes nest inside contexts)."""
    found: dict[str, str] = {}

    def walk(scene: Any) -> None:
        for t in scene.transitions:
            found.setdefault(t.id, scene.id)
        for context in scene.contexts:
            for inner in context.scenes:
                walk(inner)

    for scene in entry.spec.contextual.scenes if entry.spec.contextual else []:
        walk(scene)
    return found


def robot_configs(entry: Entry, spec_text: str, run_id: str) -> dict[str, dict[str, Any]]:
    """The config of each robot agent: its pose limits, goal, role wish and arrival transitions."""
    s = entry.scenario
    scenes = _transition_scenes(entry)
    configs = {}
    for i, r in enumerate(s.robots, start=1):
        role = f"rRobot-{i}"
        arrival = [{"scene": scenes[t], "transition": t} for t in s.expected.transitions.get(r.name, []) if t in scenes]
        configs[r.name] = {
            "start": r.start.model_dump(),
            "goal": None if r.goal is None else r.goal.model_dump(),
            "radius": r.radius,
            "v_max": r.v_max or s.v_max or 1.0,
            "omega_max": r.omega_max or s.omega_max or 2.0,
            "goal_tolerance": s.expected.goal_tolerance,
            "wants": [role] if f'id="{role}"' in spec_text else [],
            "arrival": arrival,
        }
    return configs
