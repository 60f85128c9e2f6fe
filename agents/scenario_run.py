"""Run one scenario end to end, one OS process per participant, and write its report.

:func:`run_scenario` spawns, in its own :class:`~agents.processes.ProcessGroup` (stopped in a
``finally``, whatever happens): a Zenoh router on a free loopback port, the world (lock-step by
default, loading the scenario's :meth:`~scenarios.model.ScenarioFile.to_world` written to
``out_dir/world.json``, recording to ``out_dir/run.rrd``), the Supervisor (which spawns the three
managers itself) and one :class:`agents.robot.RobotAgent` process per robot. It watches
``world/poses`` until every robot that must arrive is within the goal tolerance, or the scenario's
simulated timeout, or ``timeout_s`` wall seconds, then writes ``out_dir/report.json``.

Metrics come from the poses stream and the scenario (the world keeps its own metrics in memory but
does not publish them):

* ``path_length_m``: the sum of the displacements between consecutive poses;
* ``time_to_goal_s``: the simulated time at which the robot first is within the goal tolerance
  (from the start of the run; ``moving_from_s``: when it first moved, i.e. once it had a mission);
* ``min_separation_m``: the smallest gap between this robot's disc and another robot's disc
  (centre distance minus both radii; ``< 0`` is a contact);
* ``min_clearance_m``: the smallest gap between its disc and a known obstacle or wall of the map;
* ``collisions``: contacts begun (robot-robot or robot-obstacle/wall), one per pair and contact.

It also keeps each robot's poses, the planned paths, mode switches and conflicts published on the
world's keys, and draws them on the map to ``out_dir/trajectories.png`` (:mod:`world.picture`;
``"picture"`` in the report).

The organisation file is copied, unchanged, to ``out_dir/organisation.xml`` (the record of what
ran) and handed to the Supervisor from there; a spec whose goal implementations do not load is
refused by the GoalManager, and the run ends with that reason.

``launch.py`` wires :func:`add_run_command` (``run SCENARIO [--out DIR] [--run-id ID] [--lockstep]
[--timeout S]``): exit status 0 when the run completed, 1 otherwise with the reason on stderr.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from agents import new_id
from agents.commands import standalone
from agents.presence import Presence
from agents.processes import ROOT, ProcessGroup, free_port
from agents.transport import Bus, ZenohOptions
from agents.robot.config import robot_configs
from scenarios import Entry, load
from scenarios.model import ScenarioFile, clearance
from world import keys as wkeys

MANAGERS = ("context-manager", "role-manager", "goal-manager")
EXIT_OK, EXIT_FAILED = 0, 1


# -- preparing the run -------------------------------------------------------------------------------


# -- metrics from the poses stream -----------------------------------------------------------------------


class Metrics:
    """Per-robot metrics accumulated from ``world/poses`` messages (see the module docstring)."""

    def __init__(self, scenario: ScenarioFile):
        self.s = scenario
        self.radius = {r.name: r.radius for r in scenario.robots}
        self.goal = {r.name: r.goal for r in scenario.robots}
        must = scenario.expected.reach_goal
        self.must_arrive = [r.name for r in scenario.robots if r.goal is not None and (must is None or r.name in must)]
        self.tolerance = scenario.expected.goal_tolerance
        names = list(self.radius)
        self.last: dict[str, tuple[float, float]] = {}
        self.path = dict.fromkeys(names, 0.0)
        self.reached_at: dict[str, float | None] = dict.fromkeys(names, None)
        self.moving_from: dict[str, float | None] = dict.fromkeys(names, None)
        self.separation = dict.fromkeys(names, math.inf)
        self.clearance = dict.fromkeys(names, math.inf)
        self.collisions = dict.fromkeys(names, 0)
        self.in_contact: set[tuple[str, str]] = set()
        self.trail: dict[str, list[tuple[float, float]]] = {n: [] for n in names}  # every pose, for the picture
        self.planned: dict[str, list[tuple[float, float]]] = {}
        self.modes: dict[str, str] = {}
        self.mode_switches: list[tuple[str, float, float, str]] = []
        self.conflicts: set[tuple[float, float, float]] = set()
        self.t = 0.0
        self.messages = 0

    def add(self, message: dict[str, Any]) -> None:
        self.messages += 1
        self.t = float(message["t"])
        robots = {n: (p["x"], p["y"]) for n, p in message["robots"].items() if n in self.radius}
        contacts: set[tuple[str, str]] = set()
        for name, (x, y) in robots.items():
            if name in self.last:
                lx, ly = self.last[name]
                step = math.hypot(x - lx, y - ly)
                self.path[name] += step
                if step > 0 and self.moving_from[name] is None:
                    self.moving_from[name] = self.t
            self.last[name] = (x, y)
            self.trail[name].append((x, y))
            goal = self.goal[name]
            if goal is not None and self.reached_at[name] is None and \
                    math.hypot(x - goal.x, y - goal.y) <= self.tolerance:
                self.reached_at[name] = self.t
            gap, which = clearance(self.s, x, y)
            gap -= self.radius[name]
            self.clearance[name] = min(self.clearance[name], gap)
            if gap < 0:
                contacts.add((name, which))
        names = sorted(robots)
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                (ax, ay), (bx, by) = robots[a], robots[b]
                gap = math.hypot(ax - bx, ay - by) - self.radius[a] - self.radius[b]
                self.separation[a] = min(self.separation[a], gap)
                self.separation[b] = min(self.separation[b], gap)
                if gap < 0:
                    contacts.add((a, b))
        for pair in contacts - self.in_contact:
            for name in pair:
                if name in self.collisions:
                    self.collisions[name] += 1
        self.in_contact = contacts

    def on_world(self, key: str, payload: bytes) -> None:
        """A planned path, mode or conflicts message of the world's keys (kept for the picture)."""
        try:
            self._on_world(key, json.loads(payload), key.rsplit("/", 1)[-1])
        except (ValueError, KeyError, TypeError, AttributeError):
            pass  # a malformed message (the world reports those on its errors key): not drawn

    def _on_world(self, key: str, message: Any, robot: str) -> None:
        if "/world/paths/" in key:
            self.planned[robot] = [tuple(p) for p in message["points"]]
        elif "/world/mode/" in key and self.modes.get(robot) != message["mode"]:
            self.modes[robot] = message["mode"]
            x, y = self.last.get(robot, (math.nan, math.nan))
            if robot in self.radius and not math.isnan(x):
                self.mode_switches.append((robot, x, y, message["mode"]))
        elif key.endswith("/world/conflicts"):
            self.conflicts |= {(c["x"], c["y"], c.get("radius", 0.7)) for c in message["conflicts"]}

    def picture(self, path: Path, title: str = "") -> Path:
        from world.picture import render, scenario_layers
        return render(path, **scenario_layers(self.s), paths_actual=self.trail, paths_planned=self.planned,
                      mode_switches=self.mode_switches, conflicts=sorted(self.conflicts), title=title)

    def progress(self) -> str:
        """One line for the terminal: simulated time, then each robot's mode and distance to its goal."""
        parts = []
        for name in self.radius:
            goal, last = self.goal[name], self.last.get(name)
            distance = "-" if goal is None or last is None else f"{math.hypot(last[0] - goal.x, last[1] - goal.y):.1f} m"
            state = "arrived" if self.reached_at[name] is not None else self.modes.get(name, "waiting")
            parts.append(f"{name} {state} {distance}")
        return f"t={self.t:6.1f} s  " + " | ".join(parts)

    @property
    def all_arrived(self) -> bool:
        return all(self.reached_at[n] is not None for n in self.must_arrive)

    def robots(self) -> dict[str, dict[str, Any]]:
        finite = lambda v: None if math.isinf(v) else round(v, 4)
        return {n: {"reached_goal": self.reached_at[n] is not None,
                    "time_to_goal_s": self.reached_at[n],
                    "moving_from_s": self.moving_from[n],
                    "path_length_m": round(self.path[n], 4),
                    "min_separation_m": finite(self.separation[n]),
                    "min_clearance_m": finite(self.clearance[n]),
                    "collisions": self.collisions[n]}
                for n in self.radius}


