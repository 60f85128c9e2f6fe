"""Read an organisational specification (Moise's XML plus Robotopia's scenes) into an :class:`OrganisationSpec`.

The format is a superset of Moise's organisational specification
(namespace :data:`MOISE_NS`, schema ``specs/schema/os.xsd``): every Moise file
loads unchanged. Robotopia's additions live in their own namespace
:data:`ROBOTOPIA_NS` (prefix ``r``, schema ``specs/schema/robotopia-os.xsd``):

* ``<r:contextual-specification>`` — scenes of contexts and transitions;
* ``r:context="<scene>/<context>"`` on ``<norm>`` — where the norm holds;
* ``r:implementation="module:Class"`` on ``<goal>`` — its GoalImplementation;
* ``r:min-agents`` / ``r:max-agents`` on ``<group-specification>`` — bounds on the number of
  distinct agents playing in an instance of the group and its sub-groups (``GroupSpec.agents``).

Why positions are computed here rather than taken from lxml: lxml's
``sourceline`` is the line where a start tag *ends* and it has no column,
whereas a problem should point at the ``<`` that opens the element (or at the
attribute at fault). :class:`Document` scans the text once for start tags (the
file is known to be well-formed by then) and pairs them, in document order,
with lxml's elements.

:func:`load_spec` validates before building (see :mod:`institution.spec.validate`);
:func:`build_spec` trusts a schema-valid document and reports only what the
model cannot hold (duplicate keys of its dictionaries, unknown formation
constraints).

Moise constructs read but deliberately not kept (the model has no place for
them, and nothing in Robotopia uses them) are listed in :data:`IGNORED_MOISE`.
"""

from __future__ import annotations

import bisect
import re
from collections.abc import Iterator
from pathlib import Path

from lxml import etree
from pydantic import BaseModel, ConfigDict

from institution.spec.model import (
    Cardinality,
    Compatibility,
    Context,
    ContextualSpec,
    FunctionalSpec,
    Goal,
    GroupSpec,
    Link,
    Mission,
    Norm,
    NormativeSpec,
    OrganisationSpec,
    Plan,
    RoleDef,
    RoleSlot,
    Scene,
    Scheme,
    StructuralSpec,
    SubGroup,
    Transition,
)

MOISE_NS = "http://moise.sourceforge.net/os"
ROBOTOPIA_NS = "urn:robotopia:os"
PREFIXES = {MOISE_NS: "", ROBOTOPIA_NS: "r:"}

#: Moise's implicit root role: every role extends it; it may be named in ``<extends>`` without a definition.
SOC = "soc"

#: Moise constructs that are valid (the schema checks them) but are not carried into the model, and why.
IGNORED_MOISE = {
    "properties": "free key/value annotations; nothing in Robotopia reads them",
    "notification-policy": "Moise's exception/accountability reports; Robotopia has no such mechanism",
    "preferred": "mission preferences; the RoleManager does not order missions",
    "depends-on": "goal dependencies across schemes; Robotopia's plans are explicit",
    "npl-norms": "norms in Moise's NPL language; Robotopia's norms are the <norm> elements",
    "goal@type, goal@location, plan@success-rate": "not used by the GoalManager",
    "compatibility@type": "always 'compatibility' in practice",
    "group-specification@min/max of the root group": "the model has cardinalities for sub-groups only",
    "formation cardinality of a role the group does not list": (
        "Moise stores it without using it (jojOS: 'leader' in 'team'); the model has no place for it"
    ),
}

_MARKUP = re.compile(
    r"""<!--.*?-->
      | <!\[CDATA\[.*?\]\]>
      | <\?.*?\?>
      | <!DOCTYPE(?:[^\[>]|\[.*?\])*>
      | </[^>]*>
      | <(?P<name>[^\s/>]+)(?P<attrs>(?:[^>"']|"[^"]*"|'[^']*')*)>""",
    re.S | re.X,
)
_ATTRIBUTE = re.compile(r"""(?P<name>[^\s=/]+)\s*=\s*(?:"[^"]*"|'[^']*')""")
_GOAL_WITH_ARGS = re.compile(r"^\s*([^()\s]+)\s*\((.*)\)\s*$", re.S)


