"""Agent bounds of groups (GroupSpec.agents, thesis §4.2.2 constraint (3)) in the role distribution."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from institution.roles.baseline import brute_force, naive
from institution.roles.examples import group, houses, slot, spec, sub
from institution.roles.explain import Infeasible
from institution.roles.solver import solve
from institution.roles.verify import violations
from institution.spec.model import Cardinality, GroupSpec

READINGS = ["global", "group"]


def bounded(g: GroupSpec, lo: int = 0, hi: int | None = None) -> GroupSpec:
    return g.model_copy(update={"agents": Cardinality(min=lo, max=hi)})


def agents_in(a, prefix: str) -> set[str]:
    return {x.agent for x in a.assignment if x.group == prefix or x.group.startswith(prefix + "/")}


@pytest.mark.parametrize("reading", READINGS)
def test_min_agents_forces_more_agents_than_the_roles(reading: str) -> None:
    # boss and worker compatible: one agent would do; min-agents 3 forces two more workers (worker max 3)
    ss = spec(bounded(group("team", [slot("boss", 1), slot("worker", 1, 3)], compat=[("boss", "worker")]), lo=3))
    a = solve(ss, compatibility=reading)
    assert a.agents_used == 3 and a.optimal
    assert violations(ss, a) == []
    assert len(a.holders("worker", "team")) >= 2


@pytest.mark.parametrize("reading", READINGS)
def test_max_agents_infeasible_with_a_reason(reading: str) -> None:
    ss = spec(bounded(group("team", [slot("a", 1), slot("b", 2), slot("c", 1)]), hi=3))
    with pytest.raises(Infeasible) as err:
        solve(ss, compatibility=reading)
    text = str(err.value)
    assert "group 'team' may have at most 3 agent(s) but its roles need 4 pairwise-incompatible agents" in text
    assert "2 b" in text and "1 a" in text and "1 c" in text


def test_min_agents_above_role_capacity_is_explained() -> None:
    ss = spec(bounded(group("team", [slot("a", 1, 2)]), lo=3))
    with pytest.raises(Infeasible, match="at least 3 agent.*at most 2"):
        solve(ss)


def test_min_above_max_agents_is_a_spec_problem() -> None:
    with pytest.raises(Infeasible, match="min-agents 4 > max-agents 2"):
        solve(spec(bounded(group("team", [slot("a", 1)]), lo=4, hi=2)))


def test_max_agents_changes_who_plays_but_not_the_count() -> None:
    # leader incompatible with everything; x and y compatible: 2 agents; team allows 2
    ss = spec(bounded(group("team", [slot("leader", 1), slot("x", 1), slot("y", 1)], compat=[("x", "y")]), hi=2))
    a = solve(ss)
    assert a.agents_used == 2 and violations(ss, a) == []


@pytest.mark.parametrize("reading", READINGS)
def test_nested_subgroup_agents_count_toward_the_parent(reading: str) -> None:
    # scouts: 2 pairwise-incompatible roles (2 agents); root's boss is compatible with nothing in its group
    # and, globally, with nothing at all: 3 agents in root globally, 2 under the group reading
    n = 3 if reading == "global" else 2
    scouts = group("scouts", [slot("s1", 1, 3), slot("s2", 1)])
    ss = spec(bounded(group("root", [slot("boss", 1)], subgroups=[sub(scouts, 1, 1)]), hi=n - 1))
    with pytest.raises(Infeasible, match=f"group 'root' may have at most {n - 1} agent.*need {n} pairwise"):
        solve(ss, compatibility=reading)
    ss = spec(bounded(group("root", [slot("boss", 1)], subgroups=[sub(scouts, 1, 1)]), hi=n))
    a = solve(ss, compatibility=reading)
    assert a.agents_used == n and violations(ss, a) == []
    # min-agents n+1 on root: one more agent, and it can only come from scouts' s1 (max 3 holders)
    ss = spec(bounded(group("root", [slot("boss", 1)], subgroups=[sub(bounded(scouts, hi=3), 1, 1)]), lo=n + 1))
    a = solve(ss, compatibility=reading)
    assert a.agents_used == n + 1 and a.optimal and violations(ss, a) == []
    assert len(agents_in(a, "root/scouts")) == 3 if reading == "global" else len(agents_in(a, "root")) == 3
    # the sub-group's bound caps the parent's: boss 1 + scouts at most 2 < 4
    ss = spec(bounded(group("root", [slot("boss", 1)], subgroups=[sub(bounded(scouts, hi=2), 1, 1)]), lo=4))
    with pytest.raises(Infeasible):
        solve(ss, compatibility=reading)


def test_group_reading_spreads_agents_over_instances_for_a_lower_bound() -> None:
    # two instances of a 1-role group; group reading would reuse one agent, min-agents 2 on root forbids it
    ss = spec(bounded(group("root", [], subgroups=[sub(group("cell", [slot("r", 1)]), 2, 2)]), lo=2))
    a = solve(ss, compatibility="group")
    assert a.agents_used == 2 and violations(ss, a) == []
    ss = spec(group("root", [], subgroups=[sub(bounded(group("cell", [slot("r", 1)]), lo=1, hi=1), 2, 2)]))
    assert solve(ss, compatibility="group").agents_used == 1


def test_house_bounds() -> None:
    ss = houses(3)
    root = bounded(ss.root, lo=6)
    a = solve(ss.model_copy(update={"root": root}), compatibility="group")
    assert a.agents_used == 6 and a.optimal
    assert violations(ss.model_copy(update={"root": root}), a) == []


def test_stability_with_bounds() -> None:
    g = bounded(group("team", [slot("boss", 1), slot("worker", 2, 4)], compat=[("boss", "worker")]), lo=3, hi=4)
    ss = spec(g)
    first = solve(ss, ["a", "b", "c", "d"])
    assert first.agents_used == 3 and violations(ss, first) == []
    gone = first.agents[0]
    rest = [x for x in ["a", "b", "c", "d"] if x != gone]
    again = solve(ss, rest, previous=first)
    assert violations(ss, again) == [] and again.agents_used == 3
    assert again.stability == "kept"
    for x in first.assignment:  # every still-present agent keeps its roles
        if x.agent != gone:
            assert x in again.assignment


ROLES = ["p", "q", "r"]


@st.composite
def small_orgs(draw):
    def roles(prefix: str):
        out = []
        for r in draw(st.lists(st.sampled_from(ROLES), min_size=1, max_size=2, unique=True)):
            lo = draw(st.integers(0, 2))
            out.append(slot(prefix + r, lo, draw(st.sampled_from([lo, lo + 1]))))
        return out

    def bound():
        if not draw(st.booleans()):
            return None
        lo = draw(st.integers(0, 3))
        return Cardinality(min=lo, max=draw(st.sampled_from([None, lo, lo + 1, lo + 2])))

    inner_roles = roles("i")
    outer_roles = roles("o")
    names = [s.role for s in inner_roles + outer_roles]
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i:] if draw(st.booleans())]
    inner = group("inner", inner_roles).model_copy(update={"agents": bound()})
    outer = group("outer", outer_roles, compat=pairs, subgroups=[sub(inner, 1, 1)],
                  extends_subgroups=True).model_copy(update={"agents": bound()})
    return spec(outer)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_orgs(), st.sampled_from(READINGS))
def test_agrees_with_brute_force(ss, reading: str) -> None:
    expected = brute_force(ss, reading, limit=8)
    assert naive(ss, reading).agents_used == expected
    try:
        a = solve(ss, compatibility=reading)
    except Infeasible:
        assert expected is None
        return
    assert a.agents_used == expected and a.optimal
    assert violations(ss, a) == []
