"""The sniffer, as in JADE: every ACL message of a run, live, one line each.

It subscribes to every inbox of the run (``robotopia/<run>/acl/*``) and to the
run's error key. A message sent to several receivers is one delivery per
receiver, so it shows once per receiver (``a -> b`` then ``a -> c``), the way
JADE's sniffer draws one arrow each. Once subscribed it holds a liveliness
token at ``robotopia/<run>/sniffer/<id>``: a program that sees that token knows
the sniffer will see what *it* sends next (other sessions may learn a moment later).

It joins with :func:`agents.presence.observe`: it subscribes first, and says it is ready
(``on_ready(agents present)``) only once its session sees every agent already in the run.
"""

from __future__ import annotations

import asyncio
import json
import sys
from collections.abc import Callable
from datetime import datetime
from typing import TextIO

from agents import keys
from agents.acl import BusError, Message, new_id
from agents.presence import observe
from agents.transport import Bus, ZenohOptions
from agents.wire import Rejected, decode


def format_message(message: Message, delivered_to: str, when: datetime) -> str:
    receivers = delivered_to if message.receivers == [delivered_to] else (
        f"{delivered_to} (of {','.join(message.receivers)})")
    conversation = message.conversation_id or "-"
    return (f"{when:%H:%M:%S.%f}"[:-3] + f"  {message.performative.value:<16} {message.sender} -> {receivers}"
            f"  [{conversation}]  {message.short()}")


async def sniff(run_id: str, options: ZenohOptions, out: TextIO = sys.stdout, as_json: bool = False,
                stop: asyncio.Event | None = None, on_ready: Callable[[set[str]], None] | None = None,
                timeout: float = 5.0) -> None:
    """Print the run's messages to ``out`` until ``stop`` is set (or forever).

    ``on_ready(names)`` is called once subscribed and the session sees every agent present (``names``);
    joining raises :class:`~agents.transport.BusUnavailable` when nothing answers at the endpoints, and
    ``TimeoutError`` when the present agents are not all seen within ``timeout`` seconds."""
    stop = stop or asyncio.Event()
    subscribers: list = []

    def on_messages(batch: list[tuple[str, bytes]]) -> None:
        now = datetime.now()
        for key, payload in batch:
            receiver = keys.last_chunk(key)
            for item in decode(payload):
                if isinstance(item, Rejected):
                    line = (json.dumps({"t": now.isoformat(), "key": key, "rejected": item.reason}) if as_json
                            else f"{now:%H:%M:%S.%f}"[:-3] + f"  !! {key}: {item.reason}")
                elif as_json:
                    line = json.dumps({"t": now.isoformat(), "to": receiver,
                                       "message": item.model_dump(mode="json", exclude_none=True)})
                else:
                    line = format_message(item, receiver, now)
                print(line, file=out, flush=True)

    def on_errors(batch: list[tuple[str, bytes]]) -> None:
        now = datetime.now()
        for _, payload in batch:
            try:
                error = BusError.model_validate_json(payload)
                text = f"{error.agent} rejected a payload on {error.key}: {error.reason}"
            except ValueError:
                text = payload.decode(errors="replace")[:200]
            line = json.dumps({"t": now.isoformat(), "error": text}) if as_json else (
                f"{now:%H:%M:%S.%f}"[:-3] + f"  !! error: {text}")
            print(line, file=out, flush=True)

    def prepare(bus: Bus) -> None:
        subscribers.extend([bus.subscribe(keys.all_inboxes(run_id), on_messages),
                            bus.subscribe(keys.errors(run_id), on_errors)])

    keys.run_prefix(run_id)  # a bad run id is refused before joining
    bus, present = await observe(options, run_id, timeout=timeout, prepare=prepare)
    token = bus.token(f"{keys.run_prefix(run_id)}/sniffer/{new_id()}")
    if on_ready is not None:
        on_ready(present)
    try:
        await stop.wait()
    finally:
        token.undeclare()
        for subscriber in subscribers:
            subscriber.undeclare()
        bus.close()
