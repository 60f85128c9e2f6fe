"""FIPA-ACL messages: the one shape every agent speaks on the wire.

A message is a pydantic model so that what arrives from the bus is validated
field by field; on the wire it is one JSON object with snake_case fields
(see ``docs/wire.md``, generated from this model).
"""

from __future__ import annotations

import uuid
from datetime import datetime
from enum import StrEnum
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, StringConstraints

from agents.keys import NAME_PATTERN

#: An agent name: one Zenoh key chunk (checked by pydantic-core, in Rust, on every message).
AgentName = Annotated[str, StringConstraints(pattern=NAME_PATTERN)]


class Performative(StrEnum):
    """The 22 communicative acts of the FIPA Communicative Act Library (SC00037)."""

    ACCEPT_PROPOSAL = "accept-proposal"
    AGREE = "agree"
    CANCEL = "cancel"
    CFP = "cfp"
    CONFIRM = "confirm"
    DISCONFIRM = "disconfirm"
    FAILURE = "failure"
    INFORM = "inform"
    INFORM_IF = "inform-if"
    INFORM_REF = "inform-ref"
    NOT_UNDERSTOOD = "not-understood"
    PROPAGATE = "propagate"
    PROPOSE = "propose"
    PROXY = "proxy"
    QUERY_IF = "query-if"
    QUERY_REF = "query-ref"
    REFUSE = "refuse"
    REJECT_PROPOSAL = "reject-proposal"
    REQUEST = "request"
    REQUEST_WHEN = "request-when"
    REQUEST_WHENEVER = "request-whenever"
    SUBSCRIBE = "subscribe"


def new_id() -> str:
    """A short unique id for conversations and reply-with tags."""
    return uuid.uuid4().hex[:16]


class Message(BaseModel):
    """One FIPA-ACL message.

    ``content`` is any JSON value on the wire. When ``ontology`` names an
    ontology the receiver knows, ``content_type`` names one of its content
    models and the receiver gets ``content`` as a validated instance of it.
    ``sender`` may be left empty when building a message: ``Agent.send`` fills
    it; a message arriving without one is rejected.
    """

    model_config = ConfigDict(extra="forbid", use_enum_values=False)

    performative: Performative
    sender: AgentName | None = None
    receivers: list[AgentName] = Field(default_factory=list)
    reply_to: list[AgentName] = Field(default_factory=list)
    content: Any = None
    content_type: str | None = None
    language: str = "json"
    encoding: str | None = None
    ontology: str | None = None
    protocol: str | None = None
    conversation_id: str | None = None
    reply_with: str | None = None
    in_reply_to: str | None = None
    reply_by: datetime | None = None

    def create_reply(self, performative: Performative, content: Any = None, **fields: Any) -> Message:
        """A reply to this message, FIPA style.

        It goes to ``reply_to`` when set, else to the sender; it keeps the
        conversation, protocol and language; ``in_reply_to`` carries this
        message's ``reply_with`` (or its ``conversation_id`` when it had none),
        so the asker can always match the answer. The ontology is the reply's
        own: a content model sets it when sent, plain JSON content has none.
        ``fields`` override.
        """
        if self.reply_to:
            receivers = list(self.reply_to)
        elif self.sender is not None:
            receivers = [self.sender]
        else:
            raise ValueError("cannot reply to a message that has neither sender nor reply_to")
        reply = Message(
            performative=performative,
            receivers=receivers,
            content=content,
            language=self.language,
            protocol=self.protocol,
            conversation_id=self.conversation_id,
            in_reply_to=self.reply_with if self.reply_with is not None else self.conversation_id,
        )
        return reply.model_copy(update=fields) if fields else reply

    def short(self, width: int = 60) -> str:
        """A one-line summary of the content, for logs and the sniffer."""
        content = self.content
        text = content.model_dump_json() if isinstance(content, BaseModel) else repr(content)
        if self.content_type:
            text = f"{self.content_type} {text}"
        return text if len(text) <= width else text[: width - 1] + "…"


class FieldProblem(BaseModel):
    """One field of a rejected payload and what was wrong with it."""

    field: str
    problem: str


class BusError(BaseModel):
    """What an agent publishes on ``robotopia/<run>/errors`` when it rejects a payload."""

    agent: str
    key: str
    kind: str  # "invalid-message" | "behaviour-failed" | ...
    reason: str
    fields: list[FieldProblem] = Field(default_factory=list)
    payload_excerpt: str = ""


class NotUnderstoodContent(BaseModel):
    """The content of the ``not-understood`` an agent returns for a message it cannot read."""

    reason: str
    ontology: str | None = None
    content_type: str | None = None
    fields: list[FieldProblem] = Field(default_factory=list)
