"""Organisations whose optimum is known, built by hand (tests, bench and docs share them).

``house_group()`` reproduces the Moise house-building group
(``jacamo_house-building_house-os.xml``): one ``house_owner`` [1,1] and eight company roles
extending ``building_company`` (``bricklayer`` [1,2], the others [1,1]), with
``building_company <-> building_company`` compatible (intra-group). ``houses(k)`` puts k of
them under a root group ``houses`` (sub-group cardinality k..k).

Optimum, by hand: in one house the owner is compatible with nothing, the eight company
roles with each other (through their parent) — 2 agents. For k houses, reading "group":
instances never conflict, so the same 2 agents serve every house — 2. Reading "global":
``house_owner`` is not compatible with itself, so each house has its own owner, while the
company roles (of every house) are pairwise compatible, so one company agent does them all
— k + 1.
"""

from __future__ import annotations

from collections.abc import Sequence

from institution.spec.model import (
    Cardinality,
    Compatibility,
    GroupSpec,
    RoleDef,
    RoleSlot,
    StructuralSpec,
    SubGroup,
)

# -- builders: an organisation in a few lines -------------------------------------------------


def slot(role: str, lo: int, hi: int | None | str = "=") -> RoleSlot:
    """Role ``role`` with cardinality ``lo..hi`` (``hi`` defaults to ``lo``; ``None`` is unbounded)."""
    return RoleSlot(role=role, cardinality=Cardinality(min=lo, max=lo if hi == "=" else hi))


def group(gid: str, slots: Sequence[RoleSlot], compat: Sequence[tuple[str, str]] = (),
          subgroups: Sequence[SubGroup] = (), **kw: object) -> GroupSpec:
    """A group; ``compat`` pairs become Compatibility(a, b, **kw)."""
    return GroupSpec(id=gid, roles=list(slots), subgroups=list(subgroups),
                     compatibilities=[Compatibility(a=a, b=b, **kw) for a, b in compat])


def sub(g: GroupSpec, lo: int, hi: int | None) -> SubGroup:
    return SubGroup(group=g, cardinality=Cardinality(min=lo, max=hi))


def spec(root: GroupSpec, parents: dict[str, list[str]] | None = None) -> StructuralSpec:
    """A structural spec declaring every role ``root`` uses (and ``parents``' roles), with those parents."""
    parents = parents or {}
    names = {s.role for g in root.walk() for s in g.roles} | set(parents) | {p for ps in parents.values() for p in ps}
    return StructuralSpec(roles={r: RoleDef(id=r, extends=parents.get(r, [])) for r in sorted(names)}, root=root)


# -- the Moise house-building group ------------------------------------------------------------

COMPANY = ["site_prep_contractor", "bricklayer", "roofer", "window_fitter", "door_fitter", "plumber",
           "electrician", "painter"]


def house_roles() -> dict[str, RoleDef]:
    roles = {"house_owner": RoleDef(id="house_owner"), "building_company": RoleDef(id="building_company")}
    roles |= {r: RoleDef(id=r, extends=["building_company"]) for r in COMPANY}
    return roles


def house_group_spec() -> GroupSpec:
    slots = [RoleSlot(role="house_owner", cardinality=Cardinality(min=1, max=1))]
    slots += [RoleSlot(role=r, cardinality=Cardinality(min=1, max=2 if r == "bricklayer" else 1)) for r in COMPANY]
    return GroupSpec(id="house_group", roles=slots,
                     compatibilities=[Compatibility(a="building_company", b="building_company")])


def house_group() -> StructuralSpec:
    return StructuralSpec(roles=house_roles(), root=house_group_spec())


def houses(k: int) -> StructuralSpec:
    root = GroupSpec(id="houses", subgroups=[SubGroup(group=house_group_spec(), cardinality=Cardinality(min=k, max=k))])
    return StructuralSpec(roles=house_roles(), root=root)


def house_optimum(k: int, reading: str) -> int:
    return 2 if reading == "group" else k + 1
