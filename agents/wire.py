"""Payloads on an inbox key: bytes <-> messages, with reasons for what is rejected.

A payload is one JSON message object, or a JSON array of them (what an agent
sends when it coalesces a burst). An element that is not a valid message is
rejected with the fields at fault; the others in the same payload still count.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

from pydantic import TypeAdapter, ValidationError

from agents.acl import FieldProblem, Message
from agents.ontology import problems

_BATCH = TypeAdapter(list[Message])


@dataclass(frozen=True)
class Rejected:
    """A payload element that is not a message, and why."""

    reason: str
    fields: list[FieldProblem]
    excerpt: str


_OPTIONAL = tuple(name for name, field in Message.model_fields.items() if field.default is None)


def encode(message: Message) -> bytes:
    """The wire form of ``message``: one JSON object; the message's own null fields are left out.

    Only the message's fields: a null inside ``content`` is content, and stays.
    """
    fields = message.__dict__
    absent = {name for name in _OPTIONAL if fields[name] is None and name != "content"}
    # The serializer itself, without model_dump_json's Python wrapper: this is the hot path.
    return Message.__pydantic_serializer__.to_json(message, exclude=absent)


def decode(payload: bytes) -> list[Message | Rejected]:
    """Every message in ``payload``, in order, with a :class:`Rejected` for each bad element."""
    head = payload.lstrip()[:1]
    try:
        if head == b"[":
            return [_checked(m, m.model_dump(mode="json")) if m.sender is None else m
                    for m in _BATCH.validate_json(payload)]
        return [_checked(Message.model_validate_json(payload), payload)]
    except ValidationError as exc:
        if head != b"[":
            return [_rejected(exc, payload)]
    # A batch with at least one bad element: sort the good from the bad one by one.
    try:
        elements = json.loads(payload)
    except ValueError as exc:
        return [Rejected(f"payload is not valid JSON: {exc}", [], _excerpt(payload))]
    out: list[Message | Rejected] = []
    for i, element in enumerate(elements):
        try:
            out.append(_checked(Message.model_validate(element), element))
        except ValidationError as exc:
            out.append(_rejected(exc, element, prefix=f"[{i}]"))
    return out


def _checked(message: Message, raw: object) -> Message | Rejected:
    if message.sender is None:
        return Rejected("message has no sender: nobody to reply to",
                        [FieldProblem(field="sender", problem="Field required")], _excerpt(raw))
    return message


def _rejected(exc: ValidationError, raw: object, prefix: str = "") -> Rejected:
    fields = problems(exc, prefix)
    if any(err["type"] == "json_invalid" for err in exc.errors(include_url=False)):
        reason = "payload is not valid JSON"
        fields = []
    elif any(err["type"] == "model_type" and not err["loc"] for err in exc.errors(include_url=False)):
        reason = "payload is not a JSON object (an ACL message is one object with a performative)"
        fields = []
    else:
        reason = "not a valid ACL message: " + "; ".join(f"{f.field}: {f.problem}" for f in fields)
    return Rejected(reason, fields, _excerpt(raw))


def _excerpt(raw: object, width: int = 200) -> str:
    text = raw.decode("utf-8", "replace") if isinstance(raw, bytes) else json.dumps(raw, default=str)
    return text if len(text) <= width else text[:width] + "…"
