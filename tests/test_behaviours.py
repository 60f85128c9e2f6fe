"""Behaviours, the mailbox and the agent life cycle, on an in-process bus."""

from __future__ import annotations

import asyncio
import json

import pytest

from agents import (
    Agent,
    BusError,
    CyclicBehaviour,
    FSMBehaviour,
    FSMError,
    Message,
    OneShotBehaviour,
    ParallelBehaviour,
    Performative,
    SequentialBehaviour,
    Template,
    TickerBehaviour,
    WakerBehaviour,
    keys,
)


class Record(OneShotBehaviour):
    def __init__(self, log: list, label: str, result=None, delay: float = 0.0):
        super().__init__()
        self.log, self.label, self.result, self.delay = log, label, result, delay

    async def run(self):
        await asyncio.sleep(self.delay)
        self.log.append(self.label)
        return self.result


class Forever(CyclicBehaviour):
    ended = False

    async def run(self):
        await asyncio.Event().wait()

    async def on_end(self):
        self.ended = True


async def test_receive_waits_without_polling_and_unmatched_messages_stay_queued(bus, run_id):
    async with Agent("a", run_id).started(bus) as a, Agent("b", run_id).started(bus) as b:
        waiting = asyncio.create_task(b.receive(Template(performative="inform"), timeout=5))
        await asyncio.sleep(0)
        await a.send(Message(performative="request", receivers=["b"], content=1))
        await a.send(Message(performative="inform", receivers=["b"], content=2))
        assert (await waiting).content == 2
        queued = await b.receive(timeout=5)
        assert (queued.performative, queued.content, queued.sender) == (Performative.REQUEST, 1, "a")
        assert await b.receive(timeout=0.05) is None


async def test_a_message_delivered_as_the_receive_times_out_is_not_lost(bus, run_id):
    agent = Agent("a", run_id)
    for _ in range(200):
        getter = asyncio.create_task(agent.mailbox.get(timeout=0.001))
        await asyncio.sleep(0.001)
        agent.mailbox.put(Message(performative="inform", sender="x", content="late"))
        got = await getter
        if got is None:
            assert (await agent.mailbox.get(timeout=0)).content == "late"
        assert len(agent.mailbox) == 0


async def test_a_cancelled_receiver_gives_its_message_back(bus, run_id):
    agent = Agent("a", run_id)
    getter = asyncio.create_task(agent.mailbox.get())
    await asyncio.sleep(0)
    agent.mailbox.put(Message(performative="inform", sender="x", content="mine"))
    getter.cancel()  # cancelled after delivery, before it could run
    with pytest.raises(asyncio.CancelledError):
        await getter
    assert (await agent.mailbox.get(timeout=0)).content == "mine"


async def test_one_shot_waker_and_sequence_run_in_order(bus, run_id):
    log: list[str] = []
    async with Agent("a", run_id).started(bus) as agent:
        seq = agent.add_behaviour(SequentialBehaviour(Record(log, "1", delay=0.02), Record(log, "2"),
                                                      Record(log, "3", result="last")))
        waker = agent.add_behaviour(WakerBehaviour(0.05))
        waker.run = lambda: _append(log, "woken")
        assert await seq.join(timeout=5) == "last"
        await waker.join(timeout=5)
    assert log == ["1", "2", "3", "woken"]


async def _append(log, value):
    log.append(value)


async def test_ticker_keeps_its_period_and_stops_when_killed(bus, run_id):
    loop = asyncio.get_running_loop()
    stamps: list[float] = []

    class Tick(TickerBehaviour):
        async def run(self):
            stamps.append(loop.time())
            if len(stamps) == 5:
                self.kill("enough")

    async with Agent("a", run_id).started(bus) as agent:
        added = loop.time()
        ticker = agent.add_behaviour(Tick(0.02))
        assert await ticker.join(timeout=5) == "enough"
    assert ticker.ticks == 5 and len(stamps) == 5  # a kill from inside run() ends after that run
    # Never early (2 ms clock slack): tick k is due (k + 1) periods after it was added, or later if
    # it overran. Fixed rate, so a late tick is followed by a shorter gap: gaps are not the measure.
    assert all(stamp >= added + (k + 1) * 0.02 - 0.002 for k, stamp in enumerate(stamps))


async def test_kill_interrupts_a_waiting_behaviour_and_runs_on_end(bus, run_id):
    async with Agent("a", run_id).started(bus) as agent:
        forever = agent.add_behaviour(Forever())
        await asyncio.sleep(0.01)
        forever.kill(exit_code=7)
        assert await forever.join(timeout=5) == 7
        assert forever.ended and forever.is_done()


async def test_parallel_all_waits_for_every_child_and_any_stops_the_rest(bus, run_id):
    log: list[str] = []
    async with Agent("a", run_id).started(bus) as agent:
        both = agent.add_behaviour(ParallelBehaviour(Record(log, "slow", delay=0.05), Record(log, "fast")))
        await both.join(timeout=5)
        assert log == ["fast", "slow"]
        forever = Forever()
        race = agent.add_behaviour(ParallelBehaviour(forever, Record(log, "winner", result="w"), until="any"))
        assert await race.join(timeout=5) == "w"
        assert race.first_done is race.children[1]
        assert forever.ended  # the loser was killed, and ran its on_end


