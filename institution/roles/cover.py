"""The role-distribution integer program, solved as a multi-cover by bundles of compatible slots.

Why a cover
-----------
Thesis §4.2.2 minimises A(X) = sum_a OR_r x[r,a] subject to l_r <= sum_a x[r,a] <= h_r and
x[r1,a] x[r2,a] (c[r1,r2] - 1) = 0. An agent's roles (its *bundle*) are a set of pairwise
compatible slots, and any subset of a bundle is a bundle. So from any cover in which slot s
is held by >= l_s agents, dropping s from the surplus agents gives exactly l_s holders
(<= h_s) without adding an agent: the optimum is the least number of bundles covering every
slot s at least l_s times, each bundle holding s at most once. The upper bounds h only
matter as l <= h (checked beforehand) and for the agents kept from a previous distribution.

Why it is small
---------------
Slots are first merged into *twin classes*, exactly:

* true twins (compatible with each other, same other compatibilities; e.g. the eight
  building-company roles of a house, or one role, compatible with itself, in twenty group
  instances) form a ``clique`` vertex W: a maximal bundle holding one holds all, so W
  needs max_{u in W} l_u bundles;
* false twins (incompatible with each other, same other compatibilities; e.g. the house
  owners of twenty houses under the global reading) form a ``stable`` vertex: a bundle holds
  at most one of them, so W needs sum_{u in W} l_u bundles;

repeatedly, until no twins are left. Then (the bundle-count program)::

    minimise  sum_C y_C                       y_C in N: agents taking maximal bundle C
    s.t.      f_W = sum_{C ∋ W} y_C           bundles through vertex W
              f_W + E_u >= l_u                for u in W, W a clique vertex
              sum_{u in W} max(0, l_u - E_u) <= f_W     W a stable vertex

over the maximal cliques C of the quotient compatibility graph (any bundle is a subset of
a maximal one, so they suffice); ``E_u`` counts the agents of a previous distribution given
``u`` as an extra role (stability; 0 otherwise). Its LP relaxation is the fractional
weighted colouring number, so CP-SAT proves the optimum at once. Should there be more
than ``max_bundles`` maximal cliques, an agent-indexed model over the same quotient is
used instead, with agents ordered (agent k+1 used => agent k used), a greedy first-fit
hint and the weighted-clique lower bound; should that be too big too, or should nothing be
found in time, the first-fit cover is returned, marked not optimal.

Agent bounds (``GroupSpec.agents``)
-----------------------------------
With bounds ``l_G <= |agents holding a slot of G or of its sub-groups| <= h_G``
(:func:`solve_bounded_cover`), trimming to exactly ``l_u`` holders no longer preserves
optimality (a lower bound may need extra holders, up to ``h_u``) and an agent of a maximal
bundle may have to *not* play in G. So: twins are merged only among slots counted by the
same bounds (``Vertex.label``), bundle types are *all* cliques of the quotient (an agent
holds exactly its type), and per vertex the flow f_W must be realisable within the slot
cardinalities: ``max(l_u - E_u) <= f_W <= sum(h_u - E_u)`` (clique), ``sum max(0, l_u - E_u)
<= f_W <= sum(h_u - E_u)`` (stable). The agents in G are ``sum_{C ∩ G != ∅} y_C`` plus the
kept agents holding (or given) a slot of G. Too many cliques: the agent-indexed model, where
agent k is in G iff it holds a vertex of G. No cover under the bounds: ``feasible=False``.
"""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal

from ortools.sat.python import cp_model

Kind = Literal["clique", "stable"]

#: vertices² x agents above which the agent-indexed fallback is not attempted (about 10 s to build)
MAX_AGENT_MODEL = 2_000_000


@dataclass
class Vertex:
    """A twin class of slots (ids into the caller's slot list)."""

    members: list[int]
    kind: Kind
    label: object = None  # only vertices of one label are merged (the agent bounds counting them)

    def demand(self, need: Sequence[int]) -> int:
        values = [need[u] for u in self.members]
        return max(values) if self.kind == "clique" else sum(values)


