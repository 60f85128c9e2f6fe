"""The directory, the DF's job: services registered by agents, found by type and properties.

There is no directory server. A service registered by agent A is, at
``robotopia/<run>/df/<type>/<A>/<name>``, both a liveliness token (so it is
gone when A is) and a queryable that answers its description. A search is a
Zenoh query to every provider at once; a watch is a liveliness subscription.
"""

from __future__ import annotations

import asyncio
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import BaseModel, Field, JsonValue, ValidationError

from agents import keys
from agents.presence import EventStream
from agents.transport import Bus


class ServiceDescription(BaseModel):
    """A service one agent provides (JSON on the wire: the answer of its queryable)."""

    type: str
    name: str
    provider: str = ""
    properties: dict[str, JsonValue] = Field(default_factory=dict)

    def matches(self, properties: dict[str, Any]) -> bool:
        return all(self.properties.get(k) == v for k, v in properties.items())


@dataclass(frozen=True)
class DirectoryEvent:
    kind: Literal["registered", "deregistered"]
    service: ServiceDescription


class Directory:
    """Register this agent's services; search and watch everyone's."""

    def __init__(self, bus: Bus, run_id: str, agent: str):
        self._bus = bus
        self._run_id = run_id
        self._agent = agent
        self._registered: dict[tuple[str, str], tuple[ServiceDescription, Any, Any]] = {}

    def register(self, type: str, name: str | None = None, **properties: JsonValue) -> ServiceDescription:
        """Offer a service of ``type`` (named ``name``, default the type) with ``properties``."""
        name = name or type
        key = keys.service(self._run_id, type, self._agent, name)
        service = ServiceDescription(type=type, name=name, provider=self._agent, properties=properties)
        self.deregister(type, name)
        answer = service.model_dump_json().encode()
        queryable = self._bus.serve(key, lambda: answer)  # first answerable, then announced
        token = self._bus.token(key)
        self._registered[(type, name)] = (service, queryable, token)
        return service

    def deregister(self, type: str, name: str | None = None) -> None:
        entry = self._registered.pop((type, name or type), None)
        if entry is not None:
            _, queryable, token = entry
            token.undeclare()
            queryable.undeclare()

    @property
    def registered(self) -> list[ServiceDescription]:
        return [service for service, _, _ in self._registered.values()]

    def close(self) -> None:
        for type, name in list(self._registered):
            self.deregister(type, name)

    async def search(
        self, type: str | None = None, *, provider: str | None = None, timeout: float = 2.0, **properties: Any
    ) -> list[ServiceDescription]:
        """Every live service of ``type`` (any if None) whose properties include ``properties``."""
        replies = await self._bus.query(keys.service(self._run_id, type, provider, None), timeout)
        found = []
        for _, payload in replies:
            try:
                service = ServiceDescription.model_validate_json(payload)
            except ValidationError:
                continue  # somebody else's bad answer must not spoil the search
            if service.matches(properties):
                found.append(service)
        return sorted(found, key=lambda s: (s.type, s.provider, s.name))

    def watch(self, type: str | None = None, timeout: float = 2.0) -> EventStream[DirectoryEvent]:
        """A stream of :class:`DirectoryEvent` for services of ``type``; those alive now come first."""
        stream: EventStream[DirectoryEvent] = EventStream()
        known: dict[str, ServiceDescription] = {}
        alive_keys: set[str] = set()
        pending: set[asyncio.Task[None]] = set()

        async def describe(key: str) -> None:
            replies = await self._bus.query(key, timeout)
            if key not in alive_keys:
                return  # it went away while we asked: its deregistration was already told
            for _, payload in replies:
                try:
                    service = ServiceDescription.model_validate_json(payload)
                except ValidationError:
                    return
                known[key] = service
                stream._push(DirectoryEvent("registered", service))
                return

        def on_batch(batch: list[tuple[str, bool]]) -> None:
            for key, alive in batch:
                if alive:
                    alive_keys.add(key)
                    task = asyncio.get_running_loop().create_task(describe(key))
                    pending.add(task)
                    task.add_done_callback(pending.discard)
                else:
                    alive_keys.discard(key)
                    service = known.pop(key, None) or _from_key(key)
                    stream._push(DirectoryEvent("deregistered", service))

        subscriber = self._bus.watch_liveliness(keys.service(self._run_id, type, None, None), on_batch)
        stream._closers.append(subscriber.undeclare)
        def cancel_pending() -> None:
            for task in list(pending):
                task.cancel()

        stream._closers.append(cancel_pending)
        return stream


def _from_key(key: str) -> ServiceDescription:
    type, provider, name = key.split("/")[-3:]
    return ServiceDescription(type=type, name=name, provider=provider)
