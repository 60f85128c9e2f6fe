"""``python -m agents``: run agents, containers of agents, or a router, each in this process.

    python -m agents run agents.examples:PingAgent --name ping --run-id demo --connect tcp/127.0.0.1:7447
    python -m agents run pkg.mod:Worker --name w1 --run-id demo --config @w1.json   # the config from a file
    python -m agents container --run-id demo --agent w1=pkg.mod:Worker --agent w2=pkg.mod:Worker
    python -m agents router --listen tcp/127.0.0.1:7447
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from agents.cli import (
    add_zenoh_arguments,
    agent_name,
    endpoint,
    json_object,
    log_level,
    run_id,
    zenoh_config_file,
    zenoh_options,
)
from agents.runner import AgentSpec, load_class, run, run_agents, run_router
from agents.transport import DEFAULT_ROUTER, BusUnavailable


def _config_text(text: str, what: str) -> str:
    """``@FILE``: the JSON is in that file (a command-line argument is limited to 128 KiB on Linux)."""
    if not text.startswith("@"):
        return text
    path = Path(text[1:])
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ValueError(f"{what}: cannot read {path}: {exc.strerror or exc}") from None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m agents", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--log-level", default="INFO", type=log_level, help="DEBUG, INFO, WARNING ... (default INFO)")
    commands = parser.add_subparsers(dest="command", required=True)

    run_cmd = commands.add_parser("run", help="run one agent in this process")
    run_cmd.add_argument("agent_class", metavar="module:AgentClass")
    run_cmd.add_argument("--name", required=True, type=agent_name)
    run_cmd.add_argument("--run-id", required=True, type=run_id)
    run_cmd.add_argument("--config", default="{}", metavar="JSON|@FILE",
                         help="the agent's configuration (a JSON object, or @FILE: the file holding it)")
    add_zenoh_arguments(run_cmd)

    container = commands.add_parser("container", help="run several agents in this process, on one session")
    container.add_argument("--run-id", required=True, type=run_id)
    container.add_argument("--agent", action="append", required=True, metavar="NAME=module:Class",
                           help="an agent to host (repeatable)")
    container.add_argument("--config", action="append", default=[], metavar="NAME=JSON|NAME=@FILE",
                           help="configuration of agent NAME (repeatable; @FILE: the file holding it)")
    add_zenoh_arguments(container)

    router = commands.add_parser("router", help="run a zenoh router (how the processes of a run meet)")
    router.add_argument("--listen", action="append", default=None, metavar="ENDPOINT", type=endpoint,
                        help=f"endpoint to listen on (default {DEFAULT_ROUTER})")
    router.add_argument("--connect", action="append", default=[], metavar="ENDPOINT", type=endpoint,
                        help="another router to join (multi-host runs)")
    router.add_argument("--zenoh-config", type=zenoh_config_file, default=None, metavar="FILE")

    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level, stream=sys.stderr,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    try:
        if args.command == "router":
            args.mode = "router"
            options = zenoh_options(args)
            endpoints = ", ".join(args.listen or [DEFAULT_ROUTER])
            run(run_router(options, lambda: print(f"router listening on {endpoints}", flush=True)))
            return 0
        if args.command == "run":
            config = json_object(_config_text(args.config, "--config"), "--config")
            specs = [AgentSpec(args.name, args.agent_class, config)]
        else:
            configs = {}
            for item in args.config:
                name, sep, text = item.partition("=")
                if not sep:
                    raise ValueError(f"--config {item!r} must be NAME=JSON")
                configs[name] = json_object(_config_text(text, f"--config for {name}"), f"--config for {name}")
            specs = []
            for item in args.agent:
                name, sep, cls = item.partition("=")
                if not sep:
                    raise ValueError(f"--agent {item!r} must be NAME=module:Class")
                try:
                    agent_name(name)
                except argparse.ArgumentTypeError as exc:
                    raise ValueError(f"--agent {item!r}: {exc}") from None
                specs.append(AgentSpec(name, cls, configs.pop(name, {})))
            if len({spec.name for spec in specs}) != len(specs):
                raise ValueError(f"--agent: agent names must be unique in a container, got {[s.name for s in specs]}")
            if configs:
                raise ValueError(f"--config for unknown agents {sorted(configs)}")
        for spec in specs:
            load_class(spec.cls)  # fail before joining the bus, with the reason
        run(run_agents(specs, args.run_id, zenoh_options(args)))
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except BusUnavailable as exc:
        what = "the router could not listen" if args.command == "router" else "could not join the bus"
        print(f"error: {what}: {exc.reason}", file=sys.stderr)
        return 1
    except ExceptionGroup as failed:  # an agent's setup() or run raised: the traceback for the log, then why
        for error in failed.exceptions:
            logging.getLogger("agents").error("an agent stopped on an error", exc_info=error)
        for error in failed.exceptions:
            why = str(error) if isinstance(error, ValueError) else f"{type(error).__name__}: {error}"
            print(f"error: {why}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
