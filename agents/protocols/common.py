"""What the protocols share: their errors, deadlines and reply templates."""

from __future__ import annotations

import asyncio
from datetime import UTC, datetime, timedelta
from typing import Any

from agents.acl import Message, Performative
from agents.template import Template


class ProtocolError(Exception):
    """A protocol did not end in success; ``message`` is the reply that ended it, if any."""

    def __init__(self, reason: str, message: Message | None = None):
        super().__init__(reason)
        self.message = message

    @property
    def content(self) -> Any:
        return None if self.message is None else self.message.content


class Refused(ProtocolError):
    """The responder refused (its reason is the reply's content)."""


class Failed(ProtocolError):
    """The responder agreed or was awarded, then failed (its reason is the reply's content)."""


class NotUnderstood(ProtocolError):
    """The responder could not read the message."""


class ProtocolTimeout(ProtocolError, TimeoutError):
    """No answer came before the deadline."""


class Refuse(Exception):
    """Raise in a responder's handler to answer ``refuse`` with ``reason`` as content."""

    def __init__(self, reason: Any = None):
        super().__init__(reason)
        self.reason = reason


def reply_by(timeout: float) -> datetime:
    """The FIPA ``reply_by`` stamp for a deadline ``timeout`` seconds from now (UTC)."""
    return datetime.now(UTC) + timedelta(seconds=timeout)


def expired(message: Message) -> bool:
    """True when ``message`` carries a ``reply_by`` that has passed."""
    if message.reply_by is None:
        return False
    stamp = message.reply_by if message.reply_by.tzinfo else message.reply_by.replace(tzinfo=UTC)
    return stamp < datetime.now(UTC)


def replies_to(message: Message) -> Template:
    """Matches the answers to ``message`` (same conversation, in reply to its reply_with)."""
    return Template(conversation_id=message.conversation_id, in_reply_to=message.reply_with)


class Deadline:
    """Seconds left until a point on the loop's clock."""

    def __init__(self, timeout: float):
        self._loop = asyncio.get_running_loop()
        self.timeout = timeout
        self._at = self._loop.time() + timeout

    def left(self) -> float:
        return max(0.0, self._at - self._loop.time())


def outcome_error(reply: Message, what: str) -> ProtocolError:
    """The exception for a reply that ends a protocol without success."""
    kinds = {
        Performative.REFUSE: (Refused, "refused"),
        Performative.FAILURE: (Failed, "failed"),
        Performative.NOT_UNDERSTOOD: (NotUnderstood, "did not understand"),
    }
    cls, verb = kinds.get(reply.performative, (ProtocolError, f"answered {reply.performative.value} to"))
    return cls(f"{reply.sender} {verb} {what}: {reply.short()}", reply)


def failure_reason(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"
