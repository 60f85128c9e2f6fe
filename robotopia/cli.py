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
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from agents import Agent, Bus, Performative, ZenohOptions, new_id
from agents.cli import add_zenoh_arguments, zenoh_options
from agents.presence import Presence
from agents.processes import ProcessGroup, free_port, runs_dir, zenoh_flags
from agents.protocols import contract_net, request, subscribe
from agents.runner import run
from agents.sniffer import sniff
from agents.transport import DEFAULT_ROUTER
from robotopia import __version__

DEFAULT_CONNECT = (DEFAULT_ROUTER,)


def _bus_options(args: argparse.Namespace) -> ZenohOptions:
    options = zenoh_options(args)
    if not options.connect and options.config_file is None:
        options = ZenohOptions(mode=options.mode, connect=DEFAULT_CONNECT, listen=options.listen)
    return options


def cmd_sniff(args: argparse.Namespace) -> int:
    options = _bus_options(args)
    print(f"sniffing run {args.run_id!r} via {', '.join(options.connect) or 'config file'} (Ctrl-C to stop)",
          file=sys.stderr, flush=True)
    try:
        run(sniff(args.run_id, options, as_json=args.json))
    except KeyboardInterrupt:
        pass
    return 0


def cmd_agents(args: argparse.Namespace) -> int:
    async def listing() -> set[str]:
        bus = Bus.open(_bus_options(args))
        try:
            return await Presence(bus, args.run_id).agents(timeout=args.timeout)
        finally:
            bus.close()

    for name in sorted(run(listing())):
        print(name)
    return 0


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
        bus = Bus.open(_bus_options(args))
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
        print(f"error: no world is running in run {args.run_id!r} (waited {args.timeout} s)", file=sys.stderr)
        return 1
    print(obstacle.model_dump_json())
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """Router, a ping agent, three bidders in one container, a counter — then talk to all of them."""
    run_id = args.run_id or f"demo-{new_id()[:6]}"
    endpoint = args.listen or f"tcp/127.0.0.1:{free_port()}"
    log_dir = (Path(args.out) if args.out else runs_dir(run_id)) / "logs"
    agent_options = ZenohOptions(connect=(endpoint,))
    bidders = {"bidder-1": (0, 0), "bidder-2": (5, 5), "bidder-3": (2, 3)}
    print(f"run {run_id}: router on {endpoint}; logs in {log_dir}/")
    print(f"  watch it:  robotopia sniff --run-id {run_id} --connect {endpoint}")
    with ProcessGroup(log_dir=log_dir) as processes:
        processes.spawn_router(endpoint)
        processes.spawn_agent("ping", "agents.examples:PingAgent", run_id, agent_options)
        processes.spawn_agent("counter", "agents.examples:Counter", run_id, agent_options, '{"period": 0.2}')
        container = ["python", "-m", "agents", "container", "--run-id", run_id, *zenoh_flags(agent_options)]
        for name, (x, y) in bidders.items():
            container += ["--agent", f"{name}=agents.examples:Bidder", "--config", f'{name}={{"x": {x}, "y": {y}}}']
        processes.spawn("bidders", container)
        print(f"  processes: router, ping, counter, bidders ({', '.join(bidders)}) — pids "
              + ", ".join(str(p.pid) for p in processes.processes.values()))
        return run(_drive_demo(run_id, agent_options, list(bidders), args.timeout))


async def _drive_demo(run_id: str, options: ZenohOptions, bidders: list[str], timeout: float) -> int:
    bus = Bus.open(options)
    try:
        async with Agent("demo", run_id).started(bus) as me:
            await me.presence.wait_for("ping", "counter", *bidders, timeout=timeout)
            print(f"  alive: {', '.join(sorted(await me.presence.agents()))}")

            started = time.perf_counter()
            pong = await request(me, "ping", "ping", performative=Performative.QUERY_REF, timeout=timeout)
            print(f"  query-ref 'ping' -> {pong.performative.value} {pong.content!r} "
                  f"in {(time.perf_counter() - started) * 1e3:.1f} ms")

            services = await me.directory.search("bidder")
            print("  directory: " + ", ".join(f"{s.provider} at ({s.properties['x']}, {s.properties['y']})"
                                              for s in services))
            task = {"x": 3, "y": 4}
            result = await contract_net(me, [s.provider for s in services], task, proposal_timeout=timeout)
            offers = ", ".join(f"{p.sender} {p.content:.2f}" for p in result.proposals)
            print(f"  contract net for {json.dumps(task)}: proposals {offers}; awarded to "
                  f"{', '.join(result.winners)} -> {result.results[0].content if result.results else 'no result'}")

            async with subscribe(me, "counter", timeout=timeout) as counts:
                values = [(await counts.next(timeout=timeout)).content for _ in range(3)]
            print(f"  subscribed to counter: {values}")
        ok = pong.content == "pong" and bool(result.results) and len(values) == 3
        print("demo finished: " + ("every exchange succeeded" if ok else "something went wrong"))
        return 0 if ok else 1
    finally:
        bus.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="robotopia", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"robotopia {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)

    demo = commands.add_parser("demo", help="run a small multi-process agent demo and talk to it")
    demo.add_argument("--run-id", default=None)
    demo.add_argument("--listen", default=None, metavar="ENDPOINT", help="router endpoint (default a free loopback port)")
    demo.add_argument("--out", default=None, metavar="DIR", help="where logs go (default runs/<run-id>)")
    demo.add_argument("--timeout", type=float, default=20.0, help="bound on every wait, in s")
    demo.set_defaults(func=cmd_demo)

    sniffer = commands.add_parser("sniff", help="print every ACL message of a run, live")
    sniffer.add_argument("--run-id", required=True)
    sniffer.add_argument("--json", action="store_true", help="one JSON object per line")
    add_zenoh_arguments(sniffer)
    sniffer.set_defaults(func=cmd_sniff)

    inject = commands.add_parser("inject-obstacle", help="add (or move) a disc obstacle in a running world")
    inject.add_argument("--run-id", required=True)
    inject.add_argument("--x", type=float, required=True)
    inject.add_argument("--y", type=float, required=True)
    inject.add_argument("--radius", type=float, required=True)
    inject.add_argument("--vx", type=float, default=0.0, help="constant velocity, m/s")
    inject.add_argument("--vy", type=float, default=0.0)
    inject.add_argument("--id", default=None, help="obstacle id (an existing id is moved; default a new one)")
    inject.add_argument("--timeout", type=float, default=10.0, help="how long to wait for the world, in s")
    add_zenoh_arguments(inject)
    inject.set_defaults(func=cmd_inject_obstacle)

    alive = commands.add_parser("agents", help="list the agents alive in a run")
    alive.add_argument("--run-id", required=True)
    alive.add_argument("--timeout", type=float, default=2.0)
    add_zenoh_arguments(alive)
    alive.set_defaults(func=cmd_agents)

    from institution.roles.cli import add_roles_command
    from institution.spec.cli import add_validate_command
    from scenarios.run import add_run_command
    from scenarios.cli import add_list_command

    add_validate_command(commands)
    add_roles_command(commands)
    add_list_command(commands)
    add_run_command(commands)

    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:  # bad input: say what, exit 2 like argparse does
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
