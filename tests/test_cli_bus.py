"""The commands that look at a run (``robotopia agents``, ``sniff``, ``inject-obstacle``) see everything
already on the bus when they start, in client mode (their default) and in peer mode, every time.

A Zenoh peer learns other peers' liveliness tokens only over its direct links to them (a router does not
relay a peer's tokens to another peer), and makes those links after it opens; its liveliness get, right
after opening, listed 0, 1 or all 9 of the agents of a container (measured: 5 of 10 tries listed 0)."""

from __future__ import annotations

import asyncio
import subprocess
import sys
from pathlib import Path

import pytest

from agents.presence import Presence
from agents.processes import zenoh_flags
from tests.conftest import agent_options
from tests.test_world_process import start_world

ROOT = Path(__file__).resolve().parent.parent  # the repository
AGENTS = [f"agent-{i}" for i in range(1, 10)]
TRIES = 5


def robotopia(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "launch.py", *argv], check=False, cwd=ROOT, capture_output=True,
                          text=True, timeout=60)


async def start_container(processes, router: str, run_id: str, router_bus) -> None:
    argv = ["python", "-m", "agents", "container", "--run-id", run_id, *zenoh_flags(agent_options(router))]
    for name in AGENTS:
        argv += ["--agent", f"{name}=agents.examples:PingAgent"]
    processes.spawn("container", argv)
    await Presence(router_bus, run_id).wait_for(*AGENTS, timeout=30)


@pytest.mark.parametrize("mode", ["peer", "client"])
async def test_agents_lists_every_agent_present_every_time(processes, router, router_bus, run_id, mode):
    await start_container(processes, router, run_id, router_bus)
    for attempt in range(TRIES):
        done = await asyncio.to_thread(robotopia, "agents", "--run-id", run_id, "--connect", router, "--mode", mode)
        assert done.returncode == 0, done.stderr
        assert done.stdout.split() == AGENTS, f"try {attempt + 1} of {TRIES}: {done.stdout.split()}"
    default = await asyncio.to_thread(robotopia, "agents", "--run-id", run_id, "--connect", router)  # client
    assert default.stdout.split() == AGENTS


@pytest.mark.parametrize("mode", ["peer", "client"])
async def test_sniff_sees_every_agent_present_when_it_starts(processes, router, router_bus, run_id, mode):
    await start_container(processes, router, run_id, router_bus)
    for attempt in range(3):
        name = f"sniff-{mode}-{attempt}"
        command = f'exec "{sys.executable}" launch.py sniff --run-id {run_id} --connect {router} --mode {mode} 2>&1'
        processes.spawn(name, ["sh", "-c", command], stdout_pipe=True)
        line = await asyncio.to_thread(processes.read_line, name, "agent(s) present", 30)
        assert f"{len(AGENTS)} agent(s) present ({', '.join(AGENTS)})" in line, line
        processes.kill(name)


@pytest.mark.parametrize("mode", ["peer", "client"])
async def test_inject_obstacle_finds_the_running_world_every_time(processes, router, router_bus, run_id, tmp_path,
                                                                  mode):
    start_world(processes, router, run_id, tmp_path, "--realtime", "1", "--no-perception")
    await Presence(router_bus, run_id).wait_for("world", timeout=20)
    for attempt in range(3):
        done = await asyncio.to_thread(robotopia, "inject-obstacle", "--run-id", run_id, "--connect", router,
                                       "--mode", mode, "--x", "3", "--y", str(attempt), "--radius", "0.2",
                                       "--id", f"box-{attempt}", "--timeout", "10")
        assert done.returncode == 0, done.stderr
        assert f'"id":"box-{attempt}"' in done.stdout.replace(" ", "")


@pytest.mark.process
def test_demo_prints_its_results_on_stdout_and_what_it_sets_up_on_stderr(tmp_path):
    done = subprocess.run([sys.executable, "launch.py", "demo", "--out", str(tmp_path / "demo")],
                          check=False, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    out = done.stdout.splitlines()
    assert any("query-ref 'ping' -> inform 'pong'" in line for line in out), done.stdout
    assert out[-1] == "demo finished: every exchange succeeded"
    assert not any(word in done.stdout for word in ("router on", "watch it", "processes:", "alive:"))
    assert "router on tcp/127.0.0.1:" in done.stderr and "alive: " in done.stderr
