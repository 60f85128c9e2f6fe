"""Message templates: predicates over messages that compose with ``&``, ``|``, ``~``.

    Template(performative=Performative.INFORM) & Template(sender="robot-1")
    Template(protocol="fipa-request") | Template.where(lambda m: m.content == "ping")
    ~Template(conversation_id="c42")

A behaviour that receives with a template takes only the messages that match;
the others stay queued in the agent's mailbox for other behaviours.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from agents.acl import Message, Performative

_FIELDS = ("performative", "sender", "conversation_id", "protocol", "ontology",
           "content_type", "in_reply_to", "reply_with", "language")


class Template:
    """Matches messages whose named fields equal the given values (all of them).

    A value may also be a set/tuple/list/frozenset of accepted values.
    """

    __slots__ = ("_predicate", "_description")

    def __init__(self, **fields: Any):
        unknown = set(fields) - set(_FIELDS)
        if unknown:
            raise TypeError(f"Template got unknown fields {sorted(unknown)}; use one of {list(_FIELDS)} "
                            "or Template.where(predicate)")
        checks = []
        for name, value in fields.items():
            if name == "performative":
                value = _performatives(value)
            if isinstance(value, (set, frozenset, tuple, list)):
                accepted = frozenset(value)
                checks.append(lambda m, n=name, a=accepted: getattr(m, n) in a)
            else:
                checks.append(lambda m, n=name, v=value: getattr(m, n) == v)
        self._predicate: Callable[[Message], bool] = (
            (lambda m: all(c(m) for c in checks)) if len(checks) != 1 else checks[0]
        ) if checks else (lambda m: True)
        self._description = " & ".join(f"{k}={v!r}" for k, v in fields.items()) or "any"

    @classmethod
    def where(cls, predicate: Callable[[Message], bool], description: str | None = None) -> Template:
        """A template from any predicate on the message."""
        t = cls.__new__(cls)
        t._predicate = predicate
        t._description = description or str(getattr(predicate, "__name__", "predicate"))
        return t

    def match(self, message: Message) -> bool:
        return bool(self._predicate(message))

    __call__ = match

    def __and__(self, other: Template) -> Template:
        a, b = self._predicate, other._predicate
        return Template.where(lambda m: a(m) and b(m), f"({self._description} & {other._description})")

    def __or__(self, other: Template) -> Template:
        a, b = self._predicate, other._predicate
        return Template.where(lambda m: a(m) or b(m), f"({self._description} | {other._description})")

    def __invert__(self) -> Template:
        a = self._predicate
        return Template.where(lambda m: not a(m), f"~{self._description}")

    def __repr__(self) -> str:
        return f"Template({self._description})"


def _performatives(value: Any) -> Any:
    if isinstance(value, (set, frozenset, tuple, list)):
        return frozenset(Performative(v) for v in value)
    return Performative(value)


def both(first: Template | None, second: Template | None) -> Template | None:
    """``first & second`` where either may be absent."""
    if first is None:
        return second
    if second is None:
        return first
    return first & second
