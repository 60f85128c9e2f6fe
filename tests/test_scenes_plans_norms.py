"""The pure cores of the ContextManager (scenes), the GoalManager (plans) and the Supervisor (norms)."""

from __future__ import annotations

import pytest

from institution.norms import Obligation, changes, in_force, obligations
from institution.plans import GoalState, PlanError, SchemeRun
from institution.scenes import Contexts, IllegalTransition, joins_due
from institution.spec.model import (
    Context,
    ContextualSpec,
    Goal,
    Norm,
    Plan,
    Scene,
    Scheme,
    Transition,
)


def robot_scene(i: int) -> Scene:
    return Scene(id=f"sRobot{i}", contexts=[Context(id="PlanningMode", initial=True), Context(id="ReactiveMode"),
                                             Context(id="Done", final=True)],
                 transitions=[Transition(id="aON", source="PlanningMode", target="ReactiveMode"),
                              Transition(id="oAN", source="ReactiveMode", target="PlanningMode"),
                              Transition(id="arrive", source="PlanningMode", target="Done")])


def formation() -> Scene:
    leader = Scene(id="sLeader", contexts=[Context(id="Lead", initial=True), Context(id="Arrived", final=True)],
                   transitions=[Transition(id="arrive", source="Lead", target="Arrived")])
    followers = Scene(id="sFollowers", contexts=[Context(id="Follow", initial=True, final=True)])
    return Scene(id="sFormation", contexts=[Context(id="Formation", initial=True, scenes=[leader, followers]),
                                            Context(id="End", final=True)],
                 transitions=[Transition(id="dissolve", source="Formation", target="End"),
                              Transition(id="abort", source="Formation", target="End", interrupt=True)])


def test_scenes_run_in_parallel_and_the_run_ends_when_all_are_final():
    contexts = Contexts(ContextualSpec(scenes=[robot_scene(1), robot_scene(2)]))
    contexts.start(0.0)
    assert contexts.current() == {"sRobot1": "PlanningMode", "sRobot2": "PlanningMode"}
    contexts.transition("sRobot1", "aON", 1.0)
    assert contexts.active() == {"sRobot1/ReactiveMode", "sRobot2/PlanningMode"}
    contexts.transition("sRobot1", "oAN", 2.0)
    contexts.transition("sRobot1", "arrive", 3.0)
    assert not contexts.finished
    contexts.transition("sRobot2", "arrive", 4.0)
    assert contexts.finished
    assert [(c.scene, c.source, c.target, c.transition) for c in contexts.log if c.scene == "sRobot1"] == [
        ("sRobot1", None, "PlanningMode", None), ("sRobot1", "PlanningMode", "ReactiveMode", "aON"),
        ("sRobot1", "ReactiveMode", "PlanningMode", "oAN"), ("sRobot1", "PlanningMode", "Done", "arrive")]


def test_illegal_transitions_are_refused_with_the_reason_and_change_nothing():
    contexts = Contexts(ContextualSpec(scenes=[robot_scene(1)]))
    contexts.start(0.0)
    with pytest.raises(IllegalTransition, match="leaves 'ReactiveMode', but the scene is in 'PlanningMode'"):
        contexts.transition("sRobot1", "oAN", 1.0)
    with pytest.raises(IllegalTransition, match="no transition 'fly'"):
        contexts.transition("sRobot1", "fly", 1.0)
    with pytest.raises(IllegalTransition, match="scene 'sRobot9' is not running"):
        contexts.transition("sRobot9", "aON", 1.0)
    assert contexts.current() == {"sRobot1": "PlanningMode"} and len(contexts.log) == 1


def test_a_request_id_is_applied_once():
    contexts = Contexts(ContextualSpec(scenes=[robot_scene(1)]))
    contexts.start(0.0)
    first = contexts.transition("sRobot1", "aON", 1.0, request_id="r1")
    again = contexts.transition("sRobot1", "aON", 1.5, request_id="r1")
    assert first.applied and again.duplicate and again.changes == first.changes
    assert contexts.current() == {"sRobot1": "ReactiveMode"} and len(contexts.log) == 2


def test_nested_scenes_start_with_their_context_and_must_be_final_to_leave_it():
    contexts = Contexts(ContextualSpec(scenes=[formation()]))
    contexts.start(0.0)
    assert contexts.current() == {"sFormation": "Formation", "sLeader": "Lead", "sFollowers": "Follow"}
    with pytest.raises(IllegalTransition, match=r"nested scenes \['sLeader'\]"):
        contexts.transition("sFormation", "dissolve", 1.0)
    contexts.transition("sLeader", "arrive", 2.0)
    contexts.transition("sFormation", "dissolve", 3.0)
    assert contexts.current() == {"sFormation": "End"} and contexts.finished


