"""Shared harness for the peer benchmarks.

Every peer script uses the same message format, the same counts, the same
A-side driver (``drive``) and the same B-side logic (``Responder``), so the
only thing that differs between peers is the transport underneath.
"""

import argparse
import asyncio
import json
import math
import os
import signal
import socket
import statistics
import subprocess
import sys
import threading
import time

HOST = "127.0.0.1"  # loopback only, by design
PAYLOAD_LEN = 200  # bytes of message content, identical for every peer

# Same counts for every peer so the figures are comparable.  Sized for the
# slowest peer (SPADE): default stays well under a minute, quick under ~20 s.
COUNTS = {
    "quick": {"warmup": 50, "rtt": 500, "flood": 5000},
    "default": {"warmup": 200, "rtt": 5000, "flood": 50000},
}
# Hard wall-clock budgets; a watchdog thread ends the run past them, so a
# stuck library (even one blocking in native code) can never hang the script.
BUDGET_S = {"quick": 45.0, "default": 150.0}
RTT_TIMEOUT_S = 5.0  # per round trip
FLOOD_TIMEOUT_S = 60.0  # for B's ack after the last flood message
READY_TIMEOUT_S = 30.0


class BenchError(Exception):
    """A measurement failed; the message says why."""


def free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def payload(kind: str, seq: int) -> str:
    """kind: P ping, R reply, F flood, A ack.  Padded to PAYLOAD_LEN ASCII bytes."""
    return f"{kind}{seq:09d}".ljust(PAYLOAD_LEN, ".")


def parse(msg: str) -> tuple[str, int]:
    return msg[0], int(msg[1:10])


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser()
    p.add_argument("--quick", action="store_true", help="small counts")
    # Internal: how the script re-runs itself as process B.
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--port", type=int, help=argparse.SUPPRESS)
    p.add_argument("--flood", type=int, help=argparse.SUPPRESS)
    p.add_argument("--budget", type=float, help=argparse.SUPPRESS)
    return p.parse_args()


def start_watchdog(seconds: float, what: str, on_fire=None) -> None:
    def fire():
        print(f"FAIL: {what} exceeded its {seconds:.0f} s budget", file=sys.stderr, flush=True)
        if on_fire:
            on_fire()
        os._exit(2)

    t = threading.Timer(seconds, fire)
    t.daemon = True
    t.start()


