"""Presence, the AMS's job: who is alive in a run, and who comes and goes.

Each running agent holds a Zenoh liveliness token at
``robotopia/<run>/presence/<agent>``. Zenoh withdraws it when the agent stops
or when its process dies (the session's links close), so a SIGKILLed agent
is reported gone without any polling of ours.

A program that joins a run to look at it (``robotopia agents``, ``sniff``, ``inject-obstacle``) opens
its session with :func:`observe`: it returns once the session sees every agent already present.
Why that takes care: a Zenoh *peer* learns the tokens of other peers only over its direct links to
them (a router does not relay one peer's tokens to another peer), and those links are made after the
session opens, as gossip tells it where the peers are; a liveliness get from a peer is answered from
what it knows so far, so right after opening it may list none, or some, of the agents. A *client*'s
get is answered by its router, which holds every token of the run; so the complete listing is asked
as a client, and a peer (or router) session then waits until it sees every one of those agents too.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass, replace
from typing import Generic, TypeVar

import zenoh

from agents import keys
from agents.transport import Bus, ZenohOptions

Event = TypeVar("Event")


@dataclass(frozen=True)
class PresenceEvent:
    agent: str
    alive: bool


class EventStream(Generic[Event]):
    """Events pushed from the bus, read with ``async for`` or :meth:`next`; closes its subscriber."""

    def __init__(self) -> None:
        self._queue: asyncio.Queue[Event] = asyncio.Queue()
        self._closers: list[Callable[[], None]] = []

    def _push(self, event: Event) -> None:
        self._queue.put_nowait(event)

    async def next(self, timeout: float | None = None) -> Event:
        """The next event; raises ``TimeoutError`` after ``timeout`` seconds."""
        async with asyncio.timeout(timeout):
            return await self._queue.get()

    def __aiter__(self) -> AsyncIterator[Event]:
        return self

    async def __anext__(self) -> Event:
        return await self._queue.get()

    def close(self) -> None:
        while self._closers:
            self._closers.pop()()

    async def __aenter__(self) -> EventStream[Event]:
        return self

    async def __aexit__(self, *exc: object) -> None:
        self.close()


class Presence:
    """Ask who is alive, or watch arrivals and departures."""

    def __init__(self, bus: Bus, run_id: str):
        self._bus = bus
        self._key = keys.presence(run_id)

    async def agents(self, timeout: float = 2.0) -> set[str]:
        """The names of the agents alive now."""
        return {keys.last_chunk(k) for k in await self._bus.alive(self._key, timeout)}

    def watch(self, history: bool = True) -> EventStream[PresenceEvent]:
        """A stream of :class:`PresenceEvent`; with ``history``, the live agents come first.

        Use as ``async with presence.watch() as events: async for event in events: ...``.
        """
        stream: EventStream[PresenceEvent] = EventStream()

        def on_batch(batch: list[tuple[str, bool]]) -> None:
            for key, alive in batch:
                stream._push(PresenceEvent(keys.last_chunk(key), alive))

        subscriber: zenoh.Subscriber = self._bus.watch_liveliness(self._key, on_batch, history=history)
        stream._closers.append(subscriber.undeclare)
        return stream

    async def wait_for(self, *names: str, timeout: float = 10.0) -> set[str]:
        """Return once every agent in ``names`` is alive, with every agent seen alive by then;
        ``TimeoutError`` names the missing ones."""
        return await self._wait(set(names), want_alive=True, timeout=timeout)

    async def wait_gone(self, *names: str, timeout: float = 10.0) -> None:
        """Return once none of ``names`` is alive; ``TimeoutError`` names those still alive."""
        await self._wait(set(names), want_alive=False, timeout=timeout)

    async def _wait(self, names: set[str], want_alive: bool, timeout: float) -> set[str]:
        alive: set[str] = set()
        seen_history = want_alive  # for "gone", the current state must be known first
        async with self.watch() as events:
            if not want_alive:
                alive = await self.agents(timeout=min(timeout, 2.0))
                seen_history = True
            try:
                async with asyncio.timeout(timeout):
                    while True:
                        if seen_history and (names <= alive if want_alive else not (names & alive)):
                            return alive
                        event = await events.next()
                        (alive.add if event.alive else alive.discard)(event.agent)
            except TimeoutError:
                state = sorted(names - alive) if want_alive else sorted(names & alive)
                what = "never appeared" if want_alive else "still alive"
                raise TimeoutError(f"after {timeout} s, agents {state} {what}") from None


async def observe(options: ZenohOptions, run_id: str, timeout: float = 2.0,
                  prepare: Callable[[Bus], None] | None = None) -> tuple[Bus, set[str]]:
    """A session on ``options`` that already sees every agent present in ``run_id``, and their names.

    The names are asked of the endpoints as a Zenoh client (its router answers with every token it
    holds; opening fails with :class:`~agents.transport.BusUnavailable` when nothing answers there). In
    client mode that session is the one returned; in another mode (peer, router, or a config file's)
    a session in that mode is opened, ``prepare(bus)`` is called on it (declare subscriptions there, so
    that they travel with the links), and it is returned once it sees every one of those agents
    (``TimeoutError`` after ``timeout`` seconds, naming the missing ones). The caller closes the bus.
    """
    probe = Bus.open(replace(options, mode="client", listen=()))
    try:
        present = await Presence(probe, run_id).agents(timeout=timeout)
    except BaseException:
        probe.close()
        raise
    if options.mode == "client":
        if prepare is not None:
            prepare(probe)
        return probe, present
    probe.close()
    bus = Bus.open(options)
    try:
        if prepare is not None:
            prepare(bus)
        # A peer's liveliness get may still miss tokens its links already brought: use its subscriber's view.
        return bus, await Presence(bus, run_id).wait_for(*present, timeout=timeout)
    except BaseException:
        bus.close()
        raise
