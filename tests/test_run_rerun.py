"""``launch.py run SCENARIO --rerun URL`` / ``--viewer``: the world streams the run to a Rerun viewer
instead of ``run.rrd``.

The viewer is the Rerun CLI's own, headless: ``rerun --port P --save FILE`` listens for SDKs as a viewer
does and writes what it receives to FILE, so what a viewer would have been shown is read back from it.
Its usage analytics are switched off in a configuration directory of the test's own (no network).
``--viewer`` spawns a viewer on Rerun's port 9876 unless one already listens there, in which case it
connects to it: with the headless one listening there, that is what is checked (no window here).
"""

from __future__ import annotations

import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from agents.processes import ProcessGroup, free_port
from scenarios.catalogue import load
from scenarios.run import run_scenario

pytestmark = pytest.mark.process  # every test here starts processes

RERUN = Path(sys.executable).with_name("rerun")


def wait_listening(port: int, timeout: float) -> None:
    """Until something accepts TCP connections on the loopback ``port`` (bounded)."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=1.0):
                return
        except OSError:
            if time.monotonic() > deadline:
                raise TimeoutError(f"nothing listens on 127.0.0.1:{port} after {timeout} s") from None
            time.sleep(0.05)  # polling a port: the handshake itself is the connect above


VIEWER_PORT = 9876  # where rerun.spawn() looks for a running viewer


@pytest.mark.filterwarnings("ignore:RRD file has no footer")  # what `rerun --save` writes: read by stream()
def test_a_run_streams_its_recording_to_a_rerun_url(tmp_path, run_id):
    port = free_port()
    url = f"rerun+http://127.0.0.1:{port}/proxy"
    report, rows = _run_received(tmp_path, port, run_id, rerun_url=url)
    assert report["rerun"] == url
    _check_received(report, rows)


@pytest.mark.filterwarnings("ignore:RRD file has no footer")
def test_a_run_with_viewer_streams_to_the_viewer_on_rerun_s_port(tmp_path, run_id):
    with socket.socket() as probe:
        if probe.connect_ex(("127.0.0.1", VIEWER_PORT)) == 0:
            pytest.skip(f"another program listens on Rerun's viewer port {VIEWER_PORT}")
    report, rows = _run_received(tmp_path, VIEWER_PORT, run_id, viewer=True)
    assert report["rerun"] == "viewer"
    _check_received(report, rows)


def _run_received(tmp_path: Path, port: int, run_id: str, **sink: object) -> tuple[dict, list]:
    """The distributed scenario run with ``sink``, a headless viewer on ``port`` saving what it receives;
    the report and the ``/world/robots`` rows ``(sim time, positions)`` received, in time order."""
    from rerun.chunk import RrdReader

    config = tmp_path / "rerun-config"
    env = {"XDG_CONFIG_HOME": str(config), "XDG_DATA_HOME": str(config)}
    subprocess.run([str(RERUN), "analytics", "disable"], env={**os.environ, **env}, check=True,
                   capture_output=True, timeout=60)
    saved, out = tmp_path / "received.rrd", tmp_path / "run"
    with ProcessGroup(log_dir=tmp_path / "logs", env=env) as processes:
        processes.spawn("rerun", [str(RERUN), "--port", str(port), "--save", str(saved)])
        wait_listening(port, 60)
        report = run_scenario("distributed", out_dir=out, run_id=f"{run_id}-rerun", timeout_s=60, **sink)
        # Ctrl-C, as its banner says, and wait: it has written all it received when it exits.
        processes.kill("rerun", signal.SIGINT)
        processes.processes["rerun"].wait(timeout=30)
    assert report["completed"], report["reason"]
    assert report["recording"] is None and not (out / "run.rrd").exists()
    rows = []
    for chunk in RrdReader(saved).stream():
        if chunk.entity_path == "/world/robots":
            batch = chunk.to_record_batch()
            rows += zip(batch.column("sim").to_pylist(), batch.column("Points2D:positions").to_pylist())
    rows.sort(key=lambda row: row[0])
    return report, rows


def _check_received(report: dict, rows: list) -> None:
    assert rows, "the viewer received no robot positions"
    last = np.array(rows[-1][1])  # the robots where the run ended: at their goals
    goals = [r.goal for r in load("distributed").scenario.robots]
    assert len(last) == len(goals)
    assert all(min(math.hypot(x - g.x, y - g.y) for x, y in last) <= 0.3 + 1e-6 for g in goals), last
    # Streamed to the end: the report's time is when the runner saw the run end; the world may step on a
    # little while it is being stopped (lock-step robots go on answering), and that is streamed too.
    assert rows[-1][0].total_seconds() >= report["sim_time_s"] - 0.1, (rows[-1][0], report["sim_time_s"])
