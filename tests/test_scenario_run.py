"""The distributed (reactive) scenario end to end: router, world (lock-step), Supervisor and its three
managers, three robot agents, every one its own process; the report is checked."""

from __future__ import annotations

import json

import pytest

from robot import ReactiveDriver
from scenarios.run import run_scenario
from world.models import Perception

pytestmark = pytest.mark.process  # every test here starts processes


def test_distributed_scenario_every_robot_arrives_without_collision(tmp_path):
    out = tmp_path / "run"
    progress: list[str] = []
    report = run_scenario("distributed", out_dir=out, run_id="test-distributed", timeout_s=50,
                          on_progress=progress.append)
    assert progress, "no live progress was reported"
    assert all(all(f"robot-{i} " in line for i in (1, 2, 3)) for line in progress)
    assert any(" m" in line and "waiting" not in line for line in progress)  # modes and distances, once driving

    assert json.loads((out / "report.json").read_text()) == report
    assert report["completed"], report["reason"]
    assert report["scenario"] == "distributed" and report["run_id"] == "test-distributed"
    assert 0 < report["sim_time_s"] <= 120 and report["wall_time_s"] > 0
    assert set(report["robots"]) == {"robot-1", "robot-2", "robot-3"}
    for name, robot in report["robots"].items():
        assert robot["reached_goal"], name
        assert robot["collisions"] == 0, name
        assert robot["min_separation_m"] > 0, name
        assert robot["min_clearance_m"] > 0, name
        assert robot["time_to_goal_s"] > robot["moving_from_s"] >= 0, name
        assert robot["path_length_m"] >= 16.0 - 0.3, name  # at least the straight line, start to goal
    # Run-wide metrics, the entry point, the processes.
    assert report["collisions"] == 0 and report["min_separation_m"] == min(
        r["min_separation_m"] for r in report["robots"].values())
    assert report["endpoint"].startswith("tcp/127.0.0.1:") and report["unexpected"] == []
    pids = json.loads((out / "processes.json").read_text())
    assert {"router", "world", "supervisor", "robot-1", "robot-2", "robot-3"} <= set(pids)
    for name, robot in report["robots"].items():
        modes = [s["mode"] for s in robot["mode_switches"]]
        assert "attraction" in modes and modes[-1] == "arrived", (name, modes)
        assert all(s["t"] >= 0 and s["x"] is not None for s in robot["mode_switches"]), name
        assert robot["replans"] == 0 and robot["granted_speeds"] == [], name  # reactive: no supervised paths
        assert "formation_error_m" not in robot, name
    assert "formation_error_m" not in report
    # The organisation: ACL traffic, the transition log, the role distribution, the obligations.
    acl = report["acl_messages"]
    assert all(acl.get(p, 0) > 0 for p in ("request", "inform", "agree")), acl
    assert report["institution"]["finished"] and report["institution"]["phase"] == "finished"
    logged = [t["transition"] for t in report["transitions"] if t["transition"]]
    assert {"arrived1", "arrived2", "arrived3"} <= set(logged), logged
    assert logged.index("allArrived") > max(logged.index(f"arrived{i}") for i in (1, 2, 3))
    assert all(set(t) == {"time", "sim_time", "scene", "from", "to", "transition"} for t in report["transitions"])
    arrivals = [t for t in report["transitions"] if (t["transition"] or "").startswith("arrived")]
    # asked at the robot's simulated time: within the run, when it was at its goal
    assert all(0 < t["sim_time"] <= report["sim_time_s"] for t in arrivals), arrivals
    assert {(d["agent"], d["role"]) for d in report["distribution"]} == {
        ("supervisor", "rSupervisor"), ("robot-1", "rRobot-1"), ("robot-2", "rRobot-2"), ("robot-3", "rRobot-3")}
    assert report["obligations"] and {o["agent"] for o in report["obligations"]} >= {"robot-1", "robot-2", "robot-3"}
    assert report["violations"] == [] and report["departures"] == []
    assert (out / "run.rrd").stat().st_size > 0
    assert (out / "world.json").exists() and (out / "organisation.xml").exists()
    assert report["picture"] == str(out / "trajectories.png")
    assert (out / "trajectories.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _seen(x: float, y: float, theta: float = 0.0, **things: list) -> Perception:
    return Perception.model_validate({"t": 0.0, "step": 0, "robot": "r", "x": x, "y": y, "theta": theta,
                                      "range": 2.0, "robots": [], "obstacles": [], "walls": [], **things})


def test_driver_does_not_move_in_mode_stop():
    driver = ReactiveDriver((5.0, 0.0))
    assert driver.command(_seen(0, 0), "stop") == (0.0, 0.0) and driver.controller == "stop"


def test_driver_goes_to_the_goal_and_stops_there_for_good():
    driver = ReactiveDriver((5.0, 0.0), goal_tolerance=0.3)
    v, omega = driver.command(_seen(0, 0))
    assert v > 0 and abs(omega) < 1e-9 and driver.controller == "attraction"
    assert driver.command(_seen(4.8, 0)) == (0.0, 0.0) and driver.arrived
    assert driver.command(_seen(3.0, 0)) == (0.0, 0.0)  # latched: pushed away, it stays stopped


def test_two_robots_meeting_head_on_turn_the_same_way_round_each_other():
    # r at (0, 0) heading east to (6, 0); another robot straight ahead, 0.8 m away, heading west.
    east = ReactiveDriver((6.0, 0.0))
    other = {"name": "o", "x": 0.8, "y": 0.0, "radius": 0.2, "distance": 0.6}
    _, omega_east = east.command(_seen(0, 0, 0.0, robots=[other]))
    west = ReactiveDriver((-5.2, 0.0))
    mirror = {"name": "r", "x": 0.0, "y": 0.0, "radius": 0.2, "distance": 0.6}
    _, omega_west = west.command(_seen(0.8, 0, 3.141592653589793, robots=[mirror]))
    assert east.controller == west.controller == "avoidance"
    # Both turn left (counter-clockwise, omega > 0), which takes them to opposite sides: they pass.
    assert omega_east > 0 and omega_west > 0
