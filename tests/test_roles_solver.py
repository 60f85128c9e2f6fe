"""Role distribution (thesis §4.2.2): hand-made organisations whose optimum is known."""

from __future__ import annotations

from pathlib import Path

import pytest

from institution.roles import DEFAULT_READING, Infeasible, solve
from institution.roles.baseline import brute_force, naive
from institution.roles.examples import group, house_group, house_optimum, houses, slot, spec, sub
from institution.roles.verify import violations

READINGS = ["group", "global"]
MOISE = Path(__file__).resolve().parent.parent / "specs" / "examples" / "moise"
HOUSE_XML = MOISE / "jacamo_house-building_house-os.xml"


def check(ss, a, reading):
    assert violations(ss, a, reading) == []


@pytest.mark.parametrize("reading", READINGS)
def test_compatible_roles_share_one_agent(reading):
    ss = spec(group("g", [slot("a", 1), slot("b", 1)], compat=[("a", "b")]))
    a = solve(ss, compatibility=reading)
    check(ss, a, reading)
    assert (a.agents_used, a.optimal) == (1, True)
    assert {(x.agent, x.role, x.group) for x in a.assignment} == {("agent-1", "a", "g"), ("agent-1", "b", "g")}


@pytest.mark.parametrize("reading", READINGS)
def test_incompatible_roles_need_their_own_agents(reading):
    ss = spec(group("g", [slot("a", 3, 4), slot("b", 2, 2)]))
    a = solve(ss, compatibility=reading)
    check(ss, a, reading)
    assert a.agents_used == 5 and a.lower_bound == 5
    with_compat = spec(group("g", [slot("a", 3, 4), slot("b", 2, 2)], compat=[("a", "b")]))
    assert solve(with_compat, compatibility=reading).agents_used == 3


def test_compatibility_is_inherited_and_one_way_suffices():
    parents = {"a": ["p"], "b": ["p"], "c": []}
    ss = spec(group("g", [slot("a", 1), slot("b", 1), slot("c", 1)], compat=[("p", "p")]), parents)
    assert solve(ss).agents_used == 2  # a and b through their parent; c alone
    one_way = spec(group("g", [slot("a", 1), slot("c", 1)], compat=[("p", "c")], bidirectional=False), parents)
    assert solve(one_way).agents_used == 1
    # a compatibility on a child does not hold for its parent
    child_only = spec(group("g", [slot("p", 1), slot("c", 1)], compat=[("a", "c")]), parents)
    assert solve(child_only).agents_used == 2


def _mine():
    """root: leader [1,1]; team x [2,3]: miner [2,2], scout [1,1], miner ~ scout."""
    team = group("team", [slot("miner", 2), slot("scout", 1)], compat=[("miner", "scout")])
    return spec(group("root", [slot("leader", 1)], subgroups=[sub(team, 2, 3)]))


def test_nested_subgroups_use_min_instances_and_name_them():
    ss = _mine()
    a = solve(ss, compatibility="global")
    check(ss, a, "global")
    assert a.groups == ["root", "root/team[1]", "root/team[2]"]
    # leader alone; miners are not compatible with themselves: 2 per team; scouts ride with miners
    assert a.agents_used == 1 + 4
    assert solve(ss, compatibility="global", instances={"team": 3}).agents_used == 1 + 6
    with pytest.raises(Infeasible, match="4 instance"):
        solve(ss, instances={"team": 4})


def test_single_instance_subgroup_has_no_index():
    ss = spec(group("root", [slot("a", 1)], subgroups=[sub(group("crew", [slot("b", 1)]), 1, 1)]))
    assert solve(ss).groups == ["root", "root/crew"]


def test_the_two_readings_differ():
    ss = _mine()
    group_reading = solve(ss, compatibility="group")
    check(ss, group_reading, "group")
    # per instance: root needs 1, each team 2 (2 miners, one also scouting); the same 2 agents serve all
    assert group_reading.agents_used == 2
    assert solve(ss, compatibility="global").agents_used == 5
    assert DEFAULT_READING == "global"


