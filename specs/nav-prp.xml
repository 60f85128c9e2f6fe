<?xml version="1.0" encoding="UTF-8"?>
<!--
  Centralised/distributed navigation, Planning - Reactive - re-Planning (thesis §5.4, §7.3, fig. 5.7,
  7.7): supervised planning as in nav-centralised.xml; on an unexpected obstacle a robot switches to
  reactive avoidance (transition aON, "Avoid Obstacle N", §7.3 t6) without supervision, and once it is
  avoided (oAN, "Obstacle Avoided N", t7) it plans again from where it is, supervised, under
  NPlanningMode (§5.4: "une deuxième planification en collaboration avec le superviseur").
  The thesis' N is the robot's number: robot 1's transitions are aON1 / oAN1 in its scene sRobot-1.

  Common to the four navigation files (specs/nav-*.xml): the mission names of chapters 4 and 5
  (mSupervision, mPlanification, mReactif, mFormation, mCalc; chapter 6 calls them mSupervisor, mPlan,
  mReact, mCalc), the norms of §4.1.4 (NSupervision, NPlanningMode, NReactiveMode, NFormationMode),
  one per robot role (NPlanningMode-1 binds rRobot-1); the thesis' mode scene (sReactif,
  sPlanificationReplanification, sPlanificationReactifReplanification, sFormation) is a root scene
  whose first context runs the robots' scenes in parallel, and which ends, by a transition that
  waits for them (a join), once every robot has arrived.
  mSuiviTrajectoire (trajectory following) is folded into mPlanification: a norm binds one mission
  and Moise missions cannot call each other, while the thesis' mPlanification "fait appel" to it.
  r:implementation names the GoalImplementation class each goal will have; the validator checks
  only that it is module:Class, the GoalManager refuses the file until the classes exist.
