"""The validator: one small document per kind of mistake, each problem at its exact file:line (and col).

Every case edits one part of a valid base document (:func:`document`); the lines
expected to carry a problem end with the marker comment ``<!--!-->``, so the
expected line numbers are read from the text rather than counted by hand.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from institution.spec.loader import SpecError, load_spec
from institution.spec.validate import validate

MARK = "<!--!-->"

ROLES = """\
<role id="rBoss"/>
<role id="rWorker"/>"""
GROUP = """\
<group-specification id="team">
  <roles>
    <role id="rBoss" min="1" max="1"/>
    <role id="rWorker" min="1" max="2"/>
  </roles>
  <links>
    <link from="rBoss" to="rWorker" type="authority"/>
  </links>
</group-specification>"""
SCHEME = """\
<scheme id="sch">
  <goal id="gRoot">
    <plan operator="sequence">
      <goal id="gA"/>
      <goal id="gB"/>
    </plan>
  </goal>
  <mission id="mBoss" min="1" max="1"><goal id="gRoot"/></mission>
  <mission id="mWork" min="1" max="2"><goal id="gA"/><goal id="gB"/></mission>
</scheme>"""
SCENES = """\
<r:scene id="sWork">
  <r:context id="working" initial="true"/>
  <r:context id="done" final="true"/>
  <r:transition id="finish" from="working" to="done"/>
</r:scene>"""
NORMS = """\
<norm id="n1" type="obligation" role="rWorker" mission="mWork" r:context="sWork/working"/>"""


def document(roles: str = ROLES, group: str = GROUP, scheme: str = SCHEME, scenes: str = SCENES,
             norms: str = NORMS, extra: str = "") -> str:
    """A small valid specification, with any part replaced."""
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<organisational-specification id="t" os-version="1.1"
    xmlns="http://moise.sourceforge.net/os" xmlns:r="urn:robotopia:os">
<structural-specification>
<role-definitions>
{roles}
</role-definitions>
{group}
</structural-specification>
<functional-specification>
{scheme}
</functional-specification>
<r:contextual-specification>
{scenes}
</r:contextual-specification>
{extra}
<normative-specification>
{norms}
</normative-specification>
</organisational-specification>
"""


