"""Property-based: whatever lands on an inbox, the agent keeps running and says what it rejected."""

from __future__ import annotations

import asyncio
import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from agents import Agent, Bus, BusError, Performative, keys, new_id
from agents.examples import PingAgent
from agents.protocols import request
from agents.wire import Rejected, decode
from tests.conftest import ISOLATED

FIELDS = ["performative", "sender", "receivers", "reply_to", "content", "content_type", "language",
          "encoding", "ontology", "protocol", "conversation_id", "reply_with", "in_reply_to", "reply_by"]

json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=20),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=8), children, max_size=4),
    max_leaves=12,
)
# Objects that look like messages reach deeper into validation than random JSON does.
message_like = st.fixed_dictionaries(
    {"performative": st.sampled_from([p.value for p in Performative]) | st.text(max_size=8)},
    optional={name: json_values | st.text(max_size=12) for name in FIELDS[1:]},
)


class Harness:
    """One ping agent and one client on an isolated bus, reused across examples (one event loop)."""

    def __init__(self) -> None:
        self.runner = asyncio.Runner()
        self.run_id = f"fuzz-{new_id()[:8]}"
        self.errors: list[BusError] = []
        self.runner.run(self._start())

    async def _start(self) -> None:
        self.bus = Bus.open(ISOLATED)
        self.subscriber = self.bus.subscribe(keys.errors(self.run_id), lambda b: self.errors.extend(
            BusError.model_validate_json(p) for _, p in b))
        self.ping_cm = PingAgent("ping", self.run_id).started(self.bus)
        self.client_cm = Agent("client", self.run_id).started(self.bus)
        await self.ping_cm.__aenter__()
        self.client = await self.client_cm.__aenter__()

    def check(self, payload: bytes) -> None:
        self.runner.run(self._check(payload))

    async def _check(self, payload: bytes) -> None:
        before = len(self.errors)
        expected_errors = sum(isinstance(item, Rejected) for item in decode(payload))
        self.bus.put(keys.inbox(self.run_id, "ping"), payload)
        pong = await request(self.client, "ping", "ping", performative=Performative.QUERY_REF, timeout=5)
        assert pong.content == "pong"  # alive, and still answering
        async with asyncio.timeout(5):
            while len(self.errors) - before < expected_errors:
                await asyncio.sleep(0.001)
        assert all(e.agent == "ping" and e.kind == "invalid-message" and e.reason for e in self.errors[before:])
        self.client.mailbox._messages.clear()  # replies to fuzzed messages that happened to be valid

    def close(self) -> None:
        async def stop() -> None:
            await self.client_cm.__aexit__(None, None, None)
            await self.ping_cm.__aexit__(None, None, None)
            self.subscriber.undeclare()
            self.bus.close()
        self.runner.run(stop())
        self.runner.close()


def _fuzz(strategy, examples: int):
    harness = Harness()
    try:
        @settings(max_examples=examples, deadline=None, suppress_health_check=[HealthCheck.too_slow])
        @given(strategy)
        def property_holds(payload: bytes) -> None:
            harness.check(payload)

        property_holds()
    finally:
        harness.close()


def test_arbitrary_bytes_on_an_inbox():
    _fuzz(st.binary(max_size=300), examples=150)


def test_arbitrary_json_on_an_inbox():
    _fuzz(json_values.map(lambda v: json.dumps(v).encode()), examples=150)


def test_message_like_objects_and_batches_on_an_inbox():
    _fuzz((message_like | st.lists(message_like, max_size=4)).map(lambda v: json.dumps(v).encode()), examples=200)