-->
<organisational-specification id="nav-prp" os-version="1.1"
    xmlns="http://moise.sourceforge.net/os"
    xmlns:r="urn:robotopia:os">

    <structural-specification>
        <role-definitions>
            <role id="rSupervisor"/>
            <!-- rRobot is never played (no group lists it): it carries the links every robot role inherits -->
            <role id="rRobot"/>
            <role id="rRobot-1"> <extends role="rRobot"/> </role>
            <role id="rRobot-2"> <extends role="rRobot"/> </role>
            <role id="rRobot-3"> <extends role="rRobot"/> </role>
        </role-definitions>

        <group-specification id="team">
            <roles>
                <role id="rSupervisor" min="1" max="1"/>
                <role id="rRobot-1" min="1" max="1"/>
                <role id="rRobot-2" min="1" max="1"/>
                <role id="rRobot-3" min="1" max="1"/>
            </roles>
            <links>
                <!-- §4.1.1: authority only from the supervisor to the robots -->
                <link from="rSupervisor" to="rRobot" type="authority"     scope="intra-group" bi-dir="false"/>
                <!-- §4.1.1: bilateral communication between all agents -->
                <link from="rSupervisor" to="rRobot" type="communication" scope="intra-group" bi-dir="true"/>
                <link from="rRobot"      to="rRobot" type="communication" scope="intra-group" bi-dir="true"/>
            </links>
            <!-- no <compatibility>: every role needs an agent of its own -->
        </group-specification>
    </structural-specification>

    <functional-specification>
        <scheme id="schNavigation">
            <!-- §4.1.2: "g1 || {g2 .. gp}" (g1, then the others in parallel) is sequence(g1, parallel(g2 .. gp)).
                 gRoot is the scheme's root ("sert à la création de l'agent superviseur"): it is in the
                 supervisor's mission and its first step creates the supervisor.
                 Reacting only happens on an unexpected obstacle: gNavigate needs min="2" of its sub-goals. -->
            <goal id="gRoot" ds="the navigation: the supervisor is created, the robots wait for it, then all work">
                <plan operator="sequence">
                    <goal id="gCreateSupervisor" ds="create and initialise the supervisor agent" r:implementation="institution.goals:CreateSupervisor"/>
                    <goal id="gWaitSupervisor" ds="once ready, wait until the supervisor is created and initialised" r:implementation="institution.goals:WaitSupervisor"/>
                    <goal id="gNavigate" min="2" ds="every robot reaches its target without conflict">
                        <plan operator="parallel">
                            <goal id="gSupervise" ds="check the trajectories sent, change speeds to avoid conflicts, authorise them"/>
                            <goal id="gPlanning" ds="plan a trajectory, have it authorised, follow it">
                                <plan operator="sequence">
                                    <goal id="gPlanTrajectory" ds="plan a trajectory to the target (A*-like planner, annex A)"/>
                                    <goal id="gSendTrajectory" ds="send it to the supervisor and wait for its authorisation"/>
                                    <goal id="gFollowTrajectory" ds="follow the authorised trajectory at the speed given"/>
                                </plan>
                            </goal>
                            <goal id="gReactive" ds="navigate reactively: avoid obstacles while attracted to the target">
                                <plan operator="parallel">
                                    <goal id="gAvoidObstacle" ds="avoid obstacles with the reactive controller"/>
                                    <goal id="gAttractionToTarget" ds="be attracted to the (possibly moving) target"/>
                                </plan>
                            </goal>
                        </plan>
                    </goal>
                </plan>
            </goal>

            <mission id="mSupervision" min="1" max="1">
                <goal id="gRoot"/>
                <goal id="gCreateSupervisor"/>
                <goal id="gSupervise"/>
            </mission>
            <!-- the three robots share the robot missions: at most one agent per robot role -->
            <mission id="mPlanification" min="1" max="3">
                <goal id="gWaitSupervisor"/>
                <goal id="gPlanning"/>
                <goal id="gPlanTrajectory"/>
                <goal id="gSendTrajectory"/>
                <goal id="gFollowTrajectory"/>
            </mission>
            <!-- only robots that meet an unexpected obstacle react: min="0" -->
            <mission id="mReactif" min="0" max="3">
                <goal id="gReactive"/>
                <goal id="gAvoidObstacle"/>
                <goal id="gAttractionToTarget"/>
            </mission>
        </scheme>
    </functional-specification>

    <r:contextual-specification>
        <!-- §4.1.4: NSupervision holds in sSupervision/life. The supervisor lives as long as the run:
             life is initial and final at once, so this scene never holds the end of the run back. -->
        <r:scene id="sSupervision">
            <r:context id="life" initial="true" final="true"/>
        </r:scene>

        <!-- the robots' scenes, in parallel: planning, reactive on an unexpected obstacle, planning again -->
        <r:scene id="sPlanificationReactifReplanification">
            <r:context id="Navigation" initial="true">
                <r:scene id="sRobot-1">
                    <r:context id="PlanningMode" initial="true"/>
                    <r:context id="ReactiveMode"/>
                    <r:context id="Arrived" final="true"/>
                    <r:transition id="aON1"     from="PlanningMode" to="ReactiveMode"/>
                    <r:transition id="oAN1"     from="ReactiveMode" to="PlanningMode"/>
                    <r:transition id="arrived1" from="PlanningMode" to="Arrived"/>
                </r:scene>
                <r:scene id="sRobot-2">
                    <r:context id="PlanningMode" initial="true"/>
                    <r:context id="ReactiveMode"/>
                    <r:context id="Arrived" final="true"/>
                    <r:transition id="aON2"     from="PlanningMode" to="ReactiveMode"/>
                    <r:transition id="oAN2"     from="ReactiveMode" to="PlanningMode"/>
                    <r:transition id="arrived2" from="PlanningMode" to="Arrived"/>
                </r:scene>
                <r:scene id="sRobot-3">
                    <r:context id="PlanningMode" initial="true"/>
                    <r:context id="ReactiveMode"/>
                    <r:context id="Arrived" final="true"/>
                    <r:transition id="aON3"     from="PlanningMode" to="ReactiveMode"/>
                    <r:transition id="oAN3"     from="ReactiveMode" to="PlanningMode"/>
                    <r:transition id="arrived3" from="PlanningMode" to="Arrived"/>
                </r:scene>
            </r:context>
            <r:context id="Done" final="true"/>
            <r:transition id="allArrived" from="Navigation" to="Done"/>
        </r:scene>
    </r:contextual-specification>

    <!-- §5.4: NSupervision, NPlanningMode (planning and re-planning, supervised), NReactiveMode (avoidance,
         not supervised) -->
    <normative-specification>
        <norm id="NSupervision" type="obligation" role="rSupervisor" mission="mSupervision" r:context="sSupervision/life"/>
        <norm id="NPlanningMode-1" type="obligation" role="rRobot-1" mission="mPlanification" r:context="sRobot-1/PlanningMode"/>
        <norm id="NReactiveMode-1" type="obligation" role="rRobot-1" mission="mReactif" r:context="sRobot-1/ReactiveMode"/>
        <norm id="NPlanningMode-2" type="obligation" role="rRobot-2" mission="mPlanification" r:context="sRobot-2/PlanningMode"/>
        <norm id="NReactiveMode-2" type="obligation" role="rRobot-2" mission="mReactif" r:context="sRobot-2/ReactiveMode"/>
        <norm id="NPlanningMode-3" type="obligation" role="rRobot-3" mission="mPlanification" r:context="sRobot-3/PlanningMode"/>
        <norm id="NReactiveMode-3" type="obligation" role="rRobot-3" mission="mReactif" r:context="sRobot-3/ReactiveMode"/>
    </normative-specification>
</organisational-specification>
