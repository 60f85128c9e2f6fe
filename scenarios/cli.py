"""``list``: the scenarios of ``specs/scenarios/``, one per line, name first (the name ``run`` takes).

:func:`add_list_command` registers the sub-command on any argparse sub-parsers object (``launch.py``
wires it in); :func:`main` runs it alone: ``python -m scenarios.cli list``.

Each line is ``NAME  MODE  ROBOTS  TITLE`` (space-aligned columns). Exit status 0 when every file
loads; 2 when one does not, with each problem as ``file: field: message`` on stderr (2, like
argparse's usage errors: the input is at fault) — the good scenarios are still listed. Warnings
(e.g. robots the organisation gives no role) go to stderr without changing the status.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents.commands import standalone
from scenarios.catalogue import SCENARIO_DIR, discover

EXIT_OK = 0
EXIT_INVALID = 2


def add_list_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``list [--dir DIR]``; the parsed namespace's ``func(args)`` returns the exit status."""
    parser = subparsers.add_parser(
        "list", help="list the scenarios (name first: the name is what run takes)",
        description="List the scenarios of specs/scenarios/, one per line: name, mode, robot count, title. "
                    "Every file is checked (fields, geometry, organisation); broken ones are reported on stderr.")
    parser.add_argument("--dir", default=str(SCENARIO_DIR), metavar="DIR",
                        help="where the scenario files are (default: specs/scenarios)")
    parser.set_defaults(func=cmd_list)
    return parser


def cmd_list(args: argparse.Namespace) -> int:
    directory = Path(args.dir)
    if not directory.is_dir():
        what = "is not a directory" if directory.exists() else "no such directory"
        print(f"error: --dir {args.dir}: {what} (the scenarios are *.json files in a directory, "
              f"default {SCENARIO_DIR})", file=sys.stderr)
        return EXIT_INVALID
    entries, errors = discover(directory)
    if not entries and not errors:
        print(f"{args.dir}: no scenario files (*.json) there", file=sys.stderr)
    rows = [(e.name, e.scenario.mode, f"{len(e.scenario.robots)} robots", e.scenario.title) for e in entries]
    widths = [max((len(r[k]) for r in rows), default=0) for k in range(3)]
    for row in rows:
        print("  ".join(cell.ljust(w) for cell, w in zip(row, widths)) + "  " + row[3])
    for entry in entries:
        for warning in entry.warnings:
            print(f"{entry.path}: warning: {warning}", file=sys.stderr)
    for error in errors:
        print(error, file=sys.stderr)
    if errors:
        print(f"{len(errors)} scenario file(s) could not be loaded", file=sys.stderr)
        return EXIT_INVALID
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    return standalone("python -m scenarios.cli", add_list_command, argv=argv)


if __name__ == "__main__":
    sys.exit(main())