class Problem(BaseModel):
    """One thing wrong with a specification file, where it is."""

    model_config = ConfigDict(frozen=True)

    file: str
    line: int | None = None
    col: int | None = None
    message: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line or 0}:{self.col or 0}: {self.message}"


class SpecError(Exception):
    """A specification that cannot be used; ``problems`` says every reason, each with its place."""

    def __init__(self, problems: list[Problem]):
        self.problems = problems
        listing = "\n".join(f"  {p}" for p in problems)
        super().__init__(f"{len(problems)} problem(s) in the organisational specification:\n{listing}")


def qname(tag: str) -> str:
    """``{ns}local`` as written with Robotopia's conventional prefixes: ``goal``, ``r:scene``."""
    q = etree.QName(tag)
    if q.namespace is None:
        return q.localname
    return PREFIXES.get(q.namespace, f"{{{q.namespace}}}") + q.localname


def moise(local: str) -> str:
    return f"{{{MOISE_NS}}}{local}"


def robotopia(local: str) -> str:
    return f"{{{ROBOTOPIA_NS}}}{local}"


class Document:
    """A well-formed file: its lxml tree and where each element (and attribute) starts in the text."""

    def __init__(self, path: str, root: etree._Element, text: str):
        self.path = path
        self.root = root
        self._line_starts = [0] + [m.end() for m in re.finditer("\n", text)]
        self._elements: dict[etree._Element, tuple[int, dict[str, int]]] = {}
        elements = list(root.iter(etree.Element))
        tags = list(self._start_tags(text))
        if len(tags) == len(elements):  # always, unless entities expanded to elements; then lines only
            for element, (offset, attributes) in zip(elements, tags):
                self._elements[element] = (offset, attributes)
        self._by_position = {self.where(e): e for e in elements}

    @staticmethod
    def _start_tags(text: str) -> Iterator[tuple[int, dict[str, int]]]:
        for m in _MARKUP.finditer(text):
            if m.group("name"):
                base = m.start("attrs")
                attributes = {a.group("name"): base + a.start() for a in _ATTRIBUTE.finditer(m.group("attrs"))}
                yield m.start(), attributes

    def _position(self, offset: int) -> tuple[int, int]:
        index = bisect.bisect_right(self._line_starts, offset) - 1
        return index + 1, offset - self._line_starts[index] + 1

    def where(self, element: etree._Element, attribute: str | None = None) -> tuple[int | None, int | None]:
        """1-based (line, col) of the element's ``<``, or of ``attribute`` (``{ns}name`` or ``name``) in it."""
        if element not in self._elements:
            return element.sourceline, None
        offset, attributes = self._elements[element]
        if attribute is not None:
            written = self._written_name(element, attribute)
            offset = attributes.get(written, offset)
        return self._position(offset)

    @staticmethod
    def _written_name(element: etree._Element, attribute: str) -> str:
        q = etree.QName(attribute)
        if q.namespace is None:
            return q.localname
        prefix = next((p for p, ns in element.nsmap.items() if ns == q.namespace and p), None)
        return f"{prefix}:{q.localname}" if prefix else q.localname

    def element_at(self, line: int | None, col: int | None) -> etree._Element | None:
        """The element that starts at (line, col), as recorded in the model's ``Located``."""
        return self._by_position.get((line, col))

    def located(self, element: etree._Element) -> dict[str, int | None]:
        line, col = self.where(element)
        return {"line": line, "col": col}

    def problem(self, element: etree._Element, message: str, attribute: str | None = None) -> Problem:
        line, col = self.where(element, attribute)
        return Problem(file=self.path, line=line, col=col, message=message)


