"""An agent that plays roles in the organisation: it offers itself, obeys only authority, runs missions.

It registers the directory service ``org-member`` (config ``wants``: roles
it would rather play), so the RoleManager counts it. An obligation from the
Supervisor is a FIPA-Request; it is accepted only if the RoleManager says the
sender has authority over this agent (an authority link in the SS),
otherwise it is refused with the reason. Accepted missions are in
``self.missions``; subclasses (the robots) act on them in :meth:`on_mission`.
"""

from __future__ import annotations

from agents import Agent, Message, Performative
from agents.protocols import Refuse, RequestResponder, request
from agents.template import Template
from institution.ontology import MEMBER_SERVICE, AuthorityAnswer, AuthorityQuery, ObligationOrder, institution


class OrgMember(Agent):
    ontologies = (institution,)

    async def setup(self) -> None:
        self.role_manager = self.config.get("role_manager", "role-manager")
        self.missions: dict[str, ObligationOrder] = {}
        self.refused: list[tuple[str, str]] = []  # (sender, reason) of orders refused for lack of authority
        self.add_behaviour(_Obey(self), Template(ontology=institution.name, content_type="obligation"))
        self.directory.register(MEMBER_SERVICE, wants=list(self.config.get("wants", [])))

    async def on_mission(self, order: ObligationOrder) -> None:
        """Called when a mission is given (``order.active``) or withdrawn; override to act on it."""


class _Obey(RequestResponder):
    def __init__(self, member: OrgMember):
        super().__init__()
        self.member = member

    async def handle_request(self, order_message: Message) -> str:
        member, order = self.member, order_message.content
        answer = await request(member, member.role_manager,
                               AuthorityQuery(sender=order_message.sender, receiver=member.name), timeout=10,
                               performative=Performative.QUERY_REF)
        verdict: AuthorityAnswer = answer.content
        if not verdict.allowed:
            member.refused.append((order_message.sender, verdict.reason))
            raise Refuse(f"{order_message.sender} has no authority over {member.name}: {verdict.reason}")
        if order.active:
            member.missions[order.mission] = order
        else:
            member.missions.pop(order.mission, None)
        await member.on_mission(order)
        return f"{'accepted' if order.active else 'released'} {order.mission}"
