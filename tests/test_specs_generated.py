"""The generated organisations in specs/ are what specs/generate.py writes (nobody edits them by hand)."""

from __future__ import annotations

import runpy
from pathlib import Path

import pytest

from institution.roles import solve
from institution.spec.validate import validate

SPECS = Path(__file__).resolve().parent.parent / "specs"
generate = runpy.run_path(str(SPECS / "generate.py"))


def test_the_warehouse_organisation_is_the_generated_one_and_valid():
    path = SPECS / "nav-warehouse.xml"
    assert path.read_text(encoding="utf-8") == generate["prp"](20, "nav-warehouse"), \
        "regenerate it: python specs/generate.py --robots 20 --id nav-warehouse > specs/nav-warehouse.xml"
    spec, problems = validate(path)
    assert problems == [] and spec is not None
    assert {f"rRobot-{i}" for i in range(1, 21)} <= set(spec.structural.roles)


def test_a_generated_organisation_of_any_size_validates(tmp_path):
    path = tmp_path / "nav-prp-5.xml"
    path.write_text(generate["prp"](5, "nav-prp-5"), encoding="utf-8")
    spec, problems = validate(path)
    assert problems == [] and len(spec.normative.norms) == 1 + 2 * 5


def _shape(value):
    """A spec's dump without what only documents it (source positions, goal descriptions)."""
    if isinstance(value, dict):
        return {k: _shape(v) for k, v in value.items() if k not in ("line", "col", "description", "source")}
    if isinstance(value, list):
        return [_shape(v) for v in value]
    return value


@pytest.mark.parametrize("mode", ["prp", "centralised", "distributed"])
def test_each_mode_for_three_robots_is_the_hand_written_organisation(tmp_path, mode):
    path = tmp_path / f"nav-{mode}.xml"
    path.write_text(generate["organisation"](3, f"nav-{mode}", mode), encoding="utf-8")
    spec, problems = validate(path)
    assert problems == [] and spec is not None
    hand, _ = validate(SPECS / f"nav-{mode}.xml")
    assert _shape(spec.model_dump()) == _shape(hand.model_dump())


@pytest.mark.parametrize("mode", ["prp", "centralised", "distributed"])
@pytest.mark.parametrize("n", [1, 8, 16])
def test_every_robot_of_n_plays_its_own_role(tmp_path, mode, n):
    path = tmp_path / "nav.xml"
    path.write_text(generate["organisation"](n, f"nav-{mode}-{n}", mode), encoding="utf-8")
    spec, problems = validate(path)
    assert problems == []
    robots = [f"robot-{i}" for i in range(1, n + 1)]
    assignment = solve(spec.structural, ["supervisor"] + robots)
    assert sorted((a.agent, a.role) for a in assignment.assignment) == \
        sorted([("supervisor", "rSupervisor")] + [(r, f"rRobot-{r.split('-')[1]}") for r in robots])


def test_an_unknown_mode_is_refused():
    with pytest.raises(ValueError, match="unknown navigation mode"):
        generate["organisation"](3, "x", "teleport")
