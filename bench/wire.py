"""How fast the wire JSON is built: from the pydantic models vs hand-built ``json.dumps``, same run.

    python bench/wire.py            # markdown table; the last line is JSON
    python bench/wire.py --quick    # fewer repetitions

For every message the world and the robots put per step (``world/poses``, ``world/perception/<robot>``
for every robot, ``world/cmd/<robot>``) and the rarer ones (a planned path, the Supervisor's
conflicts), it times, in one process on the same data (the variants take turns, 7 batches each, the best
batch of each counts):

* ``hand``: the dicts built in Python and ``json.dumps`` (what the code did before; the baseline);
* ``model``: what the code does now: the same plain rows through ``Model.model_validate(...)`` (one
  pydantic-core call for a nested message) then ``model_dump_json()`` (``world.process.poses_json`` /
  ``perception_json``), or the small model built with its fields (command, path, conflicts: ``robot/agent.py``,
  ``institution/supervisor.py``);
* ``built`` (perceptions only): every nested model (``SeenRobot`` ...) built in Python, then dumped;

and prints ``model / hand`` and ``built / hand`` (time ratios: below 1 is faster than hand-built).
Every variant's JSON parses to the same value as the hand-built one (checked before timing): the keys
and value shapes are the wire contract (``docs/wire.md``). The scene is ``bench/world.py``'s (one robot
per 4 m^2, sensor range 2 m), sensed once.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from world import process
from world.core import World
from world.models import (
    Command,
    Conflict,
    Conflicts,
    Perception,
    PlannedPath,
    SeenObstacle,
    SeenRobot,
    SeenWall,
)

# -- the hand-built baselines (the code as it was) -------------------------------------------------------


def hand_poses(world: World) -> bytes:
    rows = zip(world.names, world.pose.tolist(), world.v.tolist(), world.omega.tolist())
    robots = {name: {"x": p[0], "y": p[1], "theta": p[2], "v": v, "omega": w} for name, p, v, w in rows}
    message = {"t": world.t, "robots": robots}
    moving = {d.id: {"x": d.x, "y": d.y, "vx": d.vx, "vy": d.vy} for d in world.discs.values() if d.moving}
    if moving:
        message["obstacles"] = moving
    return json.dumps(message).encode()


def _perception_dict(world: World, i: int) -> dict:
    s = world.sensing
    ids, rows = world.disc_arrays()
    names, pose, radius, speed = world.names, world.pose, world.radius, world.v
    a, b = s.robot_offsets[i], s.robot_offsets[i + 1]
    robots = [{"name": names[j], "x": float(pose[j, 0]), "y": float(pose[j, 1]), "radius": float(radius[j]),
               "distance": float(d), "v": float(speed[j])}
              for j, d in zip(s.robot_other[a:b].tolist(), s.robot_distance[a:b].tolist())]
    obstacles = []
    a, b = s.disc_offsets[i], s.disc_offsets[i + 1]
    for k, d in zip(s.disc_index[a:b].tolist(), s.disc_distance[a:b].tolist()):
        disc = world.discs[ids[k]]
        obstacles.append({"id": disc.id, "x": float(rows[k, 0]), "y": float(rows[k, 1]), "radius": disc.radius,
                          "vx": disc.vx, "vy": disc.vy, "known": disc.known, "distance": float(d)})
    a, b = s.wall_offsets[i], s.wall_offsets[i + 1]
    walls = [{"id": world.walls[k].id, "x": float(p[0]), "y": float(p[1]), "distance": float(d)}
             for k, d, p in zip(s.wall_index[a:b].tolist(), s.wall_distance[a:b].tolist(),
                                s.wall_point[a:b].tolist())]
    x, y, theta = pose[i].tolist()
    return {"t": world.t, "step": world.steps, "robot": names[i], "x": x, "y": y, "theta": theta,
            "range": world.sensor_range, "robots": robots, "obstacles": obstacles, "walls": walls}


def hand_perceptions(world: World) -> list[bytes]:
    return [json.dumps(_perception_dict(world, i)).encode() for i in range(len(world.names))]


def hand_command(v: float, omega: float, step: int | None) -> bytes:
    return json.dumps({"v": v, "omega": omega, "step": step}).encode()


def hand_path(points: np.ndarray) -> bytes:
    return json.dumps({"points": [[round(x, 4), round(y, 4)] for x, y in points]}).encode()


def hand_conflicts(zones: list[tuple[list[str], float, float]], radius: float) -> bytes:
    return json.dumps({"conflicts": [{"robots": r, "x": x, "y": y, "radius": radius} for r, x, y in zones]}).encode()


# -- from the models --------------------------------------------------------------------------------------


def model_perceptions(world: World) -> list[bytes]:
    return [process.perception_json(world, i) for i in range(len(world.names))]


def model_perceptions_built(world: World) -> list[bytes]:
    """Every nested model built with validation, then dumped."""
    out = []
    for i in range(len(world.names)):
        d = _perception_dict(world, i)
        out.append(Perception(**{**d, "robots": [SeenRobot(**r) for r in d["robots"]],
                                 "obstacles": [SeenObstacle(**o) for o in d["obstacles"]],
                                 "walls": [SeenWall(**w) for w in d["walls"]]}).model_dump_json().encode())
    return out


def model_command(v: float, omega: float, step: int | None) -> bytes:
    return Command(v=v, omega=omega, step=step).model_dump_json().encode()


def model_path(points: np.ndarray) -> bytes:
    return PlannedPath(points=[(round(x, 4), round(y, 4)) for x, y in points.tolist()]).model_dump_json().encode()


def model_conflicts(zones: list[tuple[list[str], float, float]], radius: float) -> bytes:
    return Conflicts(conflicts=[Conflict(robots=r, x=x, y=y, radius=radius) for r, x, y in zones]) \
        .model_dump_json().encode()


# -- timing -----------------------------------------------------------------------------------------------


def _timed(fns: dict[str, Callable[[], object]], seconds: float, rounds: int = 7) -> dict[str, float]:
    """Seconds per call of each function: batches of about ``seconds / rounds`` each, the functions taking
    turns round after round (a shared machine's load then weighs on all alike), the best batch of each."""
    batch = {}
    for name, fn in fns.items():
        fn()  # warm-up
        n, start = 0, time.perf_counter()
        while time.perf_counter() - start < 0.02:
            fn()
            n += 1
        batch[name] = max(1, int(n * seconds / rounds / 0.02))
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(rounds):
        for name, fn in fns.items():
            start = time.perf_counter()
            for _ in range(batch[name]):
                fn()
            best[name] = min(best[name], (time.perf_counter() - start) / batch[name])
    return best


def _bench_world():
    """``bench/world.py`` (its scene), loaded by path: on ``sys.path`` it would shadow the ``world`` package."""
    spec = importlib.util.spec_from_file_location("bench_world", Path(__file__).with_name("world.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _same(a: bytes | list[bytes], b: bytes | list[bytes], what: str) -> None:
    la = [a] if isinstance(a, bytes) else a
    lb = [b] if isinstance(b, bytes) else b
    if [json.loads(x) for x in la] != [json.loads(x) for x in lb]:
        raise AssertionError(f"{what}: the JSON differs from the hand-built one")


def cases(seconds: float) -> list[dict[str, object]]:
    scene = _bench_world().scene

    results = []
    for n in (10, 100, 1000):
        world, v, omega = scene(n)
        world.step(0.05, v, omega)
        world.sensing = world.sense()
        for what, hand, variants in (
                (f"poses, {n} robots", lambda w=world: hand_poses(w), {"model": lambda w=world: process.poses_json(w)}),
                (f"perception x {n} robots", lambda w=world: hand_perceptions(w),
                 {"model": lambda w=world: model_perceptions(w), "built": lambda w=world: model_perceptions_built(w)})):
            for f in variants.values():
                _same(hand(), f(), what)
            times = _timed({"hand": hand, **variants}, seconds)
            base = times["hand"]
            row: dict[str, object] = {"message": what, "hand_us": round(base * 1e6, 1)}
            for name in variants:
                row[f"{name}_us"], row[f"{name}_ratio"] = round(times[name] * 1e6, 1), round(times[name] / base, 2)
            results.append(row)
    rng = np.random.default_rng(0)
    points = rng.uniform(0, 40, (200, 2))
    zones = [(sorted([f"robot-{k}", f"robot-{k + 1}"]), *rng.uniform(0, 40, 2).tolist()) for k in range(50)]
    for what, hand, model in (
            ("command", lambda: hand_command(0.512, -0.25, 1234), lambda: model_command(0.512, -0.25, 1234)),
            ("path, 200 points", lambda: hand_path(points), lambda: model_path(points)),
            ("conflicts, 50 zones", lambda: hand_conflicts(zones, 0.7), lambda: model_conflicts(zones, 0.7))):
        _same(hand(), model(), what)
        times = _timed({"hand": hand, "model": model}, seconds)
        base, t = times["hand"], times["model"]
        results.append({"message": what, "hand_us": round(base * 1e6, 1), "model_us": round(t * 1e6, 1),
                        "model_ratio": round(t / base, 2)})
    return results


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="shorter timings (noisier)")
    args = parser.parse_args(argv)
    results = cases(0.2 if args.quick else 1.0)
    print("| message | hand-built json.dumps (µs) | model (µs) | model / hand | nested models built (µs) "
          "| built / hand |")
    print("|---|---:|---:|---:|---:|---:|")
    for r in results:
        more = f"{r['built_us']:,} | {r['built_ratio']:.2f}" if "built_us" in r else "– | –"
        print(f"| {r['message']} | {r['hand_us']:,} | {r['model_us']:,} | {r['model_ratio']:.2f} | {more} |")
    print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
