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

from institution.spec.model import (
    Cardinality, Compatibility, GroupSpec, RoleDef, RoleSlot, StructuralSpec, SubGroup,
)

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
