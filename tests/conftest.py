"""Shared fixtures: a run id per test, loopback-only buses, and process groups that always die."""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator, Iterator
from pathlib import Path

import pytest

from agents import Agent, Bus, ZenohOptions, new_id
from agents.processes import ProcessGroup, free_port


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Every test that uses the ``processes`` fixture starts processes: mark it (``make test-fast`` skips those).
    Modules that start processes otherwise say so with ``pytestmark = pytest.mark.process``."""
    for item in items:
        if "processes" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.process)


@pytest.fixture(scope="session", autouse=True)
def compiled_search() -> None:
    """The timed paths' search compiled (or loaded from Numba's cache) before any test starts a clock: in a
    fresh clone the first Supervisor would otherwise spend its first seconds compiling before it is up."""
    from coordination.timed import warm

    warm()


#: A session that neither listens nor connects: agents on it talk only to each other, in-process.
ISOLATED = ZenohOptions(mode="peer", listen=(), extra={"scouting/gossip/enabled": "false"})


@pytest.fixture
def run_id() -> str:
    return f"test-{new_id()[:10]}"


@pytest.fixture
async def bus() -> AsyncIterator[Bus]:
    """An isolated in-process bus (its own key space: nothing else is on it)."""
    bus = Bus.open(ISOLATED)
    try:
        yield bus
    finally:
        bus.close()


@pytest.fixture
def processes(tmp_path: Path) -> Iterator[ProcessGroup]:
    """Processes started by a test; all of them (and their groups) are killed at the end, pass or fail."""
    with ProcessGroup(log_dir=tmp_path / "logs") as group:
        yield group


@pytest.fixture
def router(processes: ProcessGroup) -> str:
    """A router on a free loopback port; returns its endpoint."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    processes.spawn_router(endpoint)
    return endpoint


@pytest.fixture
async def router_bus(router: str) -> AsyncIterator[Bus]:
    """This test process on the router's bus."""
    bus = Bus.open(ZenohOptions(connect=(router,)))
    try:
        yield bus
    finally:
        bus.close()


@pytest.fixture
async def me(router_bus: Bus, run_id: str) -> AsyncIterator[Agent]:
    """A plain agent in the test process, joined to the router's bus."""
    async with Agent("tester", run_id).started(router_bus) as agent:
        yield agent


def agent_options(router: str) -> ZenohOptions:
    return ZenohOptions(connect=(router,))


def config(**values: object) -> str:
    return json.dumps(values)


async def wait_until(predicate, timeout: float = 5.0, step: float = 0.01) -> None:
    """For state only observable by polling (e.g. a counter in this process); bounded."""
    async with asyncio.timeout(timeout):
        while not predicate():
            await asyncio.sleep(step)
