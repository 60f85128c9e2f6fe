"""mango-agents peer: one agent per process, each in its own TCP container on
127.0.0.1 (default JSON codec).  A sends with Agent.send_message; B answers
from handle_message, replying to the sender address found in the meta data.
"""

import asyncio

from _common import HOST, Child, Responder, drive, free_port, main, queue_recv, signal_ready
from mango import Agent, AgentAddress, activate, create_tcp_container, sender_addr


class Peer(Agent):
    def __init__(self, on_message):
        super().__init__()
        self._on_message = on_message

    def handle_message(self, content, meta):
        self._on_message(content, meta)


async def parent(counts: dict, budget: float) -> dict:
    q: asyncio.Queue = asyncio.Queue()
    container = create_tcp_container((HOST, free_port()))
    agent = container.register(Peer(lambda content, meta: q.put_nowait(content)), suggested_aid="a")
    async with activate(container):
        b_port = free_port()
        with Child(__file__, b_port, counts["flood"], budget) as child:
            await child.wait_ready()
            b_addr = AgentAddress((HOST, b_port), "b")

            async def send(msg: str) -> None:
                if not await agent.send_message(msg, receiver_addr=b_addr):
                    raise RuntimeError("mango send_message failed")

            return await drive(send, queue_recv(q), counts, child)


async def child(port: int, flood: int) -> None:
    responder = Responder(flood)
    container = create_tcp_container((HOST, port))

    def on_message(content, meta):
        reply = responder.on_message(content)
        if reply is not None:
            # handle_message is synchronous; sending is a coroutine, so schedule it.
            agent.schedule_instant_task(agent.send_message(reply, receiver_addr=sender_addr(meta)))

    agent = container.register(Peer(on_message), suggested_aid="b")
    async with activate(container):
        signal_ready()
        await asyncio.Event().wait()  # serve until A kills us


if __name__ == "__main__":
    main(
        "mango",
        lambda args, counts, budget: asyncio.run(parent(counts, budget)),
        lambda args: asyncio.run(child(args.port, args.flood)),
    )
