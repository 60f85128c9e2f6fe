"""A robot process killed mid-run (SIGKILL): the run ends at once, not completed, with a reason naming
the robot; the institution notices the departure (presence); nothing of the run is left alive."""

from __future__ import annotations

import asyncio
import json
import math
import os
import signal

import pytest

from agents.processes import free_port
from agents.transport import Bus, ZenohOptions
from tests.test_run_support import RunInThread, left_alive
from world import keys as wkeys

pytestmark = pytest.mark.process  # every test here starts processes

START_2 = (2.0, 18.0)  # robot-2's start in the distributed scenario


async def test_a_robot_killed_mid_run_ends_the_run_with_its_name_and_the_institution_notices(tmp_path, run_id):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    out = tmp_path / "run"
    with RunInThread("distributed", out_dir=out, run_id=run_id, listen=endpoint, timeout_s=90) as run:
        await asyncio.to_thread(run.wait_listening, 30)
        bus = Bus.open(ZenohOptions(connect=(endpoint,)))
        moved = asyncio.Event()

        def on_poses(batch: list[tuple[str, bytes]]) -> None:
            for _key, payload in batch:
                pose = json.loads(payload)["robots"].get("robot-2")
                if pose and math.hypot(pose["x"] - START_2[0], pose["y"] - START_2[1]) > 1.0:
                    moved.set()

        poses = bus.subscribe(wkeys.poses(run_id), on_poses)
        try:
            await asyncio.wait_for(moved.wait(), timeout=60)  # robot-2 is on its way
        finally:
            poses.undeclare()
            bus.close()
        pids = json.loads((out / "processes.json").read_text())
        os.kill(pids["robot-2"], signal.SIGKILL)
        report = await asyncio.to_thread(run.result, 60)

    assert report["completed"] is False
    reason = report["reason"]
    assert "robot-2" in reason and "SIGKILL" in reason, reason
    assert "robot-1" not in reason and "robot-3" not in reason, reason
    assert not report["robots"]["robot-2"]["reached_goal"]
    assert json.loads((out / "report.json").read_text()) == report
    assert left_alive(out) == {}  # every process group of the run is gone (the managers are in the Supervisor's)

    # The institution noticed (the Supervisor watches its role players' presence) and the reason says so.
    assert "the institution noticed" in reason, reason
    assert [(d["agent"], d["roles"]) for d in report["departures"]] == [("robot-2", ["rRobot-2"])]
    assert any(v["agent"] == "robot-2" and "left the run" in v["reason"] for v in report["violations"])
    assert report["institution"] is not None and "institution_error" not in report
