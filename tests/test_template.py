"""Templates match on fields and predicates, and compose with & | ~."""

from __future__ import annotations

import pytest

from agents import Message, Performative, Template

INFORM_A = Message(performative="inform", sender="a", conversation_id="c1", protocol="p", ontology="o")
REQUEST_B = Message(performative="request", sender="b", conversation_id="c2")


def test_fields_match_exactly_and_sets_accept_any_of_their_values():
    assert Template(performative=Performative.INFORM).match(INFORM_A)
    assert not Template(performative="inform").match(REQUEST_B)
    assert Template(sender={"a", "b"}).match(REQUEST_B)
    assert Template(conversation_id="c1", protocol="p", ontology="o").match(INFORM_A)
    assert not Template(conversation_id="c1", protocol="other").match(INFORM_A)


def test_composition():
    inform, from_b = Template(performative="inform"), Template(sender="b")
    assert (inform | from_b).match(REQUEST_B) and (inform | from_b).match(INFORM_A)
    assert not (inform & from_b).match(INFORM_A)
    assert (~inform).match(REQUEST_B) and not (~inform).match(INFORM_A)
    ping = Template.where(lambda m: m.content == "ping", "content is ping")
    assert (ping & ~from_b).match(Message(performative="query-ref", sender="c", content="ping"))
    assert "content is ping" in repr(ping & ~from_b)


def test_unknown_fields_and_performatives_are_refused_with_help():
    with pytest.raises(TypeError, match="unknown fields"):
        Template(colour="red")
    with pytest.raises(ValueError):
        Template(performative="shout")
