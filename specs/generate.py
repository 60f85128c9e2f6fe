"""Write the navigation organisation for N robots: one role, one scene and its norms per robot, from one template.

The thesis' organisations name a role per robot (rRobot-1 .. rRobot-3), each with its own scene
(sRobot-N) and norms. For a fleet that is repetitive, so this writes it, for a navigation mode:

* ``prp`` (nav-prp.xml): PlanningMode, ReactiveMode, Arrived; aONN, oANN, arrivedN; norms
  NPlanningMode-N, NReactiveMode-N;
* ``centralised`` (nav-centralised.xml): PlanningMode, ReplanningMode (mission mCalc), Arrived;
  obstacleN, replannedN, arrivedN; norms NPlanningMode-N, NReplanningMode-N;
* ``distributed`` (nav-distributed.xml): ReactiveMode, Arrived; arrivedN; norm NReactiveMode-N, and a
  supervisor that only runs the institution (no gSupervise).

::

    python specs/generate.py --robots 20 --id nav-warehouse > specs/nav-warehouse.xml
    python specs/generate.py --robots 8 --mode centralised --id nav-centralised-8

``tests/test_specs_generated.py`` checks that the file in the tree is what this writes.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

TEMPLATE = """<?xml version="1.0" encoding="UTF-8"?>
<!--
{comment}
-->
<organisational-specification id="{id}" os-version="1.1"
    xmlns="http://moise.sourceforge.net/os"
    xmlns:r="urn:robotopia:os">

    <structural-specification>
        <role-definitions>
            <role id="rSupervisor"/>
            <role id="rRobot"/>
{roles}
        </role-definitions>

        <group-specification id="team">
            <roles>
                <role id="rSupervisor" min="1" max="1"/>
{group_roles}
            </roles>
            <links>
                <link from="rSupervisor" to="rRobot" type="authority"     scope="intra-group" bi-dir="false"/>
                <link from="rSupervisor" to="rRobot" type="communication" scope="intra-group" bi-dir="true"/>
                <link from="rRobot"      to="rRobot" type="communication" scope="intra-group" bi-dir="true"/>
            </links>
        </group-specification>
    </structural-specification>

    <functional-specification>
        <scheme id="schNavigation">
            <goal id="gRoot" ds="the navigation: the supervisor is created, the robots wait for it, then all work">
                <plan operator="sequence">
                    <goal id="gCreateSupervisor" ds="create and initialise the supervisor agent" r:implementation="institution.goals:CreateSupervisor"/>
                    <goal id="gWaitSupervisor" ds="once ready, wait until the supervisor is created and initialised" r:implementation="institution.goals:WaitSupervisor"/>
                    <goal id="gNavigate"{navigate_min} ds="every robot reaches its target without conflict">
                        <plan operator="parallel">
{navigate}
                        </plan>
                    </goal>
                </plan>
            </goal>

{missions}
        </scheme>
    </functional-specification>

    <r:contextual-specification>
        <r:scene id="sSupervision">
            <r:context id="life" initial="true" final="true"/>
        </r:scene>
        <r:scene id="{root_scene}">
            <r:context id="Navigation" initial="true">
{scenes}
            </r:context>
            <r:context id="Done" final="true"/>
            <r:transition id="allArrived" from="Navigation" to="Done"/>
        </r:scene>
    </r:contextual-specification>

    <normative-specification>
        <norm id="NSupervision" type="obligation" role="rSupervisor" mission="mSupervision" r:context="sSupervision/life"/>
{norms}
    </normative-specification>
