"""`launch.py inject-obstacle` against a world running in its own process."""

from __future__ import annotations

import asyncio
import json
import subprocess
import sys
from pathlib import Path

import pytest

from agents.presence import Presence
from tests.test_world_process import Inbox, start_world
from world import keys as wkeys

pytestmark = pytest.mark.process  # every test here starts processes

ROOT = Path(__file__).resolve().parent.parent  # the repository


def inject(router: str, run_id: str, *argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "launch.py", "inject-obstacle", "--run-id", run_id, "--connect", router,
                           *argv], cwd=ROOT, capture_output=True, text=True, timeout=60)


async def test_an_injected_obstacle_shows_in_the_perception_of_the_robot_in_front(
        processes, router, router_bus, run_id, tmp_path):
    seen = Inbox(router_bus, wkeys.perception(run_id, "r1"))
    start_world(processes, router, run_id, tmp_path, "--realtime", "4", "--rate", "20")
    await Presence(router_bus, run_id).wait_for("world", timeout=15)
    done = await asyncio.to_thread(inject, router, run_id, "--x", "1.5", "--y", "0", "--radius", "0.4",
                                   "--id", "crate", "--vx", "0.1")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == {"id": "crate", "x": 1.5, "y": 0.0, "radius": 0.4, "vx": 0.1, "vy": 0.0}
    reading = await seen.until(lambda m: any(o["id"] == "crate" for o in m["obstacles"]), timeout=10)
    crate = next(o for o in reading["obstacles"] if o["id"] == "crate")
    assert crate["known"] is False and crate["vx"] == 0.1


def test_bad_obstacles_and_a_missing_world_are_refused(router, run_id):
    bad = inject(router, run_id, "--x", "1", "--y", "0", "--radius", "-0.5")
    assert bad.returncode == 2 and "--radius" in bad.stderr
    nobody = inject(router, run_id, "--x", "1", "--y", "0", "--radius", "0.5", "--timeout", "1")
    assert nobody.returncode == 1 and "no world is running" in nobody.stderr
