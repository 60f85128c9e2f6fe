#!/usr/bin/env python3
"""How fast a killed agent is noticed: SIGKILL an agent process, time until its presence token is gone.

    python bench/presence.py [--trials N]

Each trial starts a PingAgent process, waits until it is present, SIGKILLs
its process group and times the liveliness DELETE seen by a watcher in this
process. The last line is JSON: ``{"trials", "median_ms", "max_ms"}``.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from agents import Agent, Bus, ZenohOptions, new_id  # noqa: E402
from agents.processes import ProcessGroup, free_port  # noqa: E402
from agents.runner import run  # noqa: E402


async def trial(processes: ProcessGroup, me: Agent, router: str, run_id: str, n: int) -> float:
    name = f"victim-{n}"
    processes.spawn_agent(name, "agents.examples:PingAgent", run_id, ZenohOptions(connect=(router,)))
    async with me.presence.watch() as events:
        await me.presence.wait_for(name, timeout=30)
        processes.kill(name)
        killed = time.perf_counter()
        async with asyncio.timeout(30):
            async for event in events:
                if event.agent == name and not event.alive:
                    return (time.perf_counter() - killed) * 1e3
    raise AssertionError("unreachable")


async def main(trials: int) -> dict:
    router = f"tcp/127.0.0.1:{free_port()}"
    run_id = f"bench-{new_id()[:6]}"
    with tempfile.TemporaryDirectory() as logs, ProcessGroup(log_dir=Path(logs)) as processes:
        processes.spawn_router(router)
        bus = Bus.open(ZenohOptions(connect=(router,)))
        try:
            async with Agent("watcher", run_id).started(bus) as me:
                delays = [await trial(processes, me, router, run_id, n) for n in range(trials)]
        finally:
            bus.close()
    for n, delay in enumerate(delays):
        print(f"trial {n}: SIGKILL noticed after {delay:.1f} ms")
    return {"trials": trials, "median_ms": round(statistics.median(delays), 1), "max_ms": round(max(delays), 1)}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trials", type=int, default=5)
    print(json.dumps(run(main(parser.parse_args().trials))))
