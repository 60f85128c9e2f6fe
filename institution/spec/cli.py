"""``validate FILE``: check an organisational specification from the command line.

:func:`add_validate_command` registers the sub-command on any argparse
sub-parsers object (``launch.py`` wires it in); :func:`main` runs it alone:
``python -m institution.spec.cli validate specs/chapter6-planning.xml``.

Exit status 0 with a one-line summary on stdout when the file is valid; 2 with
every problem, one ``file:line:col: message`` per line, on stderr otherwise
(2, like argparse's own usage errors: the input is at fault, not the program).
"""

from __future__ import annotations

import argparse
import sys

from agents.commands import standalone
from institution.spec.model import OrganisationSpec
from institution.spec.validate import all_scenes, validate

EXIT_VALID = 0
EXIT_INVALID = 2


def add_validate_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``validate FILE`` to ``subparsers``; the parsed namespace's ``func(args)`` returns the exit status."""
    parser = subparsers.add_parser(
        "validate", help="check an organisational specification (Moise XML + Robotopia scenes)",
        description="Check an organisational specification: XML syntax, the Moise and Robotopia schemas, "
                    "and its meaning (references, ids, cardinalities, scenes). Prints every problem at once.")
    parser.add_argument("file", metavar="FILE", help="the specification, e.g. specs/chapter6-planning.xml")
    parser.set_defaults(func=cmd_validate)
    return parser


def cmd_validate(args: argparse.Namespace) -> int:
    spec, problems = validate(args.file)
    if problems or spec is None:
        for problem in problems:
            print(problem, file=sys.stderr)
        print(f"{args.file}: {len(problems)} problem(s)", file=sys.stderr)
        return EXIT_INVALID
    print(summary(spec))
    return EXIT_VALID


def summary(spec: OrganisationSpec) -> str:
    """What a valid specification holds, in one line."""
    ss, fs, sc = spec.structural, spec.functional, spec.contextual
    groups = len(ss.root.walk()) if ss.root else 0
    goals = sum(len(s.root.walk()) for s in fs.schemes.values())
    missions = sum(len(s.missions) for s in fs.schemes.values())
    scenes = all_scenes(sc.scenes)
    contexts = sum(len(s.contexts) for s in scenes)
    transitions = sum(len(s.transitions) for s in scenes)
    return (f"{spec.source}: valid organisation '{spec.id}': {len(ss.roles)} roles, {groups} groups; "
            f"{len(fs.schemes)} schemes, {goals} goals, {missions} missions; "
            f"{len(scenes)} scenes, {contexts} contexts, {transitions} transitions; "
            f"{len(spec.normative.norms)} norms")


def main(argv: list[str] | None = None) -> int:
    return standalone("python -m institution.spec.cli", add_validate_command, argv=argv)


if __name__ == "__main__":
    sys.exit(main())
