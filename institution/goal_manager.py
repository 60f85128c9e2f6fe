"""The GoalManager: runs the plans of the SF with goal states, and reports progress (thesis ch. 6).

    request  load-functional  -> inform loaded | refuse (implementations that do not load)
    request  goal-report      -> inform goal-progress | refuse (not a legal move now)
    subscribe                 -> inform goal-progress on every change

Enabled goals that name an implementation are pursued by it (each in a
behaviour owned by the manager); the others wait for the agents to report.
"""

from __future__ import annotations

from agents import Agent, Message, OneShotBehaviour
from agents.protocols import Refuse
from institution.goals import GoalImplementation, resolve
from institution.managers import Dispatch, Topic
from institution.ontology import GoalProgress, GoalReport, Loaded, LoadFunctional, institution
from institution.plans import GoalState, PlanError, SchemeRun


class GoalManager(Agent):
    ontologies = (institution,)

    async def setup(self) -> None:
        self.runs: dict[str, SchemeRun] = {}
        self.implementations: dict[tuple[str, str], type[GoalImplementation]] = {}
        self.topic = self.add_behaviour(Topic(lambda: [self.progress(s) for s in self.runs]))
        self.add_behaviour(Dispatch({LoadFunctional: self.load, GoalReport: self.report}))
        self.directory.register("goal-manager")

    def progress(self, scheme: str) -> GoalProgress:
        run = self.runs[scheme]
        return GoalProgress(scheme=scheme, states={g: s.value for g, s in run.state.items()}, finished=run.finished)

    async def load(self, content: LoadFunctional, request: Message) -> Loaded:
        implementations, problems = {}, []
        for scheme in content.spec.schemes.values():
            for goal in scheme.root.walk():
                if goal.implementation:
                    try:
                        implementations[(scheme.id, goal.id)] = resolve(goal.implementation)
                    except ValueError as exc:
                        problems.append(f"scheme {scheme.id!r} goal {goal.id!r}: {exc}")
        if problems:
            raise Refuse("; ".join(problems))
        self.implementations = implementations
        self.runs = {s.id: SchemeRun(s) for s in content.spec.schemes.values()}
        for scheme in self.runs:
            await self._pursue(scheme)
        return Loaded(part="functional", summary=f"{len(self.runs)} schemes, "
                                                 f"{len(implementations)} goals with implementations")

    async def report(self, content: GoalReport, request: Message) -> GoalProgress:
        run = self.runs.get(content.scheme)
        if run is None:
            raise Refuse(f"no scheme {content.scheme!r} is running (running: {sorted(self.runs)})")
        try:
            {"achieved": run.achieve, "failed": run.fail, "active": run.start}[content.state](content.goal)
        except PlanError as exc:
            raise Refuse(str(exc)) from None
        await self._changed(content.scheme)
        return self.progress(content.scheme)

    async def _changed(self, scheme: str) -> None:
        await self.topic.notify(self.progress(scheme))
        await self._pursue(scheme)

    async def _pursue(self, scheme: str) -> None:
        run = self.runs[scheme]
        for goal in run.enabled():
            cls = self.implementations.get((scheme, goal))
            if cls is not None:
                run.start(goal)
                self.add_behaviour(_Pursue(self, scheme, cls(run.goals[goal], run.scheme, self)))


class _Pursue(OneShotBehaviour):
    """One goal pursued by its implementation; the outcome moves the plan on."""

    def __init__(self, manager: GoalManager, scheme: str, implementation: GoalImplementation):
        super().__init__()
        self.manager, self.scheme, self.implementation = manager, scheme, implementation

    async def run(self) -> None:
        goal = self.implementation.goal.id
        run = self.manager.runs[self.scheme]
        try:
            await self.implementation.achieve()
        except Exception as exc:
            self.manager.log.warning("goal %s/%s failed: %s", self.scheme, goal, exc)
            if run.state[goal] is GoalState.ACTIVE:
                run.fail(goal)
        else:
            if run.state[goal] is GoalState.ACTIVE:
                run.achieve(goal)
        await self.manager._changed(self.scheme)
