"""Check an organisational specification file and say everything that is wrong with it, each at its place.

Four stages, in order; a stage runs only if the previous ones found nothing,
because each needs what they guarantee (a tree, then a tree of the expected
shape), but within a stage every problem is reported at once:

1. well-formed XML (:func:`institution.spec.loader.read_document`);
2. schemas: the Moise part, with every ``urn:robotopia:os`` element and
   attribute stripped, against Moise's ``specs/schema/os.xsd``; the Robotopia
   additions against ``specs/schema/robotopia-os.xsd`` (stages (b) and (c) of
   the design; they are independent, so both are reported together);
3. building the model (duplicate ids that its dictionaries would swallow,
   formation constraints naming nothing);
4. meaning: every reference resolves, ids are unique, cardinalities are
   ordered, role inheritance has no cycle, every scene has one initial and a
   final context and all its contexts are reachable, transitions stay in their
   scene, implementations are ``module:Class``.

The schemas ship with the project (``specs/schema``), so validation never
needs the network nor files outside it.
"""

from __future__ import annotations

import copy
import functools
import re
from collections import deque
from collections.abc import Iterable
from pathlib import Path

from lxml import etree

import specs
from institution.spec.loader import (
    MOISE_NS,
    ROBOTOPIA_NS,
    SOC,
    Document,
    Problem,
    SpecError,
    build_spec,
    moise,
    qname,
    read_document,
    robotopia,
)
from institution.spec.model import (
    Cardinality,
    ContextualSpec,
    FunctionalSpec,
    Located,
    NormativeSpec,
    OrganisationSpec,
    Scene,
    StructuralSpec,
)

__all__ = ["Problem", "validate", "check_semantics", "all_scenes", "SCHEMA_DIR"]

SCHEMA_DIR = specs.path("schema")
MOISE_SCHEMA = "os.xsd"
ROBOTOPIA_SCHEMA = "robotopia-os.xsd"

#: ``module.path:ClassName`` — what the GoalManager imports for a goal.
IMPLEMENTATION = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*:[A-Za-z_]\w*$")

#: The Moise element each Robotopia attribute belongs on.
ATTRIBUTE_HOSTS = {robotopia("context"): moise("norm"), robotopia("implementation"): moise("goal"),
                   robotopia("min-agents"): moise("group-specification"),
                   robotopia("max-agents"): moise("group-specification")}

_SCHEMA_MESSAGE = re.compile(
    r"^Element '(?P<element>[^']+)'(?:, attribute '(?P<attribute>[^']+)')?: (?P<text>.*)$", re.S)


def validate(path: str | Path) -> tuple[OrganisationSpec | None, list[Problem]]:
    """The specification in ``path`` and every problem found, sorted by place.

    The specification is ``None`` when it could not be built (malformed XML,
    schema errors); it is returned alongside semantic problems so that tools
    can still show it, but it must not be run: :func:`~institution.spec.loader.load_spec`
    refuses it.
    """
    try:
        doc = read_document(path)
    except SpecError as exc:
        return None, exc.problems
    problems = moise_schema_problems(doc) + robotopia_schema_problems(doc)
    if problems:
        return None, _sorted(problems)
    spec, problems = build_spec(doc)
    problems += check_semantics(spec, doc)
    return spec, _sorted(problems)


def _sorted(problems: list[Problem]) -> list[Problem]:
    return sorted(set(problems), key=lambda p: (p.line or 0, p.col or 0, p.message))


@functools.cache
def _schema(name: str) -> etree.XMLSchema:
    """A schema shipped in ``specs/schema`` (parsed once per process: they do not change while it runs)."""
    return etree.XMLSchema(etree.parse(str(SCHEMA_DIR / name)))


def _schema_problems(doc: Document, errors: Iterable, scope: etree._Element, schema_name: str) -> list[Problem]:
    """lxml's schema errors, each placed at the element (or attribute) it names inside ``scope``.

    lxml gives the line of the node only; the element and attribute names in its
    message find the node again, hence its exact column.
    """
    problems = []
    for error in errors:
        m = _SCHEMA_MESSAGE.match(error.message)
        element = attribute = None
        text = error.message
        if m:
            element = next((e for e in scope.iter(m.group("element")) if e.sourceline == error.line), None)
            attribute, text = m.group("attribute"), m.group("text")
        where = f"<{qname(m.group('element'))}>" if m else ""
        if attribute:
            where += f" attribute {qname(attribute)}"
        message = f"{where}: {_readable(text)} ({schema_name})" if where else f"{_readable(text)} ({schema_name})"
        if element is not None:
            problems.append(doc.problem(element, message, attribute))
        else:
            problems.append(Problem(file=doc.path, line=error.line, message=message))
    return problems


