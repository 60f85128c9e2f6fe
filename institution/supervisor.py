"""The Supervisor: loads the spec, starts the managers, sends each its part, then enforces the norms.

Config (JSON, ``--config``): ``spec`` (path, required); ``spawn_managers``
(default true: start the three managers as separate processes joined to the
same router, else find them running); ``connect`` (router endpoints for the
spawned managers); ``plays`` (roles it wants, default ``["rSupervisor"]``);
``timeout`` (s, bound on every wait, default 30); ``obligation_timeout``.

On every context change it computes the obligations in force (norms x
contexts x role distribution) and tells each agent concerned with a
FIPA-Request; a refusal, failure or silence is recorded as a violation.
``query-ref report-query`` returns the institution report.
"""

from __future__ import annotations

import asyncio
from pathlib import Path

from agents import Agent, Message, OneShotBehaviour, ZenohOptions
from agents.processes import ProcessGroup
from agents.protocols import ProtocolError, request, subscribe
from institution.managers import Dispatch, Topic
from institution.norms import Obligation, changes, obligations
from institution.ontology import (
    MEMBER_SERVICE, CurrentContexts, Distribution, InstitutionReport, LoadContextual, LoadFunctional,
    LoadStructural, ObligationOrder, ReportQuery, SentObligation, Violation, institution,
)
from institution.spec.validate import validate

MANAGERS = {
    "context-manager": "institution.context_manager:ContextManager",
    "role-manager": "institution.role_manager:RoleManager",
    "goal-manager": "institution.goal_manager:GoalManager",
}


class Supervisor(Agent):
    ontologies = (institution,)

    async def setup(self) -> None:
        path = self.config.get("spec")
        if not path:
            raise ValueError('the Supervisor needs a spec: --config \'{"spec": "specs/....xml"}\'')
        spec, problems = validate(Path(path))
        if problems or spec is None:
            raise ValueError("invalid organisational specification:\n" + "\n".join(map(str, problems)))
        self.spec = spec
        self.timeout = float(self.config.get("timeout", 30))
        self.report = InstitutionReport(spec=str(path))
        self.processes: ProcessGroup | None = None
        self.distribution: Distribution | None = None
        self.in_force: set[Obligation] = set()
        self.directory.register(MEMBER_SERVICE, wants=list(self.config.get("plays", ["rSupervisor"])))
        self.add_behaviour(Dispatch({ReportQuery: self.answer_report}))
        self.topic = self.add_behaviour(Topic(lambda: self.report))
        self.institute = self.add_behaviour(_Institute(self))

    async def takedown(self) -> None:
        if self.processes is not None:
            await asyncio.to_thread(self.processes.stop)

    async def answer_report(self, content: ReportQuery, message: Message) -> InstitutionReport:
        return self.report

    def start_managers(self) -> None:
        log_dir = self.config.get("log_dir")
        self.processes = ProcessGroup(log_dir=Path(log_dir) if log_dir else None, new_groups=False)
        options = ZenohOptions(connect=tuple(self.config.get("connect", ())))
        for name, cls in MANAGERS.items():
            self.processes.spawn_agent(name, cls, self.run_id, options)

    async def advance(self, phase: str) -> None:
        self.report.phase = phase
        self.log.info("phase: %s", phase)
        await self.topic.notify(self.report)

    async def enforce(self, contexts: CurrentContexts) -> None:
        """Tell every agent concerned what the norms in force now require of it."""
        players: dict[str, list[str]] = {}
        for played in self.distribution.assignment if self.distribution else []:
            players.setdefault(played.role, []).append(played.agent)
        now = obligations(self.spec.normative.norms, players, set(contexts.active))
        new, withdrawn = changes(self.in_force, now)
        self.in_force = now
        orders = [(o, True) for o in new] + [(o, False) for o in withdrawn]
        await asyncio.gather(*(self._order(o, active) for o, active in orders))
        if orders:
            await self.topic.notify(self.report)  # subscribers see every enforcement, not only phases

    async def _order(self, obligation: Obligation, active: bool) -> None:
        order = ObligationOrder(norm=obligation.norm, type=obligation.type, role=obligation.role,
                                mission=obligation.mission, active=active)
        self.report.obligations_sent.append(SentObligation(agent=obligation.agent, order=order))
        if obligation.agent == self.name:
            return  # the Supervisor's own missions are what it is doing
        try:
            await request(self, obligation.agent, order, timeout=float(self.config.get("obligation_timeout", 10)))
        except ProtocolError as exc:
            self.report.violations.append(Violation(agent=obligation.agent, norm=obligation.norm,
                                                    mission=obligation.mission, reason=str(exc)))


class _Institute(OneShotBehaviour):
    """The Supervisor's life: managers up, parts sent, SS instantiated, then norms on every change."""

    def __init__(self, supervisor: Supervisor):
        super().__init__()
        self.sup = supervisor

    async def run(self) -> None:
        sup, timeout = self.sup, self.sup.timeout
        if sup.config.get("spawn_managers", True):
            sup.start_managers()
        await sup.presence.wait_for(*MANAGERS, timeout=timeout)
        await sup.advance("loading")
        spec = sup.spec
        await asyncio.gather(
            request(sup, "role-manager", LoadStructural(spec=spec.structural,
                                                        compatibility=sup.config.get("compatibility")), timeout=timeout),
            request(sup, "context-manager", LoadContextual(spec=spec.contextual), timeout=timeout),
            request(sup, "goal-manager", LoadFunctional(spec=spec.functional), timeout=timeout),
        )
        sup.add_behaviour(_FollowGoals(sup))
        await sup.advance("instantiating")
        async with subscribe(sup, "role-manager", timeout=timeout) as distributions:
            while sup.distribution is None or not sup.distribution.complete:
                sup.distribution = (await distributions.next()).content
            sup.report.distribution = sup.distribution
            async with subscribe(sup, "context-manager", timeout=timeout) as updates:
                await sup.advance("enforcing")
                while True:
                    contexts: CurrentContexts = (await updates.next()).content
                    if (later := distributions.latest()) is not None:
                        sup.distribution = sup.report.distribution = later.content
                    await sup.enforce(contexts)
                    if contexts.finished:
                        sup.report.transitions = contexts.log
                        sup.report.finished = True
                        await sup.advance("finished")
                        return


class _FollowGoals(OneShotBehaviour):
    """Keeps the GoalManager's progress of every scheme in the report."""

    def __init__(self, supervisor: Supervisor):
        super().__init__()
        self.sup = supervisor

    async def run(self) -> None:
        async with subscribe(self.sup, "goal-manager", timeout=self.sup.timeout) as progress:
            async for update in progress:
                self.sup.report.goals[update.content.scheme] = update.content
