"""Start and stop the OS processes of a run, each in its own process group.

Used by the launcher and the tests: whatever happens, :meth:`ProcessGroup.stop`
(called on exit of the ``with`` block) terminates every process it started,
children included — SIGTERM first so agents take themselves down, SIGKILL
for what is still there after the grace period.
"""

from __future__ import annotations

import os
import selectors
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import IO

from agents.transport import ZenohOptions

#: Where the platform's package is imported from: children find it there whatever their working directory.
IMPORT_ROOT = Path(__file__).resolve().parent.parent


def runs_dir(run_id: str) -> Path:
    """Where a run's outputs go by default: ``./runs/<run-id>/`` in the current directory."""
    return Path.cwd() / "runs" / run_id


def free_port() -> int:
    """A TCP port free on loopback right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def zenoh_flags(options: ZenohOptions) -> list[str]:
    """The command-line flags that give a child process the same way onto the bus."""
    flags: list[str] = []
    if options.mode:
        flags += ["--mode", options.mode]
    for endpoint in options.connect:
        flags += ["--connect", endpoint]
    for endpoint in options.listen or ():
        flags += ["--listen", endpoint]
    if options.config_file:
        flags += ["--zenoh-config", str(options.config_file)]
    return flags


class ProcessGroup:
    """The processes one program started; a context manager that stops them all."""

    def __init__(self, log_dir: Path | None = None, env: dict[str, str] | None = None, new_groups: bool = True):
        """``new_groups=False``: children stay in our process group, so whoever kills our group kills them too
        (a supervisor's managers die with it)."""
        self.log_dir = log_dir
        self.new_groups = new_groups
        self.env = {**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})}
        python_path = [str(IMPORT_ROOT), *filter(None, self.env.get("PYTHONPATH", "").split(os.pathsep))]
        self.env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(python_path))
        self.processes: dict[str, subprocess.Popen[bytes]] = {}
        self._logs: list[IO[bytes]] = []
        self._partial: dict[str, bytearray] = {}

    def __enter__(self) -> ProcessGroup:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def spawn(self, name: str, argv: list[str], *, stdout_pipe: bool = False) -> subprocess.Popen[bytes]:
        """Start ``argv`` (``python`` means this interpreter) as a new process group."""
        if name in self.processes:
            raise ValueError(f"a process named {name!r} was already started")
        if argv and argv[0] == "python":
            argv = [sys.executable, *argv[1:]]
        stderr: int | IO[bytes] = subprocess.DEVNULL
        stdout: int | IO[bytes] = subprocess.PIPE if stdout_pipe else subprocess.DEVNULL
        if self.log_dir is not None:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            log = open(self.log_dir / f"{name}.log", "wb")
            self._logs.append(log)
            stderr = log
            if not stdout_pipe:
                stdout = log
        process = subprocess.Popen(argv, env=self.env, stdin=subprocess.DEVNULL, stdout=stdout,
                                   stderr=stderr, start_new_session=self.new_groups)
        self.processes[name] = process
        return process

    def spawn_agent(self, name: str, agent_class: str, run_id: str, options: ZenohOptions,
                    config: str | None = None) -> subprocess.Popen[bytes]:
        argv = ["python", "-m", "agents", "run", agent_class, "--name", name, "--run-id", run_id,
                *zenoh_flags(options)]
        if config is not None:
            argv += ["--config", config]
        return self.spawn(name, argv)

    def spawn_router(self, endpoint: str, timeout: float = 10.0) -> subprocess.Popen[bytes]:
        """Start a router on ``endpoint`` and return once it listens."""
        process = self.spawn("router", ["python", "-m", "agents", "router", "--listen", endpoint],
                             stdout_pipe=True)
        self.read_line("router", "router listening", timeout)
        return process

    def read_line(self, name: str, expected: str, timeout: float) -> str:
        """Wait (bounded) for a line of ``name``'s stdout that contains ``expected``.

        Reads the pipe unbuffered (``os.read``) so that lines already read are
        never hidden in a buffer that ``select`` cannot see.
        """
        process = self.processes[name]
        assert process.stdout is not None
        fd = process.stdout.fileno()
        pending = self._partial.setdefault(name, bytearray())
        deadline = time.monotonic() + timeout
        with selectors.DefaultSelector() as selector:
            selector.register(fd, selectors.EVENT_READ)
            while True:
                while b"\n" in pending:
                    raw, _, rest = bytes(pending).partition(b"\n")
                    pending[:] = rest
                    line = raw.decode(errors="replace")
                    if expected in line:
                        return line
                left = deadline - time.monotonic()
                if left <= 0 or not selector.select(left):
                    raise TimeoutError(f"{name} did not print {expected!r} within {timeout} s{self._log_hint(name)}")
                chunk = os.read(fd, 65536)
                if not chunk:
                    raise RuntimeError(f"{name} exited (status {process.wait()}) before printing {expected!r}"
                                       f"{self._log_hint(name)}")
                pending += chunk

    def _log_hint(self, name: str) -> str:
        return f"; see {self.log_dir / (name + '.log')}" if self.log_dir else ""

    def kill(self, name: str, sig: int = signal.SIGKILL) -> None:
        """Send ``sig`` to the whole process group of ``name``."""
        process = self.processes[name]
        try:
            if self.new_groups:
                os.killpg(process.pid, sig)
            else:
                process.send_signal(sig)
        except ProcessLookupError:
            pass

    def stop(self, grace: float = 5.0) -> None:
        """SIGTERM every group, wait up to ``grace`` s, then SIGKILL what is left."""
        for name, process in self.processes.items():
            if process.poll() is None:
                self.kill(name, signal.SIGTERM)
        deadline = time.monotonic() + grace
        for name, process in self.processes.items():
            try:
                process.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
            self.kill(name, signal.SIGKILL)  # also reaps grandchildren left in the group
            process.wait()
            if process.stdout is not None:
                process.stdout.close()
        for log in self._logs:
            log.close()
        self._logs.clear()
