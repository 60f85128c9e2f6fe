"""Agents in separate OS processes, meeting through a router on loopback."""

from __future__ import annotations

import asyncio
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from agents import BusError, Performative, Template, ZenohOptions, keys
from agents.processes import zenoh_flags
from agents.protocols import contract_net, request, subscribe
from tests.conftest import agent_options, config

pytestmark = pytest.mark.process  # every test here starts processes

ROOT = Path(__file__).resolve().parent.parent  # the repository


async def test_request_reply_between_two_processes(processes, router, me, run_id):
    processes.spawn_agent("echo", "tests.agents_for_tests:Echo", run_id, agent_options(router))
    await me.presence.wait_for("echo", timeout=20)
    for i in range(20):
        reply = await request(me, "echo", {"n": i}, timeout=10)
        assert (reply.sender, reply.content) == ("echo", {"n": i})


async def test_contract_net_with_five_agents_over_three_processes(processes, router, me, run_id):
    positions = {"w1": (0, 0), "w2": (9, 9), "w3": (4, 4), "w4": (-3, 2), "w5": (5, 5)}
    groups = {"workers-a": ["w1", "w2", "w3"], "workers-b": ["w4", "w5"]}
    for process, names in groups.items():
        argv = ["python", "-m", "agents", "container", "--run-id", run_id, *zenoh_flags(agent_options(router))]
        for name in names:
            x, y = positions[name]
            argv += ["--agent", f"{name}=agents.examples:Bidder", "--config", f"{name}={config(x=x, y=y)}"]
        processes.spawn(process, argv)
    await me.presence.wait_for(*positions, timeout=20)
    result = await contract_net(me, list(positions), {"x": 4.5, "y": 4.5}, proposal_timeout=10)
    assert len(result.proposals) == 5 and result.silent == [] and result.refusals == []
    assert result.winners in (["w3"], ["w5"])  # both 0.71 away; the first proposal to arrive wins the tie
    assert result.results[0].content["done_by"] == result.winners[0]
    services = await me.directory.search("bidder")
    assert sorted(s.provider for s in services) == sorted(positions)


async def test_subscription_stream_from_another_process(processes, router, me, run_id):
    processes.spawn_agent("counter", "agents.examples:Counter", run_id, agent_options(router), config(period=0.02))
    await me.presence.wait_for("counter", timeout=20)
    async with subscribe(me, "counter", timeout=10) as counts:
        values = [(await counts.next(timeout=10)).content for _ in range(10)]
    assert values == list(range(values[0], values[0] + 10))  # every update, in order


async def test_sigkill_is_seen_as_a_departure(processes, router, me, run_id):
    processes.spawn_agent("victim", "agents.examples:PingAgent", run_id, agent_options(router))
    async with me.presence.watch() as events:
        await me.presence.wait_for("victim", timeout=20)
        processes.kill("victim")  # SIGKILL: no takedown, no goodbye
        killed_at = time.monotonic()
        async with asyncio.timeout(10):
            async for event in events:
                if event.agent == "victim" and not event.alive:
                    break
    detected_after = time.monotonic() - killed_at
    print(f"SIGKILL detected after {detected_after * 1e3:.0f} ms")
    assert "victim" not in await me.presence.agents()


async def test_sigterm_runs_takedown_and_withdraws_presence(processes, router, me, run_id):
    processes.spawn_agent("leaver", "tests.agents_for_tests:Farewell", run_id, agent_options(router),
                          config(notify="tester"))
    await me.presence.wait_for("leaver", timeout=20)
    processes.kill("leaver", 15)
    goodbye = await me.receive(Template(sender="leaver"), timeout=10)
    assert goodbye is not None and goodbye.content == "goodbye"
    await me.presence.wait_gone("leaver", timeout=10)
    assert processes.processes["leaver"].wait(timeout=10) == 0


async def test_burst_of_10000_messages_none_lost_order_kept(processes, router, me, run_id):
    count = 10_000
    processes.spawn_agent("burster", "tests.agents_for_tests:Burster", run_id, agent_options(router),
                          config(to="tester", count=count))
    seqs = []
    burst = Template(sender="burster", conversation_id="burst")
    async with asyncio.timeout(60):
        while len(seqs) < count:
            message = await me.receive(burst)
            seqs.append(message.content["seq"])
    assert seqs == list(range(count))


