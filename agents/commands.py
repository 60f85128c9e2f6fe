"""Sub-commands that live with their feature and plug into the ``robotopia`` command, or run alone.

A feature module defines ``add_X_command(subparsers)`` (registering a parser whose
``func(args)`` returns the exit status); ``robotopia.cli`` adds them all, and the module's
own ``main()`` is ``standalone("python -m module", add_X_command)``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import Any

AddCommand = Callable[[Any], Any]


def standalone(prog: str, *add_commands: AddCommand, argv: list[str] | None = None) -> int:
    """Parse ``argv`` for the given sub-commands only and run the chosen one; a ``ValueError`` (bad input)
    is one line on stderr and exit status 2, as argparse answers its own usage errors."""
    parser = argparse.ArgumentParser(prog=prog)
    commands = parser.add_subparsers(dest="command", required=True)
    for add in add_commands:
        add(commands)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
