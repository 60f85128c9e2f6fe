"""Run one scenario end to end, one OS process per participant, and write its report.

:func:`run_scenario` spawns, in its own :class:`~agents.processes.ProcessGroup` (stopped in a
``finally``, whatever happens, and on SIGINT / SIGTERM): a Zenoh router listening on the run's entry
point (``listen``, default a free loopback port; every participant connects there, and so can any
Zenoh program), the world (lock-step by default, or real time at a factor; loading the scenario's
:meth:`~scenarios.model.ScenarioFile.to_world` written to ``out_dir/world.json``), the Supervisor
(which spawns the three managers itself, in its own process group) and one
:class:`robot.RobotAgent` process per robot. ``out_dir/processes.json`` (``{name: pid}``;
each pid leads its process group) is written as soon as they are spawned.

The runner itself is on the bus: it watches the world's keys (:class:`scenarios.metrics.Metrics`;
the world puts the scenario's unexpected obstacles down itself, :mod:`world.unexpected`), counts the
run's ACL messages and follows the Supervisor's report with an in-process agent, ``run-observer``
(:mod:`scenarios.observer`).

**Completion**: every robot that must arrive is within the goal tolerance *and* the Supervisor's
report says ``finished`` (every scene final). The run ends, not completed, with a reason, when: the
robots arrived but the organisation did not finish within ``finish_grace_s`` seconds, simulated and
wall (in lock-step a slow plan holds the clock: counting wall seconds alone, a loaded machine would
end a run that an idle one completes; the reason names the scenes not final, asked of the
ContextManager); a process of the run ended (a
robot: the reason names it, how it ended, and whether the Supervisor recorded its departure); the
scenario's simulated timeout or ``timeout_s`` wall seconds passed; or a signal interrupted it. At
the end the latest Supervisor report is asked for (briefly; if the Supervisor is gone the report
says so and keeps the last one it streamed).

``out_dir`` receives ``report.json`` (fields: README, section "Running a scenario"),
``trajectories.png`` (:mod:`scenarios.picture`), ``run.rrd`` (the Rerun recording; with a viewer or a
URL the world streams there instead, since it records to one sink), ``organisation.xml`` (the
spec, unchanged, as handed to the Supervisor), ``world.json``, ``map.json`` (the robots' map, read by each
robot at setup), ``processes.json`` and ``logs/``.

``launch.py`` wires :func:`add_run_command`: ``run SCENARIO [--out DIR] [--run-id ID] [--realtime
FACTOR | --lockstep] [--viewer | --rerun URL] [--timeout S] [--listen ENDPOINT]``; exit status 0 when
the run completed, 1 otherwise with the reason on stderr, 128 + the signal when interrupted.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from agents import new_id
from agents.commands import standalone
from agents.processes import ProcessGroup, free_port, runs_dir
from agents.protocols import ProtocolError
from agents.transport import Bus, ZenohOptions
from institution.ontology import InstitutionReport
from robot.config import RobotConfig
from scenarios import Entry, load
from scenarios.metrics import Metrics
from scenarios.model import ScenarioError
from scenarios.observer import SUPERVISOR, AclCounter, InstitutionWatch, RunObserver
from scenarios.report import coordination_why, measured
from scenarios.robots import robot_configs, robot_map

MANAGERS = ("context-manager", "role-manager", "goal-manager")
EXIT_OK, EXIT_FAILED = 0, 1
DEFAULT_TIMEOUT_S = 180.0
#: After a robot process died: how long the runner waits for the Supervisor to record the departure.
DEPARTURE_WAIT_S = 5.0
#: Bound on the questions asked at the end of a run (Supervisor report, ContextManager contexts).
QUERY_TIMEOUT_S = 3.0
#: Lock-step: wall seconds a step waits for a robot's command (see _world_flags).
LOCKSTEP_DEADLINE = 60.0


def run_scenario(name_or_path: str | Path | Entry, *, out_dir: str | Path, run_id: str | None = None,
                 realtime: float | None = None, viewer: bool = False, rerun_url: str | None = None,
                 timeout_s: float | None = None, dt: float = 0.05, listen: str | None = None,
                 finish_grace_s: float = 10.0, on_progress: Callable[[str], None] | None = None,
                 on_listening: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the scenario (a name of ``specs/scenarios``, a file, or one loaded) and return the report (also in
    ``out_dir/report.json``). Every process it starts is stopped before it returns or raises.

    ``realtime``: a real-time clock at that factor instead of lock-step. ``viewer`` / ``rerun_url``:
    the world streams to a spawned Rerun viewer / a viewer's URL instead of ``run.rrd``.
    ``timeout_s``: wall seconds (default: the scenario's ``timeouts.wall``, else 180). ``listen``: the
    router's endpoint (default a free loopback port); ``on_listening(endpoint)`` is called once it
    listens. ``on_progress`` gets a line of live progress about once a wall second.
    SIGINT / SIGTERM (when called from the main thread) end the run, not completed."""
    if viewer and rerun_url:
        raise ValueError("give at most one of viewer and rerun_url")
    if realtime is not None and not realtime > 0:
        raise ValueError(f"realtime: the factor must be positive, got {realtime}")
    entry = name_or_path if isinstance(name_or_path, Entry) else load(name_or_path)
    out = Path(out_dir).resolve()  # children get absolute paths: they do not depend on our directory
    out.mkdir(parents=True, exist_ok=True)
    run_id = run_id or f"{entry.name}-{new_id()[:8]}"
    timeout_s = timeout_s or entry.scenario.timeouts.wall or DEFAULT_TIMEOUT_S
    listen = listen or f"tcp/127.0.0.1:{free_port()}"
    started = time.monotonic()
    report: dict[str, Any] = {"scenario": entry.name, "run_id": run_id, "completed": False, "reason": None,
                              "lockstep": realtime is None, "realtime": realtime, "dt": dt, "endpoint": listen}
    run = _Run(entry, out, run_id, listen, realtime, viewer, rerun_url, timeout_s, dt, finish_grace_s,
               report, on_progress, on_listening)
    with ProcessGroup(log_dir=out / "logs") as group:
        run.group = group
        try:
            asyncio.run(run.main())
        except Exception as exc:  # noqa: BLE001 - the report says what went wrong; the processes still go
            report["reason"] = report["reason"] or f"{type(exc).__name__}: {exc}"
        finally:
            with _signals_deferred():
                _stop(group)
    _finish_report(run, started)
    return report


