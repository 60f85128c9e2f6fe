"""Small agents to learn from and to check a bus with.

* :class:`PingAgent` answers ``query-ref "ping"`` with ``inform "pong"``.
* :class:`Bidder` answers calls for proposals with a cost (contract net).
* :class:`Counter` publishes a count to its subscribers (FIPA-Subscribe).
"""

from __future__ import annotations

import math

from agents.acl import Message, Performative
from agents.agent import Agent
from agents.behaviours import CyclicBehaviour, TickerBehaviour
from agents.protocols import ContractNetResponder, Refuse, SubscribeResponder
from agents.template import Template


class PingAgent(Agent):
    """The smallest useful agent: ``query-ref "ping"`` -> ``inform "pong"``, same conversation."""

    async def setup(self) -> None:
        self.add_behaviour(_AnswerPing(), Template(performative=Performative.QUERY_REF))


class _AnswerPing(CyclicBehaviour):
    async def run(self) -> None:
        query = await self.receive()
        if query is None:
            return
        if query.content == "ping":
            await self.send(query.create_reply(Performative.INFORM, "pong"))
        else:
            await self.send(query.create_reply(Performative.NOT_UNDERSTOOD,
                                               {"reason": f"I only answer \"ping\", not {query.content!r}"}))


class Bidder(Agent):
    """Bids its distance to a task's position (config: ``{"x": .., "y": .., "max_range": ..}``).

    A task is ``{"x": .., "y": ..}``; beyond ``max_range`` it refuses. An awarded
    task is answered with ``{"done_by": name, "cost": ...}``.
    """

    async def setup(self) -> None:
        bid = self.add_behaviour(_Bid(self.config))
        if math.isinf(bid.max_range):  # infinity is not JSON: no range means any
            self.directory.register("bidder", x=bid.x, y=bid.y)
        else:
            self.directory.register("bidder", x=bid.x, y=bid.y, max_range=bid.max_range)


class _Bid(ContractNetResponder):
    def __init__(self, config: dict):
        super().__init__()
        self.x, self.y = float(config.get("x", 0.0)), float(config.get("y", 0.0))
        self.max_range = float(config.get("max_range", math.inf))

    async def propose(self, cfp: Message) -> float:
        try:
            cost = math.hypot(float(cfp.content["x"]) - self.x, float(cfp.content["y"]) - self.y)
        except (TypeError, KeyError, ValueError):
            raise Refuse("a task is {\"x\": number, \"y\": number}") from None
        if cost > self.max_range:
            raise Refuse(f"out of range ({cost:.1f} > {self.max_range:.1f})")
        return cost

    async def perform(self, cfp: Message, award: Message) -> dict:
        return {"done_by": self._require_agent().name, "cost": award.content}


class Counter(Agent):
    """Counts every ``period`` seconds (config ``{"period": 0.1}``) and tells its subscribers."""

    async def setup(self) -> None:
        self.topic = self.add_behaviour(_CountTopic())
        self.add_behaviour(_Tick(float(self.config.get("period", 0.1)), self.topic))


class _CountTopic(SubscribeResponder):
    count = 0

    async def accept(self, subscription: Message) -> int:
        return self.count


class _Tick(TickerBehaviour):
    def __init__(self, period: float, topic: _CountTopic):
        super().__init__(period)
        self.topic = topic

    async def run(self) -> None:
        self.topic.count += 1
        await self.topic.notify(self.topic.count)
