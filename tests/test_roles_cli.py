"""The ``roles`` sub-command: JSON on stdout, exit 2 with the explanation on stderr."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from institution.roles.cli import main, parse_agents

MOISE = Path(__file__).resolve().parent.parent / "specs" / "examples" / "moise"
HOUSE_XML = MOISE / "jacamo_house-building_house-os.xml"

pytest.importorskip("institution.spec.loader")


def test_prints_the_distribution(capsys):
    assert main(["roles", str(HOUSE_XML), "--agents", "ann, bob,cy"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["agents_used"] == 2 and out["optimal"] is True and out["idle"] == ["cy"]
    assert {"agent": "ann", "role": "house_owner", "group": "house_group"} in out["assignment"]


def test_too_few_agents_exit_2_with_the_reason(capsys):
    assert main(["roles", str(HOUSE_XML), "--agents", "1", "--compatibility", "group"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "needs at least 2 agents" in captured.err


def test_parse_agents():
    assert parse_agents("3") == 3 and parse_agents("a,b") == ["a", "b"] and parse_agents(None) is None
