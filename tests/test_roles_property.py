"""Small random organisations: the solver's optimum equals a brute force's, under both readings."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from institution.roles import Infeasible, solve
from institution.roles.baseline import brute_force
from institution.roles.examples import group, slot, spec, sub
from institution.roles.structure import instantiate
from institution.roles.verify import violations

ROLES = ["r0", "r1", "r2", "r3"]
PARENTS = {"r0": ["p"], "r1": ["p"], "r2": [], "r3": ["q"]}  # p and q are only ever named in compatibilities


@st.composite
def organisations(draw):
    def slots(k):
        roles = draw(st.lists(st.sampled_from(ROLES), min_size=1, max_size=k, unique=True))
        return [slot(r, lo, lo + draw(st.integers(0, 1))) for r in roles for lo in [draw(st.integers(0, 2))]]

    pairs = st.lists(st.tuples(st.sampled_from(ROLES + ["p", "q"]), st.sampled_from(ROLES + ["p", "q"])), max_size=3)
    inner = group("team", slots(2), compat=draw(pairs))
    n = draw(st.integers(0, 2))
    root = group("root", slots(3), compat=draw(pairs), subgroups=[sub(inner, n, n + draw(st.integers(0, 1)))],
                 extends_subgroups=draw(st.booleans()))
    return spec(root, PARENTS)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(organisations(), st.sampled_from(["group", "global"]))
def test_optimum_matches_brute_force(ss, reading):
    demand = sum(s.min for s in instantiate(ss).slots)  # one agent per unit of demand always suffices
    expected = brute_force(ss, reading, limit=demand + 1)
    a = solve(ss, compatibility=reading, time_limit_s=5)
    assert violations(ss, a, reading) == []
    assert a.optimal and a.agents_used == expected
    assert a.lower_bound is not None and a.lower_bound <= a.agents_used
    if expected:
        try:
            solve(ss, expected - 1, compatibility=reading)
            raise AssertionError("one agent fewer than the optimum must be infeasible")
        except Infeasible as e:
            assert e.explanation.needed == expected