def write_robot_configs(entry: Entry, out: Path, run_id: str, spec_file: Path, *,
                        lockstep: bool = True) -> dict[str, RobotConfig]:
    """The robots' configs, their map written once to ``out/map.json`` (each config names it, absolute):
    inline, a warehouse's walls on every robot's command line could pass Linux's 128 KiB per argument."""
    map_file = (out / "map.json").resolve()
    map_file.write_text(robot_map(entry.scenario).model_dump_json(), encoding="utf-8")
    return robot_configs(entry, entry.spec, run_id, spec_path=spec_file, lockstep=lockstep, map_file=map_file)


def _finish_report(run: _Run, started: float) -> None:
    report, metrics = run.report, run.metrics
    report["sim_time_s"] = metrics.t
    report["wall_time_s"] = round(time.monotonic() - started, 3)
    report.update(measured(metrics, run.acl, run.watch_report))
    if run.institution_error:
        report["institution_error"] = run.institution_error
    report["recording"] = None if (run.viewer or run.rerun_url) else str(run.out / "run.rrd")
    report["rerun"] = "viewer" if run.viewer else run.rerun_url
    report["processes"] = str(run.out / "processes.json")
    try:
        report["picture"] = str(metrics.picture(run.out / "trajectories.png", title=f"{run.entry.name} ({run.run_id})"))
    except Exception as exc:  # noqa: BLE001 - a picture that fails does not lose the report
        report["picture"] = None
        report["picture_error"] = f"{type(exc).__name__}: {exc}"
    (run.out / "report.json").write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")


