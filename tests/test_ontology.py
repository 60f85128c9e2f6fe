"""Typed content: receivers get validated models, or answer not-understood with the reason."""

from __future__ import annotations

import pytest
from pydantic import BaseModel

from agents import Agent, Message, Ontology, Performative, Template

navigation = Ontology("test.navigation")


@navigation.content("goto")
class Goto(BaseModel):
    x: float
    y: float
    speed: float = 1.0


class Navigator(Agent):
    ontologies = (navigation,)


def test_an_ontology_refuses_two_models_under_one_name():
    with pytest.raises(ValueError, match="already has"):
        navigation.content("goto")(Goto)


async def test_a_model_as_content_arrives_as_a_validated_model(bus, run_id):
    async with Navigator("robot", run_id).started(bus) as robot, Agent("me", run_id).started(bus) as me:
        await me.send(Message(performative="request", receivers=["robot"], content=Goto(x=1, y=2)))
        got = await robot.receive(timeout=5)
        assert (got.ontology, got.content_type) == ("test.navigation", "goto")
        assert got.content == Goto(x=1, y=2, speed=1.0)


@pytest.mark.parametrize("ontology, content_type, content, reason, field", [
    ("test.navigation", "goto", {"x": "north", "y": 2}, "not a valid test.navigation/goto", "content.x"),
    ("test.navigation", "fly", {"x": 1}, "no content type 'fly'", None),
    ("test.navigation", None, {"x": 1, "y": 1}, "needs a content_type", None),
    ("test.weather", "rain", {}, "unknown ontology 'test.weather'", None),
])
async def test_unreadable_content_gets_not_understood_with_the_reason(bus, run_id, ontology, content_type,
                                                                       content, reason, field):
    async with Navigator("robot", run_id).started(bus) as robot, Agent("me", run_id).started(bus) as me:
        await me.send(Message(performative="request", receivers=["robot"], ontology=ontology,
                              content_type=content_type, content=content, conversation_id="c", reply_with="r"))
        answer = await me.receive(Template(conversation_id="c"), timeout=5)
        assert answer.performative is Performative.NOT_UNDERSTOOD
        assert answer.sender == "robot" and answer.in_reply_to == "r"
        assert reason in answer.content["reason"]
        if field:
            assert [f["field"] for f in answer.content["fields"]] == [field]
        assert len(robot.mailbox) == 0  # the bad message never reached a behaviour


@navigation.content("arrived")
class Arrived(BaseModel):
    x: float
    y: float


async def test_replies_carry_their_own_content_typed_or_plain(bus, run_id):
    async with Navigator("robot", run_id).started(bus) as robot, Navigator("boss", run_id).started(bus) as boss:
        await boss.send(Message(performative="request", receivers=["robot"], content=Goto(x=1, y=2),
                                conversation_id="c1"))
        order = await robot.receive(timeout=5)
        await robot.send(order.create_reply(Performative.AGREE, "on my way"))
        await robot.send(order.create_reply(Performative.INFORM, Arrived(x=order.content.x, y=order.content.y)))
        agree = await boss.receive(Template(performative="agree"), timeout=5)
        assert (agree.ontology, agree.content) == (None, "on my way")
        done = await boss.receive(Template(performative="inform"), timeout=5)
        assert done.content == Arrived(x=1, y=2) and done.content_type == "arrived"
        assert await robot.receive(timeout=0.05) is None  # no not-understood came back


@navigation.content("sighting")
class Sighting(BaseModel):
    obstacle: str | None  # required, and may be null: the null must survive the wire


async def test_nulls_inside_content_survive_the_wire(bus, run_id):
    async with Navigator("robot", run_id).started(bus) as robot, Agent("me", run_id).started(bus) as me:
        await me.send(Message(performative="inform", receivers=["robot"], content=Sighting(obstacle=None)))
        got = await robot.receive(timeout=5)
        assert got.content == Sighting(obstacle=None)


def test_a_timed_release_is_checked_knot_by_knot():
    """A move-release's timed path comes from the network: times that do not increase, or a value that is not
    finite, are refused with the field named, before the robot tracks it."""
    from pydantic import ValidationError

    from institution.ontology import MoveRelease

    good = MoveRelease(status="go", plan=1, trajectory=[(0.0, 1, 2, 0, 0, 0), (0.5, 1.5, 2, 0, 1, 0)])
    assert good.trajectory[1] == (0.5, 1.5, 2.0, 0.0, 1.0, 0.0)
    for bad, why in [([(0.5, 1, 2, 0, 0, 0), (0.5, 1, 2, 0, 0, 0)], "increase strictly"),
                     ([(0.0, float("nan"), 2, 0, 0, 0)], "finite"), ([(0.0, 1, 2, 0)], "trajectory")]:
        with pytest.raises(ValidationError, match=why) as caught:
            MoveRelease(status="go", plan=1, trajectory=bad)
        assert caught.value.errors()[0]["loc"][0] == "trajectory"
