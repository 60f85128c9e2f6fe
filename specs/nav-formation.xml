<?xml version="1.0" encoding="UTF-8"?>
<!--
  Navigation in formation (thesis §4.1.3 "La scène sFormation", §5.4 "Navigation en formation", §7.4):
  three robots in a triangle; the leader navigates in supervised planning / re-planning mode, with
  reactive avoidance of unexpected obstacles (aON, back to planning by oAN, "avec les mêmes consignes
  que la première fois"), and all along generates the followers' positions in the formation and
  allocates them (mFormation, gGenerateFormation); the followers navigate reactively towards their
  moving targets (mReactif, gAttractionToTarget) until the leader arrives.
  Roles: rLeader (1) and rFollower (2) instead of rRobot-1..3, because the followers are
  interchangeable and share one scene, sRobotFollowers (the thesis' two kinds of "agents/robots").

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
<organisational-specification id="nav-formation" os-version="1.1"
    xmlns="http://moise.sourceforge.net/os"
    xmlns:r="urn:robotopia:os">

    <structural-specification>
        <role-definitions>
            <role id="rSupervisor"/>
            <!-- rRobot is never played (no group lists it): it carries the links every robot role inherits -->
            <role id="rRobot"/>
            <role id="rLeader">   <extends role="rRobot"/> </role>
            <role id="rFollower"> <extends role="rRobot"/> </role>
        </role-definitions>

        <group-specification id="team">
            <roles>
                <role id="rSupervisor" min="1" max="1"/>
                <role id="rLeader" min="1" max="1"/>
                <role id="rFollower" min="2" max="2"/>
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
                 supervisor's mission and its first step creates the supervisor. -->
            <goal id="gRoot" ds="the navigation: the supervisor is created, the robots wait for it, then all work">
                <plan operator="sequence">
                    <goal id="gCreateSupervisor" ds="create and initialise the supervisor agent" r:implementation="institution.goals:CreateSupervisor"/>
                    <goal id="gWaitSupervisor" ds="once ready, wait until the supervisor is created and initialised" r:implementation="institution.goals:WaitSupervisor"/>
                    <goal id="gNavigate" ds="every robot reaches its target without conflict">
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
            <!-- the leader plans; the followers do not -->
            <mission id="mPlanification" min="1" max="1">
                <goal id="gWaitSupervisor"/>
                <goal id="gPlanning"/>
                <goal id="gPlanTrajectory"/>
                <goal id="gSendTrajectory"/>
                <goal id="gFollowTrajectory"/>
            </mission>
            <!-- the followers always, the leader on an unexpected obstacle -->
            <mission id="mReactif" min="1" max="3">
                <goal id="gReactive"/>
                <goal id="gAvoidObstacle"/>
                <goal id="gAttractionToTarget"/>
            </mission>
            <!-- the leader generates the positions; all take part in allocating them -->
            <mission id="mFormation" min="1" max="3">
                <goal id="gFormation"/>
                <goal id="gGenerateFormation"/>
                <goal id="gAllocateTargets"/>
            </mission>
        </scheme>
    </functional-specification>

    <r:contextual-specification>

        <!-- sFormation (fig. 4.8) contains the two scenes of the two kinds of robots, run in parallel while
             the formation navigates; goalReached waits for both to be final (a join).
             §4.1.4 binds NFormationMode to "sRobot{i}/Formation" and §5.4 NSupervision to "sFormation":
             the formation is generated during the leader's planning and its reactive avoidance alike, so the
             context Formation is the one of sFormation that spans both, rather than a mode of sRobotLeader.
             One leader: its transitions are aON / oAN without a number (the thesis' N). -->
        <r:scene id="sFormation">
            <r:context id="Formation" initial="true">
                <r:scene id="sRobotLeader">
                    <r:context id="PlanningMode" initial="true"/>
                    <r:context id="ReactiveMode"/>
                    <r:context id="Arrived" final="true"/>
                    <r:transition id="aON"     from="PlanningMode" to="ReactiveMode"/>
                    <r:transition id="oAN"     from="ReactiveMode" to="PlanningMode"/>
                    <r:transition id="arrived" from="PlanningMode" to="Arrived"/>
                </r:scene>
                <r:scene id="sRobotFollowers">
                    <r:context id="ReactiveMode" initial="true"/>
                    <r:context id="Arrived" final="true"/>
                    <r:transition id="leaderArrived" from="ReactiveMode" to="Arrived"/>
                </r:scene>
            </r:context>
            <r:context id="Done" final="true"/>
            <r:transition id="goalReached" from="Formation" to="Done"/>
        </r:scene>
    </r:contextual-specification>

    <normative-specification>
        <!-- leader: the four norms of fig. 5.9 (NSupervision concerns the supervisor, who supervises the leader) -->
        <norm id="NSupervision" type="obligation" role="rSupervisor" mission="mSupervision" r:context="sFormation/Formation"/>
        <norm id="NFormationMode" type="obligation" role="rLeader" mission="mFormation" r:context="sFormation/Formation"/>
        <norm id="NPlanningMode" type="obligation" role="rLeader" mission="mPlanification" r:context="sRobotLeader/PlanningMode"/>
        <norm id="NReactiveMode" type="obligation" role="rLeader" mission="mReactif" r:context="sRobotLeader/ReactiveMode"/>
        <!-- followers: two norms (fig. 5.11): reactive navigation, and their part in the dynamic allocation of
             the formation's positions (§3.3: each robot sends its distances to the targets) -->
        <norm id="NReactiveMode-followers" type="obligation" role="rFollower" mission="mReactif" r:context="sRobotFollowers/ReactiveMode"/>
        <norm id="NFormationMode-followers" type="obligation" role="rFollower" mission="mFormation" r:context="sFormation/Formation"/>
    </normative-specification>
</organisational-specification>
