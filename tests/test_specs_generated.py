"""The generated organisations in specs/ are what specs/generate.py writes (nobody edits them by hand)."""

from __future__ import annotations

import runpy
from pathlib import Path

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