def read_document(path: str | Path) -> Document:
    """Parse a file (no network, no entity expansion); malformed XML raises :class:`SpecError` with its place."""
    path = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise SpecError([Problem(file=path, message=f"cannot read the file: {exc.strerror or exc}")]) from exc
    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False)
    try:
        root = etree.fromstring(data, parser)
    except etree.XMLSyntaxError as exc:
        # Only the first error: libxml2 stops there, and what it logs after (each enclosing tag
        # "mismatched") follows from it.
        first = next((e for e in parser.error_log if e.level >= etree.ErrorLevels.ERROR), None)
        line, col, message = (first.line, first.column, first.message) if first else (exc.lineno, None, exc.msg)
        problem = Problem(file=path, line=line, col=col or None, message=f"XML syntax error: {message}")
        raise SpecError([problem]) from exc
    encoding = (root.getroottree().docinfo.encoding or "utf-8").lower()
    text = data.decode("utf-8-sig" if encoding in ("utf-8", "utf8") else encoding, errors="replace")
    return Document(path, root, text)


def load_spec(path: str | Path) -> OrganisationSpec:
    """Validate the file and build its specification; raises :class:`SpecError` listing every problem."""
    from institution.spec.validate import validate  # validate builds with this module: import here, not at the top

    spec, problems = validate(path)
    if problems or spec is None:
        raise SpecError(problems)
    return spec


def build_spec(doc: Document) -> tuple[OrganisationSpec, list[Problem]]:
    """The specification of a schema-valid document, and the problems the model could not have kept."""
    builder = _Builder(doc)
    return builder.spec(), builder.problems


def _bool(value: str | None, default: bool = False) -> bool:
    return default if value is None else value.strip() in ("true", "1")


def _int(value: str | None) -> int | None:
    return None if value is None or not value.strip() else int(value)


def _cardinality(element: etree._Element, min_default: int = 0) -> Cardinality:
    """Moise's reading: absent ``min`` is 0 (unless said otherwise), absent ``max`` is unbounded."""
    low = _int(element.get("min"))
    return Cardinality(min=min_default if low is None else low, max=_int(element.get("max")))


def split_goal_id(declared: str) -> tuple[str, list[str]]:
    """``mp(X,Y)`` -> (``mp``, [``X``, ``Y``]); ``g1`` -> (``g1``, [])."""
    m = _GOAL_WITH_ARGS.match(declared)
    if not m:
        return declared.strip(), []
    return m.group(1), [a.strip() for a in m.group(2).split(",") if a.strip()]