def _readable(text: str) -> str:
    return text.replace(f"{{{MOISE_NS}}}", "").replace(f"{{{ROBOTOPIA_NS}}}", "r:").strip()


def moise_schema_problems(doc: Document) -> list[Problem]:
    """Validate a copy of the tree without Robotopia's elements and attributes against Moise's schema."""
    if doc.root.tag != moise("organisational-specification"):
        return [doc.problem(doc.root, f"the root element is <{qname(doc.root.tag)}>; a specification is "
                                      f'<organisational-specification xmlns="{MOISE_NS}">')]
    stripped = copy.deepcopy(doc.root)  # keeps source lines
    for element in list(stripped.iter(etree.Element)):
        if etree.QName(element).namespace == ROBOTOPIA_NS:
            if element.getparent() is not None:
                element.getparent().remove(element)
            continue
        for key in [k for k in element.attrib if etree.QName(k).namespace == ROBOTOPIA_NS]:
            del element.attrib[key]
    schema = _schema(MOISE_SCHEMA)
    if schema.validate(stripped):
        return []
    return _schema_problems(doc, schema.error_log, doc.root, MOISE_SCHEMA)


def robotopia_schema_problems(doc: Document) -> list[Problem]:
    """Validate Robotopia's elements (where they may be) and attributes (on the elements they belong to)."""
    schema = _schema(ROBOTOPIA_SCHEMA)
    problems: list[Problem] = []
    specifications = 0
    for element in doc.root.iter(etree.Element):
        parent = element.getparent()
        if etree.QName(element).namespace == ROBOTOPIA_NS:
            if parent is None or etree.QName(parent).namespace == ROBOTOPIA_NS:
                continue  # the root (reported by the Moise stage) or inside a Robotopia subtree (validated whole)
            if element.tag != robotopia("contextual-specification") or parent is not doc.root:
                problems.append(doc.problem(element, f"<{qname(element.tag)}> is not allowed inside "
                                            f"<{qname(parent.tag)}>: Robotopia's scenes go in one "
                                            "<r:contextual-specification>, a child of <organisational-specification>"))
                continue
            specifications += 1
            if specifications > 1:
                problems.append(doc.problem(element, "a second <r:contextual-specification>: put all scenes in one"))
            if not schema.validate(element):
                problems += _schema_problems(doc, schema.error_log, element, ROBOTOPIA_SCHEMA)
            continue
        problems += _attribute_problems(doc, element, schema)
    return problems


def _attribute_problems(doc: Document, element: etree._Element, schema: etree.XMLSchema) -> list[Problem]:
    """Robotopia's attributes on a Moise element: on the right element, and as declared in the schema."""
    ours = {k: v for k, v in element.attrib.items() if etree.QName(k).namespace == ROBOTOPIA_NS}
    if not ours:
        return []
    problems = []
    for key in ours:
        host = ATTRIBUTE_HOSTS.get(key)
        parent = element.getparent()
        if host is not None and element.tag != host:
            problems.append(doc.problem(element, f"{qname(key)} belongs on <{qname(host)}>, "
                                                 f"not on <{qname(element.tag)}>", key))
        elif key == robotopia("implementation") and parent is not None and parent.tag == moise("mission"):
            problems.append(doc.problem(element, "r:implementation belongs on the goal's definition in the "
                                                 f"scheme's goal tree, not on its reference in mission "
                                                 f"'{parent.get('id')}'", key))
    carrier = etree.Element(robotopia("attributes"), ours)
    if not schema.validate(carrier):
        for error in schema.error_log:
            m = _SCHEMA_MESSAGE.match(error.message)
            attribute = m.group("attribute") if m else None
            text = _readable(m.group("text") if m else error.message)
            name = f" {qname(attribute)}" if attribute else ""
            problems.append(doc.problem(element, f"<{qname(element.tag)}> attribute{name}: {text} "
                                                 f"({ROBOTOPIA_SCHEMA})", attribute))
    return problems


# -- meaning ---------------------------------------------------------------------------------------


def check_semantics(spec: OrganisationSpec, doc: Document | None = None) -> list[Problem]:
    """Every semantic problem of a built specification.

    With the ``doc`` it came from, a problem about one attribute or one
    reference points at it; without, at the element the model recorded.
    """
    checker = _Checker(spec, doc)
    checker.structural(spec.structural)
    checker.functional(spec.functional)
    checker.contextual(spec.contextual)
    checker.normative(spec.normative)
    return checker.problems


