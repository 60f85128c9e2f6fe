"""The RoleManager: distributes the SS roles among the agents present, and answers about them (thesis §4.2.2).

    request  load-structural     -> inform loaded
    query    roles-query         -> inform roles (the same answer when asked again)
    query    distribution-query  -> inform distribution (complete: is every required role played?)
    query    authority-query     -> inform authority (may this agent order that one?)
    subscribe                    -> inform distribution on every change

Candidates are the agents that register the directory service ``org-member``
(property ``wants``: roles they would rather play). The distribution is the
integer program of ``institution.roles`` solved with CP-SAT; when agents join
or leave it is re-solved keeping what it can of the previous one.
"""

from __future__ import annotations

from agents import Agent, Message, OneShotBehaviour
from agents.protocols import Refuse
from institution.authority import may_order
from institution.managers import Dispatch, Topic
from institution.ontology import (
    MEMBER_SERVICE,
    AuthorityAnswer,
    AuthorityQuery,
    Distribution,
    DistributionQuery,
    Loaded,
    LoadStructural,
    RolePlayed,
    RolesAnswer,
    RolesQuery,
    institution,
)
from institution.preferences import relabel
from institution.roles import Infeasible, solve
from institution.spec.model import StructuralSpec


class RoleManager(Agent):
    ontologies = (institution,)

    async def setup(self) -> None:
        self.ss: StructuralSpec | None = None
        self.compatibility: str | None = None
        self.candidates: dict[str, list[str]] = {}  # agent -> roles it wants
        self.solution = None
        self.distribution = Distribution(complete=False, explanation="no structural specification loaded yet")
        self.topic = self.add_behaviour(Topic(lambda: self.distribution))
        self.add_behaviour(Dispatch({LoadStructural: self.load, RolesQuery: self.roles,
                                     DistributionQuery: self.query, AuthorityQuery: self.authority}))
        self.add_behaviour(_WatchMembers(self))
        self.directory.register("role-manager")

    async def load(self, content: LoadStructural, request: Message) -> Loaded:
        self.ss, self.compatibility, self.solution = content.spec, content.compatibility, None
        await self.redistribute()
        return Loaded(part="structural", summary=f"{len(content.spec.roles)} roles")

    async def redistribute(self) -> None:
        """Solve again for the current candidates and tell the subscribers."""
        if self.ss is None:
            return
        agents = sorted(self.candidates)
        kwargs = {"compatibility": self.compatibility} if self.compatibility else {}
        try:
            first = self.solution is None
            self.solution = solve(self.ss, agents, previous=self.solution, **kwargs)
            if first:  # wishes shape the first distribution; later ones keep what they can of it
                rename = relabel([(a.agent, a.role, a.group) for a in self.solution.assignment], agents,
                                 self.candidates)
                self.solution = self.solution.model_copy(update={
                    "assignment": [a.model_copy(update={"agent": rename.get(a.agent, a.agent)})
                                   for a in self.solution.assignment],
                    "agents": [rename.get(a, a) for a in self.solution.agents]})
        except Infeasible as exc:
            self.distribution = Distribution(complete=False, candidates=agents, explanation=str(exc))
        else:
            self.distribution = Distribution(
                complete=True, agents_used=self.solution.agents_used, candidates=agents,
                assignment=[RolePlayed(agent=a.agent, role=a.role, group=a.group) for a in self.solution.assignment])
        await self.topic.notify(self.distribution)

    def roles_of(self, agent: str) -> list[RolePlayed]:
        return [p for p in self.distribution.assignment if p.agent == agent]

    async def roles(self, content: RolesQuery, request: Message) -> RolesAnswer:
        return RolesAnswer(agent=content.agent, roles=self.roles_of(content.agent))

    async def query(self, content: DistributionQuery, request: Message) -> Distribution:
        return self.distribution

    async def authority(self, content: AuthorityQuery, request: Message) -> AuthorityAnswer:
        if self.ss is None:
            raise Refuse("no structural specification loaded yet")
        allowed, reason = may_order(self.ss, [p.role for p in self.roles_of(content.sender)],
                                    [p.role for p in self.roles_of(content.receiver)])
        return AuthorityAnswer(sender=content.sender, receiver=content.receiver, allowed=allowed, reason=reason)


class _WatchMembers(OneShotBehaviour):
    """Candidates come and go with their ``org-member`` service (a killed agent's goes with it)."""

    def __init__(self, manager: RoleManager):
        super().__init__()
        self.manager = manager

    async def run(self) -> None:
        async with self.manager.directory.watch(MEMBER_SERVICE) as events:
            async for event in events:
                wants = event.service.properties.get("wants") or []
                if event.kind == "registered":
                    self.manager.candidates[event.service.provider] = [str(w) for w in wants]
                else:
                    self.manager.candidates.pop(event.service.provider, None)
                try:
                    await self.manager.redistribute()
                except Exception as exc:  # one bad solve must not stop the watching
                    self.manager.report_error("behaviour-failed", f"redistribution failed: {exc!r}")
