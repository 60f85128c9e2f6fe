<?xml version="1.0" encoding="UTF-8"?>
<!--
  Heterogeneous navigation (thesis §7.5 and Annex C): two multi-robot systems in the same world at the
  same time, each a triangle formation of three robots (nav-formation.xml) with its own leader, mission
  and goal, run by the same code: "exécuter en même temps et avec les mêmes codes sources, deux mêmes
  systèmes au même moment". Each leader navigates in supervised planning / re-planning mode with
  reactive avoidance of unexpected obstacles (aON-A / oAN-A, aON-B / oAN-B) and generates its followers'
  positions; the followers chase those positions reactively.

  Choices (the annex's figures carry the details the text lost):
  * one supervisor for both formations (the thesis' single rSupervisor), in the root group "fleet";
    each formation is a sub-group (formationA, formationB) with its own leader and follower roles.
    The roles are distinct per formation (rLeader-A, rFollower-A, ...) rather than one formation group
    instantiated twice, because the norms bind roles to scenes: the scene of formation A must bind
    only A's robots, which a shared role could not say.
  * the supervisor's links to the robots are inter-group (it is in "fleet", they are in the
    formations); the robots of a formation talk within it (intra-group), and leaders talk to each other
    across formations (inter-group) so that the two systems can share the road.
  * the root scene sHeterogeneous runs the two formation scenes in parallel and ends once both have
    arrived (a join), as the root scenes of the other navigation files do.
-->
<organisational-specification id="nav-heterogeneous" os-version="1.1"
    xmlns="http://moise.sourceforge.net/os"
    xmlns:r="urn:robotopia:os">

    <structural-specification>
        <role-definitions>
            <role id="rSupervisor"/>
            <!-- rRobot is never played (no group lists it): it carries the links every robot role inherits -->
            <role id="rRobot"/>
            <role id="rLeader">     <extends role="rRobot"/> </role>
            <role id="rFollower">   <extends role="rRobot"/> </role>
            <role id="rLeader-A">   <extends role="rLeader"/> </role>
            <role id="rFollower-A"> <extends role="rFollower"/> </role>
            <role id="rLeader-B">   <extends role="rLeader"/> </role>
            <role id="rFollower-B"> <extends role="rFollower"/> </role>
        </role-definitions>

        <group-specification id="fleet">
            <roles>
                <role id="rSupervisor" min="1" max="1"/>
            </roles>
            <links>
                <!-- §4.1.1: authority only from the supervisor to the robots, here across groups -->
                <link from="rSupervisor" to="rRobot" type="authority"     scope="inter-group" bi-dir="false"/>
                <link from="rSupervisor" to="rRobot" type="communication" scope="inter-group" bi-dir="true"/>
                <!-- the two leaders share the world -->
                <link from="rLeader"     to="rLeader" type="communication" scope="inter-group" bi-dir="true"/>
            </links>
            <subgroups>
                <group-specification id="formationA" min="1" max="1">
                    <roles>
                        <role id="rLeader-A" min="1" max="1"/>
                        <role id="rFollower-A" min="2" max="2"/>
                    </roles>
                    <links>
                        <link from="rRobot" to="rRobot" type="communication" scope="intra-group" bi-dir="true"/>
                    </links>
                </group-specification>
                <group-specification id="formationB" min="1" max="1">
                    <roles>
                        <role id="rLeader-B" min="1" max="1"/>
                        <role id="rFollower-B" min="2" max="2"/>
                    </roles>
                    <links>
                        <link from="rRobot" to="rRobot" type="communication" scope="intra-group" bi-dir="true"/>
                    </links>
                </group-specification>
            </subgroups>
            <!-- no <compatibility>: every role needs an agent of its own -->
        </group-specification>
    </structural-specification>

    <functional-specification>
        <!-- the scheme of nav-formation.xml; the missions' maxima count both formations -->
        <scheme id="schNavigation">
            <goal id="gRoot" ds="the navigation: the supervisor is created, the robots wait for it, then all work">
                <plan operator="sequence">
                    <goal id="gCreateSupervisor" ds="create and initialise the supervisor agent" r:implementation="institution.goals:CreateSupervisor"/>
                    <goal id="gWaitSupervisor" ds="once ready, wait until the supervisor is created and initialised" r:implementation="institution.goals:WaitSupervisor"/>
                    <goal id="gNavigate" ds="every formation reaches its target without conflict">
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
                            <goal id="gFormation" ds="keep the formation: positions generated and allocated all along">
                                <plan operator="parallel">
                                    <goal id="gGenerateFormation" ds="generate the followers' positions in the formation from the leader's"/>
                                    <goal id="gAllocateTargets" ds="allocate the formation positions to the followers (dynamic, hierarchical, §3.3)"/>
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
            <!-- the two leaders plan; the followers do not -->
            <mission id="mPlanification" min="2" max="2">
                <goal id="gWaitSupervisor"/>
                <goal id="gPlanning"/>
                <goal id="gPlanTrajectory"/>
                <goal id="gSendTrajectory"/>
                <goal id="gFollowTrajectory"/>
            </mission>
            <!-- the four followers always, a leader on an unexpected obstacle -->
            <mission id="mReactif" min="1" max="6">
                <goal id="gReactive"/>
                <goal id="gAvoidObstacle"/>
                <goal id="gAttractionToTarget"/>
            </mission>
            <mission id="mFormation" min="2" max="6">
                <goal id="gFormation"/>
                <goal id="gGenerateFormation"/>
                <goal id="gAllocateTargets"/>
            </mission>
        </scheme>
    </functional-specification>

    <r:contextual-specification>
        <!-- the two formations of nav-formation.xml's sFormation, side by side -->
        <r:scene id="sHeterogeneous">
            <r:context id="Navigation" initial="true">
                <r:scene id="sFormation-A">
                    <r:context id="Formation" initial="true">
                        <r:scene id="sRobotLeader-A">
                            <r:context id="PlanningMode" initial="true"/>
                            <r:context id="ReactiveMode"/>
                            <r:context id="Arrived" final="true"/>
                            <r:transition id="aON-A"     from="PlanningMode" to="ReactiveMode"/>
                            <r:transition id="oAN-A"     from="ReactiveMode" to="PlanningMode"/>
                            <r:transition id="arrived-A" from="PlanningMode" to="Arrived"/>
                        </r:scene>
                        <r:scene id="sRobotFollowers-A">
                            <r:context id="ReactiveMode" initial="true"/>
                            <r:context id="Arrived" final="true"/>
                            <r:transition id="leaderArrived-A" from="ReactiveMode" to="Arrived"/>
                        </r:scene>
                    </r:context>
                    <r:context id="Done" final="true"/>
                    <r:transition id="goalReached-A" from="Formation" to="Done"/>
                </r:scene>
                <r:scene id="sFormation-B">
                    <r:context id="Formation" initial="true">
                        <r:scene id="sRobotLeader-B">
                            <r:context id="PlanningMode" initial="true"/>
                            <r:context id="ReactiveMode"/>
                            <r:context id="Arrived" final="true"/>
                            <r:transition id="aON-B"     from="PlanningMode" to="ReactiveMode"/>
                            <r:transition id="oAN-B"     from="ReactiveMode" to="PlanningMode"/>
                            <r:transition id="arrived-B" from="PlanningMode" to="Arrived"/>
                        </r:scene>
                        <r:scene id="sRobotFollowers-B">
                            <r:context id="ReactiveMode" initial="true"/>
                            <r:context id="Arrived" final="true"/>
                            <r:transition id="leaderArrived-B" from="ReactiveMode" to="Arrived"/>
                        </r:scene>
                    </r:context>
                    <r:context id="Done" final="true"/>
                    <r:transition id="goalReached-B" from="Formation" to="Done"/>
                </r:scene>
            </r:context>
            <r:context id="Done" final="true"/>
            <r:transition id="bothArrived" from="Navigation" to="Done"/>
        </r:scene>
    </r:contextual-specification>

    <normative-specification>
        <!-- the supervisor supervises both leaders as long as either formation navigates -->
        <norm id="NSupervision" type="obligation" role="rSupervisor" mission="mSupervision" r:context="sHeterogeneous/Navigation"/>
        <!-- formation A: the norms of nav-formation.xml, bound to A's roles and scenes -->
        <norm id="NFormationMode-A" type="obligation" role="rLeader-A" mission="mFormation" r:context="sFormation-A/Formation"/>
        <norm id="NPlanningMode-A" type="obligation" role="rLeader-A" mission="mPlanification" r:context="sRobotLeader-A/PlanningMode"/>
        <norm id="NReactiveMode-A" type="obligation" role="rLeader-A" mission="mReactif" r:context="sRobotLeader-A/ReactiveMode"/>
        <norm id="NReactiveMode-followers-A" type="obligation" role="rFollower-A" mission="mReactif" r:context="sRobotFollowers-A/ReactiveMode"/>
        <norm id="NFormationMode-followers-A" type="obligation" role="rFollower-A" mission="mFormation" r:context="sFormation-A/Formation"/>
        <!-- formation B: the same, bound to B's -->
        <norm id="NFormationMode-B" type="obligation" role="rLeader-B" mission="mFormation" r:context="sFormation-B/Formation"/>
        <norm id="NPlanningMode-B" type="obligation" role="rLeader-B" mission="mPlanification" r:context="sRobotLeader-B/PlanningMode"/>
        <norm id="NReactiveMode-B" type="obligation" role="rLeader-B" mission="mReactif" r:context="sRobotLeader-B/ReactiveMode"/>
        <norm id="NReactiveMode-followers-B" type="obligation" role="rFollower-B" mission="mReactif" r:context="sRobotFollowers-B/ReactiveMode"/>
        <norm id="NFormationMode-followers-B" type="obligation" role="rFollower-B" mission="mFormation" r:context="sFormation-B/Formation"/>
    </normative-specification>
</organisational-specification>
