"""The world on the bus: a thin shell around :class:`world.core.World`.

It listens for commands, joins, obstacles, paths, modes and conflicts, steps
the core on one of two clocks, and publishes poses and perceptions. Every
inbound payload is checked by a pydantic model; a bad one is reported on
``robotopia/<run>/errors`` and the world goes on.

Clocks:

* **real time** (``factor`` x wall clock): one step every ``dt / factor``
  wall seconds with each robot's latest command (held until the next);
  poses and perceptions go out at ``rate`` Hz of wall time.
* **lock-step**: step ``k`` happens once every *waited-for* robot (in the
  world and present on the bus) has sent a command for step ``k`` (``step``
  field equal to ``k``, or absent: "for the current step"), or when
  ``deadline`` wall seconds have passed since step ``k`` began waiting.
  Poses and perceptions go out after every step, so a robot can answer them.
  While nobody is waited for, the clock stands still: a run starts with its
  first robot, and is the same however late that robot comes.

A robot whose presence token disappears is no longer waited for and its
command drops to zero (its body stays where it stopped).

The scenario's unexpected obstacles are put down by the world itself, after the
step they are due at (:mod:`world.unexpected`), so that the perceptions of that
step already show them; each is announced on ``world/obstacles/add`` (as any
program could put one down) and ``world/unexpected`` (when and why).
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ValidationError

from agents import keys
from agents.acl import BusError, FieldProblem
from agents.transport import Bus
from world import keys as wkeys
from world.core import DiscBody, WallBody, World
from world.models import (
    Command,
    Conflicts,
    Join,
    Mode,
    ObstacleAdd,
    ObstacleRemove,
    Perception,
    PlannedPath,
    Poses,
    Scenario,
    Unexpected,
)
from world.recording import Recorder
from world.unexpected import UnexpectedSchedule

log = logging.getLogger("robotopia.world")

Clock = Literal["realtime", "lockstep"]


def world_from_scenario(scenario: Scenario) -> World:
    """A core :class:`World` holding the scenario's robots, obstacles (all *known*) and walls."""
    world = World(sensor_range=scenario.sensor_range, v_max=scenario.v_max, omega_max=scenario.omega_max)
    for robot in scenario.robots:
        world.add_robot(robot.name, robot.x, robot.y, robot.theta, robot.radius)
    for d in scenario.obstacles:
        world.put_disc(DiscBody(d.id, d.x, d.y, d.radius, d.vx, d.vy, known=True, waypoints=d.waypoints, speed=d.speed,
                             give_way=d.give_way))
    world.walls = [WallBody(w.id, w.x0, w.y0, w.x1, w.y1) for w in scenario.walls]
    return world


def poses_json(world: World, modes: dict[str, str] | None = None) -> bytes:
    """``{"t", "robots": {name: {"x", "y", "theta", "v", "omega", "mode"?}}, "obstacles": {id: {"x", "y", "vx",
    "vy", "radius"}}}``: every robot (with the controller its last command said it came from, ``modes``), and the
    obstacles that move (the key is left out when none does)."""
    rows = zip(world.names, world.pose.tolist(), world.v.tolist(), world.omega.tolist())
    robots: dict[str, dict] = {name: {"x": p[0], "y": p[1], "theta": p[2], "v": v, "omega": w}
                               for name, p, v, w in rows}
    for name, mode in (modes or {}).items():
        if name in robots:
            robots[name]["mode"] = mode
    moving = {d.id: {"x": d.x, "y": d.y, "vx": d.vx, "vy": d.vy, "radius": d.radius}
              for d in world.discs.values() if d.moving}
    # Plain rows validated in one pydantic-core call, then dumped: 0.3-0.7x the time of json.dumps on
    # the same rows (bench/wire.py, "poses").
    poses = Poses.model_validate({"t": world.t, "robots": robots, "obstacles": moving})
    return poses.model_dump_json(exclude=None if moving else {"obstacles"}, exclude_none=True).encode()


