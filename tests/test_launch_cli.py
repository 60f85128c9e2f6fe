"""launch.py's institution commands, as a user runs them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.test_cli_errors import INVALID_SPEC

pytestmark = pytest.mark.process  # every test here starts processes

ROOT = Path(__file__).resolve().parent.parent  # the repository


MOISE = ROOT / "specs" / "examples" / "moise"


def launch(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "launch.py", *argv], cwd=ROOT, capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("spec", [*sorted(MOISE.glob("*.xml")), *sorted((ROOT / "specs").glob("*.xml"))],
                         ids=lambda p: p.name)
def test_validate_accepts_the_moise_examples_and_our_specs(spec):
    done = launch("validate", str(spec))
    assert done.returncode == 0, done.stderr
    assert "valid organisation" in done.stdout


def test_validate_reports_every_problem_with_its_place(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text(INVALID_SPEC)
    done = launch("validate", str(bad))
    assert done.returncode == 2
    lines = [line for line in done.stderr.splitlines() if line.startswith(str(bad))]
    assert len(lines) >= 2
    assert any(":6:" in line for line in lines)  # the duplicate role
    assert any(":9:" in line for line in lines)  # the undefined role / min > max


def test_roles_prints_the_distribution_as_json_and_explains_infeasibility():
    spec = ROOT / "specs" / "chapter6-planning.xml"
    done = launch("roles", str(spec), "--agents", "sup,r1,r2,r3,spare")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["agents_used"] == 4
    assert {a["role"] for a in result["assignment"]} == {"rSupervisor", "rRobot-1", "rRobot-2", "rRobot-3"}
    assert all({"agent", "role", "group"} <= set(a) for a in result["assignment"])
    short = launch("roles", str(spec), "--agents", "2")
    assert short.returncode == 2 and "at least 4 agents" in short.stderr


@pytest.mark.parametrize("spec, agents", [("jacamo_house-building_house-os.xml", 2),
                                          ("jacamo_writing-paper_wp-os.xml", 1),
                                          ("moise_specifications_mining-robots-OS.xml", 4),
                                          ("moise_tutorial_jojOS.xml", 12)])
def test_roles_instantiates_the_moise_examples(spec, agents):
    done = launch("roles", str(MOISE / spec))
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    # mining: 4 miners, and leader / courier compatible with them; the others: see tests/test_roles_*.py
    assert result["agents_used"] == agents and result["optimal"]