@dataclass
class Partial:
    """An agent that already holds slots in the scope and may take some of ``candidates`` as extras."""

    agent: str
    candidates: list[int]
    holds: list[int] = field(default_factory=list)  # the slots it keeps (for agent bounds)


@dataclass
class Quotient:
    vertices: list[Vertex]
    adj: list[int]  # bitsets over vertices: compatible (no self bit)
    need: Sequence[int]
    demand: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.demand = [v.demand(self.need) for v in self.vertices]

    def compatible(self, i: int, j: int) -> bool:
        return bool(self.adj[i] >> j & 1)


@dataclass
class Cover:
    bundles: list[list[int]]  # each a new agent's slots
    extras: dict[str, list[int]]  # slots added to partial agents
    optimal: bool
    lower_bound: int  # proven bound on the number of bundles
    quotient: Quotient | None  # the twin classes solved over (for explanations)
    method: str
    status: str = "OPTIMAL"
    vertices: int = 0
    bundle_types: int = 0
    feasible: bool = True  # False: no cover meets the agent bounds (solve_bounded_cover)


def quotient(vertices: list[Vertex], compatible: Callable[[int, int], bool], need: Sequence[int]) -> Quotient:
    """Build the compatibility graph over ``vertices`` (judged on one member each) and merge twins."""
    n = len(vertices)
    adj = [0] * n
    for i in range(n):
        ui = vertices[i].members[0]
        for j in range(i + 1, n):
            if compatible(ui, vertices[j].members[0]):
                adj[i] |= 1 << j
                adj[j] |= 1 << i
    while True:
        merged = _merge_twins(vertices, adj, "clique") or _merge_twins(vertices, adj, "stable")
        if merged is None:
            return Quotient(vertices, adj, need)
        vertices, adj = merged


def _merge_twins(vertices: list[Vertex], adj: list[int], kind: Kind) -> tuple[list[Vertex], list[int]] | None:
    """One pass merging true (``clique``: same closed neighbourhood) or false (``stable``: same open one) twins."""
    classes: dict[int, list[int]] = defaultdict(list)
    for i, v in enumerate(vertices):
        if v.kind == kind or len(v.members) == 1:
            classes[v.label, adj[i] | (1 << i) if kind == "clique" else adj[i]].append(i)
    groups = [g for g in classes.values() if len(g) > 1]
    if not groups:
        return None
    new_of = list(range(len(vertices)))
    absorbed: set[int] = set()
    for g in groups:
        for i in g[1:]:
            new_of[i] = g[0]
            absorbed.add(i)
    keep = [i for i in range(len(vertices)) if i not in absorbed]
    index = {old: new for new, old in enumerate(keep)}
    out_vertices = []
    for i in keep:
        twins = [j for j in range(len(vertices)) if new_of[j] == i]
        members = [u for j in twins for u in vertices[j].members]
        out_vertices.append(Vertex(members, kind if len(twins) > 1 else vertices[i].kind, vertices[i].label))
    out_adj = []
    for i in keep:
        bits = 0
        for j in _bits(adj[i]):
            target = index[new_of[j]]
            if target != index[i]:
                bits |= 1 << target
        out_adj.append(bits)
    return out_vertices, out_adj


def _bits(x: int) -> list[int]:
    out = []
    while x:
        low = x & -x
        out.append(low.bit_length() - 1)
        x ^= low
    return out


def maximal_cliques(adj: list[int], cap: int) -> list[list[int]] | None:
    """Bron–Kerbosch with pivoting on bitsets; ``None`` once more than ``cap`` are found."""
    out: list[list[int]] = []

    def expand(r: list[int], p: int, x: int) -> bool:
        if not p and not x:
            out.append(r)
            return len(out) <= cap
        pivot = max(_bits(p | x), key=lambda u: (adj[u] & p).bit_count())
        for v in _bits(p & ~adj[pivot]):
            if not expand(r + [v], p & adj[v], x & adj[v]):
                return False
            p &= ~(1 << v)
            x |= 1 << v
        return True

    return out if expand([], (1 << len(adj)) - 1, 0) else None


