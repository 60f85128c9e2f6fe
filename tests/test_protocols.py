"""FIPA-Request, Contract-Net and Subscribe between agents on an in-process bus."""

from __future__ import annotations

import asyncio
from contextlib import AsyncExitStack

import pytest

from agents import Agent, Message, Performative, Template
from agents.examples import Bidder, Counter
from agents.protocols import (
    ContractNetResponder,
    Failed,
    NotUnderstood,
    ProtocolTimeout,
    Refuse,
    Refused,
    RequestResponder,
    SubscribeResponder,
    contract_net,
    request,
    subscribe,
)


class Calculator(RequestResponder):
    async def handle_request(self, request: Message):
        op, a, b = request.content
        if op == "div" and b == 0:
            raise ZeroDivisionError("division by zero")
        if op not in ("add", "div"):
            raise Refuse(f"unknown operation {op!r}")
        return a + b if op == "add" else a / b


class SlowCalculator(Calculator):
    agree_first = True

    async def handle_request(self, request: Message):
        await asyncio.sleep(0.02)
        return await super().handle_request(request)


class CalculatorAgent(Agent):
    async def setup(self):
        self.add_behaviour(SlowCalculator() if self.config.get("slow") else Calculator())


async def test_request_inform_refuse_failure(bus, run_id):
    async with CalculatorAgent("calc", run_id).started(bus), Agent("me", run_id).started(bus) as me:
        reply = await request(me, "calc", ["add", 2, 3], timeout=5)
        assert (reply.performative, reply.content, reply.sender) == (Performative.INFORM, 5, "calc")
        with pytest.raises(Refused, match="unknown operation") as refused:
            await request(me, "calc", ["pow", 2, 3], timeout=5)
        assert refused.value.message.performative is Performative.REFUSE
        with pytest.raises(Failed, match="ZeroDivisionError"):
            await request(me, "calc", ["div", 1, 0], timeout=5)
        assert len(me.mailbox) == 0  # every reply was consumed by its own conversation


async def test_request_with_agree_then_inform(bus, run_id):
    agreed: list[Message] = []
    async with CalculatorAgent("calc", run_id, {"slow": True}).started(bus), \
            Agent("me", run_id).started(bus) as me:
        reply = await request(me, "calc", ["div", 1, 4], timeout=5, on_agree=agreed.append)
        assert reply.content == 0.25
        assert [m.performative for m in agreed] == [Performative.AGREE]


async def test_request_times_out_when_nobody_answers(bus, run_id):
    async with Agent("me", run_id).started(bus) as me:
        with pytest.raises(ProtocolTimeout, match="nobody did not answer"):
            await request(me, "nobody", "anything", timeout=0.1)


async def test_expired_requests_are_refused(bus, run_id):
    async with CalculatorAgent("calc", run_id).started(bus), Agent("me", run_id).started(bus) as me:
        from datetime import UTC, datetime, timedelta
        await me.send(Message(performative="request", receivers=["calc"], content=["add", 1, 1],
                              protocol="fipa-request", conversation_id="old", reply_with="r",
                              reply_by=datetime.now(UTC) - timedelta(seconds=1)))
        reply = await me.receive(Template(conversation_id="old"), timeout=5)
        assert reply.performative is Performative.REFUSE and "reply_by" in reply.content


async def test_ping_agent_answers_pong_and_not_understood_otherwise(bus, run_id):
    from agents.examples import PingAgent
    async with PingAgent("ping", run_id).started(bus), Agent("me", run_id).started(bus) as me:
        pong = await request(me, "ping", "ping", performative=Performative.QUERY_REF, timeout=5)
        assert pong.content == "pong"
        with pytest.raises(NotUnderstood):
            await request(me, "ping", "pong?", performative=Performative.QUERY_REF, timeout=5)


