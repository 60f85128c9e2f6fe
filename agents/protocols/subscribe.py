"""FIPA-Subscribe: ask to be told, be told again and again, cancel.

Initiator::

    async with subscribe(agent, "context-manager", "contexts") as updates:
        async for inform in updates:
            ...

Responder::

    class Contexts(SubscribeResponder):
        async def accept(self, subscription):   # raise Refuse to refuse
            return self.current()              # optional first inform
    ...
    await contexts.notify(new_state)           # an inform to every subscriber
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from agents.acl import Message, Performative, new_id
from agents.behaviours import CyclicBehaviour
from agents.protocols.common import (
    Deadline,
    ProtocolTimeout,
    Refuse,
    failure_reason,
    outcome_error,
    replies_to,
    reply_by,
)
from agents.template import Template

PROTOCOL = "fipa-subscribe"


class Subscription:
    """The stream of ``inform`` messages of one subscription."""

    def __init__(self, agent: Any, publisher: str, request: Message):
        self.agent = agent
        self.publisher = publisher
        self.request = request
        self.conversation_id = request.conversation_id
        self.cancelled = False
        # Updates carry no in_reply_to; the acknowledgement of our cancel does.
        self._informs = Template(conversation_id=request.conversation_id, performative=Performative.INFORM,
                                 in_reply_to=None)
        self._ends = Template(conversation_id=request.conversation_id,
                              performative={Performative.FAILURE, Performative.REFUSE})

    async def next(self, timeout: float | None = None) -> Message:
        """The next inform; raises :class:`ProtocolTimeout` after ``timeout`` s, or the failure that ended it."""
        ended = self.agent.mailbox.take(self._ends)
        if ended is not None:
            raise outcome_error(ended, f"subscription {self.conversation_id}")
        message = await self.agent.receive(self._informs | self._ends, timeout=timeout)
        if message is None:
            raise ProtocolTimeout(f"no update from {self.publisher} within {timeout} s")
        if message.performative is not Performative.INFORM:
            raise outcome_error(message, f"subscription {self.conversation_id}")
        return message

    def latest(self) -> Message | None:
        """The newest update already received, without waiting (older queued ones are dropped); or None."""
        newest = None
        while (message := self.agent.mailbox.take(self._informs)) is not None:
            newest = message
        return newest

    def __aiter__(self) -> AsyncIterator[Message]:
        return self

    async def __anext__(self) -> Message:
        return await self.next()

    async def cancel(self, timeout: float = 2.0) -> None:
        """Tell the publisher to stop; waits (bounded) for its acknowledgement."""
        if self.cancelled:
            return
        self.cancelled = True
        cancel = Message(performative=Performative.CANCEL, receivers=[self.publisher], protocol=PROTOCOL,
                         conversation_id=self.conversation_id, reply_with=new_id(),
                         content=self.request.content)
        await self.agent.send(cancel)
        await self.agent.receive(replies_to(cancel), timeout=timeout)
        # Updates that were already on their way are of no use to anyone now.
        while self.agent.mailbox.take(self._informs) is not None:
            pass


@asynccontextmanager
async def subscribe(
    agent: Any, publisher: str, content: Any = None, *, timeout: float = 5.0, **fields: Any
) -> AsyncIterator[Subscription]:
    """Subscribe to ``publisher``; the subscription is cancelled when the block exits.

    Raises :class:`Refused` if the publisher refuses and :class:`ProtocolTimeout`
    if it does not answer within ``timeout``.
    """
    request = Message(
        performative=Performative.SUBSCRIBE, receivers=[publisher], content=content, protocol=PROTOCOL,
        conversation_id=fields.pop("conversation_id", None) or agent.new_conversation_id(),
        reply_with=new_id(), reply_by=reply_by(timeout), **fields,
    )
    await agent.send(request)
    answer = await agent.receive(
        replies_to(request) & Template(performative={Performative.AGREE, Performative.REFUSE,
                                                     Performative.NOT_UNDERSTOOD, Performative.FAILURE}),
        timeout=Deadline(timeout).left(),
    )
    if answer is None:
        raise ProtocolTimeout(f"{publisher} did not answer subscription {request.conversation_id} within {timeout} s")
    if answer.performative is not Performative.AGREE:
        raise outcome_error(answer, f"subscription {request.conversation_id}")
    subscription = Subscription(agent, publisher, request)
    try:
        yield subscription
    except asyncio.CancelledError:
        # We are being stopped: tell the publisher, but wait for no acknowledgement
        # (it may be stopping too, and a stop must not hang on it).
        if not subscription.cancelled:
            await asyncio.shield(subscription.cancel(timeout=0))
        raise
    finally:
        if not subscription.cancelled:
            await asyncio.shield(subscription.cancel())


class SubscribeResponder(CyclicBehaviour):
    """Keeps the subscriptions of a topic and sends each of them every :meth:`notify`.

    Subscribers whose agent disappears (presence) are forgotten.
    """

    def __init__(self, template: Template | None = None):
        base = Template(protocol=PROTOCOL, performative={Performative.SUBSCRIBE, Performative.CANCEL})
        super().__init__(base & template if template is not None else base)
        self.subscriptions: dict[str, Message] = {}

    async def accept(self, subscription: Message) -> Any:
        """Decide on a new subscription: raise :class:`Refuse` to refuse.

        A non-None return value is sent at once as the first ``inform``.
        """
        return None

    async def subscribed(self, subscription: Message) -> None:
        """Called once the subscription is agreed (and its first inform sent); e.g. to send more state."""

    async def notify(self, content: Any, **fields: Any) -> int:
        """Send ``content`` in an ``inform`` to every subscriber; returns how many were told."""
        for subscription in list(self.subscriptions.values()):
            await self.send(subscription.create_reply(Performative.INFORM, content, in_reply_to=None, **fields))
        return len(self.subscriptions)

    def forget(self, agent: str) -> None:
        for conversation, subscription in list(self.subscriptions.items()):
            if subscription.sender == agent:
                del self.subscriptions[conversation]

    async def _body(self) -> None:
        async with asyncio.TaskGroup() as group:
            watcher = group.create_task(self._forget_departed())
            try:
                await super()._body()
            finally:
                watcher.cancel()

    async def _forget_departed(self) -> None:
        async with self._require_agent().presence.watch(history=False) as events:
            async for event in events:
                if not event.alive:
                    self.forget(event.agent)

    async def run(self) -> None:
        message = await self.receive()
        if message is None:
            return
        conversation = message.conversation_id
        if conversation is None:  # nothing could name this subscription to cancel it
            await self.send(message.create_reply(Performative.REFUSE, "a subscription needs a conversation_id"))
            return
        if message.performative is Performative.CANCEL:
            self.subscriptions.pop(conversation, None)
            await self.send(message.create_reply(Performative.INFORM, "cancelled"))
            return
        try:
            first = await self.accept(message)
        except Refuse as refusal:
            await self.send(message.create_reply(Performative.REFUSE, refusal.reason))
            return
        except Exception as exc:
            await self.send(message.create_reply(Performative.FAILURE, failure_reason(exc)))
            return
        self.subscriptions[conversation] = message
        await self.send(message.create_reply(Performative.AGREE))
        if first is not None:
            await self.send(message.create_reply(Performative.INFORM, first, in_reply_to=None))
        await self.subscribed(message)