def incompatible_clique(q: Quotient, time_limit_s: float = 2.0) -> tuple[int, list[int]]:
    """max sum_W demand_W s_W, s_W + s_W' <= 1 for compatible W, W': the lower bound and its vertices."""
    if not q.vertices:
        return 0, []
    m = cp_model.CpModel()
    s = [m.new_bool_var(f"s{i}") for i in range(len(q.vertices))]
    for i in range(len(s)):
        for j in _bits(q.adj[i]):
            if j > i:
                m.add_bool_or([s[i].negated(), s[j].negated()])
    m.maximize(sum(d * v for d, v in zip(q.demand, s)))
    solver = _solver(time_limit_s, workers=1)
    if solver.solve(m) not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return max(q.demand), [q.demand.index(max(q.demand))]
    chosen = [i for i in range(len(s)) if solver.value(s[i])]
    # a feasible (not proven maximal) set is still a valid lower bound: it is pairwise incompatible
    return sum(q.demand[i] for i in chosen), chosen


def greedy_bundles(q: Quotient) -> list[set[int]]:
    """First fit: each vertex, by decreasing demand, joins the first bundles it is compatible with."""
    bundles: list[set[int]] = []
    for w in sorted(range(len(q.vertices)), key=lambda i: -q.demand[i]):
        left = q.demand[w]
        for b in bundles:
            if left and all(q.compatible(w, x) for x in b):
                b.add(w)
                left -= 1
        bundles += [{w} for _ in range(left)]
    return bundles


def solve_cover(vertices: list[Vertex], compatible: Callable[[int, int], bool], need: Sequence[int],
                partials: Sequence[Partial] = (), *, time_limit_s: float = 10.0,
                max_bundles: int = 100_000) -> Cover:
    """Cover slot u ``need[u]`` times with new bundles and extras on ``partials``, fewest bundles first."""
    q = quotient(vertices, compatible, need)
    if not q.vertices:
        return Cover([], {}, True, 0, q, "empty", vertices=0)
    cliques = maximal_cliques(q.adj, max_bundles)
    if cliques is None and len(q.vertices) ** 2 * sum(q.demand) > MAX_AGENT_MODEL:
        # the agent-indexed model would not even be built in time: first fit, not proven
        return Cover(_members(q, greedy_bundles(q), list(need)), {}, False, 0, q, "greedy", "UNKNOWN",
                     len(q.vertices))
    m = cp_model.CpModel()
    extras, coverage_by_extras = _extras(m, partials, compatible, need)
    if cliques is not None:
        method = "bundles"
        y, flow = _bundle_vars(m, cliques, len(q.vertices), [max(q.demand[w] for w in c) for c in cliques])
        n_bundles = sum(y)
    else:
        method = "agents"
        hint = greedy_bundles(q)
        lb, _ = incompatible_clique(q, time_limit_s / 4) if not partials else (0, [])
        z, used = _agent_columns(m, q, len(hint))
        for k in range(len(hint)):
            for w in range(len(q.vertices)):
                m.add_hint(z[w][k], w in hint[k])
        flow = [sum(row) for row in z]
        n_bundles = sum(used)
        if not partials:
            m.add(n_bundles >= lb)
    for w, v in enumerate(q.vertices):
        if v.kind == "clique":
            for u in v.members:
                m.add(flow[w] + coverage_by_extras.get(u, 0) >= need[u])
        else:
            short = [m.new_int_var(0, need[u], f"t{u}") for u in v.members]
            for u, t in zip(v.members, short):
                m.add(t >= need[u] - coverage_by_extras.get(u, 0))
            m.add(sum(short) <= flow[w])
    # fewest new agents first, then fewest roles added to kept agents
    weight = len(extras) + 1
    m.minimize(weight * n_bundles + sum(extras.values()))
    small = cliques is not None and len(cliques) <= 2000
    solver = _solver(time_limit_s, workers=1 if small else 2)
    status = solver.solve(m)
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):  # nothing in time: first fit is always a cover
        bundles = _members(q, greedy_bundles(q), list(need))
        return Cover(bundles, {}, False, 0, q, "greedy", status.name, len(q.vertices))
    chosen, added, got = _read(solver, (cliques, y) if method == "bundles" else (None, z), extras)
    bundles = _members(q, chosen, [need[u] - got[u] for u in range(len(need))])
    # weight * bundles + extras >= bound and extras < weight: bundles >= floor(bound / weight)
    bound = int(solver.best_objective_bound + 1e-6) // weight
    return Cover(bundles, dict(added), status == cp_model.OPTIMAL, bound, q, method, status.name, len(q.vertices),
                 len(cliques) if cliques is not None else len(chosen))