@pytest.mark.parametrize("reading", READINGS)
@pytest.mark.parametrize("k", [1, 3, 20])
def test_house_group_optimum(reading, k):
    ss = houses(k)
    a = solve(ss, compatibility=reading)
    check(ss, a, reading)
    assert a.agents_used == house_optimum(k, reading) and a.optimal
    assert a.solve_s < 1.0


def test_house_group_matches_references():
    for reading in READINGS:
        assert brute_force(house_group(), reading) == 2
        assert brute_force(houses(3), reading) == house_optimum(3, reading)
        ref = naive(houses(3), reading, time_limit_s=5)
        assert ref.optimal and ref.agents_used == house_optimum(3, reading)


def test_house_group_from_the_moise_file():
    loader = pytest.importorskip("institution.spec.loader")
    ss = loader.load_spec(HOUSE_XML).structural
    a = solve(ss, ["owner", "company", "spare"])
    check(ss, a, DEFAULT_READING)
    assert a.agents_used == 2 and a.idle == ["spare"]
    assert [x.role for x in a.roles_of("owner")] == ["house_owner"]
    assert len(a.roles_of("company")) == 8 and a.holders("bricklayer", "house_group") == ["company"]


def test_given_names_are_used_in_order():
    a = solve(house_group(), ["ann", "bob", "cy"])
    assert a.agents == ["ann", "bob"] and a.idle == ["cy"]
    assert solve(house_group(), 4).idle == ["agent-3", "agent-4"]


def test_too_few_agents_says_which_roles_conflict():
    team = group("team", [slot("miner", 4), slot("leader", 1), slot("courier", 1)])
    with pytest.raises(Infeasible) as e:
        solve(spec(team), 5)
    msg = str(e.value)
    assert "needs at least 6 agents" in msg and "only 5 agents are available" in msg
    assert "4 miner + 1 courier + 1 leader are pairwise incompatible" in msg
    assert e.value.explanation.needed == 6 and e.value.explanation.available == 5


def test_too_few_agents_under_global_reading_points_to_the_other_reading():
    with pytest.raises(Infeasible) as e:
        solve(houses(20), 5, compatibility="global")
    msg = str(e.value)
    assert "needs at least 21 agents" in msg and "house_owner in each of 20 group instances" in msg
    assert "'group' compatibility reading 2 agent(s) would do" in msg


def test_too_few_agents_in_one_group_instance_names_it():
    with pytest.raises(Infeasible, match=r"group 'root/team\[1\]' needs at least 2 agents"):
        solve(_mine(), 1, compatibility="group")


def test_contradictory_cardinalities_are_explained():
    with pytest.raises(Infeasible, match=r"role 'x' in group 'g': min 3 > max 2"):
        solve(spec(group("g", [slot("x", 3, 2)])))
    inner = group("crew", [slot("y", 1)])
    with pytest.raises(Infeasible, match=r"sub-group 'crew' in group 'g': min 2 > max 1 instances"):
        solve(spec(group("g", [slot("x", 1)], subgroups=[sub(inner, 2, 1)])))


def test_abstract_role_that_must_be_played_is_explained():
    ss = spec(group("g", [slot("soc", 1)]))
    ss.roles["soc"].abstract = True
    with pytest.raises(Infeasible, match="abstract"):
        solve(ss)


def test_agent_indexed_fallback_agrees():
    for ss, reading in [(_mine(), "global"), (_mine(), "group"), (houses(4), "global"), (house_group(), "global")]:
        a, b = solve(ss, compatibility=reading), solve(ss, compatibility=reading, max_bundles=0)
        check(ss, b, reading)
        assert b.method == "agents" and a.method == "bundles"
        assert (a.agents_used, b.agents_used, b.optimal) == (a.agents_used, a.agents_used, True)


def test_bad_arguments():
    with pytest.raises(ValueError):
        solve(house_group(), compatibility="scoped")  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        solve(house_group(), ["a", "a"])
