"""`python launch.py run`'s command line: bad arguments are refused before anything starts, and an entry
point that cannot be listened on ends the run with a reason naming it."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.process  # every test here starts processes

ROOT = Path(__file__).resolve().parent.parent  # the repository



def launch_run(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "launch.py", "run", *argv], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)


@pytest.mark.parametrize("argv, message", [
    (["distributed", "--realtime", "0"], "--realtime: the factor must be positive"),
    (["distributed", "--realtime", "2", "--lockstep"], "not allowed with argument"),
    (["distributed", "--viewer", "--rerun", "rerun+http://127.0.0.1:9876/proxy"], "not allowed with argument"),
    (["distributed", "--timeout", "-1"], "--timeout: must be positive"),
    (["no-such-scenario"], "no scenario named 'no-such-scenario'"),
])
def test_bad_arguments_are_refused_with_exit_2_and_the_reason(argv, message, tmp_path):
    done = launch_run(*argv, "--out", str(tmp_path / "run"))
    assert done.returncode == 2 and message in done.stderr, done.stderr
    assert not (tmp_path / "run" / "processes.json").exists()  # nothing was started


def test_an_entry_point_already_in_use_ends_the_run_with_a_reason_naming_it(tmp_path):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        endpoint = f"tcp/127.0.0.1:{taken.getsockname()[1]}"
        done = launch_run("distributed", "--listen", endpoint, "--out", str(tmp_path / "run"))
    assert done.returncode == 1
    report = json.loads((tmp_path / "run" / "report.json").read_text())
    assert not report["completed"] and f"could not listen on {endpoint}" in report["reason"]
    assert report["endpoint"] == endpoint and f"could not listen on {endpoint}" in done.stderr
    assert set(json.loads((tmp_path / "run" / "processes.json").read_text())) == {"router"}  # nothing after it
    # stdout is only the machine-readable outcome, one JSON line; the human text went to stderr
    [line] = done.stdout.splitlines()
    outcome = json.loads(line)
    assert outcome["completed"] is False and outcome["run_id"] == report["run_id"]
    assert outcome["report"] == str((tmp_path / "run" / "report.json").resolve())
    assert "report: " in done.stderr and "outputs in" in done.stderr
