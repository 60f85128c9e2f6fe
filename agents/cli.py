"""Command-line helpers shared by every program of the platform and those built on it.

``add_zenoh_arguments(parser)`` adds ``--connect/--listen/--mode/--zenoh-config``; ``zenoh_options(args)``
turns them into :class:`~agents.transport.ZenohOptions`; ``json_object`` reads a ``--config`` value.

The argument types below (``run_id``, ``agent_name``, ``endpoint``, ``positive``, ...) make argparse
refuse a bad value before anything starts: one ``prog: error: argument --x: what is wrong`` line after
the usage, exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import zenoh

from agents import keys
from agents.transport import ZenohOptions, zenoh_error_text

LOG_LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR", "CRITICAL")


def run_id(text: str) -> str:
    """A run id: one key chunk (``agents/keys.py``)."""
    try:
        return keys.check_name(text, "run id")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def agent_name(text: str) -> str:
    try:
        return keys.check_name(text, "agent name")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def endpoint(text: str) -> str:
    """A Zenoh endpoint, ``<protocol>/<address>``, as Zenoh itself parses it."""
    try:
        zenoh.Config().insert_json5("connect/endpoints", json.dumps([text]))
    except zenoh.ZError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a Zenoh endpoint: write <protocol>/<address>, e.g. tcp/127.0.0.1:7447") from None
    return text


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def number(text: str) -> float:
    """A finite float (``nan`` and ``inf`` refused)."""
    return _number(text)


def whole(text: str) -> int:
    """An integer (the sign is the command's business)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None


def positive(text: str) -> float:
    """A finite float > 0."""
    value = _number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def non_negative(text: str) -> float:
    value = _number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must not be negative, got {text}")
    return value


def log_level(text: str) -> str:
    level = text.upper()
    if level not in LOG_LEVELS:
        raise argparse.ArgumentTypeError(f"{text!r} is not a log level: one of {', '.join(LOG_LEVELS)}")
    return level


def zenoh_config_file(text: str) -> Path:
    """A readable Zenoh JSON5 configuration file that Zenoh accepts."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: is a directory, not a Zenoh config file")
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"{text}: no such file")
    try:
        zenoh.Config.from_file(str(path))
    except zenoh.ZError as exc:
        raise argparse.ArgumentTypeError(f"{text}: not a valid Zenoh config file: {zenoh_error_text(exc)}") from None
    except OSError as exc:
        raise argparse.ArgumentTypeError(f"{text}: cannot read it: {exc.strerror}") from None
    return path


def out_dir(text: str) -> Path:
    """A directory to write into: refused if it is a file (created later if it does not exist)."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: exists and is not a directory")
    for parent in path.resolve().parents:
        if parent.exists():
            if not parent.is_dir():
                raise argparse.ArgumentTypeError(f"{text}: {parent} is not a directory")
            break
    return path


def add_zenoh_arguments(parser: argparse.ArgumentParser, default_mode: str = "peer") -> None:
    group = parser.add_argument_group("zenoh")
    group.add_argument("--connect", action="append", default=[], metavar="ENDPOINT", type=endpoint,
                       help="endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)")
    group.add_argument("--listen", action="append", default=None, metavar="ENDPOINT", type=endpoint,
                       help="endpoint to listen on (repeatable; default loopback only)")
    group.add_argument("--mode", choices=("peer", "client", "router"), default=None,
                       help=f"zenoh mode (default {default_mode})")
    group.add_argument("--zenoh-config", type=zenoh_config_file, default=None, metavar="FILE",
                       help="a zenoh JSON5 config file; the flags above override it")


def zenoh_options(args: argparse.Namespace) -> ZenohOptions:
    if args.zenoh_config is not None and not Path(args.zenoh_config).is_file():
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
