"""``python -m world``: the simulated world of a run, as one process on the bus.

    python -m world --run-id demo --connect tcp/127.0.0.1:7447 --scenario specs/scene.json --lockstep
    python -m world --run-id demo --connect tcp/127.0.0.1:7447 --realtime 4 --rate 10 --viewer

The recording goes to ``./runs/<run>/world.rrd`` unless ``--rerun-rrd``, ``--viewer`` or ``--rerun URL`` says otherwise.
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import sys
from pathlib import Path

from pydantic import ValidationError

from agents.cli import add_zenoh_arguments, log_level, number, run_id, zenoh_options
from agents.processes import runs_dir
from agents.runner import on_signals, run
from agents.transport import Bus, BusUnavailable, ZenohOptions
from world.process import Settings, WorldProcess, load_scenario, world_from_scenario
from world.recording import Recorder


async def serve(run_id: str, options: ZenohOptions, settings: Settings, scenario: Path | None,
                recorder: Recorder | None) -> None:
    stop = asyncio.Event()
    with on_signals(stop.set):
        bus = Bus.open(options)
        try:
            loaded = load_scenario(scenario)
            await WorldProcess(bus, run_id, world_from_scenario(loaded), settings, recorder,
                               unexpected=loaded.unexpected).run(stop)
        finally:
            bus.close()


PROG = "python -m world"


def scenario_problem(path: Path, exc: Exception) -> str:
    """Why the scenario file cannot be loaded, in one line."""
    if isinstance(exc, ValidationError):
        errors = exc.errors()
        first = errors[0]
        where = ".".join(map(str, first["loc"])) or "(file)"
        if first["type"] == "json_invalid":
            what = f"not valid JSON: {first.get('ctx', {}).get('error', first['msg'])}"
        else:
            what = f"{where}: {first['msg']}"
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        return f"--scenario {path}: {what}{more}"
    if isinstance(exc, IsADirectoryError):
        return f"--scenario {path}: is a directory, not a scenario file"
    if isinstance(exc, FileNotFoundError):
        return f"--scenario {path}: no such file"
    if isinstance(exc, OSError):
        return f"--scenario {path}: cannot read it: {exc.strerror or exc}"
    if isinstance(exc, UnicodeDecodeError):
        return f"--scenario {path}: not a text file ({exc.reason})"
    return f"--scenario {path}: {exc}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--run-id", required=True, type=run_id)
    parser.add_argument("--dt", type=number, default=0.05, help="simulation step [s] (default 0.05)")
    clock = parser.add_mutually_exclusive_group()
    clock.add_argument("--realtime", type=number, default=1.0, metavar="FACTOR",
                       help="real-time clock, FACTOR simulated seconds per wall second (default 1)")
    clock.add_argument("--lockstep", action="store_true",
                       help="advance one step per round of robot commands (or at the deadline)")
    parser.add_argument("--deadline", type=number, default=1.0, metavar="S",
                        help="lock-step: wall seconds to wait for late commands (default 1)")
    parser.add_argument("--rate", type=number, default=20.0, metavar="HZ",
                        help="real time: poses and perceptions per wall second (default 20)")
    parser.add_argument("--no-perception", action="store_true", help="do not publish perceptions")
    parser.add_argument("--scenario", type=Path, default=None, metavar="FILE", help="scenario (JSON)")
    rerun = parser.add_mutually_exclusive_group()
    rerun.add_argument("--rerun-rrd", type=Path, default=None, metavar="PATH", help="save the recording here")
    rerun.add_argument("--viewer", action="store_true", help="spawn a Rerun viewer")
    rerun.add_argument("--rerun", default=None, metavar="URL", help="stream to a running viewer")
    rerun.add_argument("--no-rerun", action="store_true", help="no recording")
    parser.add_argument("--log-level", default="INFO", type=log_level)
    add_zenoh_arguments(parser)
    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    for name, value in (("--dt", args.dt), ("--realtime", args.realtime), ("--rate", args.rate),
                        ("--deadline", args.deadline)):
        if not value > 0:
            parser.error(f"{name} must be positive, got {value}")
    settings = Settings(dt=args.dt, clock="lockstep" if args.lockstep else "realtime", factor=args.realtime,
                        rate=args.rate, deadline=args.deadline, perception=not args.no_perception)
    if args.rerun_rrd is not None and args.rerun_rrd.is_dir():
        parser.error(f"argument --rerun-rrd: {args.rerun_rrd} is a directory; give the path of a .rrd file")
    try:
        options = zenoh_options(args)
    except ValueError as exc:
        parser.error(str(exc))
    try:
        load_scenario(args.scenario)  # fail early, with the file's problem, before joining the bus
    except (ValueError, OSError) as exc:  # pydantic's ValidationError and UnicodeDecodeError are ValueErrors
        print(f"{PROG}: error: {scenario_problem(args.scenario, exc)}", file=sys.stderr)
        return 2
    recorder = None
    if not args.no_rerun:
        rrd = args.rerun_rrd or runs_dir(args.run_id) / "world.rrd"
        recorder = Recorder(args.run_id, rrd=None if (args.viewer or args.rerun) else rrd,
                            viewer=args.viewer, url=args.rerun)
    try:
        run(serve(args.run_id, options, settings, args.scenario, recorder))
    except BusUnavailable as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
