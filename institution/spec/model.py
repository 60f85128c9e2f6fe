"""The organisational specification as one typed object (thesis ch. 4 and 6, Annex B).

Four parts, each a pydantic model that serialises on its own (the Supervisor
sends the SS to the RoleManager, the SC to the ContextManager, the SF to the
GoalManager, and keeps the SN):

* :class:`StructuralSpec`  (SS) — roles with inheritance, recursive groups with
  role and sub-group cardinalities, links, compatibilities;
* :class:`FunctionalSpec`  (SF) — schemes: goal trees refined by plans
  (sequence / choice / parallel), missions;
* :class:`ContextualSpec`  (SC) — Robotopia's addition: scenes, recursive state
  machines of contexts, all scenes running in parallel;
* :class:`NormativeSpec`   (SN) — obligations / permissions binding a role to a
  mission, in a context.

Every element keeps the ``line`` / ``col`` it came from, so that a problem can
be reported as ``file:line:col``. Identifiers are plain strings; a goal
declared ``mp(X,Y)`` has the id ``mp`` (its arguments are kept in ``args``).
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field


class Located(BaseModel):
    """Where an element was written (1-based), when it came from a file."""

    model_config = ConfigDict(extra="forbid")

    line: int | None = None
    col: int | None = None


class Cardinality(BaseModel):
    """``min <= n <= max``; ``max=None`` is unbounded."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    min: int = 0
    max: int | None = None

    def admits(self, n: int) -> bool:
        return n >= self.min and (self.max is None or n <= self.max)


# -- structural specification -----------------------------------------------------------


class RoleDef(Located):
    id: str
    extends: list[str] = Field(default_factory=list)  # parent roles (Moise: <extends role=.../>)
    abstract: bool = False  # e.g. Moise's implicit "soc"; never assigned


LinkType = str  # "communication" | "authority" | "acquaintance" | user-defined link-type id
Scope = Literal["intra-group", "inter-group"]


class Link(Located):
    source: str  # role id (Moise: from)
    target: str  # role id (Moise: to)
    type: LinkType
    scope: Scope = "intra-group"
    bidirectional: bool = False
    extends_subgroups: bool = False


class Compatibility(Located):
    """Roles ``a`` and ``b`` may be played by one agent (Moise: <compatibility from to .../>)."""

    a: str
    b: str
    scope: Scope = "intra-group"
    bidirectional: bool = True
    extends_subgroups: bool = False


class RoleSlot(Located):
    """A role played in a group, with its cardinality there."""

    role: str
    cardinality: Cardinality = Cardinality()


class SubGroup(Located):
    """A group nested in another, with how many instances of it the parent has."""

    group: GroupSpec
    cardinality: Cardinality = Cardinality(min=1, max=1)


class GroupSpec(Located):
    """A group: its role slots, sub-groups, links and compatibilities.

    ``agents`` bounds the number of *distinct agents* playing at least one role in an
    instance of this group or of any of its sub-group instances, recursively (thesis
    §4.2.2, constraint (3): ``l_G <= A(X_G) + sum_i minA(X_Gi) <= h_G``). An agent that plays
    several roles there counts once. ``None`` (the default) is no bound; ``max=None`` no
    upper bound. Unlike :attr:`SubGroup.cardinality` (how many *instances* of a group, as
    in Moise), it counts agents. Written ``r:min-agents`` / ``r:max-agents`` on
    ``<group-specification>``.
    """

    id: str
    roles: list[RoleSlot] = Field(default_factory=list)
    subgroups: list[SubGroup] = Field(default_factory=list)
    links: list[Link] = Field(default_factory=list)
    compatibilities: list[Compatibility] = Field(default_factory=list)
    agents: Cardinality | None = None  # distinct agents in an instance and its sub-group instances

    def walk(self) -> list[GroupSpec]:
        """This group and every group nested in it, depth first."""
        out = [self]
        for sub in self.subgroups:
            out += sub.group.walk()
        return out


class StructuralSpec(Located):
    roles: dict[str, RoleDef] = Field(default_factory=dict)
    link_types: list[str] = Field(default_factory=list)
    root: GroupSpec | None = None


# -- functional specification -------------------------------------------------------------

PlanOperator = Literal["sequence", "choice", "parallel"]


class Plan(Located):
    operator: PlanOperator
    goals: list[Goal] = Field(default_factory=list)


class Goal(Located):
    id: str
    args: list[str] = Field(default_factory=list)  # mp(X,Y) -> id "mp", args ["X", "Y"]
    description: str | None = None  # Moise: ds
    min: int | None = None  # how many sub-goals must be achieved (Moise: min)
    ttf: str | None = None  # time to fulfil (Moise), e.g. "20 seconds"
    plan: Plan | None = None
    implementation: str | None = None  # Robotopia: "module:Class" of its GoalImplementation

    def walk(self) -> list[Goal]:
        out = [self]
        for sub in self.plan.goals if self.plan else []:
            out += sub.walk()
        return out


class Mission(Located):
    id: str
    cardinality: Cardinality = Cardinality(min=1, max=None)
    goals: list[str] = Field(default_factory=list)


class Scheme(Located):
    id: str
    root: Goal
    missions: dict[str, Mission] = Field(default_factory=dict)


class FunctionalSpec(Located):
    schemes: dict[str, Scheme] = Field(default_factory=dict)


# -- contextual specification (Robotopia) ----------------------------------------------------


class Context(Located):
    """A state of a scene. Entering it starts its nested scenes."""

    id: str
    initial: bool = False
    final: bool = False
    scenes: list[Scene] = Field(default_factory=list)


class Transition(Located):
    """A named, message-triggered move between two contexts of one scene (e.g. ``aON``, ``oAN``).

    Leaving a context that has nested scenes waits for all of them to be final
    (join), unless ``interrupt`` is set, which abandons them.
    """

    id: str
    source: str
    target: str
    interrupt: bool = False


class Scene(Located):
    id: str
    contexts: list[Context] = Field(default_factory=list)
    transitions: list[Transition] = Field(default_factory=list)


class ContextualSpec(Located):
    """Scenes that run in parallel; a context is named ``<scene>/<context>`` (scene ids are unique)."""

    scenes: list[Scene] = Field(default_factory=list)


# -- normative specification ------------------------------------------------------------------


class Norm(Located):
    id: str
    type: Literal["obligation", "permission"]
    role: str
    mission: str
    context: str | None = None  # Robotopia: "<scene>/<context>" in which the norm holds; None: always
    condition: str | None = None  # Moise's condition, kept verbatim
    time_constraint: str | None = None


class NormativeSpec(Located):
    norms: list[Norm] = Field(default_factory=list)


# -- the whole ----------------------------------------------------------------------------------


class OrganisationSpec(BaseModel):
    model_config = ConfigDict(extra="forbid")

    id: str
    os_version: str = "0.8"
    source: str | None = None  # the file it was read from
    structural: StructuralSpec = Field(default_factory=StructuralSpec)
    functional: FunctionalSpec = Field(default_factory=FunctionalSpec)
    contextual: ContextualSpec = Field(default_factory=ContextualSpec)
    normative: NormativeSpec = Field(default_factory=NormativeSpec)


SubGroup.model_rebuild()
Plan.model_rebuild()
Context.model_rebuild()