class _Checker:
    def __init__(self, spec: OrganisationSpec, doc: Document | None):
        self.spec = spec
        self.doc = doc
        self.file = doc.path if doc else (spec.source or "<specification>")
        self.problems: list[Problem] = []
        self.roles = set(spec.structural.roles) | {SOC}

    def report(self, at: Located, message: str, attribute: str | None = None,
               ref: tuple[str, str, str] | None = None) -> None:
        """A problem at ``at``, or at its ``attribute``, or at the attribute of its child named by ``ref``.

        ``ref=("goal", "id", "g3")`` points at ``id`` of the child ``<goal id="g3">``.
        """
        element = self.doc.element_at(at.line, at.col) if self.doc else None
        if element is None:
            self.problems.append(Problem(file=self.file, line=at.line, col=at.col, message=message))
            return
        if ref is not None:
            local, name, value = ref
            child = next((c for c in element.iterchildren(moise(local)) if c.get(name) == value), None)
            if child is not None:
                element, attribute = child, name
        self.problems.append(self.doc.problem(element, message, attribute))

    def unique(self, items: Iterable[Located], kind: str, scope: str = "", key: str = "id") -> None:
        """Report every item whose ``key`` (attribute ``id`` in the file) was already used among ``items``."""
        first: dict[str, Located] = {}
        for item in items:
            value = getattr(item, key)
            if value in first:
                self.report(item, f"duplicate {kind} '{value}'{scope} (first on line {first[value].line}); "
                                  "rename or remove one", "id")
            else:
                first[value] = item

    def ordered(self, at: Located, cardinality: Cardinality, what: str) -> None:
        if cardinality.max is not None and cardinality.min > cardinality.max:
            self.report(at, f"{what} has min {cardinality.min} > max {cardinality.max}", "min")

    def role(self, at: Located, role: str, what: str, attribute: str) -> None:
        if role not in self.roles:
            self.report(at, f"{what} names role '{role}', which is not defined in <role-definitions>", attribute)

    # -- SS --

    def structural(self, ss: StructuralSpec) -> None:
        for role in ss.roles.values():
            for parent in role.extends:
                if parent not in self.roles:
                    self.report(role, f"role '{role.id}' extends '{parent}', which is not defined in "
                                      "<role-definitions>", ref=("extends", "role", parent))
        self.inheritance_cycles(ss)
        if ss.root is None:
            return
        groups = ss.root.walk()
        self.unique(groups, "group")
        for group in groups:
            self.unique(group.roles, "role", f" in group '{group.id}'", key="role")
            for slot in group.roles:
                self.role(slot, slot.role, f"group '{group.id}'", "id")
                self.ordered(slot, slot.cardinality, f"role '{slot.role}' in group '{group.id}'")
            for sub in group.subgroups:
                self.ordered(sub, sub.cardinality, f"sub-group '{sub.group.id}' of '{group.id}'")
            if group.agents is not None and group.agents.max is not None and group.agents.min > group.agents.max:
                self.report(group, f"group '{group.id}' has r:min-agents {group.agents.min} > r:max-agents "
                                   f"{group.agents.max}", f"{{{ROBOTOPIA_NS}}}min-agents")
            for link in group.links:
                self.role(link, link.source, f"{link.type or 'a'} link", "from")
                self.role(link, link.target, f"{link.type or 'a'} link", "to")
                if not link.type:
                    self.report(link, f"link from '{link.source}' to '{link.target}' has no type: "
                                      "add type=\"communication\", \"authority\" or \"acquaintance\"")
                elif ss.link_types and link.type not in ss.link_types:
                    self.report(link, f"link type '{link.type}' is not among <link-types> "
                                      f"({', '.join(ss.link_types)})", "type")
            for compatibility in group.compatibilities:
                self.role(compatibility, compatibility.a, "compatibility", "from")
                self.role(compatibility, compatibility.b, "compatibility", "to")

    def inheritance_cycles(self, ss: StructuralSpec) -> None:
        """Report each cycle of ``<extends>`` once, at the first role of it in the file."""
        reported: set[frozenset[str]] = set()
        state: dict[str, int] = {}  # 1: on the current path, 2: done

        def visit(rid: str, path: list[str]) -> None:
            state[rid] = 1
            for parent in ss.roles[rid].extends:
                if parent not in ss.roles:
                    continue
                if state.get(parent) == 1:
                    cycle = path[path.index(parent):] + [parent]
                    if frozenset(cycle) not in reported:
                        reported.add(frozenset(cycle))
                        first = min((ss.roles[r] for r in cycle), key=lambda r: (r.line or 0, r.col or 0))
                        self.report(first, f"cyclic role inheritance: {' extends '.join(cycle)}; "
                                           "remove one of these <extends>")
                elif parent not in state:
                    visit(parent, path + [parent])
            state[rid] = 2

        for rid in ss.roles:
            if rid not in state:
                visit(rid, [rid])

    # -- SF --

    def functional(self, fs: FunctionalSpec) -> None:
        for scheme in fs.schemes.values():
            goals = scheme.root.walk()
            self.unique(goals, "goal", f" in scheme '{scheme.id}'")
            ids = {g.id for g in goals}
            for goal in goals:
                if goal.implementation is not None and not IMPLEMENTATION.match(goal.implementation):
                    self.report(goal, f"goal '{goal.id}': r:implementation '{goal.implementation}' is not of the "
                                      "form module:Class (e.g. institution.goals:WaitSupervisor)",
                                f"{{{ROBOTOPIA_NS}}}implementation")
            for mission in scheme.missions.values():
                self.ordered(mission, mission.cardinality, f"mission '{mission.id}'")
                for gid in mission.goals:
                    if gid not in ids:
                        self.report(mission, f"mission '{mission.id}' names goal '{gid}', which is not in the goal "
                                             f"tree of scheme '{scheme.id}'", ref=("goal", "id", gid))

    # -- SC --

    def contextual(self, sc: ContextualSpec) -> None:
        scenes = all_scenes(sc.scenes)
        self.unique(scenes, "scene")
        owner = {c.id: s.id for s in scenes for c in s.contexts}
        for scene in scenes:
            self.scene(scene, owner)

    def scene(self, scene: Scene, owner: dict[str, str]) -> None:
        self.unique(scene.contexts, "context", f" in scene '{scene.id}'")
        self.unique(scene.transitions, "transition", f" in scene '{scene.id}'")
        mine = {c.id for c in scene.contexts}
        broken = False  # a transition naming no context of the scene: reachability would only echo it
        for t in scene.transitions:
            for end, attribute in ((t.source, "from"), (t.target, "to")):
                if end in mine:
                    continue
                broken = True
                if end in owner:
                    self.report(t, f"transition '{t.id}' of scene '{scene.id}' links context '{end}' of scene "
                                   f"'{owner[end]}': a transition stays within its scene", attribute)
                else:
                    self.report(t, f"transition '{t.id}' names context '{end}', which scene '{scene.id}' does not "
                                   "have", attribute)
        initials = [c for c in scene.contexts if c.initial]
        if not initials:
            self.report(scene, f"scene '{scene.id}' has no initial context: mark one initial=\"true\"")
        for extra in initials[1:]:
            self.report(extra, f"scene '{scene.id}' has a second initial context '{extra.id}' (the first is "
                               f"'{initials[0].id}'): keep one initial=\"true\"", "initial")
        if not any(c.final for c in scene.contexts):
            self.report(scene, f"scene '{scene.id}' has no final context: mark one final=\"true\"")
        if initials and not broken:
            reached = _reachable(initials[0].id, [(t.source, t.target) for t in scene.transitions])
            for context in scene.contexts:
                if context.id not in reached:
                    self.report(context, f"context '{context.id}' of scene '{scene.id}' cannot be reached from "
                                         f"its initial context '{initials[0].id}': add a transition to it")

    # -- SN --

    def normative(self, ns: NormativeSpec) -> None:
        self.unique(ns.norms, "norm")
        missions = {m for s in self.spec.functional.schemes.values() for m in s.missions}
        contexts = {s.id: {c.id for c in s.contexts} for s in all_scenes(self.spec.contextual.scenes)}
        attribute = f"{{{ROBOTOPIA_NS}}}context"
        for norm in ns.norms:
            self.role(norm, norm.role, f"norm '{norm.id}'", "role")
            if norm.mission not in missions:
                self.report(norm, f"norm '{norm.id}' names mission '{norm.mission}', which no scheme defines",
                            "mission")
            if norm.context is None:
                continue
            scene, _, context = norm.context.partition("/")
            if not context or "/" in context:
                self.report(norm, f"norm '{norm.id}': r:context '{norm.context}' is not of the form "
                                  "<scene>/<context>", attribute)
            elif scene not in contexts:
                self.report(norm, f"norm '{norm.id}' holds in scene '{scene}', which the contextual "
                                  "specification does not define", attribute)
            elif context not in contexts[scene]:
                self.report(norm, f"norm '{norm.id}' holds in context '{context}', which scene '{scene}' does "
                                  "not have", attribute)


def all_scenes(scenes: list[Scene]) -> list[Scene]:
    """Scenes and their sub-scenes, depth first, in file order."""
    out = []
    for scene in scenes:
        out.append(scene)
        for context in scene.contexts:
            out += all_scenes(context.scenes)
    return out


def _reachable(start: str, edges: list[tuple[str, str]]) -> set[str]:
    seen, queue = {start}, deque([start])
    while queue:
        here = queue.popleft()
        for source, target in edges:
            if source == here and target not in seen:
                seen.add(target)
                queue.append(target)
    return seen
