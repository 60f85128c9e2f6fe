"""Joint coordination end to end (lock-step, every participant its own process) on generated scenarios
nobody tuned: an antipodal circle (every goal is another robot's start), two groups swapping sides
through one door, and a crossing run twice to the same report. Larger and harder ones are ``slow``."""

from __future__ import annotations

import json
from typing import Any

import pytest

from control.conflicts import SAFETY_RADIUS
from scenarios.generate import generate, write
from scenarios.run import run_scenario

pytestmark = pytest.mark.process

#: Report fields that depend on the wall clock or on where and when the run was made, not on what happened.
WALL = ("wall", "time_s", "run_id", "recording", "picture", "processes", "rerun", "endpoint", "acl_messages",
        "out", "pose_messages", "ready")


def _run(tmp_path, run_id: str, kind: str, robots: int, seed: int = 0, **options: Any) -> dict:
    scenario, organisation = generate(kind, robots, seed, **options)
    path = write(scenario, organisation, tmp_path / "in")
    return run_scenario(path, out_dir=tmp_path / "out", run_id=f"{run_id}-{scenario.name}",
                        timeout_s=scenario.timeouts.wall)


def _run_twice(processes, tmp_path, run_id: str, kind: str, robots: int, seed: int = 0,
               **options: Any) -> tuple[dict, dict]:
    """The same generated scenario run twice at once, as two ``robotopia run`` processes: each loads the
    machine for the other, and a lock-step run must not care. Both are killed (their groups) however the
    test ends (the ``processes`` fixture)."""
    scenario, organisation = generate(kind, robots, seed, **options)
    path = write(scenario, organisation, tmp_path / "in")
    timeout = scenario.timeouts.wall
    runs = {tag: (tmp_path / f"out-{tag}", processes.spawn(f"run-{tag}", [
        "python", "-m", "robotopia.cli", "run", str(path), "--out", str(tmp_path / f"out-{tag}"),
        "--run-id", f"{run_id}-{scenario.name}-{tag}", "--timeout", str(timeout)])) for tag in ("a", "b")}
    for _, process in runs.values():
        process.wait(timeout=timeout + 30)  # the run's own wall timeout, then its report
    first, second = (json.loads((out / "report.json").read_text()) for out, _ in runs.values())
    return first, second


def _check(report: dict) -> None:
    """Everyone arrived, nobody touched anyone (people included), supervised centres kept the safety radius."""
    assert report["completed"], report["reason"]
    assert report["collisions"] == 0, report["contacts"]
    assert all(r["reached_goal"] and r["collisions"] == 0 for r in report["robots"].values())
    radius = 0.2
    if report["min_separation_supervised_m"] is not None:
        assert report["min_separation_supervised_m"] + 2 * radius >= SAFETY_RADIUS - 1e-9
    coordination = report["coordination"]
    assert coordination["kind"] == "mapf" and coordination["solves"][0]["solved"]
    assert coordination["deadlock"] == []
    arrivals = [t["transition"] for t in report["transitions"] if (t["transition"] or "").startswith("arrived")]
    assert len(arrivals) == len(report["robots"])  # the organisation's own arrival transitions, one each


def test_antipodal_circle_of_8_completes(tmp_path, run_id):
    report = _run(tmp_path, run_id, "circle", 8)
    _check(report)
    # One plan for all eight, solved when every member had asked.
    assert report["coordination"]["solves"][0]["robots"] == 8


def test_two_groups_of_3_swap_through_a_door(tmp_path, run_id):
    report = _run(tmp_path, run_id, "swap", 6)
    _check(report)


def _without_wall_clock(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _without_wall_clock(v) for k, v in value.items()
                if not any(w in k for w in WALL) and k not in ("time", "spec", "releases")}
    if isinstance(value, list):
        return [_without_wall_clock(v) for v in value]
    return value


def test_lockstep_crossing_gives_the_same_report_twice(processes, tmp_path, run_id):
    """With an unexpected obstacle on robot-1's way: it goes round it reactively (aON), comes back (oAN), tells
    the Supervisor what it met and rejoins a plan re-solved round it; twice alike, the two runs at once."""
    first, second = _run_twice(processes, tmp_path, run_id, "crossing", 6, seed=1, unexpected=1)
    _check(first)
    _check_avoidance_ends(first)
    a, b = _without_wall_clock(first), _without_wall_clock(second)
    assert a["robots"] == b["robots"]  # trajectories: lengths, times to goal, mode switches where and when
    assert a["transitions"] == b["transitions"]
    assert a == b