async def test_a_client_with_only_zenoh_and_json_gets_pong(processes, router, me, run_id, tmp_path):
    processes.spawn_agent("ping", "agents.examples:PingAgent", run_id, agent_options(router))
    await me.presence.wait_for("ping", timeout=20)
    # -I: isolated mode, and run from elsewhere, so that no Robotopia module could be imported by accident.
    script = ROOT / "docs" / "raw_zenoh_ping.py"
    done = await asyncio.to_thread(subprocess.run, [sys.executable, "-I", str(script), "--connect", router,
                                                    "--run-id", run_id, "--agent", "ping", "--timeout", "20"],
                                   cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    reply = json.loads(done.stdout)
    assert (reply["performative"], reply["content"], reply["sender"]) == ("inform", "pong", "ping")
    assert reply["in_reply_to"] == "ping-1"
    source = script.read_text()
    assert "import agents" not in source and "from agents" not in source


async def test_bad_payload_to_a_process_is_reported_and_it_keeps_answering(processes, router, router_bus, me, run_id):
    errors: list[BusError] = []
    subscriber = router_bus.subscribe(keys.errors(run_id), lambda b: errors.extend(
        BusError.model_validate_json(p) for _, p in b))
    try:
        processes.spawn_agent("ping", "agents.examples:PingAgent", run_id, agent_options(router))
        await me.presence.wait_for("ping", timeout=20)
        router_bus.put(keys.inbox(run_id, "ping"),
                       b'{"performative": "query-ref", "sender": "tester", "receivers": "ping"}')
        pong = await request(me, "ping", "ping", performative=Performative.QUERY_REF, timeout=10)
        assert pong.content == "pong"
        async with asyncio.timeout(10):
            while not errors:
                await asyncio.sleep(0.01)
        assert errors[0].agent == "ping" and [f.field for f in errors[0].fields] == ["receivers"]
    finally:
        subscriber.undeclare()


async def test_container_agents_reach_each_other_and_the_outside(processes, router, me, run_id):
    argv = ["python", "-m", "agents", "container", "--run-id", run_id, *zenoh_flags(agent_options(router)),
            "--agent", "echo=tests.agents_for_tests:Echo",
            "--agent", "burster=tests.agents_for_tests:Burster",
            "--config", f"burster={config(to='echo', count=3, padding=1)}"]
    processes.spawn("container", argv)
    await me.presence.wait_for("echo", "burster", timeout=20)
    reply = await request(me, "echo", "hello", timeout=10)
    assert reply.content == "hello"


@pytest.mark.parametrize("argv, message", [
    (["run", "agents.examples:Nope", "--name", "x", "--run-id", "r"], "has no 'Nope'"),
    (["run", "agents.examples", "--name", "x", "--run-id", "r"], "module:Class"),
    (["run", "no.such.module:X", "--name", "x", "--run-id", "r"], "cannot import module"),
    (["run", "agents.examples:PingAgent", "--name", "x", "--run-id", "r", "--config", "{bad"], "not valid JSON"),
    (["run", "agents.examples:PingAgent", "--name", "a/b", "--run-id", "r", "--listen", "tcp/127.0.0.1:0"],
     "key chunk"),
])
def test_runner_errors_say_what_is_wrong(argv, message):
    done = subprocess.run([sys.executable, "-m", "agents", *argv], cwd=ROOT, capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 2
    assert message in done.stderr


async def test_sniffer_prints_the_messages_of_a_run(processes, router, router_bus, me, run_id):
    processes.spawn_agent("ping", "agents.examples:PingAgent", run_id, agent_options(router))
    sniffer = processes.spawn("sniffer", ["python", "launch.py", "sniff", "--run-id", run_id, "--connect", router],
                              stdout_pipe=True)
    await me.presence.wait_for("ping", timeout=20)
    # The sniffer's token says its subscription reached *our* session; the ping agent's session may learn
    # of it a moment later, so the reply of the first exchange can go unseen: exchange until both show.
    async with asyncio.timeout(20):
        while not await router_bus.alive(f"{keys.run_prefix(run_id)}/sniffer/*"):
            await asyncio.sleep(0.05)
    for attempt in range(20):
        conversation = f"sniffed-{attempt}"
        await request(me, "ping", "ping", performative=Performative.QUERY_REF, timeout=10,
                      conversation_id=conversation)
        try:
            lines = [await asyncio.to_thread(processes.read_line, "sniffer", f"[{conversation}]", 5),
                     await asyncio.to_thread(processes.read_line, "sniffer", f"[{conversation}]", 1)]
        except TimeoutError:
            continue
        break
    else:
        raise AssertionError("the sniffer never showed a whole exchange")
    # The query and the reply come from two sessions by two routes: the sniffer may hear the reply first.
    line_query, line_reply = sorted(lines, key=lambda line: "ping -> tester" in line)
    assert "query-ref" in line_query and "tester -> ping" in line_query and "'ping'" in line_query
    assert "inform" in line_reply and "ping -> tester" in line_reply and "'pong'" in line_reply
    assert sniffer.poll() is None


async def test_agents_join_as_zenoh_clients_or_from_a_config_file(processes, router, me, run_id, tmp_path):
    processes.spawn_agent("as-client", "tests.agents_for_tests:Echo", run_id,
                          ZenohOptions(mode="client", connect=(router,)))
    zenoh_file = tmp_path / "zenoh.json5"
    zenoh_file.write_text(json.dumps({"mode": "peer", "connect": {"endpoints": [router]},
                                      "listen": {"endpoints": ["tcp/127.0.0.1:0"]},
                                      "scouting": {"multicast": {"enabled": False}}}))
    processes.spawn("from-file", ["python", "-m", "agents", "run", "tests.agents_for_tests:Echo",
                                  "--name", "from-file", "--run-id", run_id, "--zenoh-config", str(zenoh_file)])
    await me.presence.wait_for("as-client", "from-file", timeout=20)
    for name in ("as-client", "from-file"):
        assert (await request(me, name, name, timeout=10)).content == name


async def test_a_killed_provider_leaves_the_directory(processes, router, me, run_id):
    processes.spawn_agent("provider", "agents.examples:Bidder", run_id, agent_options(router), config(x=1, y=2))
    async with me.directory.watch("bidder") as events:
        registered = await events.next(timeout=20)
        assert (registered.kind, registered.service.provider, registered.service.properties) == (
            "registered", "provider", {"x": 1.0, "y": 2.0})
        processes.kill("provider")
        gone = await events.next(timeout=10)
        assert (gone.kind, gone.service.provider) == ("deregistered", "provider")
    assert await me.directory.search("bidder") == []
