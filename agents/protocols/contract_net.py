"""FIPA-Contract-Net: call for proposals, choose, award, get the results.

Initiator::

    result = await contract_net(agent, ["w1", "w2", "w3"], {"task": "scan"},
                                select=lambda proposals: [min(proposals, key=lambda p: p.content)])
    result.results    # the informs of the awarded participants

Responder::

    class Worker(ContractNetResponder):
        async def propose(self, cfp):        return self.cost(cfp.content)   # raise Refuse to decline
        async def perform(self, cfp, award): return "done"                   # -> inform; raise -> failure
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from agents.acl import Message, Performative, new_id
from agents.behaviours import CyclicBehaviour
from agents.protocols.common import Deadline, Refuse, expired, failure_reason, replies_to, reply_by
from agents.template import Template

PROTOCOL = "fipa-contract-net"

Select = Callable[[Sequence[Message]], Iterable[Message]]


@dataclass
class ContractNetResult:
    """Everything that happened in one contract net, for the initiator to act on."""

    conversation_id: str
    proposals: list[Message] = field(default_factory=list)
    refusals: list[Message] = field(default_factory=list)
    silent: list[str] = field(default_factory=list)  # no answer to the cfp before the deadline
    accepted: list[Message] = field(default_factory=list)
    results: list[Message] = field(default_factory=list)
    failures: list[Message] = field(default_factory=list)
    unfinished: list[str] = field(default_factory=list)  # awarded, no result before the deadline

    @property
    def winners(self) -> list[str]:
        return [p.sender for p in self.accepted if p.sender is not None]


def cheapest(proposals: Sequence[Message]) -> list[Message]:
    """The default choice: the proposal with the smallest (numeric) content; ties go to the first."""
    if not proposals:
        return []
    try:
        return [min(proposals, key=lambda p: p.content)]
    except TypeError:
        raise TypeError("proposals are not numbers: pass select=... to contract_net") from None


async def contract_net(
    agent: Any,
    participants: Sequence[str],
    task: Any,
    *,
    select: Select = cheapest,
    proposal_timeout: float = 5.0,
    result_timeout: float = 10.0,
    **fields: Any,
) -> ContractNetResult:
    """Run one contract net as initiator and return what happened.

    Proposals are collected until every participant has answered or
    ``proposal_timeout`` passes; ``select`` picks the accepted proposals (the
    others are rejected); the results of the accepted ones are awaited up to
    ``result_timeout``.
    """
    conversation = fields.pop("conversation_id", None) or agent.new_conversation_id()
    cfp = Message(
        performative=Performative.CFP, receivers=list(participants), content=task, protocol=PROTOCOL,
        conversation_id=conversation, reply_with=new_id(), reply_by=reply_by(proposal_timeout), **fields,
    )
    await agent.send(cfp)
    result = ContractNetResult(conversation)
    waiting = set(participants)
    deadline = Deadline(proposal_timeout)
    answers = replies_to(cfp) & Template(performative={Performative.PROPOSE, Performative.REFUSE,
                                                       Performative.NOT_UNDERSTOOD})
    while waiting:
        reply = await agent.receive(answers, timeout=deadline.left())
        if reply is None:
            break
        if reply.sender not in waiting:
            continue  # a duplicate or a stranger: one answer per participant counts
        waiting.discard(reply.sender)
        (result.proposals if reply.performative is Performative.PROPOSE else result.refusals).append(reply)
    result.silent = sorted(waiting)

    chosen = list(select(result.proposals)) if result.proposals else []
    chosen_ids = {id(p) for p in chosen}
    for proposal in result.proposals:
        accepted = id(proposal) in chosen_ids
        performative = Performative.ACCEPT_PROPOSAL if accepted else Performative.REJECT_PROPOSAL
        award = proposal.create_reply(performative, proposal.content, reply_with=new_id(),
                                      reply_by=reply_by(result_timeout) if accepted else None)
        await agent.send(award)
        if accepted:
            result.accepted.append(proposal)
    awarded = {p.sender for p in result.accepted if p.sender is not None}
    deadline = Deadline(result_timeout)
    outcomes = Template(conversation_id=conversation, performative={Performative.INFORM, Performative.FAILURE})
    while awarded:
        reply = await agent.receive(outcomes, timeout=deadline.left())
        if reply is None:
            break
        if reply.sender in awarded:
            awarded.discard(reply.sender)
            (result.results if reply.performative is Performative.INFORM else result.failures).append(reply)
    result.unfinished = sorted(awarded)
    return result


class ContractNetResponder(CyclicBehaviour):
    """Answers calls for proposals with :meth:`propose`, and does the work with :meth:`perform`.

    After proposing it waits up to ``award_timeout`` seconds for the decision;
    an initiator that never decides does not block it for longer.
    """

    award_timeout = 30.0

    def __init__(self, template: Template | None = None):
        base = Template(performative=Performative.CFP, protocol=PROTOCOL)
        super().__init__(base & template if template is not None else base)

    async def propose(self, cfp: Message) -> Any:
        """The content of this agent's proposal; raise :class:`Refuse` to decline."""
        raise NotImplementedError(f"{type(self).__name__} must define `async def propose(self, cfp)`")

    async def perform(self, cfp: Message, award: Message) -> Any:
        """Do the awarded work; the return value is the content of the ``inform``."""
        raise NotImplementedError(f"{type(self).__name__} must define `async def perform(self, cfp, award)`")

    async def rejected(self, cfp: Message, rejection: Message) -> None:
        """Called when the proposal is rejected."""

    async def run(self) -> None:
        cfp = await self.receive()
        if cfp is None or expired(cfp):
            return  # too late to propose: the initiator has moved on
        try:
            offer = await self.propose(cfp)
        except Refuse as refusal:
            await self.send(cfp.create_reply(Performative.REFUSE, refusal.reason))
            return
        except Exception as exc:
            await self.send(cfp.create_reply(Performative.REFUSE, failure_reason(exc)))
            return
        proposal = cfp.create_reply(Performative.PROPOSE, offer, reply_with=new_id())
        await self.send(proposal)
        decision = await self._require_agent().receive(
            replies_to(proposal) & Template(performative={Performative.ACCEPT_PROPOSAL,
                                                          Performative.REJECT_PROPOSAL}),
            timeout=self.award_timeout,
        )
        if decision is None:
            return
        if decision.performative is Performative.REJECT_PROPOSAL:
            await self.rejected(cfp, decision)
            return
        try:
            outcome = await self.perform(cfp, decision)
        except asyncio.CancelledError:
            raise
        except Exception as exc:
            await self.send(decision.create_reply(Performative.FAILURE, failure_reason(exc)))
        else:
            await self.send(decision.create_reply(Performative.INFORM, outcome))
