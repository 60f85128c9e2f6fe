"""ACL messages, their wire form and the rejection of what is not one."""

from __future__ import annotations

import json

import pytest

from agents import Message, Performative
from agents.wire import Rejected, decode, encode

FIPA_ACTS = """accept-proposal agree cancel cfp confirm disconfirm failure inform inform-if inform-ref
not-understood propagate propose proxy query-if query-ref refuse reject-proposal request request-when
request-whenever subscribe""".split()


def test_every_fipa_communicative_act_is_a_performative():
    assert sorted(p.value for p in Performative) == sorted(FIPA_ACTS)


def test_wire_form_is_one_snake_case_json_object():
    message = Message(performative="query-ref", sender="a", receivers=["b"], content="ping",
                      conversation_id="c1", reply_with="r1")
    wire = json.loads(encode(message))
    assert wire == {"performative": "query-ref", "sender": "a", "receivers": ["b"], "reply_to": [],
                    "content": "ping", "language": "json", "conversation_id": "c1", "reply_with": "r1"}
    assert decode(encode(message)) == [message]


def test_reply_keeps_the_conversation_and_answers_reply_with():
    query = Message(performative=Performative.QUERY_REF, sender="a", receivers=["b"], content="ping",
                    conversation_id="c1", reply_with="r1", protocol="fipa-query", ontology="o")
    reply = query.create_reply(Performative.INFORM, "pong")
    assert reply.receivers == ["a"]
    assert (reply.conversation_id, reply.in_reply_to, reply.protocol) == ("c1", "r1", "fipa-query")
    assert reply.ontology is None  # plain content; a content model brings its own ontology when sent
    assert reply.sender is None  # the replying agent's send() fills it


def test_reply_goes_to_reply_to_when_set_and_falls_back_to_the_conversation():
    query = Message(performative="request", sender="a", reply_to=["x", "y"], conversation_id="c9")
    reply = query.create_reply(Performative.AGREE)
    assert reply.receivers == ["x", "y"]
    assert reply.in_reply_to == "c9"


def test_a_batch_is_a_json_array_and_a_bad_element_spoils_only_itself():
    good = encode(Message(performative="inform", sender="a", receivers=["b"], content=1))
    items = decode(b"[" + good + b',{"performative":"shout","sender":"a"},' + good + b"]")
    assert isinstance(items[0], Message) and isinstance(items[2], Message)
    assert isinstance(items[1], Rejected)
    assert items[1].fields[0].field == "[1].performative"


@pytest.mark.parametrize("payload, reason, field", [
    (b"\xff\x00garbage", "not valid JSON", None),
    (b"42", "not a JSON object", None),
    (b'{"sender": "a"}', "performative", "performative"),
    (b'{"performative": "inform"}', "no sender", "sender"),
    (b'{"performative": "inform", "sender": "a", "colour": "red"}', "colour", "colour"),
    (b'{"performative": "inform", "sender": "a/b"}', "agent name", "sender"),
    (b'{"performative": "inform", "sender": "a", "reply_by": "tomorrow"}', "reply_by", "reply_by"),
])
def test_rejections_name_the_field_and_what_was_expected(payload, reason, field):
    [item] = decode(payload)
    assert isinstance(item, Rejected)
    assert reason in item.reason
    assert field is None or [f.field for f in item.fields] == [field]