def perception_json(world: World, i: int) -> bytes:
    """What robot ``i`` perceives now, nearest first (see :class:`world.models.Perception`)."""
    s = world.sensing if world.sensing is not None else world.sense()
    ids, rows = world.disc_arrays()
    names, pose, radius = world.names, world.pose, world.radius
    speed = world.v
    robots = [{"name": names[j], "x": float(pose[j, 0]), "y": float(pose[j, 1]), "radius": float(radius[j]),
               "distance": float(d), "v": float(speed[j])}
              for j, d in zip(s.robot_other[s.robot_offsets[i]:s.robot_offsets[i + 1]].tolist(),
                              s.robot_distance[s.robot_offsets[i]:s.robot_offsets[i + 1]].tolist())]
    obstacles = []
    for k, d in zip(s.disc_index[s.disc_offsets[i]:s.disc_offsets[i + 1]].tolist(),
                    s.disc_distance[s.disc_offsets[i]:s.disc_offsets[i + 1]].tolist()):
        disc = world.discs[ids[k]]
        obstacles.append({"id": disc.id, "x": float(rows[k, 0]), "y": float(rows[k, 1]), "radius": disc.radius,
                          "vx": disc.vx, "vy": disc.vy, "known": disc.known, "distance": float(d)})
    walls = [{"id": world.walls[k].id, "x": float(p[0]), "y": float(p[1]), "distance": float(d)}
             for k, d, p in zip(s.wall_index[s.wall_offsets[i]:s.wall_offsets[i + 1]].tolist(),
                                s.wall_distance[s.wall_offsets[i]:s.wall_offsets[i + 1]].tolist(),
                                s.wall_point[s.wall_offsets[i]:s.wall_offsets[i + 1]].tolist())]
    x, y, theta = pose[i].tolist()
    # As for the poses: one validation of the plain rows, then the dump, 0.4-0.7x json.dumps (bench/wire.py,
    # "perception"); building every SeenRobot ... in Python is slower.
    return Perception.model_validate({"t": world.t, "step": world.steps, "robot": names[i], "x": x, "y": y,
                                      "theta": theta, "range": world.sensor_range, "robots": robots,
                                      "obstacles": obstacles, "walls": walls}).model_dump_json().encode()


def rejection(agent: str, key: str, payload: bytes, error: Exception) -> BusError:
    """The report for a payload the world cannot use."""
    if isinstance(error, ValidationError):
        fields = [FieldProblem(field=".".join(str(p) for p in e["loc"]) or "(payload)", problem=e["msg"])
                  for e in error.errors()]
        reason = f"{len(fields)} invalid field(s): " + "; ".join(f"{f.field}: {f.problem}" for f in fields)
    else:
        fields = [FieldProblem(field="(payload)", problem=str(error))]
        reason = f"not usable: {error}"
    return BusError(agent=agent, key=key, kind="invalid-message", reason=reason, fields=fields,
                    payload_excerpt=payload[:200].decode(errors="replace"))


@dataclass
class Settings:
    dt: float = 0.05
    clock: Clock = "realtime"
    factor: float = 1.0  # real time: simulated seconds per wall second
    rate: float = 20.0  # real time: publications per wall second
    deadline: float = 1.0  # lock-step: wall seconds a step waits for late commands
    perception: bool = True


