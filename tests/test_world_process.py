"""The world in its own process, on a real router: poses, perception, obstacles, errors, lock-step, recording."""

from __future__ import annotations

import asyncio
import json
import math
from pathlib import Path

import numpy as np
import pytest
import zenoh

from agents import keys
from agents.presence import Presence
from agents.processes import ProcessGroup
from agents.transport import Bus
from world import keys as wkeys
from world.models import Perception, Poses

pytestmark = pytest.mark.process  # every test here starts processes

SCENE = {
    "sensor_range": 3.0,
    "robots": [{"name": "r1", "x": 0.0, "y": 0.0, "theta": 0.0}, {"name": "r2", "x": 0.0, "y": 10.0}],
    "obstacles": [{"id": "rock", "x": -5.0, "y": 0.0, "radius": 0.5}],
}


class Inbox:
    """Samples of one key expression, awaited with a bound."""

    def __init__(self, bus: Bus, key: str):
        self.queue: asyncio.Queue[tuple[str, bytes]] = asyncio.Queue()
        self.subscriber = bus.subscribe(key, lambda batch: [self.queue.put_nowait(s) for s in batch])

    async def next(self, timeout: float = 5.0) -> dict:
        async with asyncio.timeout(timeout):
            return json.loads((await self.queue.get())[1])

    async def until(self, predicate, timeout: float = 5.0) -> dict:
        async with asyncio.timeout(timeout):
            while True:
                message = json.loads((await self.queue.get())[1])
                if predicate(message):
                    return message

    def drain(self) -> None:
        while not self.queue.empty():
            self.queue.get_nowait()


def start_world(processes: ProcessGroup, router: str, run_id: str, tmp_path: Path, *extra: str,
                scene_data: dict = SCENE) -> Path:
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(scene_data))
    rrd = tmp_path / "world.rrd"
    processes.spawn("world", ["python", "-m", "world", "--run-id", run_id, "--connect", router,
                              "--scenario", str(scene), "--rerun-rrd", str(rrd), *extra])
    return rrd


async def test_poses_shape_and_an_obstacle_from_plain_zenoh_reaches_perception(
        processes, router, router_bus, run_id, tmp_path):
    poses = Inbox(router_bus, wkeys.poses(run_id))
    seen = Inbox(router_bus, wkeys.perception(run_id, "r1"))
    start_world(processes, router, run_id, tmp_path, "--realtime", "4", "--rate", "20")
    await Presence(router_bus, run_id).wait_for("world", timeout=15)

    message = await poses.next()
    assert set(message) == {"t", "robots"}
    assert set(message["robots"]) == {"r1", "r2"}
    for pose in message["robots"].values():
        assert set(pose) == {"x", "y", "theta", "v", "omega"}
    Poses.model_validate(message)

    # A plain Zenoh client (only zenoh + json) drops a rock 2 m in front of r1.
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([router]))
    config.insert_json5("scouting/multicast/enabled", "false")
    with zenoh.open(config) as session:
        session.put(f"robotopia/{run_id}/world/obstacles/add",
                    json.dumps({"id": "surprise", "x": 2.0, "y": 0.0, "radius": 0.3, "vx": 0, "vy": 0}))
        reading = await seen.until(lambda m: any(o["id"] == "surprise" for o in m["obstacles"]))
    Perception.model_validate(reading)
    surprise = next(o for o in reading["obstacles"] if o["id"] == "surprise")
    assert surprise["known"] is False
    assert math.isclose(surprise["distance"], 2.0 - 0.3, abs_tol=1e-9)
    assert all(o["id"] != "rock" for o in reading["obstacles"])  # 4.5 m away: out of a 3 m range

    router_bus.put(wkeys.obstacles_remove(run_id), json.dumps({"id": "surprise"}).encode())
    await seen.until(lambda m: all(o["id"] != "surprise" for o in m["obstacles"]))


async def test_malformed_obstacles_are_reported_and_the_world_goes_on(processes, router, router_bus, run_id, tmp_path):
    errors = Inbox(router_bus, keys.errors(run_id))
    poses = Inbox(router_bus, wkeys.poses(run_id))
    start_world(processes, router, run_id, tmp_path, "--realtime", "4", "--rate", "20")
    await Presence(router_bus, run_id).wait_for("world", timeout=15)
    add = wkeys.obstacles_add(run_id)
    bad = {
        "colour": (b'{"id": "a", "x": 1, "y": 1, "radius": 1, "colour": "red"}', "colour"),
        "nan": (b'{"id": "b", "x": NaN, "y": 1, "radius": 1}', "x"),
        "negative": (b'{"id": "c", "x": 1, "y": 1, "radius": -1}', "radius"),
        "not json": (b"rock at 1, 1", "(payload)"),
    }
    for payload, field in bad.values():
        router_bus.put(add, payload)
        report = await errors.next()
        assert report["agent"] == "world" and report["key"] == add and report["kind"] == "invalid-message"
        assert any(f["field"] == field for f in report["fields"]), report
        assert report["payload_excerpt"] == payload.decode()
    # A command for a robot the world does not know is reported too; once it joins, it is in the poses.
    router_bus.put(wkeys.command(run_id, "r9"), b'{"v": 1, "omega": 0}')
    report = await errors.next()
    assert report["key"] == wkeys.command(run_id, "r9") and "r9" in report["reason"]
    router_bus.put(wkeys.join(run_id), json.dumps({"name": "r9", "x": 5.0, "y": 5.0}).encode())
    joined = await poses.until(lambda m: "r9" in m["robots"])
    assert joined["robots"]["r9"]["x"] == 5.0
    poses.drain()
    first = await poses.next()
    later = await poses.until(lambda m: m["t"] > first["t"])
    assert later["t"] > first["t"]


