"""Behaviours: what an agent does, as tasks the agent owns.

Subclass one and write ``async def run(self)``:

* :class:`OneShotBehaviour`  — ``run()`` once; its return value is its ``exit_code``.
* :class:`CyclicBehaviour`   — ``run()`` again and again until ``kill()``.
* :class:`TickerBehaviour`   — ``run()`` every ``period`` seconds (fixed rate, no drift).
* :class:`WakerBehaviour`    — ``run()`` once, ``delay`` seconds after start.
* :class:`SequentialBehaviour`, :class:`ParallelBehaviour` (all / any) and
  :class:`FSMBehaviour` (named states, transitions on the states' exit codes)
  compose behaviours.

Every behaviour runs in a task owned by its agent (or by the composite that
holds it); stopping the agent cancels them all. ``kill()`` ends one behaviour:
whatever it awaits is cancelled, then its ``on_end()`` runs.
"""

from __future__ import annotations

import asyncio
from collections.abc import Hashable
from typing import TYPE_CHECKING, Any, Literal

from agents.acl import Message
from agents.template import Template, both

if TYPE_CHECKING:
    from agents.agent import Agent

_KILL = "robotopia: behaviour killed"


class Behaviour:
    """The base of all behaviours: ``on_start()``, the body, ``on_end()``."""

    def __init__(self, template: Template | None = None):
        self.template = template
        self.agent: Agent | None = None
        self.exit_code: Any = None
        self.exception: BaseException | None = None
        self._killed = False
        self._task: asyncio.Task[None] | None = None
        self._finished: asyncio.Event | None = None

    def __repr__(self) -> str:
        state = "done" if self.is_done() else "killed" if self._killed else "running" if self._task else "new"
        return f"<{type(self).__name__} {state}>"

    # -- to override --------------------------------------------------------------

    async def on_start(self) -> None:
        """Called once before the body."""

    async def run(self) -> Any:
        raise NotImplementedError(f"{type(self).__name__} must define `async def run(self)`")

    async def on_end(self) -> None:
        """Called once after the body ends or the behaviour is killed (not when its agent stops)."""

    # -- for the behaviour's own code ---------------------------------------------------

    async def receive(self, timeout: float | None = None, template: Template | None = None) -> Message | None:
        """The next message matching this behaviour's template (and ``template``), or None on timeout."""
        return await self._require_agent().receive(both(self.template, template), timeout)

    async def send(self, message: Message) -> None:
        await self._require_agent().send(message)

    def kill(self, exit_code: Any = None) -> None:
        """End this behaviour: it stops waiting, runs ``on_end()`` and is done."""
        self._killed = True
        if exit_code is not None:
            self.exit_code = exit_code
        self._interrupt()

    def _interrupt(self) -> None:
        """Stop whatever the behaviour awaits (composites stop their children instead)."""
        task = self._task
        if task is not None and not task.done() and task is not asyncio.current_task():
            task.cancel(_KILL)

    @property
    def killed(self) -> bool:
        return self._killed

    def is_done(self) -> bool:
        return self._finished is not None and self._finished.is_set()

    async def join(self, timeout: float | None = None) -> Any:
        """Wait until the behaviour is done; returns its exit code, raises what it raised."""
        if self._finished is None:
            raise RuntimeError(f"{self!r} was never started: add it to an agent first")
        async with asyncio.timeout(timeout):
            await self._finished.wait()
        if self.exception is not None:
            raise self.exception
        return self.exit_code

    # -- machinery ----------------------------------------------------------------

    def _require_agent(self) -> Agent:
        if self.agent is None:
            raise RuntimeError(f"{self!r} belongs to no agent: use agent.add_behaviour(behaviour)")
        return self.agent

    def _prepare(self, agent: Agent) -> None:
        self.agent = agent
        self._killed = False
        self.exit_code = None
        self.exception = None
        self._finished = asyncio.Event()

    async def _execute(self) -> None:
        """Run the whole life of the behaviour in the current task. Raises what the body raised."""
        self._task = task = asyncio.current_task()
        assert task is not None, "a behaviour runs in a task"
        try:
            try:
                if not self._killed:
                    await self.on_start()
                if not self._killed:
                    await self._body()
            except asyncio.CancelledError as exc:
                if not (self._killed and exc.args == (_KILL,)):
                    raise
                task.uncancel()
            await self.on_end()
        except BaseException as exc:
            self.exception = exc
            raise
        finally:
            self._task = None
            assert self._finished is not None
            self._finished.set()

    async def _body(self) -> None:
        raise NotImplementedError


class OneShotBehaviour(Behaviour):
    """``run()`` once; what it returns becomes ``exit_code`` (an FSM event)."""

    async def _body(self) -> None:
        result = await self.run()
        if result is not None:
            self.exit_code = result


class CyclicBehaviour(Behaviour):
    """``run()`` forever, until ``kill()``."""

    async def _body(self) -> None:
        while not self._killed:
            await self.run()