def _stop(group: ProcessGroup, grace: float = 5.0) -> None:
    """Everything but the router first (so sessions close while their router is still there), then the rest."""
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


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """While the processes are being stopped, a second Ctrl-C must not cut the stop short (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, signal.SIG_IGN) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


class _Run:
    """The state of one run while it is on the bus."""

    def __init__(self, entry: Entry, out: Path, run_id: str, listen: str, realtime: float | None, viewer: bool,
                 rerun_url: str | None, timeout_s: float, dt: float, finish_grace_s: float, report: dict[str, Any],
                 on_progress: Callable[[str], None] | None, on_listening: Callable[[str], None] | None):
        self.entry, self.out, self.run_id, self.listen = entry, out, run_id, listen
        self.realtime, self.viewer, self.rerun_url = realtime, viewer, rerun_url
        self.timeout_s, self.dt, self.finish_grace_s = timeout_s, dt, finish_grace_s
        self.report, self.on_progress, self.on_listening = report, on_progress, on_listening
        self.group: ProcessGroup = None  # type: ignore[assignment]  # set by run_scenario
        self.metrics = Metrics(entry.scenario, run_id)
        self.acl = AclCounter(run_id)
        self.watch: InstitutionWatch | None = None
        self.institution_error: str | None = None
        self.robots: list[str] = []
        self.events: asyncio.Queue[tuple[str, bytes]] = asyncio.Queue()
        self.bus: Bus | None = None
        self.deadline = 0.0

    @property
    def watch_report(self) -> InstitutionReport | None:
        """The latest Supervisor report the runner has (streamed or queried)."""
        return self.watch.report if self.watch is not None else None

    # -- life cycle ------------------------------------------------------------------------------------

    async def main(self) -> None:
        interrupted: list[str] = []
        task = asyncio.current_task()
        assert task is not None

        def interrupt(sig: signal.Signals) -> None:
            if not interrupted:
                interrupted.append(sig.name)
                self.report["reason"] = f"interrupted by {sig.name}"
                self.report["interrupted"] = sig.name
                task.cancel()

        with _on_signals(interrupt):
            try:
                await self._run()
            except asyncio.CancelledError:
                if not interrupted:
                    raise

    async def _run(self) -> None:
        self.deadline = time.monotonic() + self.timeout_s
        s, out, run_id = self.entry.scenario, self.out, self.run_id
        world_file = out / "world.json"
        world_file.write_text(s.to_world().model_dump_json(indent=2), encoding="utf-8")
        spec_file = out / "organisation.xml"
        spec_file.write_text(self.entry.scenario.organisation_path(self.entry.path).read_text(encoding="utf-8"),
                             encoding="utf-8")
        configs = write_robot_configs(self.entry, out, run_id, spec_file, lockstep=self.realtime is None)
        self.robots = list(configs)

        group, router = self.group, self.listen
        try:
            group.spawn_router(router)
        except (RuntimeError, TimeoutError) as exc:
            raise RuntimeError(f"the router could not listen on {router} (the run's entry point, listen): "
                               f"{exc}") from None
        finally:
            self._write_pids()
        if self.on_listening is not None:
            self.on_listening(router)
        options = ZenohOptions(connect=(router,))
        self.bus = bus = Bus.open(options)
        feed = lambda batch: [self.events.put_nowait(item) for item in batch]
        subscribers = [bus.subscribe(key, feed) for key in self.metrics.keys()]
        subscribers.append(bus.subscribe(self.acl.key, self.acl.on_batch))
        follow: asyncio.Task[None] | None = None
        try:
            async with RunObserver("run-observer", run_id).started(bus) as me:
                self.watch = InstitutionWatch(me, on_change=lambda: self.events.put_nowait(("", b"")))
                group.spawn("world", ["python", "-m", "world", "--run-id", run_id, "--connect", router,
                                      "--scenario", str(world_file), "--dt", str(self.dt), *self._world_flags()])
                group.spawn_agent(SUPERVISOR, "institution.supervisor:Supervisor", run_id, options,
                                  json.dumps({"spec": str(spec_file), "connect": [router], "timeout": 60,
                                              "log_dir": str(out / "logs" / "managers"),
                                              "coordination": s.coordination, "timed_paths": s.timed_paths,
                                              "lockstep": self.realtime is None,
                                              "v_max": min(c.v_max for c in configs.values()),
                                              "omega_max": min(c.omega_max for c in configs.values()),
                                              "robots": {r.name: [r.start.x, r.start.y] for r in s.robots},
                                              "map_file": str((out / "map.json").resolve())}))
                self._write_pids()
                await me.presence.wait_for("world", timeout=min(30, self._remaining()))
                for name, config in configs.items():
                    group.spawn_agent(name, "robot:RobotAgent", run_id, options, config.model_dump_json())
                self._write_pids()
                await me.presence.wait_for(SUPERVISOR, *MANAGERS, *configs, timeout=min(60, self._remaining()))
                self.report["ready_wall_s"] = round(self.timeout_s - (self.deadline - time.monotonic()), 3)
                follow = asyncio.create_task(self.watch.follow(timeout=min(30, self._remaining())))
                try:
                    dead = await self._watch_run()
                    await self._conclude(dead)
                finally:
                    follow.cancel()
                    with contextlib.suppress(asyncio.CancelledError):
                        await follow
        finally:
            for sub in subscribers:
                sub.undeclare()
            bus.close()

    def _world_flags(self) -> list[str]:
        # The clock is held while the organisation answers, however long a loaded machine takes (a lock-step
        # run must be the same on every run); a robot that stops answering stops being waited for when its
        # presence goes.
        clock = ["--lockstep", "--deadline", str(LOCKSTEP_DEADLINE)] if self.realtime is None \
            else ["--realtime", str(self.realtime)]
        if self.viewer:
            sink = ["--viewer"]
        elif self.rerun_url:
            sink = ["--rerun", self.rerun_url]
        else:
            sink = ["--rerun-rrd", str(self.out / "run.rrd")]
        return [*clock, *sink]

    def _write_pids(self) -> None:
        pids = {name: p.pid for name, p in self.group.processes.items()}
        (self.out / "processes.json").write_text(json.dumps(pids, indent=2) + "\n", encoding="utf-8")

    def _remaining(self) -> float:
        return max(self.deadline - time.monotonic(), 0.1)

    # -- the run -------------------------------------------------------------------------------------

    async def _watch_run(self) -> list[str]:
        """Until the run ends: returns the processes that ended during it (empty otherwise)."""
        s, metrics, report = self.entry.scenario, self.metrics, self.report
        next_progress = time.monotonic()
        arrived: tuple[float, float] | None = None  # when every robot had arrived: wall and simulated time
        while True:
            if self.on_progress is not None and time.monotonic() >= next_progress:
                self.on_progress(metrics.progress())
                next_progress += 1.0
            await self._take_events(timeout=min(1.0, self._remaining()))
            if metrics.all_arrived:
                arrived = arrived or (time.monotonic(), metrics.t)
                if self.watch is not None and self.watch.finished:
                    report["completed"] = True
                    return []
                if min(time.monotonic() - arrived[0], metrics.t - arrived[1]) >= self.finish_grace_s:
                    report["reason"] = await self._not_finished_reason()
                    return []
            dead = [n for n, p in self.group.processes.items() if p.poll() is not None]
            if dead:
                return dead
            if not metrics.all_arrived and metrics.t > s.timeouts.sim:
                report["reason"] = f"simulated timeout: {s.timeouts.sim} s passed before every robot arrived " \
                                   f"(missing: {metrics.missing()})"
                return []
            if time.monotonic() >= self.deadline:
                report["reason"] = f"wall timeout: {self.timeout_s} s passed (sim {metrics.t:.2f} s), missing: " \
                                   f"{metrics.missing()}" + (
                                       "" if not metrics.all_arrived
                                       else "; every robot arrived but the organisation has not finished")
                return []

    async def _take_events(self, timeout: float) -> None:
        """Wait (bounded) for the next event, then take every one already queued."""
        try:
            first = await asyncio.wait_for(self.events.get(), timeout=timeout)
        except TimeoutError:
            return
        self._handle(*first)
        while not self.events.empty():
            self._handle(*self.events.get_nowait())

    def _handle(self, key: str, payload: bytes) -> None:
        if not key:
            return  # the institution's report changed: the loop looks at it
        self.metrics.on_message(key, payload)

    async def _wait_for(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """Take events (bounded by ``timeout``) until ``predicate()``; returns whether it holds."""
        deadline = time.monotonic() + timeout
        while not predicate():
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            await self._take_events(timeout=left)
        return True

    async def _not_finished_reason(self) -> str:
        assert self.watch is not None
        head = (f"every robot arrived but the organisation did not finish within {self.finish_grace_s:g} s "
                f"(simulated and wall; the Supervisor's report is not finished)")
        try:
            pending = await self.watch.scenes_not_final(self.entry.spec.contextual, timeout=QUERY_TIMEOUT_S)
        except ProtocolError as exc:
            return f"{head}; the ContextManager did not say which scenes are not final: {exc}"
        scenes = ", ".join(f"{scene} (in {context})" for scene, context in pending.items()) or "none (?)"
        return f"{head}: scenes not final: {scenes}"

    async def _conclude(self, dead: list[str]) -> None:
        """The latest Supervisor report, and the reason when processes ended during the run."""
        assert self.watch is not None
        dead_robots = [n for n in dead if n in self.robots]
        if dead_robots:  # the institution notices through presence: give it a moment to say so (bounded)
            await self._wait_for(lambda: all(self.watch.departed(n) for n in dead_robots), DEPARTURE_WAIT_S)
        supervisor = self.group.processes.get(SUPERVISOR)
        if supervisor is not None and supervisor.poll() is not None:
            self.institution_error = (f"the Supervisor is gone (its process ended, {_status(supervisor.returncode)});"
                                      " the institution's part of this report is the last report it streamed")
        elif await self.watch.query_report(timeout=QUERY_TIMEOUT_S) is None:
            self.institution_error = f"{self.watch.error}; the institution's part of this report is the last " \
                                     "report it streamed"
        if dead:
            self.report["completed"] = False
            self.report["reason"] = self._death_reason(dead, dead_robots)
        why = coordination_why(self.watch.report)
        if not self.report["completed"] and why:
            self.report["reason"] = f"{self.report['reason']}; {why}" if self.report["reason"] else why

    def _death_reason(self, dead: list[str], dead_robots: list[str]) -> str:
        parts = []
        for name in dead_robots:
            process = self.group.processes[name]
            part = f"robot process {name} (pid {process.pid}) ended during the run ({_status(process.returncode)})"
            assert self.watch is not None
            if self.watch.departed(name):
                departure = next(d for d in self.watch.report.departures if d.agent == name)  # type: ignore[union-attr]
                part += f"; the institution noticed: the Supervisor recorded its departure (roles {departure.roles})"
            elif self.watch.report is None:
                part += "; whether the institution noticed is unknown (no report from the Supervisor)"
            else:
                part += (f"; the institution did not record its departure within {DEPARTURE_WAIT_S:g} s "
                         "(the Supervisor's report has no departure for it)")
            parts.append(part)
        others = [n for n in dead if n not in dead_robots]
        if others:
            parts.append("process(es) ended during the run: " + ", ".join(
                f"{n} ({_status(self.group.processes[n].returncode)})" for n in sorted(others)))
        return "; ".join(parts) + f" (logs in {self.out / 'logs'})"



def _status(returncode: int | None) -> str:
    if returncode is None:
        return "still running"
    if returncode < 0:
        try:
            return f"killed by {signal.Signals(-returncode).name}"
        except ValueError:
            return f"killed by signal {-returncode}"
    return f"exit status {returncode}"


@contextlib.contextmanager
def _on_signals(callback: Callable[[signal.Signals], None]) -> Iterator[None]:
    """``callback(signal)`` on SIGINT / SIGTERM while the block runs, in the loop (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    loop = asyncio.get_running_loop()
    sigs = (signal.SIGINT, signal.SIGTERM)
    for sig in sigs:
        loop.add_signal_handler(sig, callback, sig)
    try:
        yield
    finally:
        for sig in sigs:
            loop.remove_signal_handler(sig)


# -- command line ------------------------------------------------------------------------------------------


def add_run_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``run SCENARIO ...`` (see the module docstring); ``func(args)`` is the exit status."""
    parser = subparsers.add_parser(
        "run", help="run a scenario end to end (router, world, institution, one process per robot)",
        description="Run a scenario (a name from 'list' or a file): every participant its own process. "
                    "Writes report.json, trajectories.png, run.rrd, processes.json and the logs to --out. "
                    "Exit 0 when every robot reached its goal and every scene is final, 1 otherwise. "
                    "stdout gets one JSON line (scenario, run_id, completed, sim_time_s, wall_time_s, report); "
                    "progress, where the outputs are and the reason go to stderr.")
    from agents.cli import endpoint, number, out_dir, run_id

    parser.add_argument("scenario", metavar="SCENARIO")
    parser.add_argument("--out", default=None, metavar="DIR", type=out_dir,
                        help="output directory (default: runs/<run-id>)")
    parser.add_argument("--run-id", default=None, metavar="ID", type=run_id)
    clock = parser.add_mutually_exclusive_group()
    clock.add_argument("--realtime", type=number, default=None, metavar="FACTOR",
                       help="real-time clock, FACTOR simulated seconds per wall second")
    clock.add_argument("--lockstep", action="store_true",
                       help="the world steps once every robot answered (the default)")
    sink = parser.add_mutually_exclusive_group()
    sink.add_argument("--viewer", action="store_true", help="the world streams to a spawned Rerun viewer "
                                                            "(instead of recording run.rrd)")
    sink.add_argument("--rerun", default=None, metavar="URL", help="the world streams to a running Rerun viewer "
                                                                  "(instead of recording run.rrd)")
    parser.add_argument("--timeout", type=number, default=None, metavar="S",
                        help=f"wall seconds (default: the scenario's, else {DEFAULT_TIMEOUT_S:g})")
    parser.add_argument("--listen", default=None, metavar="ENDPOINT", type=endpoint,
                        help="the run's Zenoh entry point: the router listens there (default a free loopback port)")
    parser.set_defaults(func=cmd_run)
    return parser


def cmd_run(args: argparse.Namespace) -> int:
    say = lambda line: print(line, file=sys.stderr, flush=True)
    # Said here, not raised, so that `python -m scenarios.run` answers as `robotopia run` does.
    if args.realtime is not None and not args.realtime > 0:
        say(f"error: --realtime: the factor must be positive, got {args.realtime:g}")
        return 2
    if args.timeout is not None and not args.timeout > 0:
        say(f"error: --timeout: must be positive, got {args.timeout:g}")
        return 2
    if Path(args.scenario).is_dir():
        say(f"error: {args.scenario}: is a directory; give a scenario name (robotopia list) or a scenario file")
        return 2
    try:
        entry = load(args.scenario)
    except ScenarioError as exc:
        say(f"error: {exc}")
        return 2
    if entry.idle:
        idle = ", ".join(entry.idle[:5]) + (" ..." if len(entry.idle) > 5 else "")
        say(f"error: {entry.path}: robots: {len(entry.idle)} robot(s) would play no role in "
            f"{entry.scenario.organisation!r} and stand still ({idle}): give them roles the organisation "
            "defines (robots[].role) or an organisation with a role for each")
        return 2
    run_id = args.run_id or f"{entry.name}-{new_id()[:8]}"
    out = Path(args.out) if args.out else runs_dir(run_id)
    say(f"run {run_id}: outputs in {out}")

    def listening(endpoint: str) -> None:
        say(f"run {run_id}: zenoh entry point {endpoint} (connect sniff / inject-obstacle / any zenoh program here)")
        say(f"  watch it: python launch.py sniff --run-id {run_id} --connect {endpoint}")

    report = run_scenario(entry, out_dir=out, run_id=run_id, realtime=args.realtime, viewer=args.viewer,
                          rerun_url=args.rerun, timeout_s=args.timeout, listen=args.listen, on_progress=say,
                          on_listening=listening)
    # stdout carries only the machine-readable outcome; the human text is on stderr.
    outcome = {k: report.get(k) for k in ("scenario", "run_id", "completed", "sim_time_s", "wall_time_s")}
    print(json.dumps({**outcome, "report": str(out.resolve() / "report.json")}), flush=True)
    say(f"report: {out / 'report.json'}  picture: {report.get('picture')}  recording: "
        f"{report['recording'] or report['rerun']}")
    if report.get("interrupted"):
        say(f"run interrupted ({report['interrupted']}); every process it started is stopped")
        return 128 + signal.Signals[report["interrupted"]].value
    if not report["completed"]:
        say(f"run did not complete: {report['reason']}")
        return EXIT_FAILED
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    return standalone("python -m scenarios.run", add_run_command, argv=argv)


if __name__ == "__main__":
    sys.exit(main())