class _TooMany(Exception):
    pass


def all_cliques(adj: list[int], cap: int) -> list[list[int]] | None:
    """Every non-empty clique (each once, increasing); ``None`` once more than ``cap``."""
    out: list[list[int]] = []

    def grow(r: list[int], p: int) -> None:
        for v in _bits(p):
            c = r + [v]
            out.append(c)
            if len(out) > cap:
                raise _TooMany
            grow(c, p & adj[v] & ~((1 << (v + 1)) - 1))

    try:
        grow([], (1 << len(adj)) - 1)
    except _TooMany:
        return None
    return out


def solve_bounded_cover(vertices: list[Vertex], compatible: Callable[[int, int], bool], need: Sequence[int],
                        room: Sequence[int | None], bounds: Sequence[tuple[int, int | None, frozenset[int]]],
                        partials: Sequence[Partial] = (), *, time_limit_s: float = 10.0,
                        max_bundles: int = 20_000, max_agents: int | None = None) -> Cover:
    """Like :func:`solve_cover`, with slot u held by ``need[u]..room[u]`` new agents or extras (``None``:
    unbounded) and, for each ``(lo, hi, slots)`` of ``bounds``, ``lo <= agents holding one of slots <= hi``.

    Vertices must be labelled so that twins are merged only inside the same bounds.
    """
    q = quotient(vertices, compatible, need)
    m = cp_model.CpModel()
    big = sum(need) + sum(lo for lo, _, _ in bounds) + 1
    room_ = [big if r is None else r for r in room]
    extras, ext = _extras(m, partials, compatible, room_)  # kept agents: any slot with room
    in_bound = [[w for w, v in enumerate(q.vertices) if v.members[0] in slots] for _, _, slots in bounds]
    cliques = all_cliques(q.adj, max_bundles) if q.vertices else []
    hint = greedy_bundles(q)
    if cliques is not None:
        method = "bundles"
        y, flow = _bundle_vars(m, cliques, len(q.vertices), [big] * len(cliques))
        n_bundles = sum(y)
        members = [sum(y[j] for j, c in enumerate(cliques) if not set(c).isdisjoint(ws)) for ws in in_bound]
        proven_space = True
    else:
        method = "agents"
        k_max = max(len(hint), sum(need)) + sum(lo for lo, _, _ in bounds)
        proven_space = True
        if max_agents is not None and k_max > max_agents:
            k_max = max_agents
        if len(q.vertices) ** 2 * k_max > MAX_AGENT_MODEL:
            k_max, proven_space = max(len(hint), MAX_AGENT_MODEL // max(1, len(q.vertices) ** 2)), False
        z, used = _agent_columns(m, q, k_max)
        flow = [sum(row) for row in z]
        n_bundles = sum(used)
        members = []
        for ws in in_bound:
            ins = []
            for k in range(k_max):
                b = m.new_bool_var("")
                m.add_max_equality(b, [z[w][k] for w in ws] or [0])
                ins.append(b)
            members.append(sum(ins))
    for w, v in enumerate(q.vertices):
        top = sum(room_[u] for u in v.members) - sum(ext.get(u, 0) for u in v.members)
        m.add(flow[w] <= top)
        if v.kind == "clique":
            for u in v.members:
                m.add(flow[w] + ext.get(u, 0) >= need[u])
        else:
            short = [m.new_int_var(0, need[u], f"t{u}") for u in v.members]
            for u, t in zip(v.members, short):
                m.add(t >= need[u] - ext.get(u, 0))
            m.add(sum(short) <= flow[w])
    for (lo, hi, slots), count in zip(bounds, members):
        for p in partials:
            if not slots.isdisjoint(p.holds):
                count += 1
            else:
                mine = [extras[p.agent, u] for u in p.candidates if (p.agent, u) in extras and u in slots]
                if mine:
                    b = m.new_bool_var("")
                    m.add_max_equality(b, mine)
                    count += b
        m.add(count >= lo)
        if hi is not None:
            m.add(count <= hi)
    weight = len(extras) + 1
    m.minimize(weight * n_bundles + sum(extras.values()))
    solver = _solver(time_limit_s, workers=1 if cliques is not None and len(cliques) <= 2000 else 2)
    status = solver.solve(m)
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return Cover([], {}, False, 0, q, method, status.name, len(q.vertices), feasible=False)
    chosen, added, got = _read(solver, (cliques, y) if method == "bundles" else (None, z), extras)
    lo_ = [max(0, need[u] - got[u]) for u in range(len(need))]
    hi_ = [room_[u] - got[u] for u in range(len(need))]
    bound = int(solver.best_objective_bound + 1e-6) // weight
    return Cover(_members_bounded(q, chosen, lo_, hi_), dict(added), status == cp_model.OPTIMAL and proven_space,
                 bound if proven_space else 0, q, method, status.name, len(q.vertices),
                 len(cliques) if cliques is not None else len(chosen))


def _members_bounded(q: Quotient, chosen: list[set[int]], lo: list[int], hi: list[int]) -> list[list[int]]:
    """Bundles of vertices to bundles of slots: every bundle through W gets at least one of its members,
    member u between ``lo[u]`` and ``hi[u]`` of them (the flow constraints make this possible)."""
    out: list[list[int]] = [[] for _ in chosen]
    for w, v in enumerate(q.vertices):
        through = [k for k, b in enumerate(chosen) if w in b]
        f = len(through)
        if not f:
            continue
        top = f if v.kind == "clique" else None  # a clique member is held at most once per bundle
        n = {u: lo[u] for u in v.members}
        total = sum(n.values())
        for u in v.members:  # raise holders until every bundle through W (clique) / exactly f (stable)
            while total < f and n[u] < hi[u] and (top is None or n[u] < top):
                n[u] += 1
                total += 1
        pos = 0
        for u in v.members:
            for i in range(n[u]):
                k = through[(pos + i) % f] if v.kind == "clique" else through[pos + i]
                out[k].append(u)
            pos = (pos + n[u]) % f if v.kind == "clique" else pos + n[u]
    return [sorted(b) for b in out if b]


def _read(solver: cp_model.CpSolver, columns: tuple, extras: dict[tuple[str, int], cp_model.IntVar]
          ) -> tuple[list[set[int]], dict[str, list[int]], Counter]:
    """The solution: bundles of vertices (from (cliques, y) or (None, z)), extras per kept agent, extras per slot."""
    cliques, var = columns
    if cliques is not None:
        chosen = [set(c) for j, c in enumerate(cliques) for _ in range(solver.value(var[j]))]
    else:
        chosen = [{w for w in range(len(var)) if solver.value(var[w][k])} for k in range(len(var[0]) if var else 0)]
        chosen = [b for b in chosen if b]
    added: dict[str, list[int]] = defaultdict(list)
    for (agent, u), e in extras.items():
        if solver.value(e):
            added[agent].append(u)
    return chosen, added, Counter(u for us in added.values() for u in us)


def _bundle_vars(m: cp_model.CpModel, cliques: list[list[int]], n: int,
                 upper: list[int]) -> tuple[list[cp_model.IntVar], list[cp_model.LinearExpr]]:
    """y_C (agents of bundle type C) and, per vertex, the flow sum_{C ∋ W} y_C."""
    y = [m.new_int_var(0, ub, f"y{j}") for j, ub in enumerate(upper)]
    through: list[list[cp_model.IntVar]] = [[] for _ in range(n)]
    for j, c in enumerate(cliques):
        for w in c:
            through[w].append(y[j])
    return y, [sum(t) for t in through]


def _agent_columns(m: cp_model.CpModel, q: Quotient,
                   k_max: int) -> tuple[list[list[cp_model.IntVar]], list[cp_model.IntVar]]:
    """z[w][k]: agent k holds vertex w (never two incompatible ones); used[k]; agents used in order."""
    z = [[m.new_bool_var(f"z{w}_{k}") for k in range(k_max)] for w in range(len(q.vertices))]
    used = [m.new_bool_var(f"used{k}") for k in range(k_max)]
    for k in range(k_max):
        for w in range(len(q.vertices)):
            m.add_implication(z[w][k], used[k])
            for x in range(w + 1, len(q.vertices)):
                if not q.compatible(w, x):
                    m.add_bool_or([z[w][k].negated(), z[x][k].negated()])
        if k:  # agents are interchangeable: use them in order
            m.add_implication(used[k], used[k - 1])
    return z, used


def witness(cover: Cover, time_limit_s: float = 2.0) -> list[int]:
    """Slots that are pairwise incompatible and need the most agents: why ``cover`` needs so many.

    A stable vertex contributes all its members, a clique vertex its most demanding one.
    """
    q = cover.quotient
    if q is None or not q.vertices:
        return []
    _, chosen = incompatible_clique(q, time_limit_s)
    out = []
    for w in chosen:
        v = q.vertices[w]
        out += list(v.members) if v.kind == "stable" else [max(v.members, key=lambda u: q.need[u])]
    return out


def _extras(m: cp_model.CpModel, partials: Sequence[Partial], compatible: Callable[[int, int], bool],
            need: Sequence[int]) -> tuple[dict[tuple[str, int], cp_model.IntVar], dict[int, cp_model.LinearExpr]]:
    """e[a,u] = 1 iff kept agent a also takes slot u; e[a,u] + e[a,v] <= 1 when u, v are incompatible;
    at most ``need[u]`` of them on u (no point in more holders than needed, or allowed)."""
    extras: dict[tuple[str, int], cp_model.IntVar] = {}
    by_slot: dict[int, list[cp_model.IntVar]] = defaultdict(list)
    for p in partials:
        cands = [u for u in p.candidates if need[u] > 0]
        for u in cands:
            extras[p.agent, u] = var = m.new_bool_var(f"e{p.agent}_{u}")
            by_slot[u].append(var)
        for i, u in enumerate(cands):
            for v in cands[i + 1:]:
                if not compatible(u, v):
                    m.add_bool_or([extras[p.agent, u].negated(), extras[p.agent, v].negated()])
    for u, vs in by_slot.items():
        m.add(sum(vs) <= need[u])
    return extras, {u: sum(vs) for u, vs in by_slot.items()}


def _members(q: Quotient, chosen: list[set[int]], need: list[int]) -> list[list[int]]:
    """Turn bundles of vertices into bundles of slots, each slot given to exactly ``need`` of them.

    A clique vertex's member u goes to the first ``need[u]`` bundles through it (true twins
    sit together); a stable vertex's members share its bundles, one member each.
    """
    chosen = sorted(chosen, key=lambda b: (-len(b), sorted(b)))
    out: list[list[int]] = [[] for _ in chosen]
    for w, v in enumerate(q.vertices):
        through = [k for k, b in enumerate(chosen) if w in b]
        if v.kind == "clique":
            for u in v.members:
                for k in through[:max(0, need[u])]:
                    out[k].append(u)
        else:
            it = iter(through)
            for u in v.members:
                for _ in range(max(0, need[u])):
                    out[next(it)].append(u)
    return [sorted(b) for b in out if b]


def _solver(time_limit_s: float, workers: int) -> cp_model.CpSolver:
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = max(0.01, time_limit_s)
    solver.parameters.num_workers = workers
    return solver