def write(tmp_path: Path, text: str, name: str = "spec.xml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def marked_lines(text: str) -> list[int]:
    return [n for n, line in enumerate(text.splitlines(), start=1) if MARK in line]


def test_the_base_document_is_valid(tmp_path):
    spec, problems = validate(write(tmp_path, document()))
    assert problems == []
    assert spec is not None and spec.normative.norms[0].context == "sWork/working"


# Each case: the part to replace, its text (problem lines marked), and one fragment per expected problem.
CASES = {
    "moise schema: unknown and missing attribute": (
        "roles", '<role id="rBoss"/>\n<role idx="rWorker"/>' + MARK,
        ["<role>: The attribute 'id' is required", "<role> attribute idx: The attribute 'idx' is not allowed"]),
    "moise schema: element out of place": (
        "group", GROUP.replace("<links>", "<bogus/>" + MARK + "\n  <links>"),
        ["<bogus>: This element is not expected"]),
    "robotopia schema: bad boolean": (
        "scenes", SCENES.replace('initial="true"/>', 'initial="yes"/>' + MARK), ["'yes' is not a valid value"]),
    "robotopia schema: undeclared r: attribute": (
        "norms", NORMS.replace("/>", ' r:when="now"/>' + MARK), ["attribute r:when"]),
    "robotopia attribute on the wrong element": (
        "roles", '<role id="rBoss" r:context="sWork/working"/>' + MARK + '\n<role id="rWorker"/>',
        ["r:context belongs on <norm>, not on <role>"]),
    "robotopia element outside the contextual specification": (
        "extra", '<r:scene id="stray"/>' + MARK, ["<r:scene> is not allowed inside <organisational-specification>"]),
    "undefined role in a group": (
        "group", GROUP.replace('<role id="rBoss" min', '<role id="rGhost" min="0" max="1"/>' + MARK
                                + '\n    <role id="rBoss" min'),
        ["group 'team' names role 'rGhost', which is not defined"]),
    "undefined role in a link": (
        "group", GROUP.replace('to="rWorker"', 'to="rNobody"')
                      .replace('type="authority"/>', 'type="authority"/>' + MARK),
        ["authority link names role 'rNobody'"]),
    "undefined parent role": (
        "roles", '<role id="rBoss"> <extends role="rChief"/> </role>' + MARK + '\n<role id="rWorker"/>',
        ["role 'rBoss' extends 'rChief', which is not defined"]),
    "undefined role in a norm": (
        "norms", NORMS.replace('role="rWorker"', 'role="rIntern"') + MARK, ["norm 'n1' names role 'rIntern'"]),
    "undefined goal in a mission": (
        "scheme", SCHEME.replace('<goal id="gB"/></mission>', '</mission>\n  <mission id="mX" min="0" max="1">\n'
                                 '    <goal id="gZ"/>' + MARK + '\n  </mission>'),
        ["mission 'mX' names goal 'gZ', which is not in the goal tree of scheme 'sch'"]),
    "undefined mission in a norm": (
        "norms", NORMS.replace('mission="mWork"', 'mission="mPlay"') + MARK, ["norm 'n1' names mission 'mPlay'"]),
    "undefined group in a formation constraint": (
        "group", GROUP.replace("</group-specification>", '<formation-constraints>\n'
                               '  <cardinality object="group" id="gElse" min="1" max="1"/>' + MARK
                               + '\n</formation-constraints>\n</group-specification>'),
        ["cardinality names group 'gElse', which is not a sub-group of 'team'"]),
    "undefined context in a transition": (
        "scenes", SCENES.replace('to="done"/>', 'to="finished"/>' + MARK),
        ["transition 'finish' names context 'finished', which scene 'sWork' does not have"]),
    "transition between contexts of different scenes": (
        "scenes", SCENES + '\n<r:scene id="sOther">\n  <r:context id="idle" initial="true" final="true"/>\n'
                           '  <r:transition id="jump" from="idle" to="working"/>' + MARK + '\n</r:scene>',
        ["transition 'jump' of scene 'sOther' links context 'working' of scene 'sWork'"]),
    "norm in an unknown scene": (
        "norms", NORMS.replace("sWork/working", "sPlay/working") + MARK, ["holds in scene 'sPlay'"]),
    "norm in an unknown context": (
        "norms", NORMS.replace("sWork/working", "sWork/resting") + MARK,
        ["holds in context 'resting', which scene 'sWork' does not have"]),
    "norm context not scene/context": (
        "norms", NORMS.replace("sWork/working", "working") + MARK, ["is not of the form <scene>/<context>"]),
    "duplicate role": ("roles", ROLES + '\n<role id="rBoss"/>' + MARK, ["duplicate role 'rBoss' (first on line 6)"]),
    "duplicate group": (
        "group", GROUP.replace("</group-specification>", '<subgroups>\n  <group-specification id="team"/>' + MARK
                               + '\n</subgroups>\n</group-specification>'),
        ["duplicate group 'team'"]),
    "duplicate goal in a scheme": (
        "scheme", SCHEME.replace('<goal id="gB"/>\n', '<goal id="gB"/>\n      <goal id="gA"/>' + MARK + '\n'),
        ["duplicate goal 'gA' in scheme 'sch'"]),
    "duplicate mission": (
        "scheme", SCHEME.replace("</scheme>", '  <mission id="mWork"><goal id="gA"/></mission>' + MARK + "\n</scheme>"),
        ["duplicate mission 'mWork'"]),
    "duplicate scene": (
        "scenes", SCENES + "\n" + SCENES.replace('<r:scene id="sWork">', '<r:scene id="sWork">' + MARK),
        ["duplicate scene 'sWork'"]),
    "duplicate context in a scene": (
        "scenes",
        SCENES.replace('<r:context id="done"', '<r:context id="working"/>' + MARK + '\n  <r:context id="done"'),
        ["duplicate context 'working' in scene 'sWork'"]),
    "duplicate transition in a scene": (
        "scenes", SCENES.replace("</r:scene>", '  <r:transition id="finish" from="working" to="done"/>' + MARK
                                 + "\n</r:scene>"),
        ["duplicate transition 'finish' in scene 'sWork'"]),
    "duplicate norm": ("norms", NORMS + "\n" + NORMS + MARK, ["duplicate norm 'n1'"]),
    "min > max of a role in a group": (
        "group", GROUP.replace('<role id="rWorker" min="1" max="2"/>', '<role id="rWorker" min="3" max="2"/>' + MARK),
        ["role 'rWorker' in group 'team' has min 3 > max 2"]),
    "min > max of a mission": (
        "scheme", SCHEME.replace('<mission id="mBoss" min="1" max="1">', '<mission id="mBoss" min="2" max="1">' + MARK),
        ["mission 'mBoss' has min 2 > max 1"]),
    "min > max of a sub-group": (
        "group", GROUP.replace("</group-specification>",
                               '<subgroups>\n  <group-specification id="crew" min="4" max="1"/>'
                               + MARK + '\n</subgroups>\n</group-specification>'),
        ["sub-group 'crew' of 'team' has min 4 > max 1"]),
    "min > max of a formation constraint": (
        "group", GROUP.replace("</group-specification>", '<formation-constraints>\n'
                               '  <cardinality object="role" id="rWorker" min="5" max="1"/>' + MARK
                               + '\n</formation-constraints>\n</group-specification>'),
        ["cardinality of role 'rWorker' has min 5 > max 1"]),
    "unreachable context": (
        "scenes", SCENES.replace('<r:context id="done"', '<r:context id="lost"/>' + MARK + '\n  <r:context id="done"'),
        ["context 'lost' of scene 'sWork' cannot be reached from its initial context 'working'"]),
    "scene without initial context": (
        "scenes", SCENES.replace('<r:scene id="sWork">', '<r:scene id="sWork">' + MARK).replace(' initial="true"', ""),
        ["scene 'sWork' has no initial context"]),
    "scene with two initial contexts": (
        "scenes", SCENES.replace('<r:context id="done" final="true"/>',
                                 '<r:context id="done" initial="true" final="true"/>' + MARK),
        ["scene 'sWork' has a second initial context 'done'"]),
    "scene without final context": (
        "scenes", SCENES.replace('<r:scene id="sWork">', '<r:scene id="sWork">' + MARK).replace(' final="true"', ""),
        ["scene 'sWork' has no final context"]),
    "cyclic role inheritance": (
        "roles", '<role id="rBoss"> <extends role="rWorker"/> </role>' + MARK
                 + '\n<role id="rWorker"> <extends role="rBoss"/> </role>',
        ["cyclic role inheritance: rBoss extends rWorker extends rBoss"]),
    "implementation not module:Class": (
        "scheme", SCHEME.replace('      <goal id="gA"/>',
                                 '      <goal id="gA" r:implementation="institution.goals.Wait"/>' + MARK),
        ["r:implementation 'institution.goals.Wait' is not of the form module:Class"]),
}


@pytest.mark.parametrize("part, text, fragments", CASES.values(), ids=CASES.keys())
def test_each_kind_of_problem_is_reported_at_its_line(tmp_path, part, text, fragments):
    source = document(**{part: text})
    path = write(tmp_path, source)
    _, problems = validate(path)
    assert len(problems) == len(fragments), "\n".join(map(str, problems))
    lines = marked_lines(source)
    for problem, fragment in zip(problems, fragments):
        assert problem.file == str(path)
        assert problem.line in lines, str(problem)
        assert fragment in problem.message, str(problem)
        assert str(problem) == f"{path}:{problem.line}:{problem.col}: {problem.message}"


def test_syntax_errors_are_reported_with_their_line(tmp_path):
    source = document(roles=ROLES + '\n<role id="rX">')
    path = write(tmp_path, source)
    spec, problems = validate(path)
    assert spec is None and len(problems) == 1
    assert problems[0].message.startswith("XML syntax error: Opening and ending tag mismatch")
    assert problems[0].line == source.splitlines().index("</role-definitions>") + 1


def test_columns_point_at_the_element_or_the_attribute(tmp_path):
    norm = '<norm id="n1" type="obligation" mission="mWork"\n      role="rNone" r:context="sWork/nowhere"/>'
    source = document(norms=norm)
    path = write(tmp_path, source)
    _, problems = validate(path)
    line = source.splitlines().index('      role="rNone" r:context="sWork/nowhere"/>') + 1
    assert [(p.line, p.col) for p in problems] == [(line, 7), (line, 20)]
    assert [str(p) for p in problems] == [
        f"{path}:{line}:7: norm 'n1' names role 'rNone', which is not defined in <role-definitions>",
        f"{path}:{line}:20: norm 'n1' holds in context 'nowhere', which scene 'sWork' does not have",
    ]


def test_a_mission_goal_reference_is_placed_at_the_reference(tmp_path):
    source = document(scheme=SCHEME.replace('<goal id="gB"/></mission>', '<goal id="gQ"/></mission>'))
    _, problems = validate(write(tmp_path, source))
    line = next(n for n, text in enumerate(source.splitlines(), 1) if 'id="gQ"' in text)
    assert [(p.line, p.col) for p in problems] == [(line, source.splitlines()[line - 1].index('id="gQ"') + 1)]


def test_every_problem_is_reported_at_once(tmp_path):
    source = document(
        roles=ROLES + '\n<role id="rBoss"/>' + MARK,
        norms=(NORMS.replace('role="rWorker"', 'role="rX"') + MARK + "\n"
               + NORMS.replace('id="n1"', 'id="n2"').replace("sWork/working", "sWork/nope") + MARK),
        scenes=SCENES.replace('<r:context id="done"', '<r:context id="lost"/>' + MARK + '\n  <r:context id="done"'),
        scheme=SCHEME.replace('<mission id="mBoss" min="1" max="1">', '<mission id="mBoss" min="3" max="1">' + MARK),
    )
    spec, problems = validate(write(tmp_path, source))
    assert spec is not None  # built, but with problems
    assert [p.line for p in problems] == marked_lines(source)
    with pytest.raises(SpecError) as refused:
        load_spec(tmp_path / "spec.xml")
    assert refused.value.problems == problems and "5 problem(s)" in str(refused.value)


@pytest.mark.parametrize("root", [
    '<organisational-specification os-version="1"/>',  # Moise's element, but without its namespace
    '<r:contextual-specification xmlns:r="urn:robotopia:os"/>',
])
def test_the_root_must_be_moise_organisational_specification(tmp_path, root):
    spec, problems = validate(write(tmp_path, f'<?xml version="1.0"?>\n{root}\n'))
    assert spec is None and [(p.line, p.col) for p in problems] == [(2, 1)]
    assert 'a specification is <organisational-specification xmlns="http://moise.sourceforge.net/os">' in (
        problems[0].message)


def test_a_missing_file_is_a_problem_not_a_crash(tmp_path):
    spec, problems = validate(tmp_path / "absent.xml")
    assert spec is None and "cannot read the file" in problems[0].message
