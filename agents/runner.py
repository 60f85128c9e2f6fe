"""Run agents in this process: one (``run``) or several sharing one session (``container``).

The agents of a container share one Zenoh session; their messages to each
other still go through Zenoh's local routing, so the agent code cannot tell a
neighbour in the same process from one on another host.
"""

from __future__ import annotations

import asyncio
import importlib
import logging
import os
import signal
from collections.abc import Callable, Coroutine, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from agents.agent import Agent
from agents.transport import Bus, ZenohOptions

log = logging.getLogger("robotopia.runner")


@dataclass(frozen=True)
class AgentSpec:
    """Which class to run under which name, with which configuration."""

    name: str
    cls: str  # "module:Class"
    config: dict[str, Any] = field(default_factory=dict)


def run(main: Coroutine[Any, Any, Any]) -> Any:
    """``asyncio.run`` on uvloop when it is installed (set ``ROBOTOPIA_LOOP=asyncio`` to opt out).

    uvloop wakes the loop from Zenoh's threads faster than the stock loop does,
    which is most of a message's latency here.
    """
    factory = None
    if os.environ.get("ROBOTOPIA_LOOP", "uvloop") != "asyncio":
        try:
            import uvloop
        except ImportError:
            pass
        else:
            factory = uvloop.new_event_loop
    with asyncio.Runner(loop_factory=factory) as runner:
        return runner.run(main)


@contextmanager
def on_signals(callback: Callable[[], None]) -> Iterator[None]:
    """Call ``callback`` on SIGTERM / SIGINT while the block runs (a clean stop, not a traceback)."""
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(sig, callback)
    try:
        yield
    finally:
        for sig in (signal.SIGTERM, signal.SIGINT):
            loop.remove_signal_handler(sig)


def load_class(path: str) -> type[Agent]:
    """Import ``module:Class`` and check it is an :class:`Agent`."""
    module_name, sep, class_name = path.partition(":")
    if not sep or not module_name or not class_name:
        raise ValueError(f"agent class {path!r} must be written module:Class, e.g. agents.examples:PingAgent")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"cannot import module {module_name!r} for agent class {path!r}: {exc}") from None
    cls = getattr(module, class_name, None)
    if cls is None:
        raise ValueError(f"module {module_name!r} has no {class_name!r} (agent class {path!r})")
    if not (isinstance(cls, type) and issubclass(cls, Agent)):
        raise ValueError(f"{path!r} is not a subclass of agents.Agent")
    return cls


async def run_agents(specs: Sequence[AgentSpec], run_id: str, options: ZenohOptions | None = None) -> None:
    """Start every agent on one session; return when all have stopped.

    SIGTERM and SIGINT stop them cleanly (``takedown()``, presence withdrawn).
    If one agent's ``setup()`` fails, the others are stopped too and the error is raised.
    """
    agents = [load_class(spec.cls)(spec.name, run_id, spec.config) for spec in specs]
    names = [a.name for a in agents]
    if len(set(names)) != len(names):
        raise ValueError(f"agent names must be unique in a container, got {names}")

    def stop_all() -> None:
        for agent in agents:
            agent.stop()

    with on_signals(stop_all):
        bus = Bus.open(options)
        try:
            async with asyncio.TaskGroup() as group:
                for agent in agents:
                    group.create_task(_run_one(agent, bus, stop_all), name=agent.name)
        finally:
            bus.close()


async def _run_one(agent: Agent, bus: Bus, stop_all: Any) -> None:
    try:
        await agent.run(bus)
    except Exception:
        stop_all()
        raise


async def run_router(options: ZenohOptions, on_ready: Any = None) -> None:
    """A Zenoh router in this process, until SIGTERM / SIGINT; ``on_ready()`` once it listens."""
    stop = asyncio.Event()
    with on_signals(stop.set):
        bus = Bus.open(options)
        try:
            if on_ready is not None:
                on_ready()
            await stop.wait()
        finally:
            bus.close()
