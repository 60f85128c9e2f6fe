"""The agent: a name on the bus, a mailbox, and the behaviours it owns.

    class Greeter(Agent):
        async def setup(self):
            self.add_behaviour(Hello())

An agent starts with :meth:`Agent.run` (the process runner does it for you):
it subscribes to its inbox, runs ``setup()``, announces its presence — only
then can others see it, so presence is the readiness handshake — and runs
its behaviours until :meth:`stop`. Stopping cancels every behaviour, runs
``takedown()``, withdraws its services and presence, and returns.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncIterator, Iterable
from contextlib import asynccontextmanager
from typing import Any, ClassVar, TypeVar

from pydantic import BaseModel

from agents import keys
from agents.acl import BusError, Message, NotUnderstoodContent, Performative, new_id
from agents.behaviours import Behaviour
from agents.directory import Directory
from agents.mailbox import Mailbox
from agents.ontology import ContentError, Ontology, OntologyRegistry, typed_fields
from agents.presence import Presence
from agents.template import Template
from agents.transport import Bus
from agents.wire import Rejected, decode, encode

B = TypeVar("B", bound=Behaviour)


class AgentNotRunning(RuntimeError):
    """Raised when the bus is needed before ``run()`` started the agent (or after it stopped)."""


class Agent:
    """Subclass it, override ``setup()`` (and maybe ``takedown()``), add behaviours."""

    #: The ontologies whose content this agent can read (others get ``not-understood``).
    ontologies: ClassVar[Iterable[Ontology]] = ()

    def __init__(self, name: str, run_id: str, config: dict[str, Any] | None = None):
        self.name = keys.check_name(name, "agent name")
        self.run_id = keys.check_name(run_id, "run id")
        self.config: dict[str, Any] = dict(config or {})
        self.log = logging.getLogger(f"robotopia.agent.{name}")
        self.registry = OntologyRegistry(self.ontologies)
        self.mailbox = Mailbox()
        self._behaviours: set[Behaviour] = set()
        self._pending: list[Behaviour] = []
        self._group: asyncio.TaskGroup | None = None
        self._stop: asyncio.Event | None = None
        self._ready: asyncio.Event | None = None
        self._bus: Bus | None = None
        self._presence: Presence | None = None
        self._directory: Directory | None = None
        self.inbox_key = keys.inbox(run_id, name)
        self._inbox_keys: dict[str, str] = {}  # receiver -> its inbox key (the hot path of send)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r} run={self.run_id!r}>"

    # -- to override --------------------------------------------------------------

    async def setup(self) -> None:
        """Called once the inbox is subscribed and before presence is announced."""

    async def takedown(self) -> None:
        """Called once when the agent stops, after its behaviours are cancelled."""

    # -- public API -----------------------------------------------------------------

    @property
    def bus(self) -> Bus:
        if self._bus is None:
            raise AgentNotRunning(f"{self!r} is not running: start it with `await agent.run(bus)` or the runner")
        return self._bus

    @property
    def presence(self) -> Presence:
        if self._presence is None:
            raise AgentNotRunning(f"{self!r} is not running: presence is available from setup() on")
        return self._presence

    @property
    def directory(self) -> Directory:
        if self._directory is None:
            raise AgentNotRunning(f"{self!r} is not running: the directory is available from setup() on")
        return self._directory

    @property
    def is_running(self) -> bool:
        return self._bus is not None

    def add_behaviour(self, behaviour: B, template: Template | None = None) -> B:
        """Own ``behaviour`` and start it (at once if running, else when the agent starts)."""
        if template is not None:
            behaviour.template = template
        behaviour._prepare(self)
        if self._group is None:
            self._pending.append(behaviour)
        else:
            self._start(behaviour)
        return behaviour

    def remove_behaviour(self, behaviour: Behaviour) -> None:
        behaviour.kill()

    @property
    def behaviours(self) -> list[Behaviour]:
        return [*self._behaviours, *self._pending]

    async def send(self, message: Message) -> None:
        """Send ``message`` to each of its receivers (the sender is filled in if empty).

        A pydantic model registered in an ontology as ``content`` sets
        ``ontology`` and ``content_type`` unless they are given.
        """
        if not message.receivers:
            raise ValueError("message has no receivers: set receivers=[agent names]")
        if message.sender is None:
            # Plain attribute write: pydantic's validating __setattr__ costs more than the rest of send().
            object.__setattr__(message, "sender", self.name)
        if isinstance(message.content, BaseModel) and message.content_type is None:
            message.ontology, message.content_type = typed_fields(message.content)
        payload = encode(message)
        bus = self.bus
        inbox_keys = self._inbox_keys
        for receiver in message.receivers:
            key = inbox_keys.get(receiver)
            if key is None:
                key = inbox_keys[receiver] = keys.inbox(self.run_id, receiver)
            bus.send_json(key, payload)

    async def receive(self, template: Template | None = None, timeout: float | None = None) -> Message | None:
        """The oldest message matching ``template``; waits up to ``timeout`` s (None: forever)."""
        return await self.mailbox.get(template, timeout)

    def new_conversation_id(self) -> str:
        return f"{self.name}-{new_id()}"

    def stop(self) -> None:
        """Ask the agent to stop; ``run()`` returns once it has taken itself down."""
        if self._stop is None:
            self._stop = asyncio.Event()
        self._stop.set()

    def report_error(self, kind: str, reason: str, **fields: Any) -> None:
        """Publish a :class:`BusError` on the run's error key (and log it)."""
        self.log.warning("%s: %s", kind, reason)
        error = BusError(agent=self.name, key=fields.pop("key", self.inbox_key), kind=kind, reason=reason, **fields)
        if self._bus is not None:
            self._bus.put(keys.errors(self.run_id), error.model_dump_json().encode())

    # -- life cycle -------------------------------------------------------------------

    async def run(self, bus: Bus) -> None:
        """Live on ``bus`` until :meth:`stop` is called (or this task is cancelled)."""
        if self._bus is not None:
            raise RuntimeError(f"{self!r} is already running")
        if self._stop is None:
            self._stop = asyncio.Event()
        self._bus = bus
        self._presence = Presence(bus, self.run_id)
        self._directory = Directory(bus, self.run_id, self.name)
        inbox = bus.subscribe(self.inbox_key, self._on_payloads)
        token = None
        try:
            await self.setup()
            async with asyncio.TaskGroup() as group:
                self._group = group
                for behaviour in self._pending:
                    self._start(behaviour)
                self._pending.clear()
                token = bus.token(keys.presence(self.run_id, self.name))
                self.log.info("%s is up", self.name)
                self._ready_event().set()
                await self._stop.wait()
                self._group = None
                for behaviour in list(self._behaviours):
                    if behaviour._task is not None:
                        behaviour._task.cancel()
        finally:
            self._group = None
            try:
                await self.takedown()
            finally:
                self._directory.close()
                bus.flush()
                if token is not None:
                    token.undeclare()
                inbox.undeclare()
                self._bus = None
                self.log.info("%s is down", self.name)

    @asynccontextmanager
    async def started(self, bus: Bus) -> AsyncIterator[Agent]:
        """Run this agent for the duration of an ``async with`` block (scripts, tests, launchers).

        The block starts once ``setup()`` is done and presence is announced;
        leaving it stops the agent and waits for its takedown.
        """
        task = asyncio.create_task(self.run(bus), name=self.name)
        ready = asyncio.create_task(self._ready_event().wait())
        try:
            await asyncio.wait({task, ready}, return_when=asyncio.FIRST_COMPLETED)
            if task.done():
                task.result()  # setup() failed: raise why
                raise RuntimeError(f"{self!r} stopped during setup()")
            yield self
        finally:
            ready.cancel()
            self.stop()
            await task

    def _ready_event(self) -> asyncio.Event:
        if self._ready is None:
            self._ready = asyncio.Event()
        return self._ready

    def _start(self, behaviour: Behaviour) -> None:
        assert self._group is not None
        self._behaviours.add(behaviour)
        self._group.create_task(self._supervise(behaviour), name=f"{self.name}:{type(behaviour).__name__}")

    async def _supervise(self, behaviour: Behaviour) -> None:
        """Run a top-level behaviour; its failure is reported, and the agent goes on."""
        try:
            await behaviour._execute()
        except asyncio.CancelledError:
            raise
        except Exception as exc:
            self.log.exception("behaviour %r failed", behaviour)
            self.report_error("behaviour-failed", f"{type(behaviour).__name__} raised {type(exc).__name__}: {exc}")
        finally:
            self._behaviours.discard(behaviour)

    # -- inbox ------------------------------------------------------------------------

    def _on_payloads(self, batch: list[tuple[str, bytes]]) -> None:
        for key, payload in batch:
            for item in decode(payload):
                if isinstance(item, Rejected):
                    self.report_error("invalid-message", item.reason, key=key, fields=item.fields,
                                      payload_excerpt=item.excerpt)
                elif item.ontology is not None and self._decode_content(item, item.ontology) is None:
                    continue
                else:
                    self.mailbox.put(item)

    def _decode_content(self, message: Message, ontology: str) -> Message | None:
        """Replace wire content by its ``ontology``'s model; answer not-understood if impossible."""
        try:
            message.content = self.registry.decode(ontology, message.content_type, message.content)
            return message
        except ContentError as exc:
            if message.performative is not Performative.NOT_UNDERSTOOD:
                reply = message.create_reply(
                    Performative.NOT_UNDERSTOOD,
                    NotUnderstoodContent(reason=exc.reason, ontology=message.ontology,
                                         content_type=message.content_type, fields=exc.fields).model_dump(),
                )
                reply.sender = self.name
                payload = encode(reply)
                for receiver in reply.receivers:
                    self.bus.send_json(keys.inbox(self.run_id, receiver), payload)
            self.log.info("not understood from %s: %s", message.sender, exc.reason)
            return None
