"""The institution's agents in one process (fast): norms, violations, stable roles, goals."""

from __future__ import annotations

import asyncio
from contextlib import AsyncExitStack
from pathlib import Path

import pytest

from agents import Agent, Performative
from agents.protocols import Refused, request, subscribe
from institution.context_manager import ContextManager
from institution.goal_manager import GoalManager
from institution.member import OrgMember
from institution.ontology import (
    Distribution,
    DistributionQuery,
    GoalReport,
    InstitutionReport,
    LoadFunctional,
    RolesQuery,
    TransitionRequest,
    institution,
)
from institution.role_manager import RoleManager
from institution.spec.model import FunctionalSpec, Goal, Plan, Scheme
from institution.supervisor import Supervisor
from tests.agents_for_tests import Rebel

ROOT = Path(__file__).resolve().parent.parent  # the repository

SPEC = ROOT / "specs" / "chapter6-planning.xml"


class Tester(Agent):
    __test__ = False
    ontologies = (institution,)


async def wait_phase(reports, phase: str) -> InstitutionReport:
    report = (await reports.next(timeout=30)).content
    while report.phase != phase:
        report = (await reports.next(timeout=30)).content
    return report


async def test_norms_follow_contexts_and_refusals_are_violations(bus, run_id):
    async with AsyncExitStack() as stack:
        for agent in (ContextManager("context-manager", run_id), RoleManager("role-manager", run_id),
                      GoalManager("goal-manager", run_id),
                      Supervisor("supervisor", run_id, {"spec": str(SPEC), "spawn_managers": False, "timeout": 20}),
                      OrgMember("robot-1", run_id, {"wants": ["rRobot-1"]}),
                      OrgMember("robot-2", run_id, {"wants": ["rRobot-2"]}),
                      Rebel("robot-3", run_id, {"wants": ["rRobot-3"]})):
            await stack.enter_async_context(agent.started(bus))
        me = await stack.enter_async_context(Tester("tester", run_id).started(bus))
        reports = await stack.enter_async_context(subscribe(me, "supervisor", timeout=20))
        report = await wait_phase(reports, "enforcing")
        await request(me, "context-manager", TransitionRequest(scene="sRobot-1", transition="aON1"), timeout=10)
        # robot-1 is told its planning mission is withdrawn (and gets the reactive one).
        async with asyncio.timeout(20):
            while not any(o.agent == "robot-1" and not o.order.active for o in report.obligations_sent):
                report = (await reports.next()).content
        missions = {(o.order.mission, o.order.active) for o in report.obligations_sent if o.agent == "robot-1"}
        assert ("mReact", True) in missions and ("mPlan", False) in missions
        rebels = {v.agent for v in report.violations}
        assert rebels == {"robot-3"}
        assert all("will not execute" in v.reason for v in report.violations)


async def test_roles_stay_put_when_an_agent_leaves_and_another_joins(bus, run_id):
    from institution.ontology import LoadStructural
    from institution.spec.loader import load_spec

    spec = load_spec(SPEC)
    async with AsyncExitStack() as stack:
        await stack.enter_async_context(RoleManager("role-manager", run_id).started(bus))
        me = await stack.enter_async_context(Tester("tester", run_id).started(bus))
        members = {}
        for name, wants in (("sup", "rSupervisor"), ("r1", "rRobot-1"), ("r2", "rRobot-2"), ("r3", "rRobot-3")):
            members[name] = OrgMember(name, run_id, {"wants": [wants]})
            await stack.enter_async_context(members[name].started(bus))
        distributions = await stack.enter_async_context(subscribe(me, "role-manager", timeout=10))
        await request(me, "role-manager", LoadStructural(spec=spec.structural), timeout=10)

        async def next_distribution(complete: bool) -> Distribution:
            async with asyncio.timeout(20):
                while True:
                    d = (await distributions.next()).content
                    if d.complete == complete and d.assignment or (not complete and not d.complete):
                        return d

        first = await next_distribution(True)
        before = {(p.agent, p.role) for p in first.assignment}
        assert before == {("sup", "rSupervisor"), ("r1", "rRobot-1"), ("r2", "rRobot-2"), ("r3", "rRobot-3")}
        again = await request(me, "role-manager", RolesQuery(agent="r2"), timeout=10,
                              performative=Performative.QUERY_REF)
        assert [p.role for p in again.content.roles] == ["rRobot-2"]

        await stack.enter_async_context(OrgMember("newcomer", run_id).started(bus))  # spare agent, no wishes
        members["r2"].stop()  # r2 leaves: its role goes to the newcomer, nobody else moves
        async with asyncio.timeout(20):
            while True:
                d = (await distributions.next()).content
                if d.complete and "r2" not in {p.agent for p in d.assignment}:
                    break
        after = {(p.agent, p.role) for p in d.assignment}
        assert after == (before - {("r2", "rRobot-2")}) | {("newcomer", "rRobot-2")}


