"""zenoh-python peer: two zenoh peers (no router) linked over tcp/127.0.0.1.

A listens, B connects.  A publishes on a2b, B publishes on b2a.  zenoh calls
subscriber callbacks on its own threads, so each callback only hands the
payload to the asyncio loop with call_soon_threadsafe; all logic runs there.
"""

import asyncio
import json

import zenoh
from _common import HOST, Child, Responder, drive, free_port, main, queue_recv, signal_ready, wait_until

A2B, B2A = "bench/peers/a2b", "bench/peers/b2a"


def config(listen: str | None = None, connect: str | None = None) -> zenoh.Config:
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps("peer"))
    # No multicast, no gossip: the one configured loopback link is all there is.
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("scouting/gossip/enabled", "false")
    conf.insert_json5("listen/endpoints", json.dumps([listen] if listen else []))
    conf.insert_json5("connect/endpoints", json.dumps([connect] if connect else []))
    return conf


def publisher(session: zenoh.Session, key: str) -> zenoh.Publisher:
    # The default congestion control is DROP, which loses messages in a flood;
    # BLOCK makes put() wait for queue space instead, so none are lost.
    return session.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK)


def subscribe(session: zenoh.Session, key: str, on_msg) -> zenoh.Subscriber:
    loop = asyncio.get_running_loop()
    return session.declare_subscriber(
        key, lambda sample: loop.call_soon_threadsafe(on_msg, sample.payload.to_string())
    )


async def parent(counts: dict, budget: float) -> dict:
    port = free_port()
    session = zenoh.open(config(listen=f"tcp/{HOST}:{port}"))
    try:
        q: asyncio.Queue = asyncio.Queue()
        sub = subscribe(session, B2A, q.put_nowait)  # noqa: F841 - undeclared if dropped
        pub = publisher(session, A2B)
        with Child(__file__, port, counts["flood"], budget) as child:
            await child.wait_ready()
            await wait_until(lambda: pub.matching_status, 10, "B's subscriber never seen by A")

            async def send(msg: str) -> None:
                pub.put(msg)

            return await drive(send, queue_recv(q), counts, child)
    finally:
        session.close()


async def child(port: int, flood: int) -> None:
    session = zenoh.open(config(connect=f"tcp/{HOST}:{port}"))
    pub = publisher(session, B2A)
    responder = Responder(flood)

    def on_msg(msg: str) -> None:
        reply = responder.on_message(msg)
        if reply is not None:
            pub.put(reply)

    sub = subscribe(session, A2B, on_msg)  # noqa: F841 - undeclared if dropped
    await wait_until(lambda: pub.matching_status, 10, "A's subscriber never seen by B")
    signal_ready()
    await asyncio.Event().wait()  # serve until A kills us


if __name__ == "__main__":
    main(
        "zenoh",
        lambda args, counts, budget: asyncio.run(parent(counts, budget)),
        lambda args: asyncio.run(child(args.port, args.flood)),
    )
