#!/usr/bin/env python3
"""Bus benchmark: Robotopia's ACL messaging against raw Zenoh (the ceiling), mango and SPADE (the peers).

    python bench/bus.py [--quick] [--rounds K] [--peers-python PATH]

Each system runs the same two-process workload (``bench/peers/_common.py``):
request/reply round trips of a 200-byte message (median, p99) and a one-way
flood (messages per second, none lost). The machine is noisy, so the systems
run in interleaved rounds and each figure is the median over the rounds; the
ratios against mango compare figures of the same run. The last line is one
JSON object: ``{"robotopia": {"rtt_median_us", "rtt_p99_us", "msgs_per_s"},
"zenoh": {...}, "mango": {...}, "spade": {...}}`` (null for a system that
could not run, with the reason on stderr).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
KEYS = ("rtt_median_us", "rtt_p99_us", "msgs_per_s")


def scripts(peers_python: str | None) -> dict[str, tuple[str, Path]]:
    """system -> (interpreter, script). Robotopia runs in this environment, the peers in theirs."""
    systems = {"robotopia": (sys.executable, HERE / "robotopia_peer.py")}
    if peers_python:
        for name in ("zenoh", "mango", "spade"):
            systems[name] = (peers_python, HERE / "peers" / f"{name}_peer.py")
    return systems


def run_once(python: str, script: Path, quick: bool) -> dict[str, float]:
    argv = [python, str(script), *(["--quick"] if quick else [])]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip().splitlines()[-1] if done.stderr.strip() else f"exit {done.returncode}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="small counts, one round")
    parser.add_argument("--rounds", type=int, default=None, help="interleaved rounds (default 3, quick 1)")
    parser.add_argument("--peers-python", default=None,
                        help="the interpreter that has eclipse-zenoh, mango-agents and spade (make bench sets it)")
    args = parser.parse_args()
    rounds = args.rounds or (1 if args.quick else 3)
    systems = scripts(args.peers_python)
    if not args.peers_python:
        print("no --peers-python: measuring Robotopia only (make bench installs the peers)", file=sys.stderr)
    samples: dict[str, list[dict[str, float]]] = {name: [] for name in systems}
    failures: dict[str, str] = {}
    for round_no in range(1, rounds + 1):
        for name, (python, script) in systems.items():
            if name in failures:
                continue
            try:
                figures = run_once(python, script, args.quick)
            except (RuntimeError, subprocess.TimeoutExpired, ValueError) as exc:
                failures[name] = str(exc)
                print(f"{name}: failed: {exc}", file=sys.stderr)
                continue
            samples[name].append(figures)
            print(f"round {round_no} {name:<9} rtt median {figures['rtt_median_us']:8.1f} us  "
                  f"p99 {figures['rtt_p99_us']:8.1f} us  {figures['msgs_per_s']:10.0f} msgs/s", flush=True)

    result = {name: ({key: round(statistics.median(s[key] for s in runs), 1) for key in KEYS} if runs else None)
              for name, runs in samples.items()}
    for name in ("zenoh", "mango", "spade"):
        result.setdefault(name, None)
    print(f"\nmedians over {rounds} round(s), {platform.node()} ({platform.machine()}, Python "
          f"{platform.python_version()}):")
    print("| system | RTT median (us) | RTT p99 (us) | one-way msgs/s |")
    print("|---|---:|---:|---:|")
    for name, figures in result.items():
        if figures:
            print(f"| {name} | {figures['rtt_median_us']:.0f} | {figures['rtt_p99_us']:.0f} "
                  f"| {figures['msgs_per_s']:.0f} |")
    ours, mango = result["robotopia"], result.get("mango")
    if ours and mango:
        print(f"robotopia / mango: RTT {ours['rtt_median_us'] / mango['rtt_median_us']:.2f}x "
              f"(target <= 1), throughput {ours['msgs_per_s'] / mango['msgs_per_s']:.2f}x (target >= 3)")
    print(json.dumps(result))
    return 1 if "robotopia" in failures else 0


if __name__ == "__main__":
    sys.exit(main())
