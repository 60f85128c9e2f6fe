"""Every scenario of specs/scenarios end to end (lock-step, every participant its own process), checked
on its report: the mission completed, every robot that must arrive did, no collision, the transitions
the mode calls for in order, supervision where it applies, formations kept. (``distributed`` is in
test_scenario_run.py, with the report's fields.)"""

from __future__ import annotations

import pytest

from control.conflicts import SAFETY_RADIUS
from scenarios import load
from scenarios.run import run_scenario

pytestmark = pytest.mark.process  # every test here starts processes

SUPERVISED = {"centralised", "prp"}  # every robot on an authorised path (but while avoiding, in prp)
FORMATIONS = {"formation", "formation-unexpected", "heterogeneous"}


def _in_order(expected: list[str], log: list[str]) -> bool:
    """``expected`` is a subsequence of ``log``."""
    it = iter(log)
    return all(any(t == e for t in it) for e in expected)


@pytest.mark.parametrize("name", ["centralised", "prp", "formation", "formation-unexpected", "heterogeneous"])
def test_scenario_runs_end_to_end(name, tmp_path, run_id):
    entry = load(name)
    s = entry.scenario
    report = run_scenario(name, out_dir=tmp_path / name, run_id=f"{run_id}-{name}",
                          timeout_s=min(s.timeouts.wall or 150, 400))
    assert report["completed"], report["reason"]
    assert report["institution"]["finished"] and report["institution"]["violations"] == []

    robots = report["robots"]
    must = s.expected.reach_goal or [r.name for r in s.robots if r.goal is not None]
    assert all(robots[n]["reached_goal"] for n in must), {n: robots[n]["reached_goal"] for n in must}
    assert report["collisions"] <= s.expected.collisions and all(r["collisions"] == 0 for r in robots.values())

    # The transitions the scenario's mode calls for, each robot's in order (the log is the ContextManager's).
    log = [t["transition"] for t in report["transitions"] if t["transition"]]
    for robot, expected in s.expected.transitions.items():
        assert _in_order(expected, log), (robot, expected, log)
    # The organisation ended by its own join (e.g. allArrived), fired by the Supervisor.
    root_joins = {t.id for scene in entry.spec.contextual.scenes for t in scene.transitions}
    assert set(log) & root_joins, log

    authorisations = report["institution"]["authorisations"]
    for robot, expected in s.expected.transitions.items():
        if any(t.startswith(("aON", "obstacle")) for t in expected):
            # after the unexpected obstacle: planned again from where it was, and asked again (t7)
            assert any(a["agent"] == robot and a["replan"] for a in authorisations), robot
            assert robots[robot]["replans"] >= 1 and len(robots[robot]["granted_speeds"]) >= 2
    if name in SUPERVISED:
        # Paths that conflict at full speed: the later robot is slowed (or delayed), FIFO.
        assert any(a["status"] in {"slowed", "delayed"} and a["conflicts"] for a in authorisations), authorisations
        centre_gap = min(r["min_separation_m"] for r in robots.values()) + 2 * max(r.radius for r in s.robots)
        assert centre_gap >= SAFETY_RADIUS
    if report["min_separation_supervised_m"] is not None:  # two robots tracking authorised paths at once
        supervised_gap = report["min_separation_supervised_m"] + 2 * max(r.radius for r in s.robots)
        assert supervised_gap >= SAFETY_RADIUS, report["closest_supervised"]
    if name in FORMATIONS:
        followers = [r.name for r in s.robots if r.group is not None and not r.leader]
        for f in followers:  # near their slots on average; the run ends when the leader arrives (the spec)
            error = robots[f]["formation_error_m"]
            assert error["samples"] > 50 and error["mean"] < 1.0, (f, error)
        assert min(robots[f]["formation_error_m"]["final"] for f in followers) < 0.5
    assert (tmp_path / name / "trajectories.png").stat().st_size > 0
    assert (tmp_path / name / "run.rrd").stat().st_size > 0


@pytest.mark.timeout(450)
def test_warehouse_runs_end_to_end(tmp_path, run_id):
    """20 robots among racks, crossing paths, people walking, pallets dropped: every robot arrives, the
    organisation finishes, no contact at all (robot, rack, pallet or person), the Supervisor slows or
    delays conflicting paths and sends robots round places where others stand, and robots avoid what
    was unexpected (aON) and re-plan (oAN).

    The longest test of the suite: 45-100 s of wall time here (2 vCPU) for 120-180 s simulated."""
    s = load("warehouse").scenario
    report = run_scenario("warehouse", out_dir=tmp_path / "warehouse", run_id=f"{run_id}-warehouse", timeout_s=400)
    assert report["completed"], report["reason"]
    assert report["institution"]["finished"] and report["institution"]["violations"] == []
    assert len(report["robots"]) == len(s.robots) >= 20
    assert all(r["reached_goal"] for r in report["robots"].values())
    assert report["collisions"] == 0, report["contacts"]
    # Where the Supervisor granted the paths (both robots tracking them) the centres stay the safety
    # radius apart, even when one fell behind the schedule the later grants assumed (braked behind
    # another, by a person who waits): the robot on time waits for it (robot.guard).
    radius = max(r.radius for r in s.robots)
    assert report["min_separation_supervised_m"] + 2 * radius >= SAFETY_RADIUS, report["closest_supervised"]
    authorisations = report["institution"]["authorisations"]
    assert sum(a["status"] in {"slowed", "delayed"} for a in authorisations) >= 3
    assert any(a["blocked_by"] for a in authorisations)  # planned round robots standing in the way
    log = [t["transition"] for t in report["transitions"] if t["transition"]]
    assert any(t.startswith("aON") for t in log) and any(t.startswith("oAN") for t in log)
    assert log[-1] == "allArrived"