def test_an_interrupt_abandons_nested_scenes():
    contexts = Contexts(ContextualSpec(scenes=[formation()]))
    contexts.start(0.0)
    outcome = contexts.transition("sFormation", "abort", 1.0)
    assert ("sLeader", "Lead", None) in [(c.scene, c.source, c.target) for c in outcome.changes]
    assert contexts.current() == {"sFormation": "End"}


def test_a_join_is_due_once_every_nested_scene_is_final_and_is_the_first_plain_transition():
    spec = ContextualSpec(scenes=[formation()])
    contexts = Contexts(spec)
    contexts.start(0.0)
    assert joins_due(spec, contexts.current()) == []  # the leader has not arrived
    contexts.transition("sLeader", "arrive", 1.0)
    due = joins_due(spec, contexts.current())
    assert due == [("sFormation", "dissolve")]  # not the interrupt "abort"
    contexts.transition(*due[0], 2.0)
    assert contexts.finished and joins_due(spec, contexts.current()) == []


def test_no_join_for_scenes_without_nested_scenes():
    spec = ContextualSpec(scenes=[robot_scene(1)])
    contexts = Contexts(spec)
    contexts.start(0.0)
    contexts.transition("sRobot1", "arrive", 1.0)
    assert joins_due(spec, contexts.current()) == []


def leaf(name: str) -> Goal:
    return Goal(id=name)


def scheme() -> Scheme:
    # root = plan ; (move | fly) ; (report || log)
    return Scheme(id="s", root=Goal(id="root", plan=Plan(operator="sequence", goals=[
        leaf("plan"),
        Goal(id="travel", plan=Plan(operator="choice", goals=[leaf("move"), leaf("fly")])),
        Goal(id="close", plan=Plan(operator="parallel", goals=[leaf("report"), leaf("log")])),
    ])))


def test_sequence_choice_parallel_semantics():
    run = SchemeRun(scheme())
    assert run.enabled() == ["plan"]
    run.start("plan")
    run.achieve("plan")
    assert run.enabled() == ["move", "fly"]
    run.fail("move")
    assert run.enabled() == ["fly"]
    run.achieve("fly")
    assert run.state["travel"] is GoalState.ACHIEVED
    assert run.enabled() == ["report", "log"]
    run.achieve("log")
    assert not run.finished
    run.achieve("report")
    assert run.finished and run.state["root"] is GoalState.ACHIEVED


def test_choice_drops_the_alternatives_and_failures_propagate():
    run = SchemeRun(scheme())
    run.achieve("plan")
    run.achieve("move")
    assert run.state["fly"] is GoalState.UNNEEDED
    run.fail("report")
    assert run.state["close"] is GoalState.FAILED and run.state["root"] is GoalState.FAILED
    assert run.finished and run.state["log"] is GoalState.UNNEEDED


def test_goals_move_only_from_the_right_state():
    run = SchemeRun(scheme())
    with pytest.raises(PlanError, match="'move': it is waiting"):
        run.achieve("move")
    with pytest.raises(PlanError, match="has a plan"):
        run.achieve("root")
    with pytest.raises(PlanError, match="no goal 'x'"):
        run.start("x")


def test_parallel_with_min():
    plan = Plan(operator="parallel", goals=[leaf("a"), leaf("b"), leaf("c")])
    s = Scheme(id="p", root=Goal(id="any2", min=2, plan=plan))
    run = SchemeRun(s)
    run.achieve("a")
    run.fail("b")
    assert not run.finished
    run.achieve("c")
    assert run.state["any2"] is GoalState.ACHIEVED


NORMS = [Norm(id="NSupervision", type="obligation", role="rSupervisor", mission="mSupervisor"),
         Norm(id="NPlanningMode", type="obligation", role="rRobot1", mission="mPlan", context="sRobot1/PlanningMode"),
         Norm(id="NReactiveMode", type="obligation", role="rRobot1", mission="mReact", context="sRobot1/ReactiveMode")]


def test_norms_in_force_follow_the_contexts():
    assert [n.id for n in in_force(NORMS, {"sRobot1/PlanningMode"})] == ["NSupervision", "NPlanningMode"]
    players = {"rSupervisor": ["sup"], "rRobot1": ["r1"]}
    planning = obligations(NORMS, players, {"sRobot1/PlanningMode"})
    reactive = obligations(NORMS, players, {"sRobot1/ReactiveMode"})
    new, withdrawn = changes(planning, reactive)
    assert new == [Obligation("r1", "rRobot1", "mReact", "NReactiveMode")]
    assert withdrawn == [Obligation("r1", "rRobot1", "mPlan", "NPlanningMode")]
