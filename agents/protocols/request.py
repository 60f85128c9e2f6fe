"""FIPA-Request: ask an agent to do something, get agree / refuse, then inform / failure.

Initiator::

    reply = await request(agent, "robot-1", {"goto": [3, 4]}, timeout=5)

Responder::

    class Mover(RequestResponder):
        async def handle_request(self, request):
            if busy: raise Refuse("busy")
            return "done"          # -> inform; any other exception -> failure
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from agents.acl import Message, Performative, new_id
from agents.behaviours import CyclicBehaviour
from agents.protocols.common import (
    Deadline,
    ProtocolTimeout,
    Refuse,
    expired,
    failure_reason,
    outcome_error,
    replies_to,
    reply_by,
)
from agents.template import Template

PROTOCOL = "fipa-request"


async def request(
    agent: Any,
    receiver: str,
    content: Any = None,
    *,
    timeout: float = 10.0,
    on_agree: Callable[[Message], None] | None = None,
    performative: Performative = Performative.REQUEST,
    **fields: Any,
) -> Message:
    """Send a request and return the ``inform`` that answers it.

    Raises :class:`Refused`, :class:`Failed` or :class:`NotUnderstood` with the
    reply, or :class:`ProtocolTimeout` when nothing final came within ``timeout``.
    ``performative`` may be ``query-ref`` / ``query-if`` for the FIPA-Query variant.
    """
    message = Message(
        performative=performative,
        receivers=[receiver],
        content=content,
        protocol=fields.pop("protocol", PROTOCOL),
        conversation_id=fields.pop("conversation_id", None) or agent.new_conversation_id(),
        reply_with=new_id(),
        reply_by=reply_by(timeout),
        **fields,
    )
    await agent.send(message)
    deadline = Deadline(timeout)
    answers = replies_to(message)
    while True:
        reply = await agent.receive(answers, timeout=deadline.left())
        if reply is None:
            raise ProtocolTimeout(f"{receiver} did not answer {message.performative.value} "
                                  f"{message.conversation_id} within {timeout} s")
        if reply.performative is Performative.AGREE:
            if on_agree is not None:
                on_agree(reply)
            continue
        if reply.performative is Performative.INFORM:
            return reply
        raise outcome_error(reply, f"request {message.conversation_id}")


class RequestResponder(CyclicBehaviour):
    """Answers FIPA-Request (or query) messages with :meth:`handle_request`.

    Set ``agree_first = True`` to send ``agree`` before working (for long tasks);
    requests whose ``reply_by`` has passed are refused unread.
    """

    agree_first = False

    def __init__(self, template: Template | None = None):
        base = Template(performative={Performative.REQUEST, Performative.QUERY_REF, Performative.QUERY_IF})
        super().__init__(base & template if template is not None else base)

    async def handle_request(self, request: Message) -> Any:
        """Return the content of the ``inform``; raise :class:`Refuse` to refuse."""
        raise NotImplementedError(f"{type(self).__name__} must define `async def handle_request(self, request)`")

    async def run(self) -> None:
        request = await self.receive()
        if request is not None:
            await self.answer(request)

    async def answer(self, request: Message) -> None:
        """Handle one request and send its reply (``inform``, ``refuse`` or ``failure``): for a subclass
        whose :meth:`run` decides when each request it received is served."""
        if expired(request):
            await self.send(request.create_reply(Performative.REFUSE, "reply_by has passed"))
            return
        agreed = False
        try:
            if self.agree_first:
                await self.send(request.create_reply(Performative.AGREE))
                agreed = True
            result = await self.handle_request(request)
        except Refuse as refusal:
            performative = Performative.FAILURE if agreed else Performative.REFUSE
            await self.send(request.create_reply(performative, refusal.reason))
        except Exception as exc:  # the requester must hear about it, and this agent goes on
            self._require_agent().log.exception("request %s failed", request.conversation_id)
            await self.send(request.create_reply(Performative.FAILURE, failure_reason(exc)))
        else:
            await self.send(request.create_reply(Performative.INFORM, result))
