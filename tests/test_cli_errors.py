"""Every command answers a bad input with one line saying what was wrong, exit status 2 (argparse's
usage errors: the usage, then one ``prog: error: ...`` line); nothing at the endpoint is exit status
1 with a line naming it; never a traceback. In-process ``main([...])`` where possible."""

from __future__ import annotations

import socket
import subprocess
import sys
from pathlib import Path

import pytest

import agents.__main__ as agents_main
import world.__main__ as world_main
from agents.processes import free_port
from robotopia import cli as robotopia_cli

ROOT = Path(__file__).resolve().parent.parent  # the repository
SPEC = str(ROOT / "specs" / "chapter6-planning.xml")
INVALID_SPEC = """<?xml version="1.0"?>
<organisational-specification id="bad" os-version="0.8" xmlns="http://moise.sourceforge.net/os">
  <structural-specification>
    <role-definitions>
      <role id="a"/>
      <role id="a"/>
    </role-definitions>
    <group-specification id="g">
      <roles><role id="ghost" min="3" max="1"/></roles>
    </group-specification>
  </structural-specification>
</organisational-specification>
"""


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, str]:
    d = tmp_path_factory.mktemp("bad-inputs")
    (d / "bad.json").write_text("{bad")
    (d / "list.json").write_text("[1, 2]")
    (d / "bad.xml").write_text("<organisational-specification")
    (d / "invalid.xml").write_text(INVALID_SPEC)
    (d / "a-file").write_text("not a directory")
    (d / "binary.json").write_bytes(b"\xff\xfe\x00")
    return {"dir": str(d), **{p.name.replace(".", "_").replace("-", "_"): str(p) for p in d.iterdir()}}