async def test_fsm_follows_events_and_ends_in_a_final_state(bus, run_id):
    log: list[str] = []
    attempts = iter(["retry", "retry", "ok"])

    class Try(OneShotBehaviour):
        async def run(self):
            log.append("try")
            return next(attempts)

    fsm = FSMBehaviour()
    fsm.add_state("start", Record(log, "start"), initial=True)
    fsm.add_state("try", Try())
    fsm.add_state("done", Record(log, "done"), final=True)
    fsm.add_transition("start", "try")
    fsm.add_transition("try", "try", event="retry")
    fsm.add_transition("try", "done", event="ok")
    async with Agent("a", run_id).started(bus) as agent:
        agent.add_behaviour(fsm)
        assert await fsm.join(timeout=5) == "done"
    assert log == ["start", "try", "try", "try", "done"]
    assert fsm.history == ["start", "try", "try", "try", "done"]


async def test_fsm_without_a_way_out_fails_with_the_missing_transition(bus, run_id):
    fsm = FSMBehaviour()
    fsm.add_state("a", Record([], "a", result="odd"), initial=True)
    fsm.add_state("b", Record([], "b"), final=True)
    fsm.add_transition("a", "b", event="even")
    with pytest.raises(FSMError, match="unknown FSM state 'c'"):
        fsm.add_transition("a", "c")
    async with Agent("a", run_id).started(bus) as agent:
        agent.add_behaviour(fsm)
        with pytest.raises(FSMError, match="event 'odd'"):
            await fsm.join(timeout=5)


async def test_a_failing_behaviour_is_reported_and_the_agent_goes_on(bus, run_id):
    errors: list[BusError] = []
    subscriber = bus.subscribe(keys.errors(run_id),
                               lambda batch: errors.extend(BusError.model_validate_json(p) for _, p in batch))

    class Boom(OneShotBehaviour):
        async def run(self):
            raise ValueError("bad sensor")

    try:
        async with Agent("a", run_id).started(bus) as agent:
            boom = agent.add_behaviour(Boom())
            with pytest.raises(ValueError):
                await boom.join(timeout=5)
            alive = agent.add_behaviour(Record([], "still here", result="ok"))
            assert await alive.join(timeout=5) == "ok"
            async with asyncio.timeout(5):
                while not errors:
                    await asyncio.sleep(0.01)
        assert errors[0].kind == "behaviour-failed" and "bad sensor" in errors[0].reason
    finally:
        subscriber.undeclare()


async def test_stopping_the_agent_cancels_every_behaviour_and_runs_takedown(bus, run_id):
    class Tracked(Agent):
        taken_down = False

        async def setup(self):
            self.forever = self.add_behaviour(Forever())
            self.parallel = self.add_behaviour(ParallelBehaviour(Forever(), Forever()))

        async def takedown(self):
            self.taken_down = True

    agent = Tracked("t", run_id)
    async with agent.started(bus):
        await asyncio.sleep(0.01)
    assert agent.taken_down
    assert agent.forever.is_done() and agent.parallel.is_done()
    assert all(child.is_done() for child in agent.parallel.children)
    assert not agent.behaviours and not agent.is_running
    leftovers = [t for t in asyncio.all_tasks() if t.get_name().startswith("t:")]
    assert leftovers == []


async def test_setup_failure_is_raised_by_started(bus, run_id):
    class Broken(Agent):
        async def setup(self):
            raise RuntimeError("no map file")

    with pytest.raises(RuntimeError, match="no map file"):
        async with Broken("x", run_id).started(bus):
            pass


async def test_sending_without_receivers_says_what_to_do(bus, run_id):
    async with Agent("a", run_id).started(bus) as agent:
        with pytest.raises(ValueError, match="receivers"):
            await agent.send(Message(performative="inform"))


async def test_invalid_payloads_are_reported_on_the_error_key_and_the_agent_answers_on(bus, run_id):
    errors: list[BusError] = []
    subscriber = bus.subscribe(keys.errors(run_id),
                               lambda batch: errors.extend(BusError.model_validate_json(p) for _, p in batch))
    try:
        async with Agent("a", run_id).started(bus) as a, Agent("b", run_id).started(bus) as b:
            bus.put(b.inbox_key, b"{not json")
            bus.put(b.inbox_key, json.dumps({"performative": "inform", "sender": "a", "receivers": 3}).encode())
            await a.send(Message(performative="inform", receivers=["b"], content="after"))
            assert (await b.receive(timeout=5)).content == "after"
            async with asyncio.timeout(5):
                while len(errors) < 2:
                    await asyncio.sleep(0.01)
        assert errors[0].kind == "invalid-message" and "not valid JSON" in errors[0].reason
        assert errors[0].key == b.inbox_key and errors[0].agent == "b"
        assert [f.field for f in errors[1].fields] == ["receivers"]
    finally:
        subscriber.undeclare()
