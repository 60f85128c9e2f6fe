"""`python launch.py run` stopped by Ctrl-C (SIGINT) or SIGTERM mid-run: it stops every process it
started (the Supervisor's managers included), writes its report, and exits 128 + the signal."""

from __future__ import annotations

import json
import os
import signal
import sys

import pytest

from agents.presence import Presence
from agents.processes import ProcessGroup, free_port
from agents.transport import Bus, ZenohOptions
from tests.test_run_support import kill_groups, left_alive, live_in_group

pytestmark = pytest.mark.process  # every test here starts processes


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=lambda s: s.name)
async def test_a_signal_to_launch_run_stops_every_process_of_the_run(processes: ProcessGroup, tmp_path, run_id, sig):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    out = tmp_path / "run"
    # stderr joins stdout so that the test can wait for the entry point line.
    launcher = processes.spawn("launch", ["sh", "-c", f'exec "{sys.executable}" launch.py run distributed '
                                                      f'--run-id {run_id} --listen {endpoint} --out {out} 2>&1'],
                               stdout_pipe=True)
    try:
        line = processes.read_line("launch", "zenoh entry point", timeout=30)
        assert endpoint in line and "connect sniff / inject-obstacle / any zenoh program here" in line
        bus = Bus.open(ZenohOptions(connect=(endpoint,)))
        try:
            await Presence(bus, run_id).wait_for("supervisor", "context-manager", "robot-1", "robot-2", "robot-3",
                                                 timeout=60)
        finally:
            bus.close()
        os.kill(launcher.pid, sig)
        assert launcher.wait(timeout=60) == 128 + sig.value
    finally:
        kill_groups(out)  # only does something if the launcher failed to

    report = json.loads((out / "report.json").read_text())
    assert report["completed"] is False and report["interrupted"] == sig.name
    assert report["reason"] == f"interrupted by {sig.name}"
    assert left_alive(out) == {}
    assert live_in_group(launcher.pid) == []
