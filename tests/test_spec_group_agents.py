"""r:min-agents / r:max-agents on <group-specification>: read into GroupSpec.agents, schema- and meaning-checked."""

from __future__ import annotations

from pathlib import Path

from institution.spec.loader import load_spec
from institution.spec.model import Cardinality
from institution.spec.validate import validate


def document(team_attrs: str = "", scouts_attrs: str = "", role_attrs: str = "") -> str:
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<organisational-specification id="t" os-version="1.1"
    xmlns="http://moise.sourceforge.net/os" xmlns:r="urn:robotopia:os">
<structural-specification>
<role-definitions>
  <role id="rBoss"/>
  <role id="rWorker"/>
</role-definitions>
<group-specification id="team"{team_attrs}>
  <roles>
    <role id="rBoss" min="1" max="1"{role_attrs}/>
  </roles>
  <subgroups>
    <group-specification id="scouts" min="1" max="1"{scouts_attrs}>
      <roles><role id="rWorker" min="1" max="3"/></roles>
    </group-specification>
  </subgroups>
</group-specification>
</structural-specification>
</organisational-specification>
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "os.xml"
    path.write_text(text)
    return path


def test_both_bounds_are_read(tmp_path: Path) -> None:
    spec = load_spec(write(tmp_path, document(' r:min-agents="2" r:max-agents="4"', ' r:max-agents="3"')))
    team = spec.structural.root
    assert team.agents == Cardinality(min=2, max=4)
    assert team.subgroups[0].group.agents == Cardinality(min=0, max=3)


def test_absent_is_none_and_min_alone_is_unbounded(tmp_path: Path) -> None:
    spec = load_spec(write(tmp_path, document(' r:min-agents="5"')))
    assert spec.structural.root.agents == Cardinality(min=5, max=None)
    assert spec.structural.root.subgroups[0].group.agents is None


def test_min_above_max_is_reported_at_the_attribute(tmp_path: Path) -> None:
    text = document(' r:min-agents="5" r:max-agents="3"')
    spec, problems = validate(write(tmp_path, text))
    assert len(problems) == 1, problems
    line = next(i for i, text_line in enumerate(text.splitlines(), 1) if 'id="team"' in text_line)
    col = text.splitlines()[line - 1].index("r:min-agents") + 1
    p = problems[0]
    assert (p.line, p.col) == (line, col)
    assert "r:min-agents 5 > r:max-agents 3" in p.message and "'team'" in p.message
    assert str(p).startswith(f"{write(tmp_path, text)}:{line}:{col}:")


def test_not_a_number_fails_the_schema(tmp_path: Path) -> None:
    spec, problems = validate(write(tmp_path, document(' r:max-agents="many"')))
    assert spec is None and problems
    assert any("r:max-agents" in p.message for p in problems), problems


def test_negative_fails_the_schema(tmp_path: Path) -> None:
    _, problems = validate(write(tmp_path, document(' r:min-agents="-1"')))
    assert any("r:min-agents" in p.message for p in problems), problems


def test_only_on_group_specification(tmp_path: Path) -> None:
    _, problems = validate(write(tmp_path, document(role_attrs=' r:max-agents="2"')))
    assert any("belongs on <group-specification>" in p.message for p in problems), problems