async def wait_until(cond, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            raise BenchError(f"timed out after {timeout:.0f} s: {what}")
        await asyncio.sleep(0.01)


def queue_recv(q: asyncio.Queue):
    async def recv(timeout: float):
        try:
            return await asyncio.wait_for(q.get(), timeout)
        except TimeoutError:
            return None

    return recv


# ---------------------------------------------------------------- process B


class Child:
    """Process B: this same script re-run with --child, in its own process group.

    It prints READY on stdout once it can receive; anything else it prints is
    forwarded to our stderr so our stdout stays ours.  Use as a context manager:
    leaving it kills the whole group.
    """

    _live: list["Child"] = []

    def __init__(self, script: str, port: int, flood: int, budget: float):
        argv = [sys.executable, script, "--child", f"--port={port}", f"--flood={flood}", f"--budget={budget}"]
        self.proc = subprocess.Popen(
            argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, start_new_session=True
        )
        self._ready = threading.Event()
        threading.Thread(target=self._pump, daemon=True).start()
        Child._live.append(self)

    def _pump(self):
        for line in self.proc.stdout:
            if line.strip() == "READY":
                self._ready.set()
            else:
                sys.stderr.write(f"[peer B] {line}")

    async def wait_ready(self, timeout: float = READY_TIMEOUT_S) -> None:
        deadline = time.monotonic() + timeout
        while not self._ready.is_set():
            if self.proc.poll() is not None:
                raise BenchError(f"peer B exited early with code {self.proc.returncode}")
            if time.monotonic() > deadline:
                raise BenchError(f"peer B not ready after {timeout:.0f} s")
            await asyncio.sleep(0.01)

    def kill(self) -> None:
        if self.proc.poll() is None:
            for sig in (signal.SIGTERM, signal.SIGKILL):
                try:
                    os.killpg(self.proc.pid, sig)
                    self.proc.wait(3)
                    break
                except ProcessLookupError:
                    break
                except subprocess.TimeoutExpired:
                    continue
        if self in Child._live:
            Child._live.remove(self)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.kill()

    @classmethod
    def kill_all(cls) -> None:
        for c in list(cls._live):
            c.kill()


def child_setup(budget: float) -> None:
    """Process B dies on its own if A goes away (stdin EOF) or overruns."""

    def watch_parent():
        sys.stdin.read()
        os._exit(3)

    threading.Thread(target=watch_parent, daemon=True).start()
    start_watchdog(budget, "peer B")


def signal_ready() -> None:
    print("READY", flush=True)


class Responder:
    """B side: echo every ping, count flood messages, ack once all arrived."""

    def __init__(self, flood: int):
        self.flood = flood
        self.seen = bytearray(flood)
        self.received = 0

    def on_message(self, msg: str):
        kind, seq = parse(msg)
        if kind == "P":
            return payload("R", seq)
        if kind == "F" and not self.seen[seq]:
            self.seen[seq] = 1
            self.received += 1
            if self.received == self.flood:
                return payload("A", self.flood)
        return None


# ---------------------------------------------------------------- process A


async def drive(send, recv, counts: dict, child: Child) -> dict:
    """A side.  send(str) is awaited; recv(timeout) returns a str or None."""

    async def expect(kind: str, seq: int, timeout: float) -> None:
        # Wait in short slices so a dead peer B fails the run at once.
        deadline = time.monotonic() + timeout
        while (msg := await recv(0.5)) is None:
            if child.proc.poll() is not None:
                raise BenchError(f"peer B died (exit code {child.proc.returncode}) before sending {kind}{seq}")
            if time.monotonic() > deadline:
                raise BenchError(f"no {kind}{seq} from peer B within {timeout:.0f} s")
        if parse(msg) != (kind, seq):
            raise BenchError(f"got {msg[:10]!r} from peer B, expected {kind}{seq}")

    # Request/reply: one message in flight at a time.
    warmup, n = counts["warmup"], counts["rtt"]
    rtts = []
    for seq in range(warmup + n):
        msg = payload("P", seq)
        t0 = time.perf_counter_ns()
        await send(msg)
        await expect("R", seq, RTT_TIMEOUT_S)
        if seq >= warmup:
            rtts.append((time.perf_counter_ns() - t0) / 1000)

    # One-way flood: all M sent back to back; B acks when it holds all M.
    m = counts["flood"]
    msgs = [payload("F", seq) for seq in range(m)]  # built before the clock starts
    t0 = time.perf_counter_ns()
    for msg in msgs:
        await send(msg)
    await expect("A", m, FLOOD_TIMEOUT_S)
    flood_s = (time.perf_counter_ns() - t0) / 1e9

    rtts.sort()
    return {
        "rtt_median_us": statistics.median(rtts),
        "rtt_p99_us": rtts[math.ceil(0.99 * len(rtts)) - 1],  # nearest rank
        "msgs_per_s": m / flood_s,
        "_n": n,
        "_m": m,
        "_flood_s": flood_s,
    }


def fail(name: str, why: str):
    print(f"FAIL: {name}: {why}", file=sys.stderr, flush=True)
    sys.exit(1)


def main(name: str, run_parent, run_child) -> None:
    """Entry point for a peer script.

    run_parent(args, counts, budget) -> result dict from drive()
    run_child(args) runs process B until killed.
    """
    args = parse_args()
    if args.child:
        child_setup(args.budget)
        run_child(args)
        return

    mode = "quick" if args.quick else "default"
    counts, budget = COUNTS[mode], BUDGET_S[mode]
    start_watchdog(budget, name, on_fire=Child.kill_all)
    t0 = time.monotonic()
    try:
        res = run_parent(args, counts, budget)
    except BenchError as e:
        fail(name, str(e))
    except Exception as e:  # noqa: BLE001 - any library error is a failed run
        fail(name, repr(e))
    except SystemExit as e:  # some libraries (pyjabber) exit on errors, even with code 0
        fail(name, f"library called sys.exit({e.code!r})")
    finally:
        Child.kill_all()
    print(f"{name} ({mode}): {PAYLOAD_LEN}-byte messages between two processes on {HOST}")
    print(f"  request/reply: {res['_n']} round trips after {counts['warmup']} warm-up: "
          f"median {res['rtt_median_us']:.1f} us, p99 {res['rtt_p99_us']:.1f} us")
    print(f"  one-way flood: {res['_m']} messages in {res['_flood_s']:.3f} s = {res['msgs_per_s']:.0f} msgs/s")
    print(f"  wall time {time.monotonic() - t0:.1f} s")
    out = {k: round(float(res[k]), 1) for k in ("rtt_median_us", "rtt_p99_us", "msgs_per_s")}
    print(json.dumps(out), flush=True)