def call(main, argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's usage errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def error_line(err: str) -> str:
    """The one line that says what is wrong (argparse's usage lines before it are allowed)."""
    assert "Traceback" not in err, err
    lines = [line for line in err.splitlines() if line.strip()]
    errors = [line for line in lines if "error:" in line]
    assert len(errors) == 1, err
    if not lines[0].startswith("usage:"):  # ours: exactly one line
        assert len(lines) == 1, err
    return errors[0]


ROBOTOPIA = [
    # roles: missing, a directory, malformed XML, an invalid spec, bad numbers / names
    (["roles", "missing.xml"], "missing.xml: cannot read the file"),
    (["roles", "{dir}"], "cannot read the file: Is a directory"),
    (["roles", "{bad_xml}"], "{bad_xml}:1: XML syntax error"),
    (["roles", "{invalid_xml}"], "{invalid_xml}:6:"),
    (["roles", "{invalid_xml}"], "robotopia validate {invalid_xml} lists them"),
    (["roles", SPEC, "--agents", "0"], "argument --agents: a number of agents must be at least 1"),
    (["roles", SPEC, "--agents", "-3"], "argument --agents: a number of agents must be at least 1"),
    (["roles", SPEC, "--agents", "a/b,c"], "agent name 'a/b' is not usable"),
    (["roles", SPEC, "--agents", "a,a"], "agent names must be unique"),
    (["roles", SPEC, "--time-limit", "-1"], "argument --time-limit: must be positive"),
    (["roles", SPEC, "--time-limit", "soon"], "argument --time-limit: 'soon' is not a number"),
    # validate: one problem per line is its output; covered below for missing / directory
    # the commands that join a run
    (["agents", "--run-id", "a/b"], "argument --run-id: run id 'a/b' is not usable as a key chunk"),
    (["agents", "--run-id", "a b"], "run id 'a b' is not usable"),
    (["agents", "--run-id", ""], "run id '' is not usable"),
    (["agents", "--run-id", "x", "--connect", "nonsense"], "argument --connect: 'nonsense' is not a Zenoh endpoint"),
    (["agents", "--run-id", "x", "--timeout", "-1"], "argument --timeout: must be positive"),
    (["agents", "--run-id", "x", "--timeout", "long"], "argument --timeout: 'long' is not a number"),
    (["agents", "--run-id", "x", "--zenoh-config", "missing.json5"], "missing.json5: no such file"),
    (["agents", "--run-id", "x", "--zenoh-config", "{dir}"], "is a directory, not a Zenoh config file"),
    (["agents", "--run-id", "x", "--zenoh-config", "{bad_json}"], "not a valid Zenoh config file"),
    (["agents", "--run-id", "x", "--mode", "boss"], "argument --mode: invalid choice"),
    (["sniff", "--run-id", "a/b"], "run id 'a/b' is not usable"),
    (["sniff", "--run-id", "x", "--connect", "tcp/"], "is not a Zenoh endpoint"),
    (["inject-obstacle", "--run-id", "a/b", "--x", "1", "--y", "1", "--radius", "1"], "run id 'a/b' is not usable"),
    (["inject-obstacle", "--run-id", "x", "--x", "nan", "--y", "1", "--radius", "1"],
     "argument --x: 'nan' is not a finite"),
    (["inject-obstacle", "--run-id", "x", "--x", "one", "--y", "1", "--radius", "1"],
     "argument --x: 'one' is not a number"),
    (["inject-obstacle", "--run-id", "x", "--x", "1", "--y", "1", "--radius", "-0.5"],
     "argument --radius: must be positive"),
    (["inject-obstacle", "--run-id", "x", "--x", "1", "--y", "1", "--radius", "1", "--id", "a/b",
      "--connect", "tcp/127.0.0.1:9"], "--id"),
    # list
    (["list", "--dir", "no-such-dir"], "--dir no-such-dir: no such directory"),
    (["list", "--dir", "{a_file}"], "is not a directory"),
    # run (refused before anything starts)
    (["run", "no-such-scenario"], "no scenario named 'no-such-scenario'"),
    (["run", "missing.json"], "missing.json: (file): cannot read it"),
    (["run", "{dir}"], "is a directory"),
    (["run", "{bad_json}"], "not JSON"),
    (["run", "distributed", "--run-id", "a/b"], "run id 'a/b' is not usable"),
    (["run", "distributed", "--listen", "nonsense"], "argument --listen: 'nonsense' is not a Zenoh endpoint"),
    (["run", "distributed", "--realtime", "0"], "--realtime: the factor must be positive"),
    (["run", "distributed", "--realtime", "fast"], "argument --realtime: 'fast' is not a number"),
    (["run", "distributed", "--timeout", "-1"], "--timeout: must be positive"),
    (["run", "distributed", "--out", "{a_file}"], "argument --out: {a_file}: exists and is not a directory"),
    # demo
    (["demo", "--run-id", "a/b"], "run id 'a/b' is not usable"),
    (["demo", "--timeout", "0"], "argument --timeout: must be positive"),
    (["demo", "--listen", "nonsense"], "is not a Zenoh endpoint"),
    (["demo", "--out", "{a_file}"], "exists and is not a directory"),
    # argparse's own
    (["no-such-command"], "invalid choice"),
]


@pytest.mark.parametrize("argv, message", ROBOTOPIA, ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_robotopia_refuses_bad_input_with_one_line_and_exit_2(argv, message, files, capsys, tmp_path,
                                                              monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing it might write lands in the checkout
    code, _out, err = call(robotopia_cli.main, [a.format(**files) for a in argv], capsys)
    assert code == 2, err
    assert message.format(**files) in error_line(err)
    assert not (tmp_path / "runs").exists()  # nothing was started


@pytest.mark.parametrize("argv", [["validate", "missing.xml"], ["validate", "{dir}"], ["validate", "{bad_xml}"]])
def test_validate_names_the_file_with_exit_2(argv, files, capsys):
    code, out, err = call(robotopia_cli.main, [a.format(**files) for a in argv], capsys)
    path = argv[1].format(**files)
    assert code == 2 and "Traceback" not in err and out == ""
    assert all(line.startswith(path) for line in err.splitlines())


AGENTS = [
    (["run", "agents.examples:PingAgent", "--name", "x", "--run-id", "a/b"], "run id 'a/b' is not usable"),
    (["run", "agents.examples:PingAgent", "--name", "a b", "--run-id", "r"], "agent name 'a b' is not usable"),
    (["run", "agents.examples:PingAgent", "--name", "x", "--run-id", "r", "--connect", "nonsense"],
     "'nonsense' is not a Zenoh endpoint"),
    (["run", "agents.examples:PingAgent", "--name", "x", "--run-id", "r", "--zenoh-config", "{dir}"],
     "is a directory"),
    (["run", "agents.examples:PingAgent", "--name", "x", "--run-id", "r", "--config", "[1]"],
     "--config must be a JSON object"),
    (["run", "agents.examples:Nope", "--name", "x", "--run-id", "r"], "has no 'Nope'"),
    (["container", "--run-id", "r", "--agent", "a/b=agents.examples:PingAgent"], "agent name 'a/b' is not usable"),
    (["container", "--run-id", "r", "--agent", "x=agents.examples:PingAgent", "--agent", "x=agents.examples:PingAgent"],
     "agent names must be unique"),
    (["container", "--run-id", "r", "--agent", "x"], "must be NAME=module:Class"),
    (["container", "--run-id", "r", "--agent", "x=agents.examples:PingAgent", "--config", "y={{}}"],
     "--config for unknown agents"),
    (["router", "--listen", "nonsense"], "argument --listen: 'nonsense' is not a Zenoh endpoint"),
    (["router", "--zenoh-config", "{bad_json}"], "not a valid Zenoh config file"),
    (["--log-level", "LOUD", "router"], "argument --log-level: 'LOUD' is not a log level"),
]


@pytest.mark.parametrize("argv, message", AGENTS, ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_python_m_agents_refuses_bad_input_with_one_line_and_exit_2(argv, message, files, capsys):
    code, _out, err = call(agents_main.main, [a.format(**files) for a in argv], capsys)
    assert code == 2, err
    assert message.format(**files) in error_line(err)


WORLD = [
    (["--run-id", "a/b"], "argument --run-id: run id 'a/b' is not usable as a key chunk"),
    (["--run-id", "a b"], "run id 'a b' is not usable"),
    (["--run-id", "a*"], "run id 'a*' is not usable"),
    (["--run-id", ""], "run id '' is not usable"),
    (["--run-id", "r", "--dt", "-0.1"], "--dt must be positive"),
    (["--run-id", "r", "--dt", "small"], "argument --dt: 'small' is not a number"),
    (["--run-id", "r", "--rate", "0"], "--rate must be positive"),
    (["--run-id", "r", "--realtime", "inf"], "'inf' is not a finite number"),
    (["--run-id", "r", "--scenario", "missing.json"], "--scenario missing.json: no such file"),
    (["--run-id", "r", "--scenario", "{dir}"], "is a directory, not a scenario file"),
    (["--run-id", "r", "--scenario", "{bad_json}"], "not valid JSON"),
    (["--run-id", "r", "--scenario", "{list_json}"], "Input should be"),
    (["--run-id", "r", "--scenario", "{binary_json}"], "--scenario"),
    (["--run-id", "r", "--connect", "nonsense"], "'nonsense' is not a Zenoh endpoint"),
    (["--run-id", "r", "--zenoh-config", "{bad_json}"], "not a valid Zenoh config file"),
    (["--run-id", "r", "--rerun-rrd", "{dir}", "--scenario", "missing.json"], "--rerun-rrd"),
    (["--run-id", "r", "--log-level", "LOUD"], "is not a log level"),
]


@pytest.mark.parametrize("argv, message", WORLD, ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_python_m_world_refuses_bad_input_with_one_line_and_exit_2(argv, message, files, capsys):
    code, _out, err = call(world_main.main, [a.format(**files) for a in argv], capsys)
    assert code == 2, err
    assert message.format(**files) in error_line(err)


def nothing_listening() -> str:
    """A loopback endpoint where nothing listens (a port just freed)."""
    return f"tcp/127.0.0.1:{free_port()}"


@pytest.mark.process  # a subprocess, so that a command that would wait forever is bounded (sniff did)
@pytest.mark.parametrize("mode", [None, "peer"])  # None: the default, client mode
@pytest.mark.parametrize("command", [["agents"], ["sniff"],
                                     ["inject-obstacle", "--x", "1", "--y", "0", "--radius", "0.3"]],
                         ids=lambda c: c[0])
def test_nothing_at_the_endpoint_is_said_with_exit_1(command, mode):
    endpoint = nothing_listening()
    argv = [*command, "--run-id", "x", "--connect", endpoint, "--timeout", "2"] + (["--mode", mode] if mode else [])
    done = subprocess.run([sys.executable, "launch.py", *argv], check=False, cwd=ROOT, capture_output=True,
                          text=True, timeout=30)
    assert done.returncode == 1 and done.stdout == ""
    line = error_line(done.stderr)
    assert line.startswith("error: no Zenoh router answered at " + endpoint), line


@pytest.mark.process
def test_the_default_endpoint_is_named_when_nothing_answers_there():
    with socket.socket() as s:  # is anything on Zenoh's usual port? then this test cannot say
        if s.connect_ex(("127.0.0.1", 7447)) == 0:
            pytest.skip("something listens on 127.0.0.1:7447")
    done = subprocess.run([sys.executable, "launch.py", "agents", "--run-id", "x"], check=False, cwd=ROOT,
                          capture_output=True, text=True, timeout=30)
    assert done.returncode == 1 and "no Zenoh router answered at tcp/127.0.0.1:7447" in error_line(done.stderr)


@pytest.mark.process
@pytest.mark.parametrize("argv, message", [
    (["launch.py", "roles", "missing.xml"], "error: missing.xml: cannot read the file"),
    (["launch.py", "roles", str(ROOT / "specs")], "cannot read the file: Is a directory"),
    (["-m", "robotopia", "agents", "--run-id", "a/b"], "run id 'a/b' is not usable"),
    (["-m", "world", "--run-id", "a/b"], "run id 'a/b' is not usable"),
    (["-m", "scenarios.run", "run", "distributed", "--realtime", "0"], "--realtime: the factor must be positive"),
    (["-m", "agents", "run", "agents.examples:PingAgent", "--name", "x", "--run-id", "r", "--connect", "nonsense"],
     "'nonsense' is not a Zenoh endpoint"),
], ids=lambda v: " ".join(v[:3]) if isinstance(v, list) else None)
def test_as_a_user_runs_them_no_traceback(argv, message, tmp_path):
    done = subprocess.run([sys.executable, *argv], check=False, cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    assert message in error_line(done.stderr)


def test_list_of_an_empty_directory_says_so(tmp_path, capsys):
    code, out, err = call(robotopia_cli.main, ["list", "--dir", str(tmp_path)], capsys)
    assert code == 0 and out == ""
    assert err == f"{tmp_path}: no scenario files (*.json) there\n"