class _Builder:
    """Walks a schema-valid tree once, part by part; collects what the model cannot hold as problems."""

    def __init__(self, doc: Document):
        self.doc = doc
        self.problems: list[Problem] = []
        self.role_ids: set[str] = set()  # known once <role-definitions> is read, before the groups

    def _children(self, element: etree._Element | None, *path: str) -> list[etree._Element]:
        """Direct children along a path of Moise local names (``"roles", "role"``); empty if absent."""
        level = [] if element is None else [element]
        for local in path:
            level = [c for e in level for c in e.iterchildren(moise(local))]
        return level

    def _child(self, element: etree._Element | None, local: str) -> etree._Element | None:
        found = self._children(element, local)
        return found[0] if found else None

    def _duplicate(self, element: etree._Element, kind: str, key: str, first: etree._Element) -> None:
        line, _ = self.doc.where(first)
        self.problems.append(
            self.doc.problem(element, f"duplicate {kind} '{key}' (first on line {line}); rename or remove one", "id")
        )

    # -- the whole ------------------------------------------------------------------------------

    def spec(self) -> OrganisationSpec:
        root = self.doc.root
        contextual = root.find(robotopia("contextual-specification"))
        return OrganisationSpec(
            id=root.get("id") or Path(self.doc.path).stem,
            os_version=root.get("os-version", "0.8"),
            source=self.doc.path,
            structural=self.structural(self._child(root, "structural-specification")),
            functional=self.functional(self._child(root, "functional-specification")),
            contextual=self.contextual(contextual),
            normative=self.normative(self._child(root, "normative-specification")),
        )

    # -- SS ---------------------------------------------------------------------------------------

    def structural(self, ss: etree._Element | None) -> StructuralSpec:
        if ss is None:
            return StructuralSpec()
        roles: dict[str, RoleDef] = {}
        seen: dict[str, etree._Element] = {}
        for element in self._children(ss, "role-definitions", "role"):
            rid = element.get("id")
            if rid in seen:
                self._duplicate(element, "role", rid, seen[rid])
                continue
            seen[rid] = element
            parents = [e.get("role", "") for e in self._children(element, "extends")]
            roles[rid] = RoleDef(id=rid, extends=parents, **self.doc.located(element))
        if SOC not in roles and any(SOC in r.extends for r in roles.values()):
            roles[SOC] = RoleDef(id=SOC, abstract=True)
        self.role_ids = set(roles) | {SOC}
        group = self._child(ss, "group-specification")
        return StructuralSpec(
            roles=roles,
            link_types=[e.get("id") for e in self._children(ss, "link-types", "link-type")],
            root=None if group is None else self.group(group)[0],
            **self.doc.located(ss),
        )

    def group(self, element: etree._Element) -> tuple[GroupSpec, Cardinality | None]:
        """A group and, if its formation constraints name it, the cardinality it gives itself."""
        slots = [
            RoleSlot(role=e.get("id", ""), cardinality=_cardinality(e), **self.doc.located(e))
            for e in self._children(element, "roles", "role")
        ]
        subgroups = []
        for sub in self._children(element, "subgroups", "group-specification"):
            spec, own = self.group(sub)
            subgroups.append(SubGroup(group=spec, cardinality=own or _cardinality(sub), **self.doc.located(sub)))
        for include in self._children(element, "subgroups", "include-group-specification"):
            self.problems.append(self.doc.problem(
                include, "include-group-specification is not supported: copy the included "
                "group-specification into <subgroups>"))
        own = None
        for card in self._children(element, "formation-constraints", "cardinality"):
            own = self._formation_cardinality(element, card, slots, subgroups) or own
        links = [
            Link(source=e.get("from", ""), target=e.get("to", ""), type=e.get("type", ""),
                 scope=e.get("scope", "intra-group"), bidirectional=_bool(e.get("bi-dir")),
                 extends_subgroups=_bool(e.get("extends-subgroups")), **self.doc.located(e))
            for e in self._children(element, "links", "link")
        ]
        compatibilities = [
            Compatibility(a=e.get("from"), b=e.get("to"), scope=e.get("scope", "intra-group"),
                          bidirectional=_bool(e.get("bi-dir")), extends_subgroups=_bool(e.get("extends-subgroups")),
                          **self.doc.located(e))
            for e in self._children(element, "formation-constraints", "compatibility")
        ]
        low, high = _int(element.get(robotopia("min-agents"))), _int(element.get(robotopia("max-agents")))
        agents = None if low is None and high is None else Cardinality(min=low or 0, max=high)
        group = GroupSpec(id=element.get("id"), roles=slots, subgroups=subgroups, links=links,
                          compatibilities=compatibilities, agents=agents, **self.doc.located(element))
        return group, own

    def _formation_cardinality(self, group: etree._Element, card: etree._Element, slots: list[RoleSlot],
                               subgroups: list[SubGroup]) -> Cardinality | None:
        """Apply ``<cardinality object= id=>`` to a role slot or sub-group (Moise: it overrides min/max there).

        Returns the cardinality when it is the group's own (``object="group"`` naming itself).
        """
        value, target, gid = _cardinality(card), card.get("id"), group.get("id")
        if value.max is not None and value.min > value.max:
            self.problems.append(self.doc.problem(
                card, f"cardinality of {card.get('object')} '{target}' has min {value.min} > max {value.max}", "min"))
            return None
        if card.get("object") == "role":
            for i, slot in enumerate(slots):
                if slot.role == target:
                    slots[i] = slot.model_copy(update={"cardinality": value})
            if target not in self.role_ids:
                self.problems.append(self.doc.problem(
                    card, f"cardinality names role '{target}', which is not defined in <role-definitions>", "id"))
            return None  # a defined role the group does not list: see IGNORED_MOISE
        if target == gid:
            return value
        for i, sub in enumerate(subgroups):
            if sub.group.id == target:
                subgroups[i] = sub.model_copy(update={"cardinality": value})
                return None
        self.problems.append(self.doc.problem(
            card, f"cardinality names group '{target}', which is not a sub-group of '{gid}'", "id"))
        return None

    # -- SF ---------------------------------------------------------------------------------------

    def functional(self, fs: etree._Element | None) -> FunctionalSpec:
        if fs is None:
            return FunctionalSpec()
        schemes: dict[str, Scheme] = {}
        seen: dict[str, etree._Element] = {}
        missions_seen: dict[str, etree._Element] = {}
        for element in self._children(fs, "scheme"):
            sid = element.get("id") or f"scheme{len(seen) + 1}"
            if sid in seen:
                self._duplicate(element, "scheme", sid, seen[sid])
                continue
            seen[sid] = element
            missions: dict[str, Mission] = {}
            for m in self._children(element, "mission"):
                mid = m.get("id")
                if mid in missions_seen:  # norms name missions without their scheme: ids are global
                    self._duplicate(m, "mission", mid, missions_seen[mid])
                    continue
                missions_seen[mid] = m
                missions[mid] = Mission(id=mid, cardinality=_cardinality(m),
                                        goals=[g.get("id") for g in self._children(m, "goal")],
                                        **self.doc.located(m))
            schemes[sid] = Scheme(id=sid, root=self.goal(self._child(element, "goal")), missions=missions,
                                  **self.doc.located(element))
        return FunctionalSpec(schemes=schemes, **self.doc.located(fs))

    def goal(self, element: etree._Element) -> Goal:
        gid, args = split_goal_id(element.get("id"))
        args += [a.get("id") for a in self._children(element, "argument")]
        plan_element = self._child(element, "plan")
        plan = None
        if plan_element is not None:
            plan = Plan(operator=plan_element.get("operator"),
                        goals=[self.goal(g) for g in self._children(plan_element, "goal")],
                        **self.doc.located(plan_element))
        return Goal(id=gid, args=args, description=element.get("ds"), min=_int(element.get("min")),
                    ttf=element.get("ttf"), plan=plan, implementation=element.get(robotopia("implementation")),
                    **self.doc.located(element))

    # -- SC ---------------------------------------------------------------------------------------

    def contextual(self, sc: etree._Element | None) -> ContextualSpec:
        if sc is None:
            return ContextualSpec()
        return ContextualSpec(scenes=[self.scene(s) for s in sc.iterchildren(robotopia("scene"))],
                              **self.doc.located(sc))

    def scene(self, element: etree._Element) -> Scene:
        contexts = [
            Context(id=c.get("id"), initial=_bool(c.get("initial")), final=_bool(c.get("final")),
                    scenes=[self.scene(s) for s in c.iterchildren(robotopia("scene"))], **self.doc.located(c))
            for c in element.iterchildren(robotopia("context"))
        ]
        transitions = [
            Transition(id=t.get("id"), source=t.get("from"), target=t.get("to"),
                       interrupt=_bool(t.get("interrupt")), **self.doc.located(t))
            for t in element.iterchildren(robotopia("transition"))
        ]
        return Scene(id=element.get("id"), contexts=contexts, transitions=transitions, **self.doc.located(element))

    # -- SN ---------------------------------------------------------------------------------------

    def normative(self, ns: etree._Element | None) -> NormativeSpec:
        if ns is None:
            return NormativeSpec()
        norms = [
            Norm(id=e.get("id"), type=e.get("type"), role=e.get("role"), mission=e.get("mission"),
                 context=e.get(robotopia("context")), condition=e.get("condition"),
                 time_constraint=e.get("time-constraint"), **self.doc.located(e))
            for e in self._children(ns, "norm")
        ]
        return NormativeSpec(norms=norms, **self.doc.located(ns))