class Picky(ContractNetResponder):
    """Proposes its configured price, refuses if it has none, fails the work if told to."""

    async def propose(self, cfp):
        price = self.agent.config.get("price")
        if price is None:
            raise Refuse("not interested")
        return price

    async def perform(self, cfp, award):
        if self.agent.config.get("fail"):
            raise RuntimeError("engine broke")
        return f"{self.agent.name} did {cfp.content}"


class PickyAgent(Agent):
    async def setup(self):
        self.add_behaviour(Picky())


async def test_contract_net_collects_proposals_refusals_and_silence_then_awards(bus, run_id):
    configs = {"cheap": {"price": 3}, "dear": {"price": 9}, "lazy": {}, "broken": {"price": 5, "fail": True}}
    agents = [PickyAgent(name, run_id, cfg) for name, cfg in configs.items()]
    async with AsyncExitStack() as stack:
        boss = await stack.enter_async_context(Agent("boss", run_id).started(bus))
        for agent in agents:
            await stack.enter_async_context(agent.started(bus))
        result = await contract_net(
            boss, ["cheap", "dear", "lazy", "broken", "ghost"], "dig",
            select=lambda proposals: [p for p in proposals if p.content <= 5],
            proposal_timeout=0.5, result_timeout=5,
        )
    assert sorted(p.sender for p in result.proposals) == ["broken", "cheap", "dear"]
    assert [r.sender for r in result.refusals] == ["lazy"]
    assert result.silent == ["ghost"]
    assert sorted(result.winners) == ["broken", "cheap"]
    assert [r.content for r in result.results] == ["cheap did dig"]
    assert [f.sender for f in result.failures] == ["broken"] and "engine broke" in result.failures[0].content
    assert result.unfinished == []


async def test_contract_net_default_choice_is_the_cheapest_bid(bus, run_id):
    positions = {"b1": (0, 0), "b2": (3, 3), "b3": (10, 0)}
    bidders = [Bidder(name, run_id, {"x": x, "y": y}) for name, (x, y) in positions.items()]
    async with AsyncExitStack() as stack:
        boss = await stack.enter_async_context(Agent("boss", run_id).started(bus))
        for bidder in bidders:
            await stack.enter_async_context(bidder.started(bus))
        result = await contract_net(boss, list(positions), {"x": 4, "y": 3}, proposal_timeout=5)
    assert result.winners == ["b2"]
    assert result.results[0].content == {"done_by": "b2", "cost": 1.0}
    assert len(result.proposals) == 3 and result.silent == []


async def test_subscription_stream_and_cancel(bus, run_id):
    counter = Counter("counter", run_id, {"period": 0.01})
    async with counter.started(bus), Agent("me", run_id).started(bus) as me:
        async with subscribe(me, "counter", timeout=5) as updates:
            values = [(await updates.next(timeout=5)).content for _ in range(5)]
            assert values == sorted(values) and len(set(values)) == 5
        topic = counter.topic
        assert topic.subscriptions == {}  # the cancel reached the publisher before subscribe() returned
        await asyncio.sleep(0.05)
        assert me.mailbox.take(Template(performative="inform")) is None


class Gatekeeper(SubscribeResponder):
    async def accept(self, subscription):
        if subscription.content != "open":
            raise Refuse("closed topic")
        return "welcome"


class GateAgent(Agent):
    async def setup(self):
        self.topic = self.add_behaviour(Gatekeeper())


async def test_subscription_refused_and_first_inform(bus, run_id):
    async with GateAgent("gate", run_id).started(bus) as gate, Agent("me", run_id).started(bus) as me:
        with pytest.raises(Refused, match="closed topic"):
            async with subscribe(me, "gate", "secret", timeout=5):
                pass
        async with subscribe(me, "gate", "open", timeout=5) as updates:
            assert (await updates.next(timeout=5)).content == "welcome"
            assert await gate.topic.notify("news") == 1
            assert (await updates.next(timeout=5)).content == "news"
            with pytest.raises(ProtocolTimeout):
                await updates.next(timeout=0.05)
