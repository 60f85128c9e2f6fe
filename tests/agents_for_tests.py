"""Agent classes the multi-process tests start with ``python -m agents run``."""

from __future__ import annotations

from agents import Agent, CyclicBehaviour, Message, OneShotBehaviour, Performative, Template


class Burster(Agent):
    """Waits for ``to`` to be alive, then sends it ``count`` informs numbered 0..count-1."""

    async def setup(self) -> None:
        self.add_behaviour(_Burst())


class _Burst(OneShotBehaviour):
    async def run(self) -> None:
        agent = self.agent
        to, count = agent.config["to"], int(agent.config["count"])
        await agent.presence.wait_for(to, timeout=30)
        padding = "x" * int(agent.config.get("padding", 200))
        for seq in range(count):
            await self.send(Message(performative=Performative.INFORM, receivers=[to],
                                    content={"seq": seq, "pad": padding}, conversation_id="burst"))


class Echo(Agent):
    """Answers every request with an inform carrying the same content."""

    async def setup(self) -> None:
        self.add_behaviour(_Echo(), Template(performative=Performative.REQUEST))


class _Echo(CyclicBehaviour):
    async def run(self) -> None:
        message = await self.receive()
        if message is not None:
            await self.send(message.create_reply(Performative.INFORM, message.content))


class Farewell(Agent):
    """On takedown, tells ``notify`` it is leaving (to check SIGTERM runs takedown)."""

    async def takedown(self) -> None:
        await self.send(Message(performative=Performative.INFORM, receivers=[self.config["notify"]],
                                content="goodbye"))


class FailingSetup(Agent):
    async def setup(self) -> None:
        raise RuntimeError("setup failed on purpose")


from agents.protocols import Refuse  # noqa: E402
from institution.member import OrgMember  # noqa: E402


class Rebel(OrgMember):
    """Plays its roles but refuses every mission it is given (to see violations recorded)."""

    async def on_mission(self, order) -> None:
        raise Refuse(f"{self.name} will not execute {order.mission}")
