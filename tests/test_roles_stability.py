"""Agents joining and leaving: still-present agents keep their roles; only the missing ones move."""

from __future__ import annotations

from institution.roles import Assignment, RoleAssignment, solve
from institution.roles.examples import group, houses, slot, spec
from institution.roles.verify import violations


def entries(a: Assignment, agent: str) -> set[tuple[str, str]]:
    return {(x.role, x.group) for x in a.roles_of(agent)}


def test_a_joining_agent_changes_nothing():
    ss = houses(3)
    before = solve(ss, ["a1", "a2", "a3", "a4"])
    after = solve(ss, ["a1", "a2", "a3", "a4", "newcomer"], previous=before)
    assert after.assignment == before.assignment
    assert (after.kept, after.added, after.removed, after.stability) == (len(before.assignment), 0, 0, "kept")
    assert after.idle == ["newcomer"]


def test_a_leaving_agent_hands_its_roles_to_an_idle_one_and_no_one_else_moves():
    ss = houses(3)
    names = ["a1", "a2", "a3", "a4", "spare"]
    before = solve(ss, names)
    leaver = before.agents[0]
    now = [n for n in names if n != leaver]
    after = solve(ss, now, previous=before)
    assert violations(ss, after) == []
    assert after.agents_used == before.agents_used and after.removed == 0
    for agent in before.agents[1:]:
        assert entries(after, agent) == entries(before, agent)
    assert entries(after, "spare") == entries(before, leaver)


def test_a_departed_agents_role_goes_to_a_compatible_agent_already_playing():
    ss = spec(group("g", [slot("a", 1), slot("b", 1), slot("c", 1)], compat=[("a", "b")]))
    previous = Assignment(agents_used=3, optimal=False, solve_s=0, compatibility="global", assignment=[
        RoleAssignment(agent="p1", role="a", group="g"), RoleAssignment(agent="p2", role="b", group="g"),
        RoleAssignment(agent="p3", role="c", group="g")])
    after = solve(ss, ["p1", "p3", "idle"], previous=previous)
    assert violations(ss, after) == []
    assert entries(after, "p1") == {("a", "g"), ("b", "g")} and entries(after, "p3") == {("c", "g")}
    assert (after.agents_used, after.added, after.removed, after.idle) == (2, 1, 0, ["idle"])


def test_group_reading_reuses_playing_agents_in_other_instances():
    ss = houses(2)
    before = solve(ss, ["o", "c", "x"], compatibility="group")
    assert before.agents_used == 2
    leaver = before.agents[1]
    after = solve(ss, [a for a in ["o", "c", "x"] if a != leaver], compatibility="group", previous=before)
    assert violations(ss, after, "group") == [] and after.agents_used == 2 and after.removed == 0


def test_when_keeping_everything_leaves_too_few_agents_it_starts_again():
    ss = spec(group("g", [slot("a", 1, 2), slot("b", 1), slot("c", 1)], compat=[("a", "b")]))
    previous = Assignment(agents_used=3, optimal=False, solve_s=0, compatibility="global", assignment=[
        RoleAssignment(agent="p1", role="a", group="g"), RoleAssignment(agent="p2", role="a", group="g"),
        RoleAssignment(agent="p3", role="b", group="g")])
    after = solve(ss, ["p1", "p2"], previous=previous)  # p3 left; keeping both a's would need a 3rd agent
    assert violations(ss, after) == [] and after.agents_used == 2 and after.stability == "reset"


def test_previous_roles_the_spec_no_longer_allows_are_dropped():
    ss = spec(group("g", [slot("a", 1), slot("b", 1)]))
    previous = Assignment(agents_used=1, optimal=False, solve_s=0, compatibility="global", assignment=[
        RoleAssignment(agent="p1", role="a", group="g"), RoleAssignment(agent="p1", role="b", group="g"),
        RoleAssignment(agent="p1", role="gone", group="g")])
    after = solve(ss, ["p1", "p2"], previous=previous)
    assert violations(ss, after) == []
    assert entries(after, "p1") == {("a", "g")} and entries(after, "p2") == {("b", "g")}