# -- the run -----------------------------------------------------------------------------------------------


def run_scenario(name_or_path: str | Path, *, out_dir: str | Path, run_id: str | None = None,
                 lockstep: bool = True, timeout_s: float = 120.0, dt: float = 0.05,
                 on_progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the scenario (a name of ``specs/scenarios`` or a file) and return the report (also in
    ``out_dir/report.json``). Every process it starts is stopped before it returns or raises.
    ``on_progress`` gets a line of live progress about once a wall second (each robot's mode and
    distance to its goal)."""
    entry = load(name_or_path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    run_id = run_id or f"{entry.name}-{new_id()[:8]}"
    started = time.monotonic()
    report: dict[str, Any] = {"scenario": entry.name, "run_id": run_id, "completed": False, "reason": None,
                              "lockstep": lockstep, "dt": dt}
    metrics = Metrics(entry.scenario)
    with ProcessGroup(log_dir=out / "logs") as group:
        try:
            asyncio.run(_run(entry, out, run_id, lockstep, timeout_s, dt, group, metrics, report, on_progress))
        except Exception as exc:  # noqa: BLE001 - the report says what went wrong; the processes still go
            report["reason"] = report["reason"] or f"{type(exc).__name__}: {exc}"
        finally:
            _stop(group)
    report["sim_time_s"] = metrics.t
    report["wall_time_s"] = round(time.monotonic() - started, 3)
    report["pose_messages"] = metrics.messages
    report["robots"] = metrics.robots()
    times = [r["time_to_goal_s"] for r in report["robots"].values() if r["time_to_goal_s"] is not None]
    report["makespan_s"] = max(times) if times and metrics.all_arrived else None
    report["recording"] = str(out / "run.rrd")
    try:
        report["picture"] = str(metrics.picture(out / "trajectories.png", title=f"{entry.name} ({run_id})"))
    except Exception as exc:  # noqa: BLE001 - a picture that fails does not lose the report
        report["picture"] = None
        report["picture_error"] = f"{type(exc).__name__}: {exc}"
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    return report


def _stop(group: ProcessGroup, grace: float = 5.0) -> None:
    """Everything but the router first (so sessions close while their router is still there), then the rest."""
    import signal
    import subprocess
    try:
        others = [n for n in group.processes if n != "router"]
        for name in others:
            if group.processes[name].poll() is None:
                group.kill(name, signal.SIGTERM)
        deadline = time.monotonic() + grace
        for name in others:
            try:
                group.processes[name].wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
    finally:
        group.stop()


async def _run(entry: Entry, out: Path, run_id: str, lockstep: bool, timeout_s: float, dt: float,
               group: ProcessGroup, metrics: Metrics, report: dict[str, Any],
               on_progress: Callable[[str], None] | None = None) -> None:
    s = entry.scenario
    deadline = time.monotonic() + timeout_s
    remaining = lambda: max(deadline - time.monotonic(), 0.1)

    world_file = out / "world.json"
    world_file.write_text(s.to_world().model_dump_json(indent=2), encoding="utf-8")
    spec_file = out / "organisation.xml"
    organisation = Path(s.organisation)
    if not organisation.is_absolute():
        organisation = entry.path.parent / organisation
    spec_file.write_text(organisation.read_text(encoding="utf-8"), encoding="utf-8")
    configs = robot_configs(entry, spec_file.read_text(encoding="utf-8"), run_id)

    router = f"tcp/127.0.0.1:{free_port()}"
    group.spawn_router(router)
    bus = Bus.open(ZenohOptions(connect=(router,)))
    poses: asyncio.Queue[bytes] = asyncio.Queue()
    subscriber = bus.subscribe(wkeys.poses(run_id), lambda batch: [poses.put_nowait(p) for _k, p in batch])
    on_world = lambda batch: [metrics.on_world(k, p) for k, p in batch]
    drawn = [bus.subscribe(key, on_world) for key in
             (wkeys.paths(run_id, None), wkeys.mode(run_id, None), wkeys.conflicts(run_id))]
    try:
        presence = Presence(bus, run_id)
        clock = ["--lockstep", "--deadline", "2"] if lockstep else ["--realtime", "1"]
        group.spawn("world", ["python", "-m", "world", "--run-id", run_id, "--connect", router,
                              "--scenario", str(world_file), "--rerun-rrd", str(out / "run.rrd"),
                              "--dt", str(dt), *clock])
        group.spawn_agent("supervisor", "institution.supervisor:Supervisor", run_id, ZenohOptions(connect=(router,)),
                          json.dumps({"spec": str(spec_file), "connect": [router], "timeout": 60,
                                      "log_dir": str(out / "logs" / "managers")}))
        await presence.wait_for("world", timeout=min(30, remaining()))
        for name, config in configs.items():
            group.spawn_agent(name, "agents.robot:RobotAgent", run_id, ZenohOptions(connect=(router,)),
                              json.dumps(config))
        await presence.wait_for("supervisor", *MANAGERS, *configs, timeout=min(60, remaining()))
        report["ready_wall_s"] = round(timeout_s - (deadline - time.monotonic()), 3)

        next_progress = time.monotonic()
        while True:
            if on_progress is not None and time.monotonic() >= next_progress:
                on_progress(metrics.progress())
                next_progress += 1.0
            try:
                payload = await asyncio.wait_for(poses.get(), timeout=min(1.0, remaining()))
            except TimeoutError:
                payload = None
            if payload is not None:
                metrics.add(json.loads(payload))
                while not poses.empty():
                    metrics.add(json.loads(poses.get_nowait()))
            if metrics.all_arrived:
                report["completed"] = True
                return
            dead = [n for n, p in group.processes.items() if p.poll() is not None]
            if dead:
                report["reason"] = f"process(es) ended during the run: {', '.join(sorted(dead))} (logs in {out / 'logs'})"
                return
            if metrics.t > s.timeouts.sim:
                report["reason"] = f"simulated timeout: {s.timeouts.sim} s passed before every robot arrived " \
                                   f"(missing: {[n for n in metrics.must_arrive if metrics.reached_at[n] is None]})"
                return
            if time.monotonic() >= deadline:
                report["reason"] = f"wall timeout: {timeout_s} s passed (sim {metrics.t:.2f} s), missing: " \
                                   f"{[n for n in metrics.must_arrive if metrics.reached_at[n] is None]}"
                return
    finally:
        for sub in (subscriber, *drawn):
            sub.undeclare()
        bus.close()


# -- command line ------------------------------------------------------------------------------------------


def add_run_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``run SCENARIO [--out DIR] [--run-id ID] [--lockstep] [--timeout S]``; ``func(args)`` is the exit status."""
    parser = subparsers.add_parser(
        "run", help="run a scenario end to end (router, world, institution, one process per robot)",
        description="Run a scenario (a name from 'list' or a file): every participant its own process. "
                    "Writes report.json, run.rrd and the logs to --out. Exit 0 when every robot reached its goal.")
    parser.add_argument("scenario", metavar="SCENARIO")
    parser.add_argument("--out", default=None, metavar="DIR", help="output directory (default: runs/<run-id>)")
    parser.add_argument("--run-id", default=None, metavar="ID")
    parser.add_argument("--lockstep", action="store_true", default=True,
                        help="the world steps once every robot answered (the default)")
    parser.add_argument("--realtime", dest="lockstep", action="store_false", help="real-time clock instead")
    parser.add_argument("--timeout", type=float, default=180.0, metavar="S", help="wall seconds (default 180)")
    parser.set_defaults(func=cmd_run)
    return parser


def cmd_run(args: argparse.Namespace) -> int:
    run_id = args.run_id or f"{Path(str(args.scenario)).stem}-{new_id()[:8]}"
    out = Path(args.out) if args.out else ROOT / "runs" / run_id
    print(f"run {run_id}: outputs in {out}", file=sys.stderr, flush=True)
    report = run_scenario(args.scenario, out_dir=out, run_id=run_id, lockstep=args.lockstep, timeout_s=args.timeout,
                          on_progress=lambda line: print(line, file=sys.stderr, flush=True))
    print(json.dumps({k: report[k] for k in ("scenario", "run_id", "completed", "sim_time_s", "wall_time_s")}))
    print(f"report: {out / 'report.json'}  recording: {report['recording']}")
    if not report["completed"]:
        print(f"run did not complete: {report['reason']}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    return standalone("python -m agents.scenario_run", add_run_command, argv=argv)


if __name__ == "__main__":
    sys.exit(main())
