"""The scenarios shipped in ``specs/scenarios/``: find, load and check them; look one up by name.

:func:`load_file` is the one entry point that runs every check (see :mod:`scenarios.model`), including
the organisation's: the specification must validate and its roles must be playable by the scenario's
robots plus one ``supervisor`` agent (the RoleManager's own solver decides). Robots the organisation
leaves without a role are not an error (the solver may need fewer agents than the scenario has) but
are reported as warnings, because such robots would only stand still.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import specs
from institution.roles import Assignment, Infeasible, solve
from institution.spec.model import GroupSpec, OrganisationSpec, RoleDef
from institution.spec.validate import all_scenes, validate
from scenarios.model import Problem, ScenarioError, ScenarioFile, check_world, parse

#: Where the shipped scenarios live (``specs/scenarios`` at the repository root).
SCENARIO_DIR = specs.path("scenarios")
#: The agent that plays the supervisor's role next to the robots.
SUPERVISOR = "supervisor"
#: The roles the navigation specifications (specs/nav-*.xml) give the supervisor and formation leaders.
SUPERVISOR_ROLE = "rSupervisor"
LEADER_ROLE = "rLeader"


@dataclass
class Entry:
    """A scenario that passed every check, where it came from, and what deserves a look."""

    path: Path
    scenario: ScenarioFile
    spec: OrganisationSpec
    warnings: list[str] = field(default_factory=list)
    idle: list[str] = field(default_factory=list)  # robots the organisation gives no role (run refuses them)

    @property
    def name(self) -> str:
        return self.scenario.name


def load_file(path: str | Path) -> Entry:
    """Parse and check one scenario file; :class:`ScenarioError` lists every problem (file, field, message)."""
    path = Path(path)
    scenario = parse(path)
    problems = check_world(scenario)
    if scenario.name != path.stem:
        problems.append(Problem("name", f"{scenario.name!r} differs from the file's name {path.stem!r}: "
                                        "rename one (run NAME finds the file by its name)"))
    idle: list[str] = []
    spec, more, warnings = check_organisation(scenario, path, idle)
    problems += more
    if problems or spec is None:
        raise ScenarioError(str(path), problems)
    return Entry(path=path, scenario=scenario, spec=spec, warnings=warnings, idle=idle)


def check_organisation(s: ScenarioFile, source: Path, idle: list[str] | None = None
                       ) -> tuple[OrganisationSpec | None, list[Problem], list[str]]:
    """The specification, the problems that forbid running the scenario with it, and warnings."""
    where = "organisation"
    spec_path = s.organisation_path(source)
    if not spec_path.is_file():
        return None, [Problem(where, f"{s.organisation!r} is not a file (resolved to {spec_path}); give the "
                                     "specification's path relative to the scenario file")], []
    spec, spec_problems = validate(spec_path)
    if spec_problems or spec is None:
        first = "; ".join(str(p) for p in spec_problems[:3])
        return None, [Problem(where, f"{s.organisation!r} is not a valid specification ({len(spec_problems)} "
                                     f"problem(s), e.g. {first}); run: robotopia validate {spec_path}")], []
    problems: list[Problem] = []
    warnings: list[str] = []
    robots = [r.name for r in s.robots]
    if SUPERVISOR in robots:
        problems.append(Problem("robots", f"a robot is named {SUPERVISOR!r}, the supervisor agent's name: rename it"))
    if len(set(robots)) != len(robots):
        return spec, problems, warnings  # check_world reports the duplicates; the solver needs distinct names
    try:
        # the solver fills roles in the order agents are given: the supervisor first takes rSupervisor,
        # then the robots in file order (a formation's leader before its followers)
        assignment = solve(spec.structural, [SUPERVISOR] + robots)
    except Infeasible as e:
        problems.append(Problem("robots", f"the roles of {s.organisation!r} cannot be played by these "
                                          f"{len(robots)} robot(s) and {SUPERVISOR!r}: {_one_line(str(e))}"))
    else:
        problems += _check_assignment(s, spec, assignment)
        playing = {a.agent for a in assignment.assignment}
        standing = [name for name in robots if name not in playing]
        if idle is not None:
            idle += standing
        if standing:
            warnings.append(f"{len(standing)} robot(s) play no role in {s.organisation!r} and would stand still: "
                            f"{_shorten(standing)}")
    transitions = {t.id for scene in all_scenes(spec.contextual.scenes) for t in scene.transitions}
    for robot, ids in s.expected.transitions.items():
        for k, tid in enumerate(ids):
            if tid not in transitions:
                problems.append(Problem(f"expected.transitions.{robot}[{k}]",
                                        f"{s.organisation!r} has no transition {tid!r}"))
    if s.mode == "heterogeneous":
        groups = _group_ids(spec.structural.root)
        for i, r in enumerate(s.robots):
            if r.group is not None and r.group not in groups:
                problems.append(Problem(f"robots[{i}].group", f"{s.organisation!r} has no group {r.group!r} "
                                                              f"(it has {', '.join(sorted(groups))})"))
    return spec, problems, warnings


def _check_assignment(s: ScenarioFile, spec: OrganisationSpec, assignment: Assignment) -> list[Problem]:
    """The supervisor plays rSupervisor; a leader plays a leader role, in its own group."""
    problems: list[Problem] = []
    roles = spec.structural.roles
    held: dict[str, list[tuple[str, str]]] = {}
    for a in assignment.assignment:
        held.setdefault(a.agent, []).append((a.role, a.group))
    if any(role != SUPERVISOR_ROLE for role, _ in held.get(SUPERVISOR, [])) or SUPERVISOR not in held:
        problems.append(Problem("organisation", f"{s.organisation!r} does not give {SUPERVISOR!r} exactly the "
                                                f"role {SUPERVISOR_ROLE!r} (it gives {held.get(SUPERVISOR, [])})"))
    for i, r in enumerate(s.robots):
        mine = held.get(r.name, [])
        if r.leader and LEADER_ROLE in roles and not any(_is_a(roles, role, LEADER_ROLE) for role, _ in mine):
            problems.append(Problem(f"robots[{i}].leader", f"the organisation makes {r.name!r} play {mine}, not a "
                                                           f"{LEADER_ROLE} role: list each leader before its "
                                                           "followers"))
        if s.mode == "heterogeneous" and r.group is not None and not any(
                g.split("/")[-1] == r.group for _, g in mine):
            problems.append(Problem(f"robots[{i}].group", f"the organisation puts {r.name!r} in "
                                                          f"{sorted({g for _, g in mine})}, not {r.group!r}: "
                                                          "list the robots group by group, as the groups are "
                                                          "in the specification"))
    return problems


def _is_a(roles: dict[str, RoleDef], role: str, ancestor: str) -> bool:
    """``role`` is ``ancestor`` or inherits from it (Moise ``<extends>``)."""
    seen, todo = set(), [role]
    while todo:
        r = todo.pop()
        if r == ancestor:
            return True
        if r in roles and r not in seen:
            seen.add(r)
            todo += roles[r].extends
    return False


def _group_ids(root: GroupSpec | None) -> set[str]:
    return set() if root is None else {g.id for g in root.walk()}


def _one_line(text: str) -> str:
    """Keep ``file: field: message`` one problem per line."""
    return "; ".join(line.strip() for line in text.splitlines() if line.strip())


def _shorten(names: list[str], keep: int = 5) -> str:
    return ", ".join(names[:keep]) + (f" ... (+{len(names) - keep})" if len(names) > keep else "")


def discover(directory: str | Path = SCENARIO_DIR) -> tuple[list[Entry], list[ScenarioError]]:
    """Every ``*.json`` of ``directory``, by name: those that load, and the errors of those that do not."""
    entries: list[Entry] = []
    errors: list[ScenarioError] = []
    for path in sorted(Path(directory).glob("*.json")):
        try:
            entries.append(load_file(path))
        except ScenarioError as e:
            errors.append(e)
    return sorted(entries, key=lambda e: e.name), errors


def load(name_or_path: str | Path, directory: str | Path = SCENARIO_DIR) -> Entry:
    """A scenario by name (``warehouse``: ``<directory>/warehouse.json``) or by path to its file."""
    text = str(name_or_path)
    candidate = Path(text)
    if candidate.suffix == ".json" or candidate.is_file():
        return load_file(candidate)
    path = Path(directory) / f"{text}.json"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in Path(directory).glob("*.json"))) or "none"
        raise ScenarioError(text, [Problem("(name)", f"no scenario named {text!r} in {directory} "
                                                     f"(known: {known}); or give the path to a .json file")])
    return load_file(path)
