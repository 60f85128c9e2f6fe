"""Robotopia's command line: ``robotopia COMMAND`` (``python launch.py COMMAND`` in a checkout).

    robotopia demo                   a small multi-process agent demo
    robotopia sniff --run-id RUN     every ACL message of a run, live
    robotopia agents --run-id RUN    the agents alive in a run
    robotopia validate SPEC          check an organisational specification (file:line:col problems)
    robotopia roles SPEC [--agents]  the role distribution (JSON)
    robotopia list                   the scenarios (name first: what `run` takes)
    robotopia run SCENARIO [--out DIR] [--run-id ID] [--realtime FACTOR | --lockstep]
                  [--viewer | --rerun URL] [--timeout S] [--listen ENDPOINT]
                                            a scenario end to end; report.json, trajectories.png, run.rrd
    robotopia inject-obstacle --run-id RUN --x X --y Y --radius R [--vx VX --vy VY]
    robotopia generate KIND --robots N --out DIR [--seed S] [--mode MODE] [--coordination mapf|fifo]
                  [--people K] [--no-give-way] [--unexpected K] [--door W]
                                            a scenario (circle, rotation, swap, crossing, warehouse) and
                                            its organisation for N robots
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from agents import Agent, Bus, Performative, ZenohOptions, new_id
from agents.cli import (
    add_zenoh_arguments,
    endpoint,
    number,
    out_dir,
    positive,
    run_id,
    zenoh_options,
)
from agents.presence import Presence, observe
from agents.processes import ProcessGroup, free_port, runs_dir, zenoh_flags
from agents.protocols import contract_net, request, subscribe
from agents.runner import run
from agents.sniffer import sniff
from agents.transport import DEFAULT_ROUTER, BusUnavailable
from robotopia import __version__

DEFAULT_CONNECT = (DEFAULT_ROUTER,)
EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2

#: The commands that look at a run join it as Zenoh clients unless told otherwise (see agents.presence.observe).
OBSERVER_MODE = "client"


class Unreachable(Exception):
    """Nothing answered at the endpoints: the message says where (exit status 1)."""


def _bus_options(args: argparse.Namespace) -> ZenohOptions:
    options = zenoh_options(args)
    connect = options.connect or (() if options.config_file is not None else DEFAULT_CONNECT)
    mode = options.mode or (None if options.config_file is not None else OBSERVER_MODE)
    return ZenohOptions(mode=mode, connect=connect, listen=options.listen, config_file=options.config_file)


def _where(options: ZenohOptions) -> str:
    return ", ".join(options.connect) or f"the endpoints of {options.config_file}"


def _unreachable(options: ZenohOptions, exc: BusUnavailable) -> Unreachable:
    if exc.options.mode == "client":  # observe() asks as a client first: nothing answered there
        return Unreachable(f"no Zenoh router answered at {_where(options)}: is the run up? "
                           "give its entry point with --connect ENDPOINT")
    return Unreachable(f"could not open a Zenoh {exc.options.mode or ''} session: {exc.reason}".replace("  ", " "))


async def _observe(args: argparse.Namespace, **kwargs) -> tuple[Bus, set[str]]:
    options = _bus_options(args)
    try:
        return await observe(options, args.run_id, timeout=args.timeout, **kwargs)
    except BusUnavailable as exc:
        raise _unreachable(options, exc) from None
    except TimeoutError as exc:
        raise Unreachable(f"the run's agents were not all seen from {_where(options)} in "
                          f"{options.mode or 'the config file'}'s mode: {exc}") from None


def cmd_sniff(args: argparse.Namespace) -> int:
    options = _bus_options(args)

    def ready(present: set[str]) -> None:
        print(f"sniffing run {args.run_id!r} via {_where(options)}: {len(present)} agent(s) present"
              + (f" ({', '.join(sorted(present))})" if present else "") + " (Ctrl-C to stop)",
              file=sys.stderr, flush=True)

    try:
        run(sniff(args.run_id, options, as_json=args.json, on_ready=ready, timeout=args.timeout))
    except BusUnavailable as exc:
        raise _unreachable(options, exc) from None
    except KeyboardInterrupt:
        pass
    return EXIT_OK


def cmd_agents(args: argparse.Namespace) -> int:
    async def listing() -> set[str]:
        bus, present = await _observe(args)
        bus.close()
        return present

    for name in sorted(run(listing())):
        print(name)
    return EXIT_OK


def cmd_inject_obstacle(args: argparse.Namespace) -> int:
    """The convenience form of one Zenoh put on ``robotopia/<run>/world/obstacles/add``."""
    from pydantic import ValidationError

    from world import keys as world_keys
    from world.models import ObstacleAdd

    try:
        obstacle = ObstacleAdd(id=args.id or f"injected-{new_id()[:6]}", x=args.x, y=args.y, radius=args.radius,
                               vx=args.vx, vy=args.vy)
    except ValidationError as exc:
        raise ValueError("; ".join(f"--{'.'.join(map(str, e['loc']))}: {e['msg']}" for e in exc.errors())) from None

    async def inject() -> bool:
        bus, _ = await _observe(args)
        try:
            # Seeing the world's presence means our session knows its subscription: the put will reach it.
            await Presence(bus, args.run_id).wait_for("world", timeout=args.timeout)
            bus.put(world_keys.obstacles_add(args.run_id), obstacle.model_dump_json().encode())
            return True
        except TimeoutError:
            return False
        finally:
            bus.close()

    if not run(inject()):
        print(f"error: no world is running in run {args.run_id!r} (waited {args.timeout} s at "
              f"{_where(_bus_options(args))})", file=sys.stderr)
        return EXIT_FAILED
    print(obstacle.model_dump_json())
    return EXIT_OK


def cmd_demo(args: argparse.Namespace) -> int:
    """Router, a ping agent, three bidders in one container, a counter — then talk to all of them.

    What it sets up goes to stderr; what the exchanges gave (the demo's result) to stdout."""
    run_id = args.run_id or f"demo-{new_id()[:6]}"
    endpoint = args.listen or f"tcp/127.0.0.1:{free_port()}"
    log_dir = (Path(args.out) if args.out else runs_dir(run_id)) / "logs"
    agent_options = ZenohOptions(connect=(endpoint,))
    bidders = {"bidder-1": (0, 0), "bidder-2": (5, 5), "bidder-3": (2, 3)}
    say = lambda line: print(line, file=sys.stderr, flush=True)
    say(f"run {run_id}: router on {endpoint}; logs in {log_dir}/")
    say(f"  watch it:  robotopia sniff --run-id {run_id} --connect {endpoint}")
    with ProcessGroup(log_dir=log_dir) as processes:
        try:
            processes.spawn_router(endpoint)
        except (RuntimeError, TimeoutError) as exc:
            raise Unreachable(f"the demo's router could not listen on {endpoint}: {exc}") from None
        processes.spawn_agent("ping", "agents.examples:PingAgent", run_id, agent_options)
        processes.spawn_agent("counter", "agents.examples:Counter", run_id, agent_options, '{"period": 0.2}')
        container = ["python", "-m", "agents", "container", "--run-id", run_id, *zenoh_flags(agent_options)]
        for name, (x, y) in bidders.items():
            container += ["--agent", f"{name}=agents.examples:Bidder", "--config", f'{name}={{"x": {x}, "y": {y}}}']
        processes.spawn("bidders", container)
        say(f"  processes: router, ping, counter, bidders ({', '.join(bidders)}) — pids "
            + ", ".join(str(p.pid) for p in processes.processes.values()))
        try:
            return run(_drive_demo(run_id, agent_options, list(bidders), args.timeout, say))
        except TimeoutError as exc:
            print(f"error: the demo did not finish: {exc} (logs in {log_dir}/)", file=sys.stderr)
            return EXIT_FAILED


async def _drive_demo(run_id: str, options: ZenohOptions, bidders: list[str], timeout: float,
                      say=lambda line: print(line, file=sys.stderr)) -> int:
    bus = Bus.open(options)
    try:
        async with Agent("demo", run_id).started(bus) as me:
            await me.presence.wait_for("ping", "counter", *bidders, timeout=timeout)
            say(f"  alive: {', '.join(sorted(await me.presence.agents()))}")

            started = time.perf_counter()
            pong = await request(me, "ping", "ping", performative=Performative.QUERY_REF, timeout=timeout)
            print(f"  query-ref 'ping' -> {pong.performative.value} {pong.content!r} "
                  f"in {(time.perf_counter() - started) * 1e3:.1f} ms", flush=True)

            services = await me.directory.search("bidder")
            print("  directory: " + ", ".join(f"{s.provider} at ({s.properties['x']}, {s.properties['y']})"
                                              for s in services), flush=True)
            task = {"x": 3, "y": 4}
            result = await contract_net(me, [s.provider for s in services], task, proposal_timeout=timeout)
            offers = ", ".join(f"{p.sender} {p.content:.2f}" for p in result.proposals)
            print(f"  contract net for {json.dumps(task)}: proposals {offers}; awarded to "
                  f"{', '.join(result.winners)} -> {result.results[0].content if result.results else 'no result'}",
                  flush=True)

            async with subscribe(me, "counter", timeout=timeout) as counts:
                values = [(await counts.next(timeout=timeout)).content for _ in range(3)]
            print(f"  subscribed to counter: {values}", flush=True)
        ok = pong.content == "pong" and bool(result.results) and len(values) == 3
        print("demo finished: " + ("every exchange succeeded" if ok else "something went wrong"), flush=True)
        return EXIT_OK if ok else EXIT_FAILED
    finally:
        bus.close()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="robotopia", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"robotopia {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)

    demo = commands.add_parser("demo", help="run a small multi-process agent demo and talk to it")
    demo.add_argument("--run-id", default=None, type=run_id)
    demo.add_argument("--listen", default=None, metavar="ENDPOINT", type=endpoint,
                      help="router endpoint (default a free loopback port)")
    demo.add_argument("--out", default=None, metavar="DIR", type=out_dir, help="where logs go (default runs/<run-id>)")
    demo.add_argument("--timeout", type=positive, default=20.0, help="bound on every wait, in s")
    demo.set_defaults(func=cmd_demo)

    observer_note = (f"It joins the run as a Zenoh {OBSERVER_MODE} (unless --mode says otherwise) at --connect "
                     f"(default {DEFAULT_ROUTER}); exit status 1 when nothing answers there.")
    sniffer = commands.add_parser("sniff", help="print every ACL message of a run, live",
                                  description="Print every ACL message of a run, live, one line each (stdout); "
                                              "the agents present when it starts go to stderr. " + observer_note)
    sniffer.add_argument("--run-id", required=True, type=run_id)
    sniffer.add_argument("--json", action="store_true", help="one JSON object per line")
    sniffer.add_argument("--timeout", type=positive, default=5.0,
                         help="how long to wait for the bus when joining, in s (default 5)")
    add_zenoh_arguments(sniffer, default_mode=OBSERVER_MODE)
    sniffer.set_defaults(func=cmd_sniff)

    inject = commands.add_parser("inject-obstacle", help="add (or move) a disc obstacle in a running world",
                                 description="Add (or move) a disc obstacle in a running world; prints it as JSON. "
                                             + observer_note)
    inject.add_argument("--run-id", required=True, type=run_id)
    inject.add_argument("--x", type=number, required=True)
    inject.add_argument("--y", type=number, required=True)
    inject.add_argument("--radius", type=positive, required=True)
    inject.add_argument("--vx", type=number, default=0.0, help="constant velocity, m/s")
    inject.add_argument("--vy", type=number, default=0.0)
    inject.add_argument("--id", default=None,
                        help="obstacle id (an existing id is moved; default a new one)")
    inject.add_argument("--timeout", type=positive, default=10.0, help="how long to wait for the world, in s")
    add_zenoh_arguments(inject, default_mode=OBSERVER_MODE)
    inject.set_defaults(func=cmd_inject_obstacle)

    alive = commands.add_parser("agents", help="list the agents alive in a run",
                                description="List the agents alive in a run, one name per line. " + observer_note)
    alive.add_argument("--run-id", required=True, type=run_id)
    alive.add_argument("--timeout", type=positive, default=2.0, help="bound on the question, in s (default 2)")
    add_zenoh_arguments(alive, default_mode=OBSERVER_MODE)
    alive.set_defaults(func=cmd_agents)

    from institution.roles.cli import add_roles_command
    from institution.spec.cli import add_validate_command
    from scenarios.cli import add_list_command
    from scenarios.generate import add_generate_command
    from scenarios.run import add_run_command

    add_validate_command(commands)
    add_roles_command(commands)
    add_list_command(commands)
    add_run_command(commands)
    add_generate_command(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:  # bad input: say what, exit 2 like argparse does
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except Unreachable as exc:  # nothing at the endpoint: the input may be right, the bus is not there
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
