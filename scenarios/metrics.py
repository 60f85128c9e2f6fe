"""What a run's observer computes from the world's keys: per-robot and run-wide metrics.

:class:`Metrics` is fed, in arrival order, every message the runner receives on the world's keys
(:meth:`Metrics.on_message`): ``world/poses``, ``world/mode/<robot>``, ``world/paths/<robot>``,
``world/conflicts``, ``world/obstacles/add`` / ``remove`` and ``formation/<group>/slots``. Each payload
is parsed by its pydantic model; one that does not parse is not counted but kept (the first few,
with the key and the field at fault) in :attr:`Metrics.ignored`.

Per robot (:meth:`Metrics.robots`):

* ``path_length_m``: the sum of the displacements between consecutive poses, from its start;
* ``time_to_goal_s``: the simulated time at which the robot first is within the goal tolerance
  (``moving_from_s``: when it first moved, i.e. once it had a mission);
* ``min_separation_m``: the smallest gap between this robot's disc and another robot's disc
  (centre distance minus both radii; ``< 0`` is a contact);
* ``min_clearance_m``: the smallest gap between its disc and an obstacle or wall: the map's known
  static ones, and every obstacle added at run time (the scenario's unexpected ones and any other
  program's ``obstacles/add``) from the moment it was added, moving at its constant velocity;
* ``collisions``: contacts begun (robot-robot or robot-obstacle/wall), one per pair and contact;
* ``mode_switches``: ``[{"t", "mode", "x", "y"}]``, each change of ``world/mode/<robot>`` (the robot's
  controller, :class:`world.models.Mode`) with the simulated time and the robot's pose of the latest
  poses message;
* ``formation_error_m`` (robots named in a formation's ``assignment`` only): ``{"mean", "max",
  "final", "samples"}`` of the distance from its latest pose to its assigned slot, at each slots message.

Run-wide (:meth:`Metrics.run_wide`): ``min_separation_m`` (the smallest of the robots'),
``collisions`` (contacts begun, each pair once), ``contacts`` (the first fifty of them:
``[{"t", "between", "where", "modes"}]``, the two parties, each robot's position and controller),
``min_separation_supervised_m`` (the smallest gap between two robots while both were ``tracking``
a path the Supervisor authorised, counted from when their centres were the safety radius apart, and
``APART_SLACK``: a pair already closer when the second path was granted, e.g. one granted a path out
of where it avoided the other, is counted once apart; ``null`` if that never happened) with
``closest_supervised`` (``{"t", "between"}``, when and who) and ``supervised_started_close`` (how many times such a pair
began closer), ``injected`` (every ``obstacles/add`` of an obstacle that is not one of the
scenario's unexpected ones, i.e. put down by another program: ``[{"id", "t", "x", "y", "radius", "vx",
"vy"}]``, ``t`` the simulated time it was seen at), ``unexpected`` (the scenario's unexpected
obstacles as the world announced them on ``world/unexpected``: ``[{"id", "t", "cause", "x", "y",
"radius"}]``, in the order they appeared) and, when a formation published slots, ``formation_error_m`` per group
``{"mean", "max"}`` over every sample of the group.

The scenario's moving obstacles (``moving``: people walking their loops) count in clearances and
collisions too, where the poses messages say they are (``obstacles``; until one does, where they start).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from agents.keys import run_prefix
from control.conflicts import SAFETY_RADIUS
from control.geometry import point_segment_distance
from scenarios.model import ScenarioFile
from world import keys as wkeys
from world.models import (
    Appeared,
    Conflicts,
    FormationSlots,
    Mode,
    ObstacleAdd,
    ObstacleRemove,
    PlannedPath,
    Poses,
    RobotPose,
)

#: How many unparsable messages the report keeps (the count is kept for all).
IGNORED_KEPT = 10
#: How many contacts the report describes (the count is kept for all).
CONTACTS_KEPT = 50
#: A pair of supervised robots counts once their centres are this much more than the safety radius apart:
#: one granted a path at the boundary is held where it is (no closer), less the millimetres the other
#: slides meanwhile; counted from exactly the radius, a pair granted at 0.701 m would "break" it.
APART_SLACK = 0.05


class Metrics:
    """Per-robot and run-wide metrics of one run (see the module docstring)."""

    def __init__(self, scenario: ScenarioFile, run_id: str):
        self.s = scenario
        self.run_id = run_id
        self.radius = {r.name: r.radius for r in scenario.robots}
        self.goal = {r.name: r.goal for r in scenario.robots}
        must = scenario.expected.reach_goal
        self.must_arrive = [r.name for r in scenario.robots if r.goal is not None and (must is None or r.name in must)]
        self.tolerance = scenario.expected.goal_tolerance
        names = list(self.radius)
        self.last: dict[str, tuple[float, float]] = {}
        self.heading: dict[str, float] = {}
        self.path = dict.fromkeys(names, 0.0)
        self.reached_at: dict[str, float | None] = dict.fromkeys(names, None)
        self.moving_from: dict[str, float | None] = dict.fromkeys(names, None)
        self.separation = dict.fromkeys(names, math.inf)
        self.clearance = dict.fromkeys(names, math.inf)
        self.collisions = dict.fromkeys(names, 0)
        self.contacts_begun = 0
        self.in_contact: set[tuple[str, str]] = set()
        self.supervised_gap = math.inf  # see _supervised
        self.index = {n: i for i, n in enumerate(names)}
        self.both_tracking = np.zeros((len(names), len(names)), dtype=bool)  # pairs, at the last poses
        self.counted = np.zeros((len(names), len(names)), dtype=bool)  # pairs whose gap counts (_supervised)
        self.started_close = 0
        self.supervised_closest: dict[str, Any] | None = None
        self.contact_log: list[dict[str, Any]] = []  # the first CONTACTS_KEPT contacts, with where and in which modes
        self.trail: dict[str, list[tuple[float, float]]] = {n: [] for n in names}  # for the picture
        self.planned: dict[str, list[tuple[float, float]]] = {}
        self.controllers: dict[str, str] = {}  # robot -> its latest world/mode (its controller)
        self.driving: dict[str, str] = {}  # robot -> the controller of its latest poses (world/poses' "mode")
        self.switches: dict[str, list[dict[str, Any]]] = {n: [] for n in names}
        self.conflicts: set[tuple[float, float, float]] = set()
        self.added: dict[str, tuple[ObstacleAdd, float]] = {}  # obstacles added at run time -> (it, sim time added)
        self.ever_added: dict[str, ObstacleAdd] = {}  # for the picture, even if removed later
        self.seen_added: list[dict[str, Any]] = []  # every message seen on obstacles/add, with its sim time
        self.formation_errors: dict[str, list[float]] = {}  # robot -> one error per slots message
        self.group_errors: dict[str, list[float]] = {}
        self.t = 0.0
        # The moving obstacles (people) where the latest poses say they are; at first where they start.
        self.moving_at = {d.id: d.waypoints[0] if d.waypoints else (d.x, d.y) for d in scenario.moving}
        self.messages = 0
        self.ignored_count = 0
        self.ignored: list[dict[str, str]] = []
        self._scheduled = {u.id for u in scenario.unexpected}  # the world puts these down itself
        self.appeared: list[dict[str, Any]] = []  # world/unexpected: when and why each of them appeared
        walls = scenario.all_walls()
        self._walls = np.array([(w.x0, w.y0, w.x1, w.y1) for w in walls], float).reshape(-1, 4)
        self._wall_names = [f"wall {w.id!r}" for w in walls]
        self._polygons = [(p, (min(x for x, _ in p.points), min(y for _, y in p.points),
                               max(x for x, _ in p.points), max(y for _, y in p.points))) for p in scenario.polygons]
        prefix = run_prefix(run_id)
        self.poses_key = wkeys.poses(run_id)
        self._mode = wkeys.mode(run_id, None)[:-1]
        self._paths = wkeys.paths(run_id, None)[:-1]
        self._conflicts = wkeys.conflicts(run_id)
        self._add = wkeys.obstacles_add(run_id)
        self._remove = wkeys.obstacles_remove(run_id)
        self._unexpected = wkeys.unexpected(run_id)
        self._formation = f"{prefix}/formation/"
        # Step 0 is the scenario's starts, counted here and not from the first poses message received: that
        # message may go out before the world's session knows the runner listens, and the report must not
        # depend on it (the same message received later changes nothing).
        self.add(Poses(t=0.0, robots={r.name: RobotPose(x=r.start.x, y=r.start.y, theta=r.start.theta, v=0.0,
                                                         omega=0.0) for r in scenario.robots}))
        self.messages = 0

    def keys(self) -> list[str]:
        """The key expressions to subscribe to for :meth:`on_message`."""
        r = self.run_id
        return [wkeys.poses(r), wkeys.mode(r, None), wkeys.paths(r, None), wkeys.conflicts(r),
                wkeys.obstacles_add(r), wkeys.obstacles_remove(r), wkeys.unexpected(r), wkeys.formation_slots(r, None)]

    # -- input --------------------------------------------------------------------------------------

    def on_message(self, key: str, payload: bytes) -> None:
        """One message of :meth:`keys`; one that does not parse is recorded in :attr:`ignored`."""
        try:
            if key == self.poses_key:
                self.add(Poses.model_validate_json(payload))
            elif key.startswith(self._mode):
                self._on_controller(key.rsplit("/", 1)[-1], Mode.model_validate_json(payload))
            elif key.startswith(self._paths):
                self.planned[key.rsplit("/", 1)[-1]] = list(PlannedPath.model_validate_json(payload).points)
            elif key == self._conflicts:
                self.conflicts |= {(c.x, c.y, c.radius) for c in Conflicts.model_validate_json(payload).conflicts}
            elif key == self._add:
                obstacle = ObstacleAdd.model_validate_json(payload)
                self.obstacle_added(obstacle)
                self.seen_added.append({"id": obstacle.id, "t": round(self.t, 6), "x": obstacle.x, "y": obstacle.y,
                                        "radius": obstacle.radius, "vx": obstacle.vx, "vy": obstacle.vy})
            elif key == self._unexpected:
                self.appeared.append(Appeared.model_validate_json(payload).model_dump())
            elif key == self._remove:
                self.added.pop(ObstacleRemove.model_validate_json(payload).id, None)
            elif key.startswith(self._formation) and key.endswith("/slots"):
                self.slots(key[len(self._formation):-len("/slots")], FormationSlots.model_validate_json(payload))
        except ValidationError as exc:
            self.ignored_count += 1
            if len(self.ignored) < IGNORED_KEPT:
                where = "; ".join(f"{'.'.join(map(str, e['loc'])) or '(payload)'}: {e['msg']}"
                                  for e in exc.errors(include_url=False)[:3])
                self.ignored.append({"key": key, "reason": where})

    def add(self, message: Poses) -> None:
        """One ``world/poses`` message."""
        self.messages += 1
        self.t = float(message.t)
        self.moving_at.update({k: (o.x, o.y) for k, o in message.obstacles.items() if k in self.moving_at})
        names = [n for n in message.robots if n in self.radius]
        if not names:
            return
        xy = np.array([(message.robots[n].x, message.robots[n].y) for n in names], float)
        radii = np.array([self.radius[n] for n in names])
        contacts: set[tuple[str, str]] = set()
        gaps, things = self._gaps(xy)
        clearance = self._nearest(gaps, things)[0] - radii
        gaps -= radii[:, None]  # robot disc to obstacle
        for i, name in enumerate(names):
            x, y = float(xy[i, 0]), float(xy[i, 1])
            if name in self.last:
                lx, ly = self.last[name]
                step = math.hypot(x - lx, y - ly)
                self.path[name] += step
                if step > 0 and self.moving_from[name] is None:
                    self.moving_from[name] = self.t
            self.last[name] = (x, y)
            self.heading[name] = message.robots[name].theta
            if message.robots[name].mode is not None:
                self.driving[name] = message.robots[name].mode
            self.trail[name].append((x, y))
            goal = self.goal[name]
            if goal is not None and self.reached_at[name] is None and \
                    math.hypot(x - goal.x, y - goal.y) <= self.tolerance:
                self.reached_at[name] = self.t
            self.clearance[name] = min(self.clearance[name], float(clearance[i]))
        for i, k in zip(*np.nonzero(gaps < 0)):
            contacts.add((names[i], things[k]))  # every obstacle it touches, not only the nearest
        if len(names) > 1:
            # Every pair at once: centre distance minus both radii.
            pair = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1]) \
                - radii[:, None] - radii[None, :]
            np.fill_diagonal(pair, np.inf)
            nearest = pair.min(axis=1)
            for i, name in enumerate(names):
                self.separation[name] = min(self.separation[name], float(nearest[i]))
            self._supervised(names, pair, radii)
            for i, j in zip(*np.nonzero(np.triu(pair < 0, k=1))):
                contacts.add(tuple(sorted((names[i], names[j]))))  # type: ignore[arg-type]
        for contact in contacts - self.in_contact:
            self.contacts_begun += 1
            if len(self.contact_log) < CONTACTS_KEPT:
                self.contact_log.append(self._describe(contact))
            for name in contact:
                if name in self.collisions:
                    self.collisions[name] += 1
        self.in_contact = contacts

    def _supervised(self, names: list[str], pair: np.ndarray, radii: np.ndarray) -> None:
        """The smallest gap between two robots while both track a path the Supervisor authorised, once
        their centres have been ``SAFETY_RADIUS + APART_SLACK`` apart (what the Supervisor's schedule
        and the robots' guard can keep)."""
        at = np.ix_([self.index[n] for n in names], [self.index[n] for n in names])
        # The controller the robot moved with, as the world's poses say (in step with the motion), else its
        # latest world/mode.
        on = np.array([(self.driving.get(n) or self.controllers.get(n)) == "tracking" for n in names])
        both = on[:, None] & on[None, :]
        np.fill_diagonal(both, False)
        apart = pair + radii[:, None] + radii[None, :] >= SAFETY_RADIUS + APART_SLACK
        self.started_close += int(np.triu(both & ~self.both_tracking[at] & ~apart, k=1).sum())
        counted = both & (self.counted[at] | apart)
        self.both_tracking[at], self.counted[at] = both, counted
        if not counted.any():
            return
        gaps = np.where(counted, pair, np.inf)
        i, j = divmod(int(np.argmin(gaps)), len(names))
        if gaps[i, j] < self.supervised_gap:
            self.supervised_gap = float(gaps[i, j])
            self.supervised_closest = {"t": round(self.t, 3), "between": sorted((names[i], names[j]))}

    def _describe(self, contact: tuple[str, str]) -> dict[str, Any]:
        """A contact as the report keeps it: when, who with what, where each robot was and with which controller."""
        robots = [n for n in contact if n in self.radius]
        return {"t": round(self.t, 3), "between": list(contact),
                "where": {n: [round(self.last[n][0], 3), round(self.last[n][1], 3)] for n in robots if n in self.last},
                "modes": {n: self.controllers.get(n, "waiting") for n in robots}}

    def obstacle_added(self, obstacle: ObstacleAdd) -> None:
        """An obstacle appeared now (an existing id is moved: the world replaces it)."""
        self.added[obstacle.id] = (obstacle, self.t)
        self.ever_added[obstacle.id] = obstacle

    def slots(self, group: str, message: FormationSlots) -> None:
        """A formation's slots: each assigned robot's distance to its slot, from its latest pose."""
        for robot, index in message.assignment.items():
            pose = self.last.get(robot)
            if pose is None:
                continue
            sx, sy = message.slots[index]
            error = math.hypot(pose[0] - sx, pose[1] - sy)
            self.formation_errors.setdefault(robot, []).append(error)
            self.group_errors.setdefault(group, []).append(error)

    def _on_controller(self, robot: str, message: Mode) -> None:
        controller = message.mode
        if robot not in self.radius or self.controllers.get(robot) == controller:
            return
        self.controllers[robot] = controller
        # Where and when the robot says (a lock-step run then reports the same on every run), else as seen now.
        x, y = (message.x, message.y) if message.x is not None and message.y is not None else \
            self.last.get(robot, (math.nan, math.nan))
        t = message.t if message.t is not None else self.t
        switch = {"t": round(t, 6), "mode": controller, "x": None if math.isnan(x) else round(x, 4),
                  "y": None if math.isnan(y) else round(y, 4)}
        seen = self.switches[robot]
        if seen and seen[-1]["t"] == switch["t"]:
            # The mode at a time is the last one said for it: how many came before depends on when this
            # subscribed (a robot says "waiting" as it starts), not on the run.
            seen.pop()
            if seen and seen[-1]["mode"] == controller:
                return
        seen.append(switch)

    def _gaps(self, xy: np.ndarray) -> tuple[np.ndarray, list[str]]:
        """The gap from each centre (rows) to each obstacle, wall and polygon (columns), and what each column is:
        negative inside, a centre inside a polygon at -1 from it (as :func:`scenarios.model.clearance`, plus the
        moving obstacles where they are and the obstacles added)."""
        discs = [(d.x, d.y, d.radius, f"obstacle {d.id!r}") for d in self.s.obstacles]
        discs += [(*self.moving_at[d.id], d.radius, f"obstacle {d.id!r}") for d in self.s.moving]
        for obstacle, t0 in self.added.values():
            age = self.t - t0
            discs.append((obstacle.x + obstacle.vx * age, obstacle.y + obstacle.vy * age, obstacle.radius,
                          f"obstacle {obstacle.id!r}"))
        c = np.array([d[:3] for d in discs], float).reshape(-1, 3)
        columns = [np.hypot(xy[:, None, 0] - c[None, :, 0], xy[:, None, 1] - c[None, :, 1]) - c[None, :, 2],
                   point_segment_distance(xy[:, None, :], self._walls[:, :2], self._walls[:, 2:])]
        names = [d[3] for d in discs] + self._wall_names
        for polygon, (x0, y0, x1, y1) in self._polygons:
            inside = np.full(len(xy), np.inf)
            in_box = (xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)
            for i in np.nonzero(in_box)[0]:
                if polygon.contains(float(xy[i, 0]), float(xy[i, 1])):
                    inside[i] = -1.0
            columns.append(inside[:, None])
            names.append(f"polygon {polygon.id!r}")
        return np.concatenate(columns, axis=1), names

    def _nearest(self, gaps: np.ndarray, things: list[str]) -> tuple[np.ndarray, list[str]]:
        """For each row of :meth:`_gaps`: the nearest thing's gap and name, a polygon the centre is inside first."""
        n = len(gaps)
        if not gaps.shape[1]:
            return np.full(n, np.inf), [""] * n
        k = gaps.argmin(axis=1)
        best = gaps[np.arange(n), k]
        which = [things[j] if g < np.inf else "" for j, g in zip(k, best)]
        if self._polygons:
            inside = gaps[:, -len(self._polygons):] == -1.0
            for i in np.nonzero(inside.any(axis=1))[0]:
                best[i], which[i] = -1.0, things[len(things) - len(self._polygons) + int(inside[i].argmax())]
        return best, which

    def _clearances(self, xy: np.ndarray) -> tuple[np.ndarray, list[str]]:
        """For each centre: the gap to the nearest obstacle or wall (negative inside; a centre inside a polygon
        is at -1), and what it is (the same as :func:`scenarios.model.clearance`, plus the obstacles added)."""
        return self._nearest(*self._gaps(xy))

    # -- output -------------------------------------------------------------------------------------

    @property
    def all_arrived(self) -> bool:
        return all(self.reached_at[n] is not None for n in self.must_arrive)

    def missing(self) -> list[str]:
        """The robots that must arrive and have not."""
        return [n for n in self.must_arrive if self.reached_at[n] is None]

    def progress(self) -> str:
        """One line for the terminal: simulated time, then each robot's controller and distance to its goal."""
        parts = []
        for name in self.radius:
            goal, last = self.goal[name], self.last.get(name)
            distance = ("-" if goal is None or last is None
                        else f"{math.hypot(last[0] - goal.x, last[1] - goal.y):.1f} m")
            state = "arrived" if self.reached_at[name] is not None else self.controllers.get(name, "waiting")
            parts.append(f"{name} {state} {distance}")
        return f"t={self.t:6.1f} s  " + " | ".join(parts)

    def robots(self) -> dict[str, dict[str, Any]]:
        robots = {n: {"reached_goal": self.reached_at[n] is not None,
                      "time_to_goal_s": self.reached_at[n],
                      "moving_from_s": self.moving_from[n],
                      "path_length_m": round(self.path[n], 4),
                      "min_separation_m": _finite(self.separation[n]),
                      "min_clearance_m": _finite(self.clearance[n]),
                      "collisions": self.collisions[n],
                      "mode_switches": self.switches[n]}
                  for n in self.radius}
        for name, errors in self.formation_errors.items():
            if name in robots:
                robots[name]["formation_error_m"] = {"mean": round(sum(errors) / len(errors), 4),
                                                     "max": round(max(errors), 4), "final": round(errors[-1], 4),
                                                     "samples": len(errors)}
        return robots

    def run_wide(self) -> dict[str, Any]:
        out: dict[str, Any] = {"min_separation_m": _finite(min(self.separation.values(), default=math.inf)),
                               "collisions": self.contacts_begun,
                               "contacts": self.contact_log,
                               "min_separation_supervised_m": _finite(self.supervised_gap),
                               "closest_supervised": self.supervised_closest,
                               "supervised_started_close": self.started_close,
                               "injected": [a for a in self.seen_added if a["id"] not in self._scheduled],
                               "unexpected": sorted(self.appeared, key=lambda a: a["t"])}
        if self.group_errors:
            out["formation_error_m"] = {g: {"mean": round(sum(e) / len(e), 4), "max": round(max(e), 4)}
                                        for g, e in self.group_errors.items()}
        return out

    def picture(self, path: Path, title: str = "") -> Path:
        from scenarios.picture import Obstacle, render, scenario_layers
        layers = scenario_layers(self.s)
        drawn = {o.id for o in layers["obstacles"]}
        layers["obstacles"] += [Obstacle(o.id, o.x, o.y, o.radius, False) for o in self.ever_added.values()
                                if o.id not in drawn]
        switches = [(robot, s["x"], s["y"], s["mode"]) for robot, done in self.switches.items() for s in done
                    if s["x"] is not None]
        return render(path, **layers, paths_actual=self.trail, paths_planned=self.planned,
                      mode_switches=switches, conflicts=sorted(self.conflicts), title=title)


def _finite(value: float) -> float | None:
    return None if math.isinf(value) else round(value, 4)
