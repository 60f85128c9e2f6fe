"""Does a distribution satisfy the program? (The RoleManager's third duty: "say whether every
required role is played", thesis §4.2.2.)"""

from __future__ import annotations

from collections import defaultdict

from institution.roles.solver import Assignment
from institution.roles.structure import Reading, instantiate
from institution.spec.model import StructuralSpec


def violations(ss: StructuralSpec, a: Assignment, reading: Reading | None = None) -> list[str]:
    """Every broken constraint: unknown slots, a slot held twice by one agent, cardinalities, compatibility."""
    reading = reading or a.compatibility
    st = instantiate(ss)
    index = st.slot_index()
    out = list(st.problems)
    count: dict[int, int] = defaultdict(int)
    mine: dict[str, list[int]] = defaultdict(list)
    for x in a.assignment:
        u = index.get((x.role, x.group))
        if u is None:
            out.append(f"{x.agent} plays '{x.role}' in '{x.group}', which has no such role slot")
        elif u in mine[x.agent]:
            out.append(f"{x.agent} holds '{x.role}' in '{x.group}' twice")
        else:
            mine[x.agent].append(u)
            count[u] += 1
    for u, s in enumerate(st.slots):
        if count[u] < s.min or (s.max is not None and count[u] > s.max):
            out.append(f"'{s.role}' in '{s.group}' is played by {count[u]} agent(s), "
                       f"not {s.min}..{'*' if s.max is None else s.max}")
    for agent, us in mine.items():
        for i, u in enumerate(us):
            for v in us[i + 1:]:
                s, t = st.slots[u], st.slots[v]
                if not st.compatible(s, t, reading):
                    out.append(f"{agent} plays '{s.role}' in '{s.group}' and '{t.role}' in '{t.group}', "
                               f"which are incompatible ({reading} reading)")
    for b in st.agent_bounds():
        n = sum(1 for us in mine.values() if not set(us).isdisjoint(b.slots))
        if n < b.lo or (b.hi is not None and n > b.hi):
            out.append(f"group '{b.group}' has {n} agent(s), not {b.lo}..{'*' if b.hi is None else b.hi}")
    if a.agents_used != len(mine):
        out.append(f"agents_used is {a.agents_used} but {len(mine)} agents play a role")
    return out