class WorldProcess:
    """The world of run ``run_id`` on ``bus``; :meth:`run` until ``stop`` is set."""

    NAME = "world"

    def __init__(self, bus: Bus, run_id: str, world: World, settings: Settings, recorder: Recorder | None = None,
                 unexpected: Iterable[Unexpected] = ()):
        self.bus, self.run_id, self.world, self.settings, self.recorder = bus, run_id, world, settings, recorder
        self.schedule = UnexpectedSchedule(unexpected)
        self._put_down: dict[str, ObstacleAdd] = {}  # the adds the world published itself (see _add)
        self.live: set[str] = set()  # robots whose presence token is alive
        self.drive_modes: dict[str, str] = {}  # robot -> the controller its latest command came from
        self.commanded: dict[str, int] = {}  # robot -> the step its latest command is for
        self.commands: dict[str, tuple[float, float]] = {}
        self.paths: dict[str, list[tuple[float, float]]] = {}
        self.controllers: dict[str, str] = {}  # robot -> the controller it drives with (world/mode)
        self.conflicts: list[tuple[float, float, float]] = []
        self._changed = asyncio.Event()  # a command or a presence change arrived (lock-step wakes up)
        self._handles: list[object] = []

    # -- inbound -------------------------------------------------------------------

    def _on(self, key: str, model: type[BaseModel], apply: Callable[[str, BaseModel], None]) -> None:
        def on_batch(batch: list[tuple[str, bytes]]) -> None:
            for sample_key, payload in batch:
                try:
                    message = model.model_validate_json(payload)
                    apply(sample_key, message)
                except (ValidationError, ValueError) as error:
                    self._report(sample_key, payload, error)
        self._handles.append(self.bus.subscribe(key, on_batch))

    def _report(self, key: str, payload: bytes, error: Exception) -> None:
        report = rejection(self.NAME, key, payload, error)
        log.warning("rejected %s: %s", key, report.reason)
        self.bus.put(keys.errors(self.run_id), report.model_dump_json().encode())

    def _robot(self, key: str) -> str:
        """The robot named by the last chunk of ``key``; it must be in the world."""
        name = keys.last_chunk(key)
        if name not in self.world._index:
            raise ValueError(f"no robot {name!r} in the world (list it in the scenario or publish world/join)")
        return name

    def _command(self, key: str, message: BaseModel) -> None:
        assert isinstance(message, Command)
        name = self._robot(key)
        self.commands[name] = (message.v, message.omega)
        self.commanded[name] = self.world.steps if message.step is None else message.step
        if message.mode is not None:
            self.drive_modes[name] = message.mode
        self._changed.set()

    def _join(self, _key: str, message: BaseModel) -> None:
        assert isinstance(message, Join)
        self.world.add_robot(message.name, message.x, message.y, message.theta, message.radius)
        self._changed.set()

    def _add(self, _key: str, message: BaseModel) -> None:
        assert isinstance(message, ObstacleAdd)
        if self._put_down.pop(message.id, None) == message:
            return  # our own announcement coming back: the disc is down already (and may have moved)
        self.world.put_disc(DiscBody(message.id, message.x, message.y, message.radius, message.vx, message.vy,
                                 known=False))

    def _remove(self, _key: str, message: BaseModel) -> None:
        assert isinstance(message, ObstacleRemove)
        if not self.world.remove_disc(message.id):
            raise ValueError(f"no obstacle {message.id!r} to remove")

    def _path(self, key: str, message: BaseModel) -> None:
        assert isinstance(message, PlannedPath)
        self.paths[self._robot(key)] = list(message.points)

    def _controller(self, key: str, message: BaseModel) -> None:
        assert isinstance(message, Mode)
        self.controllers[self._robot(key)] = message.mode

    def _conflicts(self, _key: str, message: BaseModel) -> None:
        assert isinstance(message, Conflicts)
        self.conflicts = [(c.x, c.y, c.radius) for c in message.conflicts]

    def _on_presence(self, batch: list[tuple[str, bool]]) -> None:
        for key, alive in batch:
            name = keys.last_chunk(key)
            if alive:
                self.live.add(name)
                self._greet(name)
            else:
                self.live.discard(name)
                self.commands.pop(name, None)  # a robot that is gone stops where it is
        self._changed.set()

    def _greet(self, name: str) -> None:
        """A robot that goes live gets the perception of the current step at once (it subscribed before its
        presence): in lock-step the world now waits for its answer to that step, which it can give."""
        world = self.world
        i = world._index.get(name)
        if i is None or not self.settings.perception:
            return
        if world.sensing is None:
            world.sensing = world.sense()
        self.bus.put(wkeys.perception(self.run_id, name), perception_json(world, i))

    # -- the loop ------------------------------------------------------------------

    def waited_for(self) -> set[str]:
        return {name for name in self.live if name in self.world._index}

    def _step(self) -> None:
        world = self.world
        v = np.zeros(len(world.names))
        omega = np.zeros(len(world.names))
        for name, (vi, wi) in self.commands.items():
            i = world._index[name]
            v[i], omega[i] = vi, wi
        world.step(self.settings.dt, v, omega)
        self._unexpected()

    def _unexpected(self) -> None:
        """Put down the scenario's unexpected obstacles that are due now, and say so."""
        if not self.schedule.pending:
            return
        world = self.world
        positions = {name: (float(world.pose[i, 0]), float(world.pose[i, 1])) for i, name in enumerate(world.names)}
        self.schedule.radii = dict(zip(world.names, map(float, world.radius)))  # robots may have joined since
        for u, record in self.schedule.due(world.t, positions):
            add = u.add()
            world.put_disc(DiscBody(add.id, add.x, add.y, add.radius, add.vx, add.vy, known=False))
            world.sensing = None  # what the robots perceive changed
            self._put_down[add.id] = add
            self.bus.put(wkeys.obstacles_add(self.run_id), add.model_dump_json().encode())
            self.bus.put(wkeys.unexpected(self.run_id), record.model_dump_json().encode())
            log.info("unexpected obstacle %s appeared at t=%.2f (%s)", u.id, record.t, record.cause)

    def publish(self) -> None:
        world = self.world
        self.bus.put(wkeys.poses(self.run_id), poses_json(world, self.drive_modes))
        if self.settings.perception:
            if world.sensing is None:
                world.sensing = world.sense()
            for i, name in enumerate(world.names):
                self.bus.put(wkeys.perception(self.run_id, name), perception_json(world, i))
        if self.recorder is not None:
            self.recorder.log(world, paths=self.paths, controllers=self.controllers, conflicts=self.conflicts)

    async def run(self, stop: asyncio.Event) -> None:
        r = self.run_id
        self._on(wkeys.command(r, None), Command, self._command)
        self._on(wkeys.join(r), Join, self._join)
        self._on(wkeys.obstacles_add(r), ObstacleAdd, self._add)
        self._on(wkeys.obstacles_remove(r), ObstacleRemove, self._remove)
        self._on(wkeys.paths(r, None), PlannedPath, self._path)
        self._on(wkeys.mode(r, None), Mode, self._controller)
        self._on(wkeys.conflicts(r), Conflicts, self._conflicts)
        self._handles.append(self.bus.watch_liveliness(keys.presence(r), self._on_presence, history=True))
        # Every subscription is in place: only now may others see the world (presence is the handshake).
        self._handles.append(self.bus.token(keys.presence(r, self.NAME)))
        self._unexpected()  # due at 0
        self.publish()  # the initial state, step 0
        print(f"world ready: run {r}, {len(self.world.names)} robots, clock {self.settings.clock}", flush=True)
        loop = self._lockstep if self.settings.clock == "lockstep" else self._realtime
        waiter = asyncio.ensure_future(stop.wait())
        try:
            main = asyncio.ensure_future(loop())
            await asyncio.wait({main, waiter}, return_when=asyncio.FIRST_COMPLETED)
            main.cancel()
            if not main.cancelled() and main.done() and main.exception():
                raise main.exception()  # type: ignore[misc]
        finally:
            waiter.cancel()
            for handle in reversed(self._handles):
                handle.undeclare()  # type: ignore[attr-defined]
            if self.recorder is not None:
                self.recorder.close()

    async def _realtime(self) -> None:
        period = self.settings.dt / self.settings.factor
        publish_every = 1.0 / self.settings.rate
        next_step = next_publish = time.monotonic()
        while True:
            self._step()
            now = time.monotonic()
            if now >= next_publish:
                self.publish()
                next_publish = max(next_publish + publish_every, now)
            next_step += period
            # The clock itself: wait for the next tick (a late tick runs at once, without catching up in a burst).
            delay = next_step - time.monotonic()
            if delay < -period:
                next_step = time.monotonic()
            await asyncio.sleep(max(delay, 0.0))

    async def _lockstep(self) -> None:
        deadline: float | None = None
        while True:
            waited = self.waited_for()
            k = self.world.steps
            if not waited:
                deadline = None
            elif all(self.commanded.get(name, -1) >= k for name in waited):
                ready = True
            else:
                ready = False
                if deadline is None:
                    deadline = time.monotonic() + self.settings.deadline
                if time.monotonic() >= deadline:
                    log.warning("step %d: no command from %s in time", k,
                                sorted(n for n in waited if self.commanded.get(n, -1) < k))
                    ready = True
            if waited and ready:
                self._step()
                self.publish()
                deadline = None
                await asyncio.sleep(0)  # let the bus deliver before judging the next round
                continue
            self._changed.clear()
            timeout = None if deadline is None else max(deadline - time.monotonic(), 0.0)
            try:
                await asyncio.wait_for(self._changed.wait(), timeout)
            except TimeoutError:
                pass


def load_scenario(path: Path | None) -> Scenario:
    if path is None:
        return Scenario()
    return Scenario.model_validate_json(Path(path).read_text())
