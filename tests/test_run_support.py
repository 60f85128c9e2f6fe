"""Helpers the ``tests/test_run_*.py`` files share (no tests here): a scenario run in a thread, and
what is left of a run's processes."""

from __future__ import annotations

import json
import os
import signal
import threading
from pathlib import Path
from typing import Any

from scenarios.run import run_scenario


def live_in_group(pgid: int) -> list[int]:
    """Pids of the processes of group ``pgid`` that are still alive (zombies waiting to be reaped don't count)."""
    alive = []
    for entry in (Path(os.sep) / "proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()  # after "pid (comm) ": state, ppid, pgrp, ...
        if int(fields[2]) == pgid and fields[0] != "Z":
            alive.append(int(entry.name))
    return alive


def left_alive(out: Path) -> dict[str, list[int]]:
    """For every process of ``out/processes.json`` (each leads its group): the live pids left in its group."""
    pids = json.loads((out / "processes.json").read_text())
    return {name: alive for name, pid in pids.items() if (alive := live_in_group(pid))}


def kill_groups(out: Path) -> None:
    """Last resort of a failing test: SIGKILL every group of ``out/processes.json``."""
    try:
        pids = json.loads((out / "processes.json").read_text())
    except (OSError, ValueError):
        return
    for pid in pids.values():
        try:
            os.killpg(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass


class RunInThread:
    """``run_scenario(...)`` in a thread; :attr:`listening` is set once the run's router listens."""

    def __init__(self, scenario: str | Path, **kwargs: Any):
        self.listening = threading.Event()
        self.report: dict[str, Any] | None = None
        self.error: BaseException | None = None
        self.out = Path(kwargs["out_dir"])
        self._thread = threading.Thread(target=self._run, args=(scenario, kwargs), daemon=True)

    def _run(self, scenario: str | Path, kwargs: dict[str, Any]) -> None:
        try:
            self.report = run_scenario(scenario, on_listening=lambda _endpoint: self.listening.set(), **kwargs)
        except BaseException as exc:  # noqa: BLE001 - re-raised in the test's thread by result()
            self.error = exc
        finally:
            self.listening.set()  # a run that failed before listening must not leave the test waiting

    def __enter__(self) -> RunInThread:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._thread.is_alive():  # the test failed while the run goes on: end it now, and wait (bounded)
            kill_groups(self.out)
            self._thread.join(timeout=60)

    def wait_listening(self, timeout: float) -> None:
        if not self.listening.wait(timeout):
            raise TimeoutError(f"the run's router did not listen within {timeout} s")
        if self.error is not None:
            raise self.error

    def result(self, timeout: float) -> dict[str, Any]:
        self._thread.join(timeout)
        if self._thread.is_alive():
            raise TimeoutError(f"run_scenario did not return within {timeout} s")
        if self.error is not None:
            raise self.error
        assert self.report is not None
        return self.report
