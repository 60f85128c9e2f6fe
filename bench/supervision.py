"""The Supervisor's FIFO authorisation (control.conflicts.authorise) on a stream of crossing requests.

    .venv/bin/python bench/supervision.py [--robots N] [--rounds K]

N robots cross a 40 x 30 m hall (random starts on the west and east sides, goals on the other side),
asking one after the other, as they do in a run: each request is authorised against every path
granted before it. Measured, in the same run, two ways of testing a candidate (speed, delay):

* baseline: the exact sampled test (``_Request.free``: every sample, full distance arrays) and every
  delay tried;
* robotopia: the same test on squared distances with every 8th sample tried first, and the delays
  past a robot parked on the path pruned (``_FastRequest``) — what the Supervisor runs.

Both must give the same answers (checked); the figures are per request, medians of K rounds.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from control import conflicts  # noqa: E402


class _Exact(conflicts._Request):
    """The test before the optimisation: exact, and no delay pruned."""

    def latest_delay(self, v_max: float, threshold: float) -> float:
        return float("inf")


def requests(n: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    paths = []
    for k in range(n):
        west = k % 2 == 0
        y0, y1 = rng.uniform(1.5, 28.5, size=2)
        a, b = (2.0, y0), (38.0, y1)
        mid = (20.0 + rng.uniform(-3, 3), (y0 + y1) / 2 + rng.uniform(-4, 4))
        path = np.array([a, mid, b]) if west else np.array([b, mid, a])
        paths.append(path)
    return paths


def serve(paths: list[np.ndarray], request_cls: type) -> tuple[list[float], list[tuple[str, float, float]]]:
    saved = conflicts._FastRequest
    conflicts._FastRequest = request_cls
    try:
        granted, times, answers = [], [], []
        for p in paths:
            t0 = time.perf_counter()
            g = conflicts.authorise(p, 1.0, granted)
            times.append(time.perf_counter() - t0)
            answers.append((g.status, round(g.speed, 6), round(g.delay, 6)))
            granted.append(g.trajectory)
        return times, answers
    finally:
        conflicts._FastRequest = saved


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=40)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="20 robots, 1 round")
    args = parser.parse_args(argv)
    n, rounds = (20, 1) if args.quick else (args.robots, args.rounds)
    base_med, fast_med, base_tot, fast_tot, statuses = [], [], [], [], None
    for r in range(rounds):
        paths = requests(n, seed=r)
        tb, ab = serve(paths, _Exact)
        tf, af = serve(paths, conflicts._FastRequest)
        if ab != af:
            disagreements = [(i, x, y) for i, (x, y) in enumerate(zip(ab, af)) if x != y]
            print(f"round {r}: the two tests disagree: {disagreements[:3]}")
            return 1
        base_med.append(statistics.median(tb)), fast_med.append(statistics.median(tf))
        base_tot.append(sum(tb)), fast_tot.append(sum(tf))
        statuses = {s: sum(a[0] == s for a in af) for s in ("granted", "slowed", "delayed", "refused")}
    bm, fm = statistics.median(base_med), statistics.median(fast_med)
    bt, ft = statistics.median(base_tot), statistics.median(fast_tot)
    print(f"{n} requests, {rounds} round(s); answers identical; last round: {statuses}")
    print(f"baseline (exact test, every delay): median {bm * 1e3:.1f} ms a request, {bt:.2f} s for all")
    print(f"robotopia (fast test, delays pruned): median {fm * 1e3:.1f} ms a request, {ft:.2f} s for all")
    print(f"speed-up: {bt / ft:.1f}x in total, {bm / fm:.1f}x per median request")
    return 0


if __name__ == "__main__":
    sys.exit(main())
