"""Independent references for the role distribution: a naive CP-SAT model and a brute force.

Both read the same :class:`~institution.roles.structure.Structure` (so the same instances and
compatibility relation) but share nothing else with :mod:`institution.roles.cover`: they
check the formulation (twins, bundles, trimming), not the reading of the spec.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from ortools.sat.python import cp_model

from institution.roles.structure import Reading, Structure, instantiate
from institution.spec.model import StructuralSpec


@dataclass
class Reference:
    agents_used: int | None  # None: infeasible (or nothing found in time)
    optimal: bool
    solve_s: float


def naive(ss: StructuralSpec, reading: Reading, agents: int | None = None, time_limit_s: float = 10.0) -> Reference:
    """The textbook model: one boolean per (slot, agent), no symmetry breaking::

        l_s <= sum_a x[s,a] <= h_s;   x[s,a] + x[t,a] <= 1 (s, t incompatible);   u_a >= x[s,a];   min sum_a u_a
    """
    start = time.perf_counter()
    st = instantiate(ss)
    bounds = st.agent_bounds()
    n = agents if agents is not None else sum(s.min for s in st.slots) + sum(b.lo for b in bounds)
    m = cp_model.CpModel()
    x = [[m.new_bool_var(f"x{s}_{a}") for a in range(n)] for s in range(len(st.slots))]
    used = [m.new_bool_var(f"u{a}") for a in range(n)]
    for s, slot in enumerate(st.slots):
        m.add(sum(x[s]) >= slot.min)
        if slot.max is not None:
            m.add(sum(x[s]) <= slot.max)
        for a in range(n):
            m.add_implication(x[s][a], used[a])
    for s in range(len(st.slots)):
        for t in range(s + 1, len(st.slots)):
            if not st.compatible(st.slots[s], st.slots[t], reading):
                for a in range(n):
                    m.add_bool_or([x[s][a].negated(), x[t][a].negated()])
    for b in bounds:  # in[a] = OR_{s in G} x[s,a];  l_G <= sum_a in[a] <= h_G
        inside = []
        for a in range(n):
            v = m.new_bool_var("")
            m.add_max_equality(v, [x[s][a] for s in b.slots] or [0])
            inside.append(v)
        m.add(sum(inside) >= b.lo)
        if b.hi is not None:
            m.add(sum(inside) <= b.hi)
    m.minimize(sum(used))
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = time_limit_s
    solver.parameters.num_workers = 2
    status = solver.solve(m)
    found = status in (cp_model.OPTIMAL, cp_model.FEASIBLE)
    return Reference(int(solver.objective_value) if found else None, status == cp_model.OPTIMAL,
                     time.perf_counter() - start)


def brute_force(ss: StructuralSpec, reading: Reading, limit: int = 12) -> int | None:
    """Smallest k <= ``limit`` such that the slots' demand units can be dealt to k agents; None if none.

    Each slot s is split into l_s units that must go to distinct agents; an agent may not hold
    two incompatible slots. Depth-first, a unit goes to an agent already used or to the next
    new one (agents are interchangeable), for k = 0, 1, 2 ...
    """
    st = instantiate(ss)
    if st.problems:
        return None
    if st.agent_bounds():
        return _brute_force_bounded(st, reading, limit)
    units = [s for s, slot in enumerate(st.slots) for _ in range(slot.min)]
    ok = [[st.compatible(a, b, reading) for b in st.slots] for a in st.slots]
    return next((k for k in range(limit + 1) if _deal(st, units, ok, k)), None)


def _deal(st: Structure, units: list[int], ok: list[list[bool]], k: int) -> bool:
    held: list[list[int]] = []

    def place(i: int) -> bool:
        if i == len(units):
            return True
        s = units[i]
        for agent in held:
            if s not in agent and all(ok[s][t] for t in agent):
                agent.append(s)
                if place(i + 1):
                    return True
                agent.pop()
        if len(held) < k:
            held.append([s])
            if place(i + 1):
                return True
            held.pop()
        return False

    return place(0)


def _brute_force_bounded(st: Structure, reading: Reading, limit: int) -> int | None:
    """With agent bounds: smallest k such that some multiset of k non-empty bundles (sets of pairwise
    compatible slots) holds each slot l..h times and meets every bound. Tiny cases only."""
    n = len(st.slots)
    ok = [[st.compatible(a, b, reading) for b in st.slots] for a in st.slots]
    bundles = [frozenset(u for u in range(n) if mask >> u & 1) for mask in range(1, 1 << n)]
    bundles = [b for b in bundles if all(ok[u][v] for u in b for v in b if u != v)]
    bounds = [(b.lo, b.hi, set(b.slots)) for b in st.agent_bounds()]
    hi = [s.max if s.max is not None else limit for s in st.slots]

    def good(chosen: list[frozenset[int]]) -> bool:
        count = [sum(u in b for b in chosen) for u in range(n)]
        if any(not st.slots[u].min <= count[u] <= hi[u] for u in range(n)):
            return False
        return all(lo <= sum(1 for b in chosen if b & slots) <= (h if h is not None else limit)
                   for lo, h, slots in bounds)

    def search(k: int, start: int, chosen: list[frozenset[int]], count: list[int]) -> bool:
        if len(chosen) == k:
            return good(chosen)
        for i in range(start, len(bundles)):
            b = bundles[i]
            if any(count[u] >= hi[u] for u in b):
                continue
            for u in b:
                count[u] += 1
            chosen.append(b)
            if search(k, i, chosen, count):
                return True
            chosen.pop()
            for u in b:
                count[u] -= 1
        return False

    return next((k for k in range(limit + 1) if search(k, 0, [], [0] * n)), None)
