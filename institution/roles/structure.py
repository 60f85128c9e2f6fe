"""A structural specification instantiated: group instances, role slots, and which slots one agent may hold together.

Pure: no solver here, only the organisation turned into the data the role-distribution
program works on.

Group instance ids
------------------
The root group's instance is named by its id (``house_group``). A sub-group's instances
are named ``<parent instance>/<sub-group id>``, followed by ``[i]`` (1-based) when its
cardinality allows more than one instance (``max != 1``), whether or not more than one is
created now, so that an id never changes when the number of instances does:
``houses/house_group[1]``, ``root/team[2]/scouts``.

How many instances
------------------
Each sub-group is instantiated ``min`` times, unless ``instances={"team": 3}`` asks for
another number (which must lie within the cardinality). More instances never lower the
number of agents the program minimises (every instance only adds role demand), so
``min`` is the optimum and nothing ever *needs* more; ``min = 0`` means no instance.

Compatibility
-------------
A slot is a role in one group instance, with the role's cardinality there (two entries
of one role in one group are merged, their bounds added). Two roles are compatible
(one agent may play both) iff some compatibility ``(a, b)`` in force relates them, where

* **inheritance** — a compatibility declared on a role holds for every role that extends
  it, transitively (Moise's house-building declares ``building_company <-> building_company``
  to let one company play bricklayer and roofer): ``r1 ~ r2`` iff ``a in anc*(r1)`` and
  ``b in anc*(r2)`` (or the other way round), ``anc*`` being the role and its ancestors;
* **direction** — a one-way compatibility ``a -> b`` (Moise: an agent playing ``a`` may
  adopt ``b``) allows the pair as much as a two-way one: a distribution has no order of
  adoption, the agent is given ``a`` first;
* **where it holds** — the compatibilities of a group instance are those its spec
  declares plus those of its ancestors declared with ``extends_subgroups``; between two
  different instances, those of either instance;
* **scope** (intra- / inter-group) is not distinguished: which pairs of slots are checked
  at all is the *reading* (below); a compatibility relates its two roles wherever it is
  checked.

A role is incompatible with itself unless a compatibility relates it to itself (or to an
ancestor on both sides): it only matters across instances, as x[r,a] is binary.

Readings (``compatibility=``)
-----------------------------
* ``"group"`` (reading A): the incompatibility constraint binds only two slots of the
  *same* group instance; roles in different instances never conflict.
* ``"global"`` (reading B): every two slots an agent holds, in whatever instances, must
  be compatible.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Literal

from institution.spec.model import Compatibility, GroupSpec, StructuralSpec

Reading = Literal["group", "global"]


@dataclass(frozen=True)
class Slot:
    """Role ``role`` in group instance ``group`` (of spec ``spec``), played by ``min..max`` agents."""

    role: str
    group: str
    spec: str
    min: int
    max: int | None
    ctx: int  # index of the set of compatibilities in force in the instance


@dataclass(frozen=True)
class Instance:
    id: str
    spec: GroupSpec
    ctx: int
    parent: str | None


@dataclass
class Structure:
    """The instantiated organisation: instances, slots, and the compatibility relation."""

    instances: list[Instance]
    slots: list[Slot]
    contexts: list[frozenset[frozenset[str]]]  # per ctx: the declared compatible pairs {a, b}
    ancestors: dict[str, frozenset[str]]
    problems: list[str] = field(default_factory=list)  # spec errors found while instantiating
    _partners: dict[tuple[int, str], frozenset[str]] = field(default_factory=dict, repr=False)

    def roles_compatible(self, ctx: int, r1: str, r2: str) -> bool:
        """``r1 ~ r2`` in context ``ctx``: some declared {a, b} with a in anc*(r1), b in anc*(r2).

        Computed as anc*(r2) ∩ P(r1) != ∅, P(r1) (the partners of r1's ancestors) cached per role.
        """
        partners = self._partners.get((ctx, r1))
        if partners is None:  # P(r1) = every b with {a, b} declared for some a in anc*(r1)
            pairs = self.contexts[ctx]
            mine = self.ancestry(r1)
            partners = frozenset(b for pair in pairs for a in pair if a in mine
                                 for b in (pair - {a} or pair))
            self._partners[ctx, r1] = partners
        return not partners.isdisjoint(self.ancestry(r2))

    def ancestry(self, role: str) -> frozenset[str]:
        return self.ancestors.get(role, frozenset((role,)))

    def compatible(self, s: Slot, t: Slot, reading: Reading) -> bool:
        """May one agent hold slots ``s`` and ``t`` (``s != t``) under ``reading``?"""
        if s.group == t.group:
            return s.role != t.role and self.roles_compatible(s.ctx, s.role, t.role)
        if reading == "group":
            return True
        return self.roles_compatible(s.ctx, s.role, t.role) or (
            s.ctx != t.ctx and self.roles_compatible(t.ctx, s.role, t.role))

    def slot_index(self) -> dict[tuple[str, str], int]:
        return {(s.role, s.group): i for i, s in enumerate(self.slots)}

    def agent_bounds(self) -> list[AgentBound]:
        """Every instance whose spec bounds its agents (``GroupSpec.agents``), with the slots it counts."""
        parent = {i.id: i.parent for i in self.instances}
        within: dict[str, list[int]] = {i.id: [] for i in self.instances}
        for u, s in enumerate(self.slots):
            g: str | None = s.group
            while g is not None:
                within[g].append(u)
                g = parent[g]
        return [AgentBound(i.id, i.spec.id, i.spec.agents.min, i.spec.agents.max, tuple(within[i.id]))
                for i in self.instances if i.spec.agents is not None]


@dataclass(frozen=True)
class AgentBound:
    """``lo <= distinct agents holding a slot of `slots` <= hi``: group instance ``group`` and its sub-groups."""

    group: str
    spec: str
    lo: int
    hi: int | None
    slots: tuple[int, ...]


def ancestors(ss: StructuralSpec) -> dict[str, frozenset[str]]:
    """anc*(r): the role and every role it extends, transitively (cycles tolerated)."""
    out: dict[str, frozenset[str]] = {}
    for rid in ss.roles:
        seen, todo = {rid}, [rid]
        while todo:
            role = ss.roles.get(todo.pop())
            for parent in role.extends if role else []:
                if parent not in seen:
                    seen.add(parent)
                    todo.append(parent)
        out[rid] = frozenset(seen)
    return out


def instantiate(ss: StructuralSpec, instances: Mapping[str, int] | None = None) -> Structure:
    """Create the group instances (``min`` of each sub-group unless ``instances`` says otherwise) and their slots."""
    instances = dict(instances or {})
    contexts: dict[frozenset[frozenset[str]], int] = {}
    out = Structure([], [], [], ancestors(ss))
    if ss.root is None:
        out.problems.append("the structural specification has no root group: there is nothing to distribute")
        return out

    def ctx_of(decls: Iterable[Compatibility]) -> int:
        key = frozenset(frozenset((c.a, c.b)) for c in decls)
        if key not in contexts:
            contexts[key] = len(contexts)
            out.contexts.append(key)
        return contexts[key]

    def visit(spec: GroupSpec, iid: str, parent: str | None, inherited: list[Compatibility]) -> None:
        ctx = ctx_of(inherited + spec.compatibilities)
        bound = spec.agents
        if (bound is not None and bound.max is not None and bound.min > bound.max
                and all(i.spec is not spec for i in out.instances)):  # once per group spec
            out.problems.append(f"group '{spec.id}': min-agents {bound.min} > max-agents {bound.max}")
        out.instances.append(Instance(iid, spec, ctx, parent))
        merged: dict[str, tuple[int, int | None]] = {}
        for slot in spec.roles:
            card, role = slot.cardinality, ss.roles.get(slot.role)
            if card.max is not None and card.min > card.max:
                out.problems.append(f"role '{slot.role}' in group '{spec.id}': min {card.min} > max {card.max}")
            if role is not None and role.abstract and card.min > 0:
                out.problems.append(f"role '{slot.role}' in group '{spec.id}' is abstract (never assigned) "
                                    f"but needs at least {card.min} agent(s)")
            lo, hi = merged.get(slot.role, (0, 0))
            merged[slot.role] = (lo + card.min, None if hi is None or card.max is None else hi + card.max)
        out.slots += [Slot(r, iid, spec.id, lo, hi, ctx) for r, (lo, hi) in merged.items()]
        passed = inherited + [c for c in spec.compatibilities if c.extends_subgroups]
        for sub in spec.subgroups:
            card, gid = sub.cardinality, sub.group.id
            if card.max is not None and card.min > card.max:
                out.problems.append(f"sub-group '{gid}' in group '{spec.id}': "
                                    f"min {card.min} > max {card.max} instances")
            n = instances.get(gid, card.min)
            if not card.admits(n):
                out.problems.append(f"{n} instance(s) of sub-group '{gid}' asked for, but group '{spec.id}' "
                                    f"allows {card.min}..{'*' if card.max is None else card.max}")
            for i in range(1, n + 1):
                visit(sub.group, f"{iid}/{gid}" + ("" if card.max == 1 else f"[{i}]"), iid, passed)

    visit(ss.root, ss.root.id, None, [])
    return out
