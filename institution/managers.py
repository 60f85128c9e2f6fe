"""What the three managers share: typed request dispatch and a topic to publish changes on."""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from typing import Any

from pydantic import BaseModel

from agents import Message, Performative, Template
from agents.protocols import Refuse, RequestResponder, SubscribeResponder
from institution.ontology import institution

Handler = Callable[[Any, Message], Awaitable[BaseModel]]


class Dispatch(RequestResponder):
    """Answers requests and queries of the institution's ontology, one handler per content type.

    Requests are handled one at a time, in arrival order: a manager's state
    changes in the order the messages came, and none is lost.
    """

    def __init__(self, handlers: dict[type[BaseModel], Handler], template: Template | None = None):
        mine = Template(ontology=institution.name)
        super().__init__(mine if template is None else mine & template)
        self.handlers = handlers

    async def handle_request(self, request: Message) -> BaseModel:
        handler = self.handlers.get(type(request.content))
        if handler is None:
            raise Refuse(f"{self.agent.name} does not handle {request.content_type!r} "
                         f"(it handles {sorted(t.__content_type__ for t in self.handlers)})")
        return await handler(request.content, request)


class Topic(SubscribeResponder):
    """A FIPA-Subscribe topic of the institution; a new subscriber first gets ``current()``
    (one state, or a list of states sent one inform each)."""

    def __init__(self, current: Callable[[], BaseModel | list[BaseModel] | None]):
        super().__init__()
        self.current = current

    async def subscribed(self, subscription: Message) -> None:
        state = self.current()
        for item in state if isinstance(state, list) else [] if state is None else [state]:
            await self.send(subscription.create_reply(Performative.INFORM, item, in_reply_to=None))
