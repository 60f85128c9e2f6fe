"""The institution end to end: Supervisor, three managers and three robot-role agents in separate processes.

The Supervisor (one process) starts the managers (three more), sends each its
part of the chapter 6 specification; three OrgMember processes offer to play
roles; the test plays transitions through the ContextManager until every
scene is final, and checks what the Supervisor enforced.
"""

from __future__ import annotations

import json
from collections import deque
from pathlib import Path

import pytest

from agents import Agent, Performative
from agents.protocols import Refused, request, subscribe
from institution.ontology import (
    Distribution,
    DistributionQuery,
    InstitutionReport,
    ObligationOrder,
    TransitionRequest,
    institution,
)
from institution.spec.loader import load_spec
from institution.spec.model import Scene
from tests.conftest import agent_options, config

ROOT = Path(__file__).resolve().parent.parent  # the repository

SPEC = ROOT / "specs" / "chapter6-planning.xml"


class Tester(Agent):
    __test__ = False  # an agent, not a test class

    ontologies = (institution,)


def path_to_final(scene: Scene, avoid_first: bool = False) -> list[str]:
    """Transition ids leading from the initial context to a final one, through as many contexts as it takes
    (breadth first, so the shortest); the test plays them in order."""
    initial = next(c.id for c in scene.contexts if c.initial)
    finals = {c.id for c in scene.contexts if c.final}
    queue, seen = deque([(initial, [])]), {initial}
    while queue:
        context, path = queue.popleft()
        if context in finals and path:
            return path
        for t in scene.transitions:
            if t.source == context and t.target not in seen:
                seen.add(t.target)
                queue.append((t.target, [*path, t.id]))
    return []


@pytest.fixture
def institution_run(processes, router, run_id, tmp_path):
    robots = ["robot-1", "robot-2", "robot-3"]
    processes.spawn("supervisor", ["python", "-m", "agents", "run", "institution.supervisor:Supervisor",
                                   "--name", "supervisor", "--run-id", run_id, "--connect", router,
                                   "--config", json.dumps({"spec": str(SPEC), "connect": [router], "timeout": 60,
                                                           "log_dir": str(tmp_path / "logs" / "managers")})])
    for i, robot in enumerate(robots, start=1):
        processes.spawn_agent(robot, "institution.member:OrgMember", run_id, agent_options(router),
                              config(wants=[f"rRobot-{i}"]))
    return robots


async def test_chapter6_institution_plays_to_the_end(institution_run, router_bus, run_id):
    spec = load_spec(SPEC)
    async with Tester("tester", run_id).started(router_bus) as me:
        await me.presence.wait_for("supervisor", "context-manager", "role-manager", "goal-manager",
                                   *institution_run, timeout=60)
        async with subscribe(me, "supervisor", timeout=30) as reports:
            report: InstitutionReport = (await reports.next(timeout=60)).content
            while report.phase not in ("enforcing", "finished"):
                report = (await reports.next(timeout=60)).content

            distribution: Distribution = (await request(
                me, "role-manager", DistributionQuery(), timeout=10,
                performative=Performative.QUERY_REF)).content
            played = {(p.agent, p.role) for p in distribution.assignment}
            assert distribution.complete
            assert {("supervisor", "rSupervisor"), ("robot-1", "rRobot-1"), ("robot-2", "rRobot-2"),
                    ("robot-3", "rRobot-3")} <= played

            # An agent with no authority cannot give orders: the robots refuse it.
            with pytest.raises(Refused, match="no authority"):
                await request(me, "robot-1", ObligationOrder(norm="x", type="obligation", role="rRobot-1",
                                                             mission="mPlan"), timeout=10)

            # An illegal transition is refused with the reason; legal ones are applied once.
            scene = spec.contextual.scenes[0]
            with pytest.raises(Refused, match="no transition"):
                await request(me, "context-manager", TransitionRequest(scene=scene.id, transition="nope"), timeout=10)
            played_transitions = []
            for scene in spec.contextual.scenes:
                for n, transition in enumerate(path_to_final(scene)):
                    rid = f"{scene.id}-{n}"
                    done = await request(me, "context-manager",
                                         TransitionRequest(scene=scene.id, transition=transition, request_id=rid),
                                         timeout=10)
                    again = await request(me, "context-manager",
                                          TransitionRequest(scene=scene.id, transition=transition, request_id=rid),
                                          timeout=10)
                    assert done.content.applied and again.content.duplicate
                    played_transitions.append((scene.id, transition))

            while report.phase != "finished":
                report = (await reports.next(timeout=60)).content

    assert report.finished and report.violations == []
    assert report.goals and all(p.states for p in report.goals.values())  # the GoalManager's progress
    logged = [(c.scene, c.transition) for c in report.transitions if c.transition]
    assert logged == played_transitions  # each applied once, in order
    ordered = {(o.agent, o.order.mission) for o in report.obligations_sent if o.order.active}
    norms_with_robots = [n for n in spec.normative.norms if n.role.startswith("rRobot")]
    assert norms_with_robots and any(agent.startswith("robot-") for agent, _ in ordered)
