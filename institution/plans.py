"""Plans: goal trees refined by sequence, choice and parallel, and the state of each goal (SF).

A :class:`SchemeRun` follows one scheme: every goal is ``waiting`` until its
plan lets it start, ``enabled`` when it may be pursued, ``active`` while an
agent or implementation pursues it, then ``achieved`` or ``failed``.

* sequence ``g1 ; g2 ; …``  — g(k+1) is enabled once g(k) is achieved; the
  parent is achieved when the last is; any failure fails the parent.
* parallel ``g1 ‖ g2 ‖ …``   — all enabled at once; achieved when all are (or
  ``min`` of them); fails as soon as that can no longer happen. (The thesis'
  "g1 then {g2 … gp} in parallel" is ``sequence(g1, parallel(g2 … gp))``.)
* choice ``g1 | g2 | …``     — all enabled; the first achieved achieves the
  parent and the others are dropped (``unneeded``); fails when all fail.

A goal with sub-goals is achieved by its plan, never directly.
"""

from __future__ import annotations

from enum import StrEnum

from institution.spec.model import Goal, Scheme


class GoalState(StrEnum):
    WAITING = "waiting"
    ENABLED = "enabled"
    ACTIVE = "active"
    ACHIEVED = "achieved"
    FAILED = "failed"
    UNNEEDED = "unneeded"  # a sibling of the chosen alternative of a choice


class PlanError(ValueError):
    """An impossible move: unknown goal, or a goal that is not in a state to do it."""


DONE = {GoalState.ACHIEVED, GoalState.FAILED, GoalState.UNNEEDED}


class SchemeRun:
    def __init__(self, scheme: Scheme):
        self.scheme = scheme
        self.goals: dict[str, Goal] = {g.id: g for g in scheme.root.walk()}
        self.parent: dict[str, str] = {}
        for goal in self.goals.values():
            for child in goal.plan.goals if goal.plan else []:
                self.parent[child.id] = goal.id
        self.state: dict[str, GoalState] = {g: GoalState.WAITING for g in self.goals}
        self._enable(scheme.root.id)

    @property
    def root(self) -> str:
        return self.scheme.root.id

    @property
    def finished(self) -> bool:
        return self.state[self.root] in DONE

    def enabled(self) -> list[str]:
        """Leaf goals that may be pursued now, in tree order."""
        return [g for g in self.goals if self.state[g] is GoalState.ENABLED and self._is_leaf(g)]

    def start(self, goal: str) -> None:
        self._require(goal, {GoalState.ENABLED}, "start")
        self.state[goal] = GoalState.ACTIVE

    def achieve(self, goal: str) -> None:
        self._require(goal, {GoalState.ENABLED, GoalState.ACTIVE}, "achieve")
        if not self._is_leaf(goal):
            raise PlanError(f"goal {goal!r} has a plan: it is achieved by its sub-goals, not directly")
        self._settle(goal, GoalState.ACHIEVED)

    def fail(self, goal: str) -> None:
        self._require(goal, {GoalState.ENABLED, GoalState.ACTIVE}, "fail")
        self._settle(goal, GoalState.FAILED)

    # -- machinery ----------------------------------------------------------------------

    def _is_leaf(self, goal: str) -> bool:
        plan = self.goals[goal].plan
        return plan is None or not plan.goals

    def _require(self, goal: str, states: set[GoalState], verb: str) -> None:
        if goal not in self.goals:
            raise PlanError(f"scheme {self.scheme.id!r} has no goal {goal!r}")
        if self.state[goal] not in states:
            raise PlanError(f"cannot {verb} goal {goal!r}: it is {self.state[goal].value}")

    def _enable(self, goal: str) -> None:
        self.state[goal] = GoalState.ENABLED
        plan = self.goals[goal].plan
        if plan is None or not plan.goals:
            return
        if plan.operator == "sequence":
            self._enable(plan.goals[0].id)
        else:
            for child in plan.goals:
                self._enable(child.id)

    def _settle(self, goal: str, state: GoalState) -> None:
        self.state[goal] = state
        parent = self.parent.get(goal)
        if parent is None or self.state[parent] in DONE:
            return
        plan = self.goals[parent].plan
        assert plan is not None
        children = [c.id for c in plan.goals]
        states = [self.state[c] for c in children]
        achieved = states.count(GoalState.ACHIEVED)
        if plan.operator == "sequence":
            if state is GoalState.FAILED:
                return self._settle(parent, GoalState.FAILED)
            following = children.index(goal) + 1
            if following < len(children):
                return self._enable(children[following])
            return self._settle(parent, GoalState.ACHIEVED)
        if plan.operator == "choice":
            if state is GoalState.ACHIEVED:
                self._drop([c for c in children if self.state[c] not in DONE])
                return self._settle(parent, GoalState.ACHIEVED)
            if all(s in DONE for s in states):
                return self._settle(parent, GoalState.FAILED)
            return
        needed = self.goals[parent].min or len(children)  # parallel
        if achieved >= needed:
            self._drop([c for c in children if self.state[c] not in DONE])
            return self._settle(parent, GoalState.ACHIEVED)
        still_possible = achieved + sum(s not in DONE for s in states)
        if still_possible < needed:
            self._drop([c for c in children if self.state[c] not in DONE])
            return self._settle(parent, GoalState.FAILED)

    def _drop(self, goals: list[str]) -> None:
        for goal in goals:
            for sub in self.goals[goal].walk():
                if self.state[sub.id] not in DONE:
                    self.state[sub.id] = GoalState.UNNEEDED
