"""Robotopia's side of the bus benchmark: two agents in two processes, FIPA-ACL over Zenoh.

Same harness as the peers (``bench/peers/_common.py``: same 200-byte content,
same counts, same driver): A is an agent in this process whose session listens
on loopback, B is an agent in a child process connected to it. Every message
is a full ACL ``Message`` built, validated, serialised, sent, received,
validated and matched against a template on the other side.

    .venv/bin/python bench/robotopia_peer.py [--quick]
"""

from __future__ import annotations

import asyncio
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE / "peers"), str(HERE.parent)]

from _common import HOST, Child, Responder, drive, free_port, main, signal_ready  # noqa: E402

from agents import Agent, Bus, CyclicBehaviour, Message, Performative, ZenohOptions  # noqa: E402
from agents.runner import run  # noqa: E402

RUN = "bench"
CHILD_SCRIPT = __file__


async def parent(counts: dict, budget: float) -> dict:
    port = free_port()
    bus = Bus.open(ZenohOptions(listen=(f"tcp/{HOST}:{port}",), extra={"scouting/gossip/enabled": "false"}))
    try:
        async with Agent("a", RUN).started(bus) as a:
            with Child(CHILD_SCRIPT, port, counts["flood"], budget) as child:
                await child.wait_ready()
                await a.presence.wait_for("b", timeout=30)

                async def send(text: str) -> None:
                    await a.send(Message(performative=Performative.INFORM, receivers=["b"], content=text))

                async def recv(timeout: float) -> str | None:
                    message = await a.receive(timeout=timeout)
                    return None if message is None else message.content

                return await drive(send, recv, counts, child)
    finally:
        bus.close()


class _Respond(CyclicBehaviour):
    def __init__(self, flood: int):
        super().__init__()
        self.responder = Responder(flood)

    async def run(self) -> None:
        message = await self.receive()
        reply = self.responder.on_message(message.content)
        if reply is not None:
            await self.send(message.create_reply(Performative.INFORM, reply))


async def child(port: int, flood: int) -> None:
    bus = Bus.open(ZenohOptions(listen=(), connect=(f"tcp/{HOST}:{port}",),
                                extra={"scouting/gossip/enabled": "false"}))
    b = Agent("b", RUN)
    b.add_behaviour(_Respond(flood))
    async with b.started(bus):
        await b.presence.wait_for("a", timeout=30)
        signal_ready()
        await asyncio.Event().wait()  # serve until A kills us


if __name__ == "__main__":
    main(
        "robotopia",
        lambda args, counts, budget: run(parent(counts, budget)),
        lambda args: run(child(args.port, args.flood)),
    )