def test_lockstep_with_people_gives_the_same_report_twice(processes, tmp_path, run_id):
    """People who do not give way: the Supervisor learns their walks from the world's poses and times the
    robots' paths round them (``timed_paths: auto``), from what it observed by the simulated time of each ask,
    never from when it heard it."""
    first, second = _run_twice(processes, tmp_path, run_id, "crossing", 4, seed=1, people=2, give_way=False)
    _check(first)
    assert any(s["planner"] == "timed" for s in first["coordination"]["solves"]), first["coordination"]["solves"]
    assert _without_wall_clock(first) == _without_wall_clock(second)


def test_lockstep_under_fifo_gives_the_same_report_twice(processes, tmp_path, run_id):
    """The thesis' scheme is first come, first served: in lock-step, "first" is by step and then by name,
    never by arrival, and the clock waits for the organisation however long it takes (two runs at once)."""
    first, second = _run_twice(processes, tmp_path, run_id, "crossing", 4, seed=1, coordination="fifo")
    assert first["completed"], first["reason"]
    assert first["collisions"] == 0, first["contacts"]
    a, b = _without_wall_clock(first), _without_wall_clock(second)
    assert a["institution"]["authorisations"] == b["institution"]["authorisations"]
    assert a == b


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["circle", "rotation", "swap", "crossing", "warehouse"])
def test_16_robots_of_every_kind_complete(tmp_path, run_id, kind):
    _check(_run(tmp_path, run_id, kind, 16))


@pytest.mark.slow
def test_people_who_do_not_give_way_are_never_touched(tmp_path, run_id):
    _check(_run(tmp_path, run_id, "crossing", 8, seed=2, people=3, give_way=False))


def test_robots_swap_through_a_door_people_walk_through(tmp_path, run_id):
    """Two people who do not give way pace across the door's approaches. The robots' paths are timed round
    their walks, and each robot tracks its own (it failed with 2 contacts before robots were held out of
    walks, and took 2-3x as long before its paths were timed)."""
    report = _run(tmp_path, run_id, "swap", 6, seed=4, people=2, give_way=False)
    _check(report)
    assert any(s["planner"] == "timed" for s in report["coordination"]["solves"])


@pytest.mark.slow
def test_unexpected_obstacles_are_solved_round(tmp_path, run_id):
    report = _run(tmp_path, run_id, "crossing", 8, seed=3, unexpected=2)
    _check(report)
    assert len(report["coordination"]["solves"]) >= 2  # re-solved once a robot met one
    _check_avoidance_ends(report)


def _check_avoidance_ends(report: dict) -> None:
    """Every robot that went round something reactively (aON) came back (oAN) once it was behind it, and
    rejoined the plan, well before its goal: reactive avoidance is not a way to the goal past the plan."""
    log = [t for t in report["transitions"] if t["transition"]]
    avoided = [t for t in log if t["transition"].startswith("aON")]
    assert avoided, "nobody met an unexpected obstacle: the run proves nothing"
    for a in avoided:
        robot = "robot-" + a["transition"][3:]
        back = [t["sim_time"] for t in log
                if t["transition"] == "oAN" + a["transition"][3:] and t["sim_time"] > a["sim_time"]]
        assert back, f"{robot} never left reactive avoidance"
        arrived = report["robots"][robot]["time_to_goal_s"]
        assert back[0] < arrived - 1.0, (robot, back[0], arrived)
        # Re-solved once it came back: the why is its rejoining, or the obstacle it told (whichever came first).
        assert any(s["t"] >= back[0] - 0.5 and s["why"] for s in report["coordination"]["solves"]), \
            (robot, report["coordination"]["solves"])


@pytest.mark.slow
def test_the_centralised_organisation_replans_jointly(tmp_path, run_id):
    report = _run(tmp_path, run_id, "crossing", 8, seed=3, unexpected=2, mode="centralised")
    _check(report)
    log = [t["transition"] for t in report["transitions"] if t["transition"]]
    assert any(t.startswith("obstacle") for t in log) and any(t.startswith("replanned") for t in log), log
    assert len(report["coordination"]["solves"]) >= 2


@pytest.mark.slow
def test_under_fifo_people_who_do_not_give_way_are_never_touched_and_a_wait_is_named(tmp_path, run_id):
    """The thesis' scheme with people who walk on: robots that drive (tracking, reactive avoidance) step
    aside as standing ones do (3 contacts before). Robot-6's goal is 1.23 m from robot-1's: FIFO keeps
    2 r_s = 1.4 m between centres, so it is never granted, and the report names whom it waits for."""
    report = _run(tmp_path, run_id, "crossing", 6, seed=1, coordination="fifo", people=2, give_way=False)
    assert report["collisions"] == 0, report["contacts"]
    waits = {w["robot"]: w["waiting_for"] for w in report["coordination"]["waiting"]}
    for robot in (n for n, r in report["robots"].items() if not r["reached_goal"]):
        assert waits.get(robot), (robot, report["reason"])
        assert f"{robot} for " in report["reason"]
