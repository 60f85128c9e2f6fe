"""An obstacle injected during a run by a plain Zenoh program (nothing of Robotopia imported for it: a
``zenoh`` client session on the run's entry point and one put), in front of a moving robot: the
robot switches to avoidance there, still reaches its goal, and nothing collides."""

from __future__ import annotations

import json
import math
import queue

import pytest
import zenoh

from agents.processes import free_port
from tests.test_run_support import RunInThread, left_alive

pytestmark = pytest.mark.process  # every test here starts processes

ROBOT, START, GOAL = "robot-1", (2.0, 2.0), (18.0, 18.0)  # the distributed scenario's robot-1
# How far ahead of the robot, on its way to the goal. Lock-step runs at 2-3x real time and the put crosses
# a loaded machine: 4.5 m leaves the robot about 4 s of simulated time before it would pass the box.
AHEAD, RADIUS = 4.5, 0.3


def plain_zenoh_session(endpoint: str) -> zenoh.Session:
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    return zenoh.open(config)


def test_an_obstacle_put_by_a_plain_zenoh_program_in_front_of_a_moving_robot_is_avoided(tmp_path, run_id):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    out = tmp_path / "run"
    with RunInThread("distributed", out_dir=out, run_id=run_id, listen=endpoint, timeout_s=90) as run:
        run.wait_listening(30)
        session = plain_zenoh_session(endpoint)
        try:
            poses: queue.Queue[bytes] = queue.Queue()
            subscriber = session.declare_subscriber(f"robotopia/{run_id}/world/poses",
                                                    lambda sample: poses.put(sample.payload.to_bytes()))
            while True:  # until the robot is on its way (each get is bounded)
                pose = json.loads(poses.get(timeout=60))["robots"].get(ROBOT)
                if pose and math.hypot(pose["x"] - START[0], pose["y"] - START[1]) > 0.3:
                    break
            # The freshest pose: the runner shares this process, and under load this queue lags behind the
            # world; a box put ahead of a stale pose would land behind the robot.
            while not poses.empty():
                pose = json.loads(poses.get_nowait())["robots"].get(ROBOT) or pose
            subscriber.undeclare()
            x, y = pose["x"], pose["y"]
            d = math.hypot(GOAL[0] - x, GOAL[1] - y)
            box = {"id": "box-injected", "x": x + AHEAD * (GOAL[0] - x) / d, "y": y + AHEAD * (GOAL[1] - y) / d,
                   "radius": RADIUS}
            session.put(f"robotopia/{run_id}/world/obstacles/add", json.dumps(box))
        finally:
            session.close()
        report = run.result(90)

    assert report["completed"], report["reason"]
    assert [(o["id"], o["x"], o["y"]) for o in report["injected"]] == [("box-injected", box["x"], box["y"])]
    injected_at = report["injected"][0]["t"]
    robot = report["robots"][ROBOT]
    after = [s for s in robot["mode_switches"] if s["t"] >= injected_at]
    first_avoidance = next(s for s in after if s["mode"] == "avoidance")
    # It is the injected box the robot avoids there (the next obstacle on its way, the central rock, is 5 m on).
    assert math.hypot(first_avoidance["x"] - box["x"], first_avoidance["y"] - box["y"]) < 2.0, (first_avoidance, box)
    assert robot["reached_goal"] and robot["collisions"] == 0
    assert robot["min_clearance_m"] > 0  # the injected box counts once it is there
    assert report["collisions"] == 0
    assert left_alive(out) == {}
