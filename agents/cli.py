"""Command-line helpers shared by every program of the platform and those built on it.

``add_zenoh_arguments(parser)`` adds ``--connect/--listen/--mode/--zenoh-config``; ``zenoh_options(args)``
turns them into :class:`~agents.transport.ZenohOptions`; ``json_object`` reads a ``--config`` value.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from agents.transport import ZenohOptions


def add_zenoh_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("zenoh")
    group.add_argument("--connect", action="append", default=[], metavar="ENDPOINT",
                       help="endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)")
    group.add_argument("--listen", action="append", default=None, metavar="ENDPOINT",
                       help="endpoint to listen on (repeatable; default loopback only)")
    group.add_argument("--mode", choices=("peer", "client", "router"), default=None,
                       help="zenoh mode (default peer)")
    group.add_argument("--zenoh-config", type=Path, default=None, metavar="FILE",
                       help="a zenoh JSON5 config file; the flags above override it")


def zenoh_options(args: argparse.Namespace) -> ZenohOptions:
    if args.zenoh_config is not None and not args.zenoh_config.is_file():
        raise ValueError(f"--zenoh-config {args.zenoh_config}: no such file")
    return ZenohOptions(
        mode=args.mode,
        connect=tuple(args.connect),
        listen=None if args.listen is None else tuple(args.listen),
        config_file=args.zenoh_config,
    )


def json_object(text: str, what: str) -> dict:
    try:
        value = json.loads(text)
    except ValueError as exc:
        raise ValueError(f"{what} is not valid JSON: {exc}") from None
    if not isinstance(value, dict):
        raise ValueError(f"{what} must be a JSON object, got {type(value).__name__}")
    return value