async def test_goal_manager_runs_plans_with_implementations_and_reports(bus, run_id):
    scheme = Scheme(id="s", root=Goal(id="root", plan=Plan(operator="sequence", goals=[
        Goal(id="auto", implementation="institution.goals:Achieved"),
        Goal(id="manual"),
    ])))
    async with GoalManager("goal-manager", run_id).started(bus), Tester("tester", run_id).started(bus) as me:
        async with subscribe(me, "goal-manager", timeout=10) as progress:
            await request(me, "goal-manager", LoadFunctional(spec=FunctionalSpec(schemes={"s": scheme})), timeout=10)
            async with asyncio.timeout(20):
                while (p := (await progress.next()).content).states["auto"] != "achieved":
                    pass
            assert p.states["manual"] == "enabled" and not p.finished
            with pytest.raises(Refused, match="cannot achieve goal 'root'|has a plan"):
                await request(me, "goal-manager", GoalReport(scheme="s", goal="root", state="achieved"), timeout=10)
            done = await request(me, "goal-manager", GoalReport(scheme="s", goal="manual", state="achieved"),
                                 timeout=10)
            assert done.content.finished and done.content.states["root"] == "achieved"
        with pytest.raises(Refused, match="cannot load goal implementation"):
            bad = Scheme(id="b", root=Goal(id="g", implementation="no.such:Thing"))
            await request(me, "goal-manager", LoadFunctional(spec=FunctionalSpec(schemes={"b": bad})), timeout=10)


async def test_distribution_query_before_any_spec_says_why(bus, run_id):
    async with RoleManager("role-manager", run_id).started(bus), Tester("tester", run_id).started(bus) as me:
        answer = await request(me, "role-manager", DistributionQuery(), timeout=10,
                               performative=Performative.QUERY_REF)
        assert not answer.content.complete and "no structural specification" in answer.content.explanation


@pytest.mark.parametrize("spec", sorted((ROOT / "specs").glob("*.xml")), ids=lambda p: p.name)
def test_every_goal_implementation_named_by_our_specs_loads(spec):
    from institution.goals import resolve
    from institution.spec.loader import load_spec

    named = [g.implementation for s in load_spec(spec).functional.schemes.values() for g in s.root.walk()
             if g.implementation]
    for path in named:
        resolve(path)  # raises, naming the path, if it does not import


def test_the_supervisor_breaks_cycles_of_robots_standing_in_each_others_way():
    """A refused for B standing in its way, B for C, C for A: each waits for the next for ever unless
    one goes first. The wait-for graph of the refusals tells the Supervisor which standing robots
    wait, through others, for the one asking: those are not in its way."""
    from institution.supervisor import Supervisor

    s = Supervisor("supervisor", "r")
    s.waiting = {"A": {"B"}, "B": {"C"}, "C": {"A"}, "D": {"E"}}
    assert s._waits_for("B", "A") and s._waits_for("C", "A")  # B waits for C, who waits for A
    assert not s._waits_for("E", "D")  # E waits for nobody: D must go round it
    assert not s._waits_for("D", "A")


async def test_a_fifo_refusal_is_a_wait_in_the_report_until_the_robot_is_granted():
    """A path ending next to where another robot stands at its goal is refused; the report's
    ``coordination.waiting`` names who waits for whom since the first refusal, until a grant."""
    import numpy as np

    from agents.acl import Message, Performative
    from control.planning import time_parameterise
    from institution.ontology import Distribution, InstitutionReport, PathRequest, RolePlayed
    from institution.supervisor import Supervisor

    s = Supervisor("supervisor", "r")
    s.report, s.coordinator, s.safety_radius, s.contact_radius = InstitutionReport(spec="x"), None, 0.7, 0.45
    s.distribution = Distribution(complete=True, assignment=[RolePlayed(agent=a, role="r", group="g")
                                                             for a in ("a", "b")])
    s.paths = {"a": time_parameterise(np.array([[0.0, 0.0], [5.0, 0.0]]), 1.0, t0=0.0)}  # a will stand at (5, 0)
    s.standing, s.waiting, s.refused = {}, {}, {}
    ask = Message(performative=Performative.REQUEST, sender="b", receivers=["supervisor"], content={})
    for t in (1.0, 2.0):
        grant = await s.authorise(PathRequest(points=[(5.0, 4.0), (5.0, 1.0)], v_max=1.0, t=t), ask)
        assert grant.status == "refused" and [z.robot for z in grant.blocked_by] == ["a"]
    s.refresh_coordination()
    assert [(w.robot, w.waiting_for, w.since) for w in s.report.coordination.waiting] == [("b", ["a"], 1.0)]
    grant = await s.authorise(PathRequest(points=[(5.0, 4.0), (3.0, 4.0)], v_max=1.0, t=3.0), ask)
    assert grant.status != "refused"
    s.refresh_coordination()
    assert s.report.coordination.waiting == []