async def test_lockstep_one_step_per_round_and_a_departed_robot_is_not_waited_for(
        processes, router, router_bus, run_id, tmp_path):
    poses = Inbox(router_bus, wkeys.poses(run_id))
    rrd = start_world(processes, router, run_id, tmp_path, "--lockstep", "--dt", "0.1", "--deadline", "60")
    await Presence(router_bus, run_id).wait_for("world", timeout=15)
    first = await poses.next()
    assert first["t"] == 0.0
    # This process plays both robots, each with its own presence token.
    r1 = router_bus.token(keys.presence(run_id, "r1"))
    r2 = router_bus.token(keys.presence(run_id, "r2"))
    await Presence(router_bus, run_id).wait_for("r1", "r2", timeout=5)

    def command(robot: str, step: int, v: float = 1.0) -> None:
        router_bus.put(wkeys.command(run_id, robot), json.dumps({"v": v, "omega": 0.0, "step": step}).encode())

    for k in range(3):
        command("r1", k)
        command("r2", k)
        message = await poses.next()
        assert math.isclose(message["t"], 0.1 * (k + 1))
        assert math.isclose(message["robots"]["r1"]["x"], 0.1 * (k + 1))
    # Only r1 speaks: no step (the deadline is a minute away).
    command("r1", 3)
    try:
        extra = await poses.next(timeout=0.5)
    except TimeoutError:
        extra = None
    assert extra is None, f"the world stepped without r2: {extra}"
    r2.undeclare()  # r2 leaves: the round is complete with r1 alone
    message = await poses.next()
    assert math.isclose(message["t"], 0.4)
    assert math.isclose(message["robots"]["r2"]["x"], 0.3)  # r2 stopped where it was when it left
    assert message["robots"]["r2"]["v"] == 0.0
    r1.undeclare()

    # The recording, read back after the world stops.
    processes.stop()
    from rerun.chunk import RrdReader

    entities: dict[str, list] = {}
    for chunk in RrdReader(rrd).stream():
        entities.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    for entity in ("/world/robots", "/world/robots/headings", "/world/robots/safety", "/world/obstacles/known"):
        assert entity in entities, sorted(entities)
    rows = [(t, p) for batch in entities["/world/robots"]
            for t, p in zip(batch.column("sim").to_pylist(), batch.column("Points2D:positions").to_pylist())]
    rows.sort(key=lambda row: row[0])
    assert len(rows) == 5  # step 0 and four steps
    assert np.allclose(rows[-1][1], [[0.4, 0.0], [0.3, 10.0]])
    assert rows[-1][0].total_seconds() == 0.4


async def test_the_world_puts_unexpected_obstacles_down_on_its_own_clock(processes, router, router_bus, run_id,
                                                                          tmp_path):
    """A timed obstacle at its time, a triggered one at the very step its robot comes within (not some
    steps later, whatever the load), one due on a robot not at all while the robot is there; each
    announced on world/unexpected and world/obstacles/add, and in the perception of that same step."""
    scene = SCENE | {"unexpected": [
        {"id": "timed", "x": -1.0, "y": 2.0, "radius": 0.3, "appear_at": 0.2},
        {"id": "crate", "x": 2.0, "y": 0.0, "radius": 0.3, "trigger": {"robot": "r1", "within": 1.0}},
        {"id": "on-r2", "x": 0.0, "y": 10.0, "radius": 0.3, "appear_at": 0.0},
    ]}
    appeared = Inbox(router_bus, wkeys.unexpected(run_id))
    added = Inbox(router_bus, wkeys.obstacles_add(run_id))
    seen = Inbox(router_bus, wkeys.perception(run_id, "r1"))
    start_world(processes, router, run_id, tmp_path, "--lockstep", "--dt", "0.1", "--deadline", "60",
                scene_data=scene)
    await Presence(router_bus, run_id).wait_for("world", timeout=15)
    await seen.next()  # step 0
    tokens = [router_bus.token(keys.presence(run_id, r)) for r in ("r1", "r2")]
    await Presence(router_bus, run_id).wait_for("r1", "r2", timeout=5)
    first_seen: dict[str, float] = {}
    for k in range(12):
        for robot, v in (("r1", 1.0), ("r2", 0.0)):
            router_bus.put(wkeys.command(run_id, robot), json.dumps({"v": v, "omega": 0.0, "step": k}).encode())
        p = Perception.model_validate(await seen.next())
        for o in p.obstacles:
            first_seen.setdefault(o.id, round(p.t, 6))
    for token in tokens:
        token.undeclare()
    events = [await appeared.next(), await appeared.next()]
    assert events == [{"id": "timed", "t": 0.2, "cause": "appear_at", "x": -1.0, "y": 2.0, "radius": 0.3},
                      {"id": "crate", "t": 1.0, "cause": "trigger", "x": 2.0, "y": 0.0, "radius": 0.3}]
    # r1 at x = 1.0 after step 10 (t = 1.0): within 1 m of the crate, seen in that step's perception
    assert first_seen.get("crate") == 1.0 and first_seen.get("timed") == 0.2, first_seen
    assert {(await added.next())["id"] for _ in range(2)} == {"timed", "crate"}
    assert "on-r2" not in first_seen  # r2 stands where it is due: it waits
    try:
        extra = await appeared.next(timeout=0.5)
    except TimeoutError:
        extra = None
    assert extra is None, extra
