"""Why a role distribution is impossible, said so that a person can act on it.

Two kinds of cause are told apart:

* the specification contradicts itself (``role 'x' in group 'g': min 3 > max 2``, a sub-group
  asked for more instances than it allows, an abstract role that must be played) — found
  while instantiating, before any solving;
* there are too few agents. The message then gives the proven number needed and a set of
  role slots that are pairwise incompatible — the weighted-clique lower bound, i.e. *why*
  that many agents are needed: "... needs at least 6 agents (4 miner + 1 leader + 1 courier
  are pairwise incompatible) but only 5 agents are available" — with, where it differs,
  how many the other compatibility reading would need.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field

from institution.roles.structure import Reading, Slot


@dataclass
class Explanation:
    reasons: list[str]
    needed: int | None = None
    available: int | None = None
    hints: list[str] = field(default_factory=list)

    def __str__(self) -> str:
        lines = self.reasons + [f"hint: {h}" for h in self.hints]
        if len(lines) == 1:
            return lines[0]
        return "\n".join(["no role distribution exists:"] + [f"  - {x}" for x in lines])


class Infeasible(Exception):
    """No role distribution satisfies the specification with the agents given; ``explanation`` says why."""

    def __init__(self, explanation: Explanation) -> None:
        super().__init__(str(explanation))
        self.explanation = explanation


def spec_problems(problems: Sequence[str]) -> Explanation:
    return Explanation(list(problems))


def describe_slots(slots: Sequence[Slot], need: Sequence[int]) -> str:
    """``4 miner + 1 leader`` (one group instance) or ``1 house_owner in each of 20 group instances (...)``."""
    single = len({s.group for s in slots}) == 1
    by_role: dict[tuple[str, int], list[str]] = defaultdict(list)
    for s, n in zip(slots, need):
        by_role[s.role, n].append(s.group)
    parts = []
    for (role, n), groups in sorted(by_role.items(), key=lambda kv: (-kv[0][1] * len(kv[1]), kv[0][0])):
        if single:
            parts.append(f"{n} {role}")
        elif len(groups) == 1:
            parts.append(f"{n} {role} in '{groups[0]}'")
        else:
            shown = ", ".join(groups) if len(groups) <= 3 else f"{groups[0]}, ..., {groups[-1]}"
            parts.append(f"{n} {role} in each of {len(groups)} group instances ({shown})")
    return " + ".join(parts)


def too_few_agents(needed: int, available: int, witness: Sequence[Slot], witness_need: Sequence[int],
                   proven: bool, reading: Reading, scope: str | None, other_reading: int | None) -> Explanation:
    where = f"group '{scope}'" if scope else "the organisation"
    bound = sum(witness_need)
    reason = f"{where} needs {'at least ' if proven else 'about '}{needed} agents"
    if witness and len(witness) > 1:
        why = f"{describe_slots(witness, witness_need)} are pairwise incompatible"
        reason += f" ({why}" + (")" if bound == needed else
                                f", which alone needs {bound}; compatibilities leave no way to do it with fewer than "
                                f"{needed})")
    elif witness:
        reason += f" ({describe_slots(witness, witness_need)}: each needs its own agent)"
    reason += f" but only {available} agent{'s are' if available != 1 else ' is'} available"
    hints = [f"add {needed - available} agent(s), or raise compatibilities / lower the minimum cardinalities "
             "of the roles listed"]
    if other_reading is not None and other_reading != needed:
        other = "group" if reading == "global" else "global"
        hints.append(f"under the '{other}' compatibility reading {other_reading} agent(s) would do "
                     + ("(roles in different group instances never conflict there)" if other == "group"
                        else ""))
    return Explanation([reason], needed, available, [h.rstrip() for h in hints])


def agent_bounds_unmet(reasons: list[str], bounds: Sequence, status: str, reading: Reading) -> Explanation:
    """The agent bounds of groups (``r:min-agents`` / ``r:max-agents``) cannot all be met."""
    if status not in ("INFEASIBLE", "MODEL_INVALID"):
        reasons = reasons or [f"no role distribution meeting the agent bounds was found in time ({status})"]
    if not reasons:
        listed = ", ".join(f"'{b.group}' {b.lo}..{'*' if b.hi is None else b.hi}" for b in bounds)
        reasons = [f"the agent bounds of the groups ({listed}) cannot all be met together with the role "
                   f"cardinalities and compatibilities ({reading} reading)"]
    hints = ["raise r:max-agents / lower r:min-agents of the groups named, or make more of their roles "
             "compatible (or change the role cardinalities)"]
    return Explanation(reasons, hints=hints)
