"""The Zenoh side of the platform: session configuration and the asyncio bridge.

Zenoh calls our callbacks on its own threads; :class:`Bus` carries what they
receive into the asyncio loop, one loop wake-up per burst rather than one per
sample, and coalesces the messages an agent sends to one key during one loop
iteration into a single Zenoh put (a JSON array, see ``docs/wire.md``).
"""

from __future__ import annotations

import asyncio
import json
import re
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import zenoh

Mode = Literal["peer", "client", "router"]

#: Where the launcher's router listens unless told otherwise (Zenoh's usual port, loopback only).
DEFAULT_ROUTER = "tcp/127.0.0.1:7447"

# A coalesced put is cut once it holds this many bytes, so one burst never becomes one giant sample.
_BATCH_BYTES = 64 * 1024


def zenoh_error_text(exc: BaseException) -> str:
    """A Zenoh error as one line, without the Rust source location it carries."""
    text = " ".join(str(exc).split())
    return re.sub(r"\s+at /\S+\.rs:\d+\.?", "", text).strip()


class BusUnavailable(ConnectionError):
    """A Zenoh session could not be opened (e.g. in client mode, when nothing answers at the endpoints)."""

    def __init__(self, options: ZenohOptions, reason: str):
        self.options = options
        self.reason = reason
        where = ", ".join(options.connect) or (f"the endpoints of {options.config_file}" if options.config_file
                                                else "no endpoint")
        super().__init__(f"could not join the bus at {where}: {reason}")


@dataclass(frozen=True)
class ZenohOptions:
    """How a process joins the bus. ``None`` means "the default for the mode" (or the config file's)."""

    mode: Mode | None = None
    connect: tuple[str, ...] = ()
    listen: tuple[str, ...] | None = None
    config_file: Path | None = None
    # Anything else, as JSON5 path -> JSON value, applied last (e.g. {"scouting/gossip/enabled": "false"}).
    extra: dict[str, str] = field(default_factory=dict)

    def to_config(self) -> zenoh.Config:
        """A ``zenoh.Config``: loopback only and multicast scouting off unless a config file says otherwise."""
        if self.config_file is not None:
            config = zenoh.Config.from_file(str(self.config_file))
        else:
            config = zenoh.Config()
            config.insert_json5("scouting/multicast/enabled", "false")
        mode = self.mode or (None if self.config_file else "peer")
        if mode is not None:
            config.insert_json5("mode", json.dumps(mode))
        listen = self.listen
        if listen is None and self.config_file is None and mode is not None:  # no file: mode is set
            listen = {"peer": ("tcp/127.0.0.1:0",), "router": (DEFAULT_ROUTER,), "client": ()}[mode]
        if listen is not None:
            config.insert_json5("listen/endpoints", json.dumps(list(listen)))
        if self.connect:
            config.insert_json5("connect/endpoints", json.dumps(list(self.connect)))
        for path, value in self.extra.items():
            config.insert_json5(path, value)
        return config


class _ToLoop:
    """Hands items from Zenoh threads to a loop callback, one wake-up per burst."""

    def __init__(self, loop: asyncio.AbstractEventLoop, deliver: Callable[[list[Any]], None]):
        self._loop = loop
        self._deliver = deliver
        self._items: deque[Any] = deque()
        self._scheduled = False

    def push(self, item: Any) -> None:  # called on a Zenoh thread
        self._items.append(item)
        if not self._scheduled:
            self._scheduled = True
            try:
                self._loop.call_soon_threadsafe(self._drain)
            except RuntimeError:  # the loop is closed: the process is going away
                pass

    def _drain(self) -> None:
        self._scheduled = False
        items = self._items
        batch = [items.popleft() for _ in range(len(items))]
        if batch:
            self._deliver(batch)


