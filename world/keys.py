"""The world's keys, all under ``robotopia/<run>/world/`` (documented in ``docs/wire.md``, section World).

A ``robot`` of ``None`` gives the wildcard that the world subscribes to.
"""

from __future__ import annotations

from agents.keys import check_name, run_prefix


def _world(run_id: str) -> str:
    return f"{run_prefix(run_id)}/world"


def _robot(robot: str | None) -> str:
    return "*" if robot is None else check_name(robot, "robot name")


def command(run_id: str, robot: str | None) -> str:
    return f"{_world(run_id)}/cmd/{_robot(robot)}"


def join(run_id: str) -> str:
    return f"{_world(run_id)}/join"


def poses(run_id: str) -> str:
    return f"{_world(run_id)}/poses"


def perception(run_id: str, robot: str | None) -> str:
    return f"{_world(run_id)}/perception/{_robot(robot)}"


def obstacles_add(run_id: str) -> str:
    return f"{_world(run_id)}/obstacles/add"


def unexpected(run_id: str) -> str:
    return f"{_world(run_id)}/unexpected"


def obstacles_remove(run_id: str) -> str:
    return f"{_world(run_id)}/obstacles/remove"


def paths(run_id: str, robot: str | None) -> str:
    return f"{_world(run_id)}/paths/{_robot(robot)}"


def mode(run_id: str, robot: str | None) -> str:
    return f"{_world(run_id)}/mode/{_robot(robot)}"


def conflicts(run_id: str) -> str:
    return f"{_world(run_id)}/conflicts"


def formation_slots(run_id: str, group: str | None) -> str:
    """A formation's slots, published by its leader as it moves (``group`` ``None``: every group);
    the payload is :class:`world.models.FormationSlots` (``t``, ``leader``, ``group``, ``slots``,
    ``assignment`` ``{robot: slot index}``, velocities, ``pose``, ``arrived``; docs/wire.md)."""
    return f"{run_prefix(run_id)}/formation/{_robot(group)}/slots"
