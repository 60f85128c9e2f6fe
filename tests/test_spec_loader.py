"""The loader on real Moise files (read in place, never copied) and on Robotopia's own specifications.

The Moise files are the project's evidence that the format is a superset of
Moise's: they must validate with zero problems and load into the expected
shape. The files of ``specs/`` are the thesis' organisations: they must
validate with zero problems too.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import BaseModel

from institution.spec.loader import load_spec, split_goal_id
from institution.spec.model import ContextualSpec, FunctionalSpec, NormativeSpec, StructuralSpec
from institution.spec.validate import all_scenes, validate

PROJECT = Path(__file__).resolve().parents[1]
MOISE = PROJECT / "specs" / "examples" / "moise"
SPECS = PROJECT / "specs"

# file: (roles, groups, schemes, goals, missions, norms)
MOISE_FILES = {
    "moise_tutorial_jojOS.xml": (7, 3, 1, 10, 3, 3),
    "moise_specifications_mining-robots-OS.xml": (3, 1, 1, 10, 2, 2),
    "jacamo_writing-paper_wp-os.xml": (3, 1, 1, 10, 3, 3),
    "jacamo_house-building_house-os.xml": (10, 1, 1, 13, 10, 10),
}
SPEC_FILES = sorted(SPECS.glob("*.xml"))


def counts(path: Path) -> tuple[int, ...]:
    spec = load_spec(path)
    schemes = spec.functional.schemes.values()
    return (len(spec.structural.roles), len(spec.structural.root.walk()), len(spec.functional.schemes),
            sum(len(s.root.walk()) for s in schemes), sum(len(s.missions) for s in schemes),
            len(spec.normative.norms))


@pytest.fixture(scope="module")
def joj():
    return load_spec(MOISE / "moise_tutorial_jojOS.xml")


@pytest.mark.parametrize("name, expected", MOISE_FILES.items(), ids=MOISE_FILES.keys())
def test_moise_files_validate_and_load(name, expected):
    spec, problems = validate(MOISE / name)
    assert problems == [], "\n".join(map(str, problems))
    assert counts(MOISE / name) == expected


def test_jojos_inheritance_groups_and_cardinalities(joj):
    roles = joj.structural.roles
    assert roles["goalkeeper"].extends == ["back"] and roles["back"].extends == ["player"]
    assert roles["player"].extends == [] and not roles["player"].abstract
    team = joj.structural.root
    assert [(s.group.id, s.cardinality.min, s.cardinality.max) for s in team.subgroups] == [
        ("attack", 1, 1), ("defense", 1, 1)]
    attack = team.subgroups[0].group
    assert [(r.role, r.cardinality.min, r.cardinality.max) for r in attack.roles] == [
        ("middle", 5, 5), ("leader", 0, 1), ("attacker", 2, 2)]
    assert [(c.a, c.b, c.bidirectional) for c in attack.compatibilities] == [("middle", "leader", True)]
    assert [(link.source, link.target, link.type, link.scope, link.extends_subgroups) for link in team.links][0] == (
        "leader", "player", "authority", "inter-group", True)


def test_jojos_goal_tree_and_missions(joj):
    root = joj.functional.schemes["sideAttack"].root
    assert (root.id, root.min, root.plan.operator) == ("scoreGoal", 1, "sequence")
    assert [g.id for g in root.plan.goals] == ["g1", "g2", "g3", "g4", "g5", "g6"]
    g2 = root.plan.goals[1]
    assert g2.plan.operator == "parallel" and [g.id for g in g2.plan.goals] == ["g7", "g8", "g9"]
    assert root.plan.goals[0].description == "get the ball"
    assert root.plan.goals[2].args == ["M2Ag"]  # <argument id="M2Ag"/>
    m1 = joj.functional.schemes["sideAttack"].missions["m1"]
    assert (m1.cardinality.min, m1.cardinality.max, m1.goals) == (1, 1, ["g1", "g3", "g7"])
    assert [(n.id, n.type, n.role, n.mission, n.context) for n in joj.normative.norms][0] == (
        "n1", "permission", "back", "m1", None)


def test_mining_robots_goal_with_arguments_is_referenced_by_its_name():
    spec = load_spec(MOISE / "moise_specifications_mining-robots-OS.xml")
    scheme = spec.functional.schemes["meeting_point"]
    assert (scheme.root.id, scheme.root.args) == ("mp", ["X", "Y"])
    assert scheme.missions["mMiner"].goals[0] == "mp"
    assert scheme.root.plan.goals[1].plan.operator == "choice"
    team = spec.structural.root  # cardinalities given in <formation-constraints> reach the role slots
    assert [(r.role, r.cardinality.min, r.cardinality.max) for r in team.roles] == [
        ("miner", 4, 4), ("leader", 1, 1), ("courier", 1, 1)]
    assert spec.structural.link_types == ["authority", "acquaintance", "communication"]


def test_writing_paper_keeps_ttf_and_time_constraints():
    spec = load_spec(MOISE / "jacamo_writing-paper_wp-os.xml")
    root = spec.functional.schemes["writePaperSch"].root
    assert root.ttf == "5 seconds" and root.plan.goals[0].plan.goals[0].ttf == "1 day"
    assert [n.time_constraint for n in spec.normative.norms] == [None, "1 day", "1 day"]


def test_positions_are_recorded(joj):
    lines = (MOISE / "moise_tutorial_jojOS.xml").read_text().splitlines()
    for located, text in [(joj.structural.roles["goalkeeper"], '<role id="goalkeeper">'),
                          (joj.normative.norms[2], '<norm id="n3"'),
                          (joj.functional.schemes["sideAttack"].root.plan.goals[1], '<goal id="g2"')]:
        assert lines[located.line - 1].index(text) + 1 == located.col


@pytest.mark.parametrize("declared, expected", [
    ("mp(X,Y)", ("mp", ["X", "Y"])), ("g1", ("g1", [])), ("f( A )", ("f", ["A"])), ("h()", ("h", [])),
])
def test_goal_ids_drop_their_arguments(declared, expected):
    assert split_goal_id(declared) == expected


@pytest.mark.parametrize("path", SPEC_FILES, ids=[p.name for p in SPEC_FILES])
def test_every_spec_file_validates(path):
    spec, problems = validate(path)
    assert problems == [], "\n".join(map(str, problems))
    assert spec.contextual.scenes and spec.normative.norms and all(n.context for n in spec.normative.norms)


def test_the_spec_files_are_the_thesis_organisations():
    assert {p.name for p in SPEC_FILES} == {"chapter6-planning.xml", "nav-centralised.xml", "nav-distributed.xml",
                                             "nav-prp.xml", "nav-formation.xml",
                                             "nav-heterogeneous.xml", "nav-warehouse.xml"}
    chapter6 = load_spec(SPECS / "chapter6-planning.xml")
    assert set(chapter6.structural.roles) >= {"rSupervisor", "rRobot-1", "rRobot-2", "rRobot-3"}
    assert set(chapter6.functional.schemes["schNavigation"].missions) == {"mPlan", "mCalc", "mReact", "mSupervisor"}
    robot1 = next(s for s in chapter6.contextual.scenes if s.id == "sRobot-1")
    assert {t.id for t in robot1.transitions} >= {"aON1", "oAN1"}
    norm_names = {n.id.split("-")[0] for name in ("nav-centralised", "nav-distributed", "nav-prp", "nav-formation")
                  for n in load_spec(SPECS / f"{name}.xml").normative.norms}
    assert {"NSupervision", "NPlanningMode", "NReactiveMode", "NFormationMode"} <= norm_names
    formation = load_spec(SPECS / "nav-formation.xml")
    (s_formation,) = formation.contextual.scenes
    assert s_formation.id == "sFormation"
    assert [s.id for s in s_formation.contexts[0].scenes] == ["sRobotLeader", "sRobotFollowers"]
    prp = {s.id: s for s in all_scenes(load_spec(SPECS / "nav-prp.xml").contextual.scenes)}
    assert {(t.id, t.source, t.target) for t in prp["sRobot-2"].transitions} >= {
        ("aON2", "PlanningMode", "ReactiveMode"), ("oAN2", "ReactiveMode", "PlanningMode")}


PARTS: dict[str, type[BaseModel]] = {
    "structural": StructuralSpec, "functional": FunctionalSpec, "contextual": ContextualSpec,
    "normative": NormativeSpec,
}


@pytest.mark.parametrize("part", PARTS)
@pytest.mark.parametrize("path", [MOISE / "moise_tutorial_jojOS.xml", SPECS / "nav-formation.xml"],
                         ids=["jojOS", "nav-formation"])
def test_each_part_serialises_on_its_own(path, part):
    original = getattr(load_spec(path), part)
    assert PARTS[part].model_validate_json(original.model_dump_json()) == original