class Bus:
    """One Zenoh session used from one asyncio loop."""

    def __init__(self, session: zenoh.Session, loop: asyncio.AbstractEventLoop):
        self.session = session
        self._loop = loop
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._outbox: dict[str, list[bytes]] = {}
        self._flush_scheduled = False

    @classmethod
    def open(cls, options: ZenohOptions | None = None) -> Bus:
        """Open a session; call from inside the running loop that will use it."""
        loop = asyncio.get_running_loop()
        options = options or ZenohOptions()
        try:
            session = zenoh.open(options.to_config())
        except zenoh.ZError as exc:
            raise BusUnavailable(options, zenoh_error_text(exc)) from None
        return cls(session, loop)

    def close(self) -> None:
        self.flush()
        for publisher in self._publishers.values():
            publisher.undeclare()
        self._publishers.clear()
        self.session.close()

    # -- publishing ---------------------------------------------------------------

    def put(self, key: str, payload: bytes) -> None:
        """Publish now, reliably; blocks (back-pressure) rather than drop when the link is full."""
        publisher = self._publishers.get(key)
        if publisher is None:
            publisher = self.session.declare_publisher(
                key,
                congestion_control=zenoh.CongestionControl.BLOCK,
                reliability=zenoh.Reliability.RELIABLE,
            )
            self._publishers[key] = publisher
        publisher.put(payload)

    def send_json(self, key: str, payload: bytes) -> None:
        """Send one JSON object to ``key``, coalescing bursts.

        The first object for a key in a loop iteration goes out at once (no
        added latency); the ones that follow it in the same iteration are
        queued and put together, as one JSON array, when the iteration ends.
        """
        queue = self._outbox.get(key)
        if queue is None:
            self.put(key, payload)
            self._outbox[key] = []  # marks the key as busy for the rest of this iteration
            if not self._flush_scheduled:
                self._flush_scheduled = True
                self._loop.call_soon(self.flush)
            return
        queue.append(payload)
        if len(queue) >= 512:
            self._flush_key(key, queue)
            queue.clear()

    def flush(self) -> None:
        """Put everything queued by :meth:`send_json`, in order, per key."""
        self._flush_scheduled = False
        outbox, self._outbox = self._outbox, {}
        for key, queue in outbox.items():
            self._flush_key(key, queue)

    def _flush_key(self, key: str, queue: list[bytes]) -> None:
        if not queue:
            return
        if len(queue) == 1:
            self.put(key, queue[0])
            return
        start, size = 0, 0
        for i, item in enumerate(queue):
            size += len(item) + 1
            if size >= _BATCH_BYTES:
                self.put(key, b"[" + b",".join(queue[start : i + 1]) + b"]")
                start, size = i + 1, 0
        if start < len(queue):
            rest = queue[start:]
            self.put(key, rest[0] if len(rest) == 1 else b"[" + b",".join(rest) + b"]")

    # -- receiving ----------------------------------------------------------------

    def subscribe(self, key: str, on_batch: Callable[[list[tuple[str, bytes]]], None]) -> zenoh.Subscriber:
        """Deliver ``(key, payload)`` pairs to ``on_batch`` in the loop, in arrival order."""
        bridge = _ToLoop(self._loop, on_batch)
        return self.session.declare_subscriber(
            key, lambda sample: bridge.push((str(sample.key_expr), sample.payload.to_bytes()))
        )

    def token(self, key: str) -> zenoh.LivelinessToken:
        """Announce something alive at ``key`` until the token is undeclared or the process dies."""
        return self.session.liveliness().declare_token(key)

    def watch_liveliness(
        self, key: str, on_batch: Callable[[list[tuple[str, bool]]], None], history: bool = True
    ) -> zenoh.Subscriber:
        """Deliver ``(key, alive)`` pairs; with ``history`` the tokens already alive come first."""
        bridge = _ToLoop(self._loop, on_batch)
        return self.session.liveliness().declare_subscriber(
            key,
            lambda sample: bridge.push((str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT)),
            history=history,
        )

    async def alive(self, key: str, timeout: float = 2.0) -> list[str]:
        """The keys of the liveliness tokens alive now under ``key``."""
        replies = await self._collect(
            lambda handler: self.session.liveliness().get(key, handler, timeout=timeout), timeout
        )
        return [k for k, _ in replies]

    async def query(self, selector: str, timeout: float = 2.0) -> list[tuple[str, bytes]]:
        """Ask every queryable under ``selector``; returns ``(key, payload)`` replies."""
        return await self._collect(
            lambda handler: self.session.get(
                selector,
                handler,
                target=zenoh.QueryTarget.ALL,
                consolidation=zenoh.ConsolidationMode.NONE,
                timeout=timeout,
            ),
            timeout,
        )

    async def _collect(self, start: Callable[[Any], Any], timeout: float) -> list[tuple[str, bytes]]:
        done = self._loop.create_future()
        replies: list[tuple[str, bytes]] = []

        def on_reply(reply: zenoh.Reply) -> None:
            if reply.ok is not None:
                replies.append((str(reply.ok.key_expr), reply.ok.payload.to_bytes()))

        def finish() -> None:
            if not done.done():
                done.set_result(None)

        def on_done() -> None:
            try:
                self._loop.call_soon_threadsafe(finish)
            except RuntimeError:
                pass

        start(zenoh.handlers.Callback(on_reply, on_done))
        # Zenoh ends the query itself at ``timeout``; the margin only guards against a lost end.
        async with asyncio.timeout(timeout + 1.0):
            await done
        return list(replies)

    def serve(self, key: str, answer: Callable[[], bytes]) -> zenoh.Queryable:
        """Answer queries on ``key`` with ``answer()`` (called on a Zenoh thread: keep it pure)."""

        def on_query(query: zenoh.Query) -> None:
            query.reply(key, answer())

        return self.session.declare_queryable(key, on_query)
