"""The robot reads from the spec which transition to ask for: same robot, other spec, other transitions."""

from __future__ import annotations

from pathlib import Path

import pytest

from institution.spec.loader import load_spec
from robot.transitions import Transitions, navigation_mode_of

SPECS = Path(__file__).resolve().parent.parent / "specs"


def transitions(name: str) -> Transitions:
    return Transitions(load_spec(SPECS / name))


def test_missions_impose_the_mode():
    assert navigation_mode_of(set()) == "stop"
    assert navigation_mode_of({"mPlanification"}) == "tracking" and navigation_mode_of({"mPlan"}) == "tracking"
    assert navigation_mode_of({"mReactif"}) == "reactive" and navigation_mode_of({"mReact"}) == "reactive"
    assert navigation_mode_of({"mPlanification", "mReactif"}) == "reactive"  # mid-switch: avoidance first
    assert navigation_mode_of({"mCalc", "mPlanification"}) == "replanning"
    assert navigation_mode_of({"mFormation", "mReactif"}) == "follower"
    assert navigation_mode_of({"mFormation", "mReactif"}, leader=True) == "reactive"
    assert navigation_mode_of({"mFormation", "mPlanification"}, leader=True) == "tracking"
    assert navigation_mode_of({"mSupervision"}) == "stop"


def test_prp_spec_blocked_is_aON_cleared_is_oAN():
    t = transitions("nav-prp.xml")
    planning = {"NPlanningMode-2"}
    blocked = t.choose("blocked", planning, {"rRobot-2"})
    assert (blocked.scene, blocked.transition, blocked.target, blocked.navigation_mode) == \
        ("sRobot-2", "aON2", "ReactiveMode", "reactive")
    cleared = t.choose("cleared", {"NReactiveMode-2"}, {"rRobot-2"})
    assert (cleared.transition, cleared.navigation_mode) == ("oAN2", "tracking")
    arrived = t.choose("arrived", planning, {"rRobot-2"})
    assert (arrived.transition, arrived.target, arrived.navigation_mode) == ("arrived2", "Arrived", None)
    # No way to arrive from ReactiveMode in this spec: the robot must clear first.
    assert t.choose("arrived", {"NReactiveMode-2"}, {"rRobot-2"}) is None


def test_same_events_in_the_centralised_spec_are_obstacle_and_replanned():
    t = transitions("nav-centralised.xml")
    blocked = t.choose("blocked", {"NPlanningMode-1"}, {"rRobot-1"})
    assert (blocked.transition, blocked.target, blocked.navigation_mode) == \
        ("obstacle1", "ReplanningMode", "replanning")
    cleared = t.choose("cleared", {"NReplanningMode-1"}, {"rRobot-1"})
    assert (cleared.transition, cleared.navigation_mode) == ("replanned1", "tracking")


def test_the_reactive_spec_has_nothing_to_ask_on_an_obstacle():
    t = transitions("nav-distributed.xml")
    norms = {n for n in ("NReactiveMode-1",)}
    assert t.choose("blocked", norms, {"rRobot-1"}) is None
    assert t.choose("arrived", norms, {"rRobot-1"}).transition == "arrived1"


def test_formation_followers_arrive_with_their_leader_and_joins_are_never_chosen():
    t = transitions("nav-formation.xml")
    follower = {"NReactiveMode-followers", "NFormationMode-followers"}
    arrived = t.choose("arrived", follower, {"rFollower"})
    assert (arrived.scene, arrived.transition) == ("sRobotFollowers", "leaderArrived")
    leader = {"NFormationMode", "NPlanningMode"}
    assert t.choose("arrived", leader, {"rLeader"}, leader=True).transition == "arrived"  # not goalReached
    blocked = t.choose("blocked", leader, {"rLeader"}, leader=True)
    assert (blocked.transition, blocked.navigation_mode) == ("aON", "reactive")


def test_unknown_events_are_an_error():
    with pytest.raises(ValueError, match="unknown event"):
        transitions("nav-prp.xml").choose("teleported", set())