</organisational-specification>
"""

# -- the goals of gNavigate's parallel plan -------------------------------------------------------------

SUPERVISE = """                            <goal id="gSupervise" ds="check the trajectories sent, change speeds to avoid conflicts, authorise them"/>"""

PLANNING = """                            <goal id="gPlanning" ds="plan a trajectory, have it authorised, follow it">
                                <plan operator="sequence">
                                    <goal id="gPlanTrajectory" ds="plan a trajectory to the target"/>
                                    <goal id="gSendTrajectory" ds="send it to the supervisor and wait for its authorisation"/>
                                    <goal id="gFollowTrajectory" ds="follow the authorised trajectory at the speed given"/>
                                </plan>
                            </goal>"""

REACTIVE = """                            <goal id="gReactive" ds="navigate reactively: avoid obstacles while attracted to the target">
                                <plan operator="parallel">
                                    <goal id="gAvoidObstacle" ds="avoid obstacles with the reactive controller"/>
                                    <goal id="gAttractionToTarget" ds="be attracted to the target"/>
                                </plan>
                            </goal>"""

REPLANNING = """                            <goal id="gReplanning" ds="re-plan from the current position, with the new obstacle">
                                <plan operator="sequence">
                                    <goal id="gUpdateObstacles" ds="get the current position and the updated obstacle list"/>
                                    <goal id="gCalculateTrajectory" ds="calculate a new trajectory from there"/>
                                </plan>
                            </goal>"""

# -- missions ------------------------------------------------------------------------------------------

M_SUPERVISION = """            <mission id="mSupervision" min="1" max="1">
                <goal id="gRoot"/>
                <goal id="gCreateSupervisor"/>
                <goal id="gSupervise"/>
            </mission>"""

M_INSTITUTION = """            <mission id="mSupervision" min="1" max="1">
                <goal id="gRoot"/>
                <goal id="gCreateSupervisor"/>
            </mission>"""

M_PLANIFICATION = """            <mission id="mPlanification" min="1" max="{n}">
                <goal id="gWaitSupervisor"/>
                <goal id="gPlanning"/>
                <goal id="gPlanTrajectory"/>
                <goal id="gSendTrajectory"/>
                <goal id="gFollowTrajectory"/>
            </mission>"""

M_REACTIF = """            <mission id="mReactif" min="0" max="{n}">
                <goal id="gReactive"/>
                <goal id="gAvoidObstacle"/>
                <goal id="gAttractionToTarget"/>
            </mission>"""

M_REACTIF_ALONE = """            <mission id="mReactif" min="1" max="{n}">
                <goal id="gWaitSupervisor"/>
                <goal id="gReactive"/>
                <goal id="gAvoidObstacle"/>
                <goal id="gAttractionToTarget"/>
            </mission>"""

M_CALC = """            <mission id="mCalc" min="0" max="{n}">
                <goal id="gReplanning"/>
                <goal id="gUpdateObstacles"/>
                <goal id="gCalculateTrajectory"/>
            </mission>"""

# -- one robot's scene and norms --------------------------------------------------------------------------

SCENE = """                <r:scene id="sRobot-{i}">
                    <r:context id="PlanningMode" initial="true"/>
                    <r:context id="ReactiveMode"/>
                    <r:context id="Arrived" final="true"/>
                    <r:transition id="aON{i}"     from="PlanningMode" to="ReactiveMode"/>
                    <r:transition id="oAN{i}"     from="ReactiveMode" to="PlanningMode"/>
                    <r:transition id="arrived{i}" from="PlanningMode" to="Arrived"/>
                </r:scene>"""

NORMS = """        <norm id="NPlanningMode-{i}" type="obligation" role="rRobot-{i}" mission="mPlanification" r:context="sRobot-{i}/PlanningMode"/>
        <norm id="NReactiveMode-{i}" type="obligation" role="rRobot-{i}" mission="mReactif" r:context="sRobot-{i}/ReactiveMode"/>"""

SCENE_CENTRALISED = """                <r:scene id="sRobot-{i}">
                    <r:context id="PlanningMode" initial="true"/>
                    <r:context id="ReplanningMode"/>
                    <r:context id="Arrived" final="true"/>
                    <r:transition id="obstacle{i}"  from="PlanningMode" to="ReplanningMode"/>
                    <r:transition id="replanned{i}" from="ReplanningMode" to="PlanningMode"/>
                    <r:transition id="arrived{i}"   from="PlanningMode" to="Arrived"/>
                </r:scene>"""

NORMS_CENTRALISED = """        <norm id="NPlanningMode-{i}" type="obligation" role="rRobot-{i}" mission="mPlanification" r:context="sRobot-{i}/PlanningMode"/>
        <norm id="NReplanningMode-{i}" type="obligation" role="rRobot-{i}" mission="mCalc" r:context="sRobot-{i}/ReplanningMode"/>"""

SCENE_DISTRIBUTED = """                <r:scene id="sRobot-{i}">
                    <r:context id="ReactiveMode" initial="true"/>
                    <r:context id="Arrived" final="true"/>
                    <r:transition id="arrived{i}" from="ReactiveMode" to="Arrived"/>
                </r:scene>"""

NORMS_DISTRIBUTED = """        <norm id="NReactiveMode-{i}" type="obligation" role="rRobot-{i}" mission="mReactif" r:context="sRobot-{i}/ReactiveMode"/>"""

# -- the header comments ------------------------------------------------------------------------------

COMMENT_PRP = """  GENERATED by specs/generate.py (python specs/generate.py, {n} robots, id {id}): do not edit by hand.

  Planning - Reactive - re-Planning for {n} robots (thesis §5.4, §7.3; the same organisation as
  nav-prp.xml, which has three): supervised planning; on an unexpected obstacle a robot switches to
  reactive avoidance (aONN) without supervision, and once it is avoided (oANN) it plans again from
  where it is, supervised. One role per robot (rRobot-N, all extending rRobot, which carries the
  links), one scene per robot (sRobot-N) nested in the context Navigation, left by allArrived (a join)
  once every robot has arrived."""

COMMON = """ One role per robot (rRobot-N, all extending rRobot, which carries the
  links), one scene per robot (sRobot-N) nested in the context Navigation, left by allArrived (a join)
  once every robot has arrived."""

COMMENT_CENTRALISED = """  GENERATED by specs/generate.py (mode centralised, {n} robots, id {id}):
  do not edit by hand.

  Centralised navigation for {n} robots (thesis §5.2, §7.1; the same organisation as nav-centralised.xml,
  which has three): supervised planning; on an unexpected obstacle a robot re-plans from where it is with
  the obstacle added (obstacleN into ReplanningMode, mission mCalc), and the new trajectory is supervised
  again (replannedN back to PlanningMode); arrivedN once at the target.""" + COMMON

COMMENT_DISTRIBUTED = """  GENERATED by specs/generate.py (mode distributed, {n} robots, id {id}):
  do not edit by hand.

  Distributed navigation for {n} robots (thesis §5.3, §7.2; the same organisation as nav-distributed.xml,
  which has three): every robot navigates reactively, with no planning and no supervision of
  trajectories; the supervisor only runs the institution (no gSupervise). arrivedN once at the
  target.""" + COMMON


@dataclass(frozen=True)
class Mode:
    """What a navigation mode puts in the template (``{n}`` in missions is the number of robots)."""

    comment: str
    navigate_min: str
    navigate: tuple[str, ...]
    missions: tuple[str, ...]
    root_scene: str
    scene: str
    norms: str


MODES: dict[str, Mode] = {
    "prp": Mode(COMMENT_PRP, ' min="2"', (SUPERVISE, PLANNING, REACTIVE),
                (M_SUPERVISION, M_PLANIFICATION, M_REACTIF), "sPlanificationReactifReplanification", SCENE, NORMS),
    "centralised": Mode(COMMENT_CENTRALISED, ' min="2"', (SUPERVISE, PLANNING, REPLANNING),
                        (M_SUPERVISION, M_PLANIFICATION, M_CALC), "sPlanificationReplanification",
                        SCENE_CENTRALISED, NORMS_CENTRALISED),
    "distributed": Mode(COMMENT_DISTRIBUTED, "", (REACTIVE,), (M_INSTITUTION, M_REACTIF_ALONE), "sReactif",
                        SCENE_DISTRIBUTED, NORMS_DISTRIBUTED),
}


def organisation(n: int, id: str, mode: str = "prp") -> str:  # noqa: A002 - the organisation's id attribute
    """The organisation of navigation mode ``mode`` (:data:`MODES`) for robots 1..n, as XML text."""
    if n < 1:
        raise ValueError("need at least one robot")
    if mode not in MODES:
        raise ValueError(f"unknown navigation mode {mode!r} (known: {', '.join(MODES)})")
    m = MODES[mode]
    robots = range(1, n + 1)
    return TEMPLATE.format(
        comment=m.comment.format(n=n, id=id), id=id,
        roles="\n".join(f'            <role id="rRobot-{i}"> <extends role="rRobot"/> </role>' for i in robots),
        group_roles="\n".join(f'                <role id="rRobot-{i}" min="1" max="1"/>' for i in robots),
        navigate_min=m.navigate_min, navigate="\n".join(m.navigate),
        missions="\n".join(m.missions).format(n=n), root_scene=m.root_scene,
        scenes="\n".join(m.scene.format(i=i) for i in robots),
        norms="\n".join(m.norms.format(i=i) for i in robots))


def prp(n: int, spec_id: str) -> str:
    """The PRP organisation for robots 1..n, as XML text."""
    return organisation(n, spec_id, "prp")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, required=True, metavar="N")
    parser.add_argument("--mode", choices=list(MODES), default="prp", help="the navigation mode (default prp)")
    parser.add_argument("--id", default=None, help="the organisation's id (default nav-<MODE>-<N>)")
    args = parser.parse_args(argv)
    if args.robots < 1:
        parser.error("--robots must be at least 1")
    sys.stdout.write(organisation(args.robots, args.id or f"nav-{args.mode}-{args.robots}", args.mode))
    return 0


if __name__ == "__main__":
    sys.exit(main())
