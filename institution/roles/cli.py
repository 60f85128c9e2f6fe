"""``roles SPEC [--agents NAMES|N] [--compatibility group|global]``: print the role distribution as JSON.

Exit status 0 with the distribution on stdout, 2 with the explanation on stderr when there
is none (too few agents, a contradictory specification).
"""

from __future__ import annotations

import argparse
import sys

from agents import keys
from agents.cli import positive
from agents.commands import standalone
from institution.roles.solver import DEFAULT_READING


def parse_agents(text: str | None) -> list[str] | int | None:
    """``"5"`` -> 5 agents; ``"ann,bob"`` -> those names; ``None`` -> as many as needed."""
    if text is None:
        return None
    text = text.strip()
    try:
        count = int(text)
    except ValueError:
        pass
    else:
        if count < 1:
            raise argparse.ArgumentTypeError(f"a number of agents must be at least 1, got {count}")
        return count
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError("--agents takes a number or comma-separated names")
    for name in names:
        try:
            keys.check_name(name, "agent name")
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    if len(set(names)) != len(names):
        twice = sorted(n for n in set(names) if names.count(n) > 1)
        raise argparse.ArgumentTypeError(f"agent names must be unique, got {twice} more than once")
    return names


def add_roles_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser("roles", help="compute the role distribution of an organisational specification",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("spec", metavar="SPEC", help="organisational specification file (Moise XML)")
    p.add_argument("--agents", type=parse_agents, default=None, metavar="NAMES|N",
                   help="comma-separated agent names, or a number N (agent-1..agent-N); default: as many as needed")
    p.add_argument("--compatibility", choices=["group", "global"], default=DEFAULT_READING,
                   help="check role compatibility only within a group instance, or across all of an agent's "
                        f"roles (default: {DEFAULT_READING})")
    p.add_argument("--time-limit", type=positive, default=10.0, metavar="S", help="solver time limit in seconds")
    p.set_defaults(func=run_roles)
    return p


def run_roles(args: argparse.Namespace) -> int:
    from institution.roles.explain import Infeasible
    from institution.roles.solver import solve
    from institution.spec.loader import SpecError, load_spec

    try:
        spec = load_spec(args.spec)
    except SpecError as e:
        print(f"error: {spec_problem(args.spec, e)}", file=sys.stderr)
        return 2
    try:
        result = solve(spec.structural, args.agents, compatibility=args.compatibility, time_limit_s=args.time_limit)
    except Infeasible as e:
        print(f"{args.spec}: {e}", file=sys.stderr)
        return 2
    print(result.model_dump_json(indent=2))
    return 0


def spec_problem(path: str, error: Exception) -> str:
    """A :class:`~institution.spec.loader.SpecError` as one line: its first problem at ``file:line``, and how
    to see the others."""
    problems = getattr(error, "problems", None) or []
    if not problems:
        return f"{path}: {error}"
    first = problems[0]
    where = f"{first.file}:{first.line}" if first.line else first.file
    more = "" if len(problems) == 1 else \
        f" (and {len(problems) - 1} more problem(s): robotopia validate {path} lists them)"
    return f"{where}: {first.message}{more}"


def main(argv: list[str] | None = None) -> int:
    return standalone("roles", add_roles_command, argv=argv)


if __name__ == "__main__":
    sys.exit(main())