class TickerBehaviour(Behaviour):
    """``run()`` every ``period`` seconds, at a fixed rate: a slow tick delays, never accumulates."""

    def __init__(self, period: float, template: Template | None = None, *, first_after: float | None = None):
        super().__init__(template)
        if period <= 0:
            raise ValueError(f"TickerBehaviour period must be > 0 s, got {period}")
        self.period = period
        self.first_after = period if first_after is None else first_after
        self.ticks = 0

    async def _body(self) -> None:
        loop = asyncio.get_running_loop()
        due = loop.time() + self.first_after
        while not self._killed:
            await asyncio.sleep(max(0.0, due - loop.time()))
            await self.run()
            self.ticks += 1
            due += self.period
            now = loop.time()
            if due < now:  # we overran one or more periods: skip them rather than burst
                due += ((now - due) // self.period + 1) * self.period


class WakerBehaviour(Behaviour):
    """``run()`` once, ``delay`` seconds after the behaviour starts."""

    def __init__(self, delay: float, template: Template | None = None):
        super().__init__(template)
        if delay < 0:
            raise ValueError(f"WakerBehaviour delay must be >= 0 s, got {delay}")
        self.delay = delay

    async def _body(self) -> None:
        await asyncio.sleep(self.delay)
        result = await self.run()
        if result is not None:
            self.exit_code = result


class _Composite(Behaviour):
    """A behaviour whose body runs children, each in its own task owned by this one."""

    def __init__(self, *children: Behaviour, template: Template | None = None):
        super().__init__(template)
        self.children: list[Behaviour] = list(children)

    def add(self, child: Behaviour) -> Behaviour:
        self.children.append(child)
        return child

    def _start_child(self, child: Behaviour) -> asyncio.Task[None]:
        """Start ``child`` in its own task. Awaiting that task ties it to ours: cancel one, cancel both."""
        child._prepare(self._require_agent())
        if child.template is None:
            child.template = self.template
        return asyncio.create_task(child._execute(), name=f"{self._require_agent().name}:{type(child).__name__}")

    def _interrupt(self) -> None:
        # The children end (running their on_end), then the body sees it was killed and returns.
        for child in self.children:
            if child._task is not None:
                child.kill()


class SequentialBehaviour(_Composite):
    """Runs its children one after the other; its exit code is the last child's."""

    async def _body(self) -> None:
        for child in self.children:
            if self._killed:
                break
            await self._start_child(child)
            self.exit_code = child.exit_code


class ParallelBehaviour(_Composite):
    """Runs its children at once; ends when all of them end, or when any one does (``until="any"``)."""

    def __init__(self, *children: Behaviour, until: Literal["all", "any"] = "all", template: Template | None = None):
        super().__init__(*children, template=template)
        if until not in ("all", "any"):
            raise ValueError(f"ParallelBehaviour until must be 'all' or 'any', got {until!r}")
        self.until = until
        self.first_done: Behaviour | None = None

    async def _body(self) -> None:
        tasks = {self._start_child(child): child for child in self.children}
        if not tasks:
            return
        try:
            if self.until == "any":
                done, _ = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
                self.first_done = tasks[next(iter(done))]
                for child in self.children:
                    if child is not self.first_done:
                        child.kill()  # the losers end properly, running their on_end
            await asyncio.wait(tasks)
            for task in tasks:
                if not task.cancelled() and (failure := task.exception()) is not None:
                    raise failure  # the first child failure is the parallel's failure
            if self.first_done is not None:
                self.exit_code = self.first_done.exit_code
        finally:
            for task in tasks:  # if we are cancelled or failed, the children go with us
                task.cancel()
            await asyncio.wait(tasks)


class FSMError(RuntimeError):
    """An FSM reached a state it cannot leave, or was built wrong."""


class FSMBehaviour(Behaviour):
    """A finite-state machine whose states are behaviours.

    When a state's behaviour ends, its ``exit_code`` is the event: the
    transition registered for (state, event) — or the state's default
    transition, registered with ``event=None`` — gives the next state.
    Reaching a final state ends the FSM; its exit code is the final state's name.
    """

    def __init__(self, template: Template | None = None):
        super().__init__(template)
        self.states: dict[str, Behaviour] = {}
        self.initial: str | None = None
        self.finals: set[str] = set()
        self.transitions: dict[tuple[str, Hashable], str] = {}
        self.current_state: str | None = None
        self.history: list[str] = []

    def add_state(self, name: str, behaviour: Behaviour, *, initial: bool = False, final: bool = False) -> None:
        if name in self.states:
            raise FSMError(f"FSM already has a state {name!r}")
        self.states[name] = behaviour
        if initial:
            if self.initial is not None:
                raise FSMError(f"FSM already has the initial state {self.initial!r}; cannot make {name!r} initial too")
            self.initial = name
        if final:
            self.finals.add(name)

    def add_transition(self, source: str, target: str, event: Hashable = None) -> None:
        for state in (source, target):
            if state not in self.states:
                raise FSMError(f"unknown FSM state {state!r}: add_state({state!r}, ...) first")
        self.transitions[(source, event)] = target

    def _interrupt(self) -> None:
        if self.current_state is not None:
            self.states[self.current_state].kill()

    async def _body(self) -> None:
        if self.initial is None:
            raise FSMError("FSM has no initial state: add_state(name, behaviour, initial=True)")
        state = self.initial
        while True:
            self.current_state = state
            self.history.append(state)
            behaviour = self.states[state]
            behaviour._prepare(self._require_agent())
            if behaviour.template is None:
                behaviour.template = self.template
            # Awaiting the state's task ties it to ours: cancelling the FSM cancels the state.
            await asyncio.create_task(behaviour._execute(), name=f"{self._require_agent().name}:{state}")
            if state in self.finals or self._killed:
                self.exit_code = state
                return
            event = behaviour.exit_code
            target = self.transitions.get((state, event)) or self.transitions.get((state, None))
            if target is None:
                raise FSMError(
                    f"FSM state {state!r} ended with event {event!r} and no transition leaves it: "
                    f"add_transition({state!r}, <target>, event={event!r})"
                )
            state = target
