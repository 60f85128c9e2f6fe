"""Every robot arrives but the organisation does not finish (robot-3's scene cannot reach a final context
by arriving): the run ends, not completed, once the grace has passed, naming the scenes that are not final."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from agents.processes import free_port
from scenarios.run import run_scenario
from tests.test_run_support import left_alive

pytestmark = pytest.mark.process  # every test here starts processes

ROOT = Path(__file__).resolve().parent.parent  # the repository

ROBOT_3_SCENE = '''<r:scene id="sRobot-3">
                    <r:context id="ReactiveMode" initial="true"/>
                    <r:context id="Arrived" final="true"/>
                    <r:transition id="arrived3" from="ReactiveMode" to="Arrived"/>
                </r:scene>'''
# Arriving leads nowhere final: the final context is one transition further, which nobody asks for.
ROBOT_3_SCENE_UNFINISHED = '''<r:scene id="sRobot-3">
                    <r:context id="ReactiveMode" initial="true"/>
                    <r:context id="Arrived"/>
                    <r:context id="Retired" final="true"/>
                    <r:transition id="arrived3" from="ReactiveMode" to="Arrived"/>
                    <r:transition id="retire3" from="Arrived" to="Retired"/>
                </r:scene>'''


def test_robots_arrived_but_the_organisation_not_finished_ends_the_run_naming_the_scenes(tmp_path, run_id):
    spec = (ROOT / "specs" / "nav-distributed.xml").read_text()
    assert ROBOT_3_SCENE in spec
    (tmp_path / "unfinished.xml").write_text(spec.replace(ROBOT_3_SCENE, ROBOT_3_SCENE_UNFINISHED))
    scenario = json.loads((ROOT / "specs" / "scenarios" / "distributed.json").read_text())
    scenario |= {"name": "unfinished", "organisation": "unfinished.xml"}
    (tmp_path / "unfinished.json").write_text(json.dumps(scenario))
    out = tmp_path / "run"

    report = run_scenario(tmp_path / "unfinished.json", out_dir=out, run_id=run_id, timeout_s=90,
                          listen=f"tcp/127.0.0.1:{free_port()}", finish_grace_s=2)

    assert all(r["reached_goal"] for r in report["robots"].values())
    assert report["completed"] is False
    reason = report["reason"]
    assert "every robot arrived but the organisation did not finish within 2 s" in reason, reason
    assert "sRobot-3 (in ReactiveMode)" in reason and "sReactif (in Navigation)" in reason, reason
    assert "sRobot-1" not in reason and "sSupervision" not in reason, reason
    assert report["institution"]["finished"] is False
    logged = {t["transition"] for t in report["transitions"]}
    assert {"arrived1", "arrived2"} <= logged and "allArrived" not in logged
    assert left_alive(out) == {}
