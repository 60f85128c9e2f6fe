"""The RoleManager's role distribution (thesis §4.2.2): who plays which role in which group instance.

``solve(ss, agents, compatibility=..., previous=...)`` is pure (no I/O, no asyncio). It solves::

    minimise  A(X) = sum_a OR_r x[r,a]                      agents that play at least one role
    s.t.      l_r <= sum_a x[r,a] <= h_r                    each role slot of each group instance
              x[r1,a] x[r2,a] (c[r1,r2] - 1) = 0             incompatible slots never share an agent
              each sub-group instantiated within its cardinality (``min`` times by default)

See :mod:`institution.roles.structure` for the group instance ids, how compatibility is read
(inheritance, one-way compatibilities, ``extends_subgroups``) and the two readings, and
:mod:`institution.roles.cover` for the formulation (bundles of compatible slots over twin
classes, counted by an integer program; the proof that the optimum holds exactly ``l_r``
agents per slot).

Readings — which pairs of slots the incompatibility constraint binds
--------------------------------------------------------------------
* ``"global"`` (default, reading B): all of an agent's slots, in every group instance, must be
  pairwise compatible. An agent that runs two houses' owner roles needs ``house_owner``
  compatible with itself.
* ``"group"`` (reading A): only slots of one group instance; an agent may play in several
  instances freely. The problem then splits per instance, and A(X) is the largest
  instance's optimum (agent k of every instance is the same agent).

The default is ``"global"`` because it is the safe one: a distribution valid under it is
valid under both readings (so under either Moise engine), and for robots, which are in
one place at a time, an unrelated role in another group instance is a real conflict.
``"group"`` gives the smallest organisations (house x20: 2 agents instead of 21).

Agents
------
``agents`` is a list of names (used in that order of preference), a count N (``agent-1`` ..
``agent-N``), or ``None`` (as many as needed, named ``agent-k``). Agents given but not
needed stay idle (they play nothing: the objective counts only agents with a role). Too
few agents raise :class:`~institution.roles.explain.Infeasible` with an explanation.

Stability (``previous=``)
-------------------------
When agents join or leave, every still-present agent keeps each (role, group) it had in
``previous`` that the spec still allows (the instance and role still exist, no more than
``max`` holders, compatible with what it already keeps); only the missing demand is
re-solved: the lexicographic objective is (1) keep everything keepable, (2) fewest agents,
(3) fewest roles added to kept agents — so a departing agent's roles go to idle agents or,
when compatible, to agents already playing, and no one else is reshuffled. If the kept
roles leave too few agents for the rest (or break an agent bound), the distribution is
recomputed from scratch (``stability="reset"``).

Agent bounds (``GroupSpec.agents``, thesis constraint (3))
-----------------------------------------------------------
``l_G <= A(X_G) + sum_i minA(X_Gi) <= h_G``: for every instance of a group whose spec has
``agents``, the number of distinct agents holding at least one slot of the instance or of
its sub-group instances (recursively) lies within the bounds, under either reading. A lower
bound may take extra agents (an agent playing a role of G beyond the role minimums, within
the role maximums); an upper bound may make the problem infeasible, explained per group.
With any bound the organisation is solved as one program (also under ``"group"``, where
an agent's footprint across instances matters); without, exactly as before.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import replace

from pydantic import BaseModel, ConfigDict, Field

from institution.roles.cover import (
    Cover,
    Partial,
    Quotient,
    Vertex,
    incompatible_clique,
    quotient,
    solve_bounded_cover,
    solve_cover,
    witness,
)
from institution.roles.explain import (
    Explanation,
    Infeasible,
    agent_bounds_unmet,
    describe_slots,
    spec_problems,
    too_few_agents,
)
from institution.roles.structure import Reading, Structure, instantiate
from institution.spec.model import StructuralSpec

DEFAULT_READING: Reading = "global"


class RoleAssignment(BaseModel):
    model_config = ConfigDict(frozen=True)

    agent: str
    role: str
    group: str  # group instance id, e.g. "house_group", "houses/house_group[2]"


class Assignment(BaseModel):
    """A role distribution, ready to be sent as JSON."""

    agents_used: int
    assignment: list[RoleAssignment]
    optimal: bool  # proven minimal (for the stability objective when ``previous`` was given)
    solve_s: float
    compatibility: Reading
    lower_bound: int | None = None  # proven lower bound on agents_used (None with ``previous``)
    agents: list[str] = Field(default_factory=list)  # the agents used, in order
    idle: list[str] = Field(default_factory=list)  # agents given but not needed
    groups: list[str] = Field(default_factory=list)  # every group instance
    method: str = "bundles"  # "bundles" (bundle-count program) or "agents" (agent-indexed fallback)
    bundle_types: int = 0  # maximal bundles (or agent columns) in the largest program solved
    stability: str = "none"  # "none" | "kept" | "reset"
    kept: int = 0  # previous (agent, role, group) entries kept
    added: int = 0  # entries not in previous
    removed: int = 0  # entries of still-present agents not kept

    def roles_of(self, agent: str) -> list[RoleAssignment]:
        return [x for x in self.assignment if x.agent == agent]

    def holders(self, role: str, group: str) -> list[str]:
        return [x.agent for x in self.assignment if x.role == role and x.group == group]


def solve(ss: StructuralSpec, agents: Sequence[str] | int | None = None, *,
          compatibility: Reading = DEFAULT_READING, previous: Assignment | None = None,
          time_limit_s: float = 10.0, instances: Mapping[str, int] | None = None,
          max_bundles: int = 100_000) -> Assignment:
    """The role distribution using the fewest agents; raises ``Infeasible`` with a reason when there is none."""
    start = time.perf_counter()
    if compatibility not in ("group", "global"):
        raise ValueError(f"compatibility must be 'group' or 'global', not {compatibility!r}")
    st = instantiate(ss, instances)
    if st.problems:
        raise Infeasible(spec_problems(st.problems))
    pool = _pool(agents, previous)
    kept = _keep(st, compatibility, previous, pool) if previous else {}
    run = _Run(ss, instances, st, compatibility, pool, kept, start + time_limit_s, max_bundles)
    covers = run.distribute()
    if covers is None and kept:  # keeping everything leaves too few agents: start again
        run = _Run(ss, instances, st, compatibility, pool, {}, start + time_limit_s, max_bundles)
        covers = run.distribute()
        run.stability = "reset"
    if covers is None:
        raise Infeasible(run.explain())
    return run.result(covers, previous, time.perf_counter() - start)


class _Pool:
    """Agent names in order of preference: a fixed list, or ``agent-1``, ``agent-2`` ... without end."""

    def __init__(self, names: list[str], bounded: bool) -> None:
        self.names, self.bounded = names, bounded
        self.taken = set(names)

    def __iter__(self) -> Iterator[str]:
        yield from self.names
        k = 0
        while not self.bounded:
            k += 1
            name = f"agent-{k}"
            if name not in self.taken:
                yield name


def _pool(agents: Sequence[str] | int | None, previous: Assignment | None) -> _Pool:
    if isinstance(agents, int) and not isinstance(agents, bool):
        if agents < 0:
            raise ValueError(f"the number of agents must be >= 0, not {agents}")
        return _Pool([f"agent-{k}" for k in range(1, agents + 1)], True)
    if agents is None:
        return _Pool(list(dict.fromkeys(previous.agents + previous.idle)) if previous else [], False)
    names = list(agents)
    if len(set(names)) != len(names):
        raise ValueError("agent names must be distinct")
    return _Pool(names, True)


def _keep(st: Structure, reading: Reading, previous: Assignment, pool: _Pool) -> dict[str, list[int]]:
    """Previous slots of still-present agents the spec still allows, first come first kept."""
    index = st.slot_index()
    present = set(pool.names) if pool.bounded else None
    holders: dict[int, int] = defaultdict(int)
    kept: dict[str, list[int]] = defaultdict(list)
    for x in previous.assignment:
        u = index.get((x.role, x.group))
        if u is None or (present is not None and x.agent not in present):
            continue
        s, mine = st.slots[u], kept[x.agent]
        if (s.max is None or holders[u] < s.max) and u not in mine and all(
                st.compatible(s, st.slots[v], reading) for v in mine):
            mine.append(u)
            holders[u] += 1
    return {a: us for a, us in kept.items() if us}


class _Run:
    """One distribution attempt: split into scopes, cover each, hand bundles to agents."""

    def __init__(self, ss: StructuralSpec, instances: Mapping[str, int] | None, st: Structure, reading: Reading,
                 pool: _Pool, kept: dict[str, list[int]], deadline: float, max_bundles: int) -> None:
        self.ss, self.instances = ss, instances
        self.st, self.reading, self.pool, self.kept = st, reading, pool, kept
        self.instance = {i.id: i for i in st.instances}
        self.deadline, self.max_bundles = deadline, max_bundles
        self.stability = "kept" if kept else "none"
        held = defaultdict(int)
        for us in kept.values():
            for u in us:
                held[u] += 1
        self.need = [max(0, s.min - held[u]) for u, s in enumerate(st.slots)]
        self.room = [None if s.max is None else max(0, s.max - held[u]) for u, s in enumerate(st.slots)]
        self.bounds = st.agent_bounds()
        self.unmet: Cover | None = None  # the cover that found no way to meet the agent bounds
        self.worst: tuple[int, Cover, str | None, list[int]] | None = None  # scope needing most bundles
        self.given: dict[str, list[int]] = {}

    def compatible(self, u: int, v: int) -> bool:
        return self.st.compatible(self.st.slots[u], self.st.slots[v], self.reading)

    def scopes(self) -> list[tuple[str | None, list[int]]]:
        """global: one scope, every slot; group: one per instance (roles of different instances never conflict)."""
        if self.reading == "global" or self.bounds:
            return [(None, list(range(len(self.st.slots))))]
        by_group: dict[str, list[int]] = defaultdict(list)
        for u, s in enumerate(self.st.slots):
            by_group[s.group].append(u)
        return [(i.id, by_group[i.id]) for i in self.st.instances]

    def cover(self, scope: str | None, slots: list[int], cache: dict) -> Cover:
        """Cover one scope's missing demand; vertices are (role, ctx) classes (globally) or slots (per instance)."""
        if self.bounds:
            return self.bounded_cover(slots)
        local = [u for u in slots if self.need[u] > 0]
        partials = []
        for agent, mine in self.kept.items():
            mine = [v for v in mine if scope is None or self.st.slots[v].group == scope]
            if mine:
                cands = [u for u in local if u not in mine
                         and all(self.compatible(u, v) for v in mine)]
                partials.append(Partial(agent, cands))
        key = None
        if scope is not None and not partials:  # identical instances are solved once
            inst = self.instance[scope]
            key = (id(inst.spec), inst.ctx, tuple((self.st.slots[u].role, self.need[u]) for u in slots))
            if key in cache:
                base, base_slots = cache[key]
                return _relabel(base, dict(zip(base_slots, slots)))
        vertices = self._vertices(local)
        cover = solve_cover(vertices, self.compatible, self.need, partials,
                            time_limit_s=max(0.05, self.deadline - time.perf_counter()),
                            max_bundles=self.max_bundles)
        if key is not None:
            cache[key] = (cover, slots)
        return cover

    def bounded_cover(self, slots: list[int]) -> Cover:
        """The whole organisation in one program with its agent bounds (any slot with room may take agents)."""
        local = [u for u in slots if self.need[u] > 0 or self.room[u] is None or self.room[u] > 0]
        partials = [Partial(agent, [u for u in local if u not in mine and all(self.compatible(u, v) for v in mine)],
                            list(mine)) for agent, mine in self.kept.items()]
        label = defaultdict(tuple)
        for k, b in enumerate(self.bounds):
            for u in b.slots:
                label[u] += (k,)
        vertices = [Vertex(v.members, v.kind, label[v.members[0]])
                    for v in self._vertices(local, lambda u: label[u])]
        return solve_bounded_cover(vertices, self.compatible, self.need, self.room,
                                   [(b.lo, b.hi, frozenset(b.slots)) for b in self.bounds], partials,
                                   time_limit_s=max(0.05, self.deadline - time.perf_counter()),
                                   max_bundles=min(self.max_bundles, 20_000))

    def _vertices(self, local: list[int], key=lambda u: None) -> list[Vertex]:
        """Slots of one role and one compatibility context are twins: true if the role is compatible with itself."""
        classes: dict[tuple[str, int, object], list[int]] = defaultdict(list)
        for u in local:
            s = self.st.slots[u]
            classes[s.role, s.ctx, key(u)].append(u)
        return [Vertex(us, "clique" if self.st.roles_compatible(ctx, role, role) else "stable")
                for (role, ctx, _), us in classes.items()]

    def distribute(self) -> list[Cover] | None:
        """Solve every scope and give bundles to agents; ``None`` if the pool runs out."""
        order = {a: k for k, a in enumerate(self.pool.names)}
        used = sorted(self.kept, key=lambda a: order.get(a, len(order)))  # agents already playing
        fresh = (a for a in self.pool if a not in self.kept)
        given: dict[str, list[int]] = defaultdict(list)
        for a, us in self.kept.items():
            given[a] += us
        covers, cache = [], {}
        for scope, slots in self.scopes():
            c = self.cover(scope, slots, cache)  # always a cover (first fit) unless agent bounds are unmet
            if not c.feasible:
                self.unmet = c
                return None
            covers.append(c)
            if self.worst is None or len(c.bundles) > len(self.worst[1].bundles):
                self.worst = (len(c.bundles), c, scope, slots)
            for a, us in c.extras.items():
                given[a] += us
            busy = {a for a, us in self.kept.items() if any(scope is None or self.st.slots[v].group == scope
                                                            for v in us)}
            takers = iter([a for a in used if a not in busy] if scope is not None else [])
            for bundle in c.bundles:
                agent = next(takers, None)
                if agent is None:
                    agent = next(fresh, None)
                    if agent is None:
                        return None
                    used.append(agent)
                given[agent] += bundle
        self.given = dict(given)
        return covers

    def explain(self) -> Explanation:
        """Too few agents: the scope that needs the most, its pairwise-incompatible slots, the other reading."""
        if self.unmet is not None:
            return self.explain_bounds()
        assert self.worst is not None
        _, c, scope, _ = self.worst
        needed = self._needed(self.reading)
        other = self._needed("group" if self.reading == "global" else "global")
        slots = witness(c)
        return too_few_agents(needed, len(self.pool.names), [self.st.slots[u] for u in slots],
                              [self.need[u] for u in slots],
                              c.optimal, self.reading, scope, other)

    def explain_bounds(self) -> Explanation:
        """No distribution meets the agent bounds: for each group, whether its own roles already rule it out."""
        reasons = []
        for b in self.bounds:
            slots = [u for u in b.slots if self.st.slots[u].min > 0]
            mins = [s.min for s in self.st.slots]
            if b.hi is not None and slots:
                q = quotient([Vertex([u], "clique") for u in slots], self.compatible, mins)
                need, chosen = incompatible_clique(q)
                if need > b.hi:
                    ws = [u for w in chosen for u in q.vertices[w].members]
                    slots = describe_slots([self.st.slots[u] for u in ws], [mins[u] for u in ws])
                    reasons.append(f"group '{b.group}' may have at most {b.hi} agent(s) but its roles need {need} "
                                   f"pairwise-incompatible agents ({slots})")
                    continue
            caps = [self.st.slots[u].max for u in b.slots]
            if None not in caps and sum(caps) < b.lo:
                reasons.append(f"group '{b.group}' must have at least {b.lo} agent(s) but its roles can be "
                               f"played by at most {sum(caps)} (the sum of their maximum cardinalities)")
        return agent_bounds_unmet(reasons, self.bounds, self.unmet.status, self.reading)

    def _needed(self, reading: Reading) -> int | None:
        """Agents the spec needs under ``reading`` (no pool limit, no previous)."""
        try:
            return solve(self.ss, None, compatibility=reading, instances=self.instances,
                         time_limit_s=max(0.1, self.deadline - time.perf_counter())).agents_used
        except Infeasible:
            return None

    def result(self, covers: list[Cover], previous: Assignment | None, elapsed: float) -> Assignment:
        order = {a: k for k, a in enumerate(self.pool.names)}
        agents = sorted(self.given, key=lambda a: (order.get(a, len(order)), _natural(a)))
        rows = [RoleAssignment(agent=a, role=self.st.slots[u].role, group=self.st.slots[u].group)
                for a in agents
                for u in sorted(self.given[a], key=lambda u: (self.st.slots[u].group, self.st.slots[u].role))]
        before = {(x.agent, x.role, x.group) for x in previous.assignment} if previous else set()
        now = {(x.agent, x.role, x.group) for x in rows}
        present = set(agents) | set(self.pool.names)
        lb = max((c.lower_bound for c in covers), default=0) if not self.kept else None
        return Assignment(
            agents_used=len(agents), assignment=rows, optimal=all(c.optimal for c in covers), solve_s=elapsed,
            compatibility=self.reading, lower_bound=lb, agents=agents,
            idle=[a for a in self.pool.names if a not in self.given], groups=[i.id for i in self.st.instances],
            method=max((c.method for c in covers), key=["empty", "bundles", "agents", "greedy"].index, default="empty"),
            bundle_types=max((c.bundle_types for c in covers), default=0), stability=self.stability,
            kept=len(before & now), added=len(now - before),
            removed=len({x for x in before if x[0] in present} - now))


def _relabel(cover: Cover, mapping: dict[int, int]) -> Cover:
    """The cover of an identical instance, moved onto this instance's slots (mapped: ``mapping``)."""
    q = cover.quotient
    moved = q and Quotient([Vertex([mapping[u] for u in v.members], v.kind) for v in q.vertices], q.adj, q.need)
    return replace(cover, bundles=[[mapping[u] for u in b] for b in cover.bundles], quotient=moved)


def _natural(name: str) -> tuple:
    head, _, tail = name.rpartition("-")
    return (head, int(tail)) if tail.isdigit() else (name, 0)
