<?xml version="1.0" encoding="UTF-8"?>
<!--
  The example of thesis chapter 6 (§6.2, figures 6.2 to 6.5): three autonomous robots navigating in
  one environment in planning / re-planning mode, under a supervisor that resolves trajectory
  conflicts. Its XML figures did not survive in the text; what it says is followed:

  * SS (fig. 6.2): one role per robot, rRobot-1 .. rRobot-3, each with cardinality 1, and a
    supervision role rSupervisor, cardinality 1.
  * SF (fig. 6.3): four missions: mPlan (plan the trajectory and follow it), mCalc (re-plan when an
    unexpected obstacle is met), mReact (avoid the obstacle reactively, then ask for a new plan),
    mSupervisor (resolve conflicts between robots). gRoot and gWaitSupervisor come from §4.1.2.
  * SC (fig. 6.4): one scene per robot with its modes and the transitions between them, and the
    supervisor's scene sSupervision/life (§4.1.4).
  * SN (fig. 6.5): the norms of §4.1.4 and §5.4, one per robot and mode.

  Choices where the text is silent are explained next to them.
  Validate: python -m institution.spec.cli validate specs/chapter6-planning.xml
-->
<organisational-specification id="chapter6-planning" os-version="1.1"
    xmlns="http://moise.sourceforge.net/os"
    xmlns:r="urn:robotopia:os">

    <structural-specification>
        <role-definitions>
            <role id="rSupervisor"/>
            <!-- rRobot is never played (no group lists it): it carries the links every robot role
                 inherits, so that they are written once -->
            <role id="rRobot"/>
            <role id="rRobot-1"> <extends role="rRobot"/> </role>
            <role id="rRobot-2"> <extends role="rRobot"/> </role>
            <role id="rRobot-3"> <extends role="rRobot"/> </role>
        </role-definitions>

        <group-specification id="team">
            <roles>
                <role id="rSupervisor" min="1" max="1"/>
                <role id="rRobot-1"    min="1" max="1"/>
                <role id="rRobot-2"    min="1" max="1"/>
                <role id="rRobot-3"    min="1" max="1"/>
            </roles>
            <links>
                <!-- §4.1.1: authority only from the supervisor to the robots -->
                <link from="rSupervisor" to="rRobot" type="authority"     scope="intra-group" bi-dir="false"/>
                <!-- §4.1.1: bilateral communication between all agents -->
                <link from="rSupervisor" to="rRobot" type="communication" scope="intra-group" bi-dir="true"/>
                <link from="rRobot"      to="rRobot" type="communication" scope="intra-group" bi-dir="true"/>
            </links>
            <!-- no <compatibility>: each role needs an agent of its own (Moise: roles are incompatible
                 unless declared compatible), hence four agents -->
        </group-specification>
    </structural-specification>

    <functional-specification>
        <scheme id="schNavigation">
            <!-- §4.1.2: the parallel operator "g1 || {g2 .. gp}" (g1, then the others in parallel) is
                 written sequence(g1, parallel(g2 .. gp)). Re-planning and reacting only happen when an
                 obstacle is met, so gNavigate needs min="2" of its sub-goals: supervision and planning.
                 gRoot is the scheme's root goal ("sert à la création de l'agent superviseur", §4.1.2): it is in
                 the supervisor's mission, and its first step, gCreateSupervisor, creates the supervisor.
                 Only gCreateSupervisor names an implementation: the GoalManager achieves it; the robots' goals are
                 achieved by the agents committed to them, which report them (they will name their
                 GoalImplementation when those classes exist, as the nav-*.xml files do). -->
            <goal id="gRoot" ds="the navigation: the supervisor is created, the robots wait for it, then all work">
                <plan operator="sequence">
                    <goal id="gCreateSupervisor" ds="create and initialise the supervisor agent"
                          r:implementation="institution.goals:Achieved"/>
                    <goal id="gWaitSupervisor" ds="once ready, wait until the supervisor is created and initialised"/>
                    <goal id="gNavigate" min="2" ds="every robot reaches its target without conflict">
                        <plan operator="parallel">
                            <goal id="gSupervise" ds="check the trajectories sent, change speeds to avoid conflicts, authorise them"/>
                            <goal id="gPlanning" ds="plan a trajectory, have it authorised, follow it">
                                <plan operator="sequence">
                                    <goal id="gPlanTrajectory"   ds="plan a trajectory to the target"/>
                                    <goal id="gSendTrajectory"   ds="send it to the supervisor and wait for its authorisation"/>
                                    <goal id="gFollowTrajectory" ds="follow the authorised trajectory at the speed given"/>
                                </plan>
                            </goal>
                            <goal id="gReplanning" ds="re-plan from the current position, with the new obstacle">
                                <plan operator="sequence">
                                    <goal id="gUpdateObstacles"      ds="get the current position and the updated obstacle list"/>
                                    <goal id="gCalculateTrajectory"  ds="calculate a new trajectory and send it for planning"/>
                                </plan>
                            </goal>
                            <goal id="gReacting" ds="avoid the unexpected obstacle reactively, then ask for a new plan">
                                <plan operator="sequence">
                                    <goal id="gAvoidObstacle"    ds="avoid the obstacle with the reactive controller"/>
                                    <goal id="gRequestPlanning"  ds="ask for a new planning once the obstacle is avoided"/>
                                </plan>
                            </goal>
                        </plan>
                    </goal>
                </plan>
            </goal>

            <!-- the three robots share the robot missions: at most one agent per robot role -->
            <mission id="mSupervisor" min="1" max="1">
                <goal id="gRoot"/>
                <goal id="gCreateSupervisor"/>
                <goal id="gSupervise"/>
            </mission>
            <mission id="mPlan" min="1" max="3">
                <goal id="gWaitSupervisor"/>
                <goal id="gPlanning"/>
                <goal id="gPlanTrajectory"/>
                <goal id="gSendTrajectory"/>
                <goal id="gFollowTrajectory"/>
            </mission>
            <!-- only robots that meet an unexpected obstacle re-plan or react: min="0" -->
            <mission id="mCalc" min="0" max="3">
                <goal id="gReplanning"/>
                <goal id="gUpdateObstacles"/>
                <goal id="gCalculateTrajectory"/>
            </mission>
            <mission id="mReact" min="0" max="3">
                <goal id="gReacting"/>
                <goal id="gAvoidObstacle"/>
                <goal id="gRequestPlanning"/>
            </mission>
        </scheme>
    </functional-specification>

    <!-- Transition ids: the thesis writes aON "avoid obstacle N" and oAN "obstacle avoided N", N being
         the robot's number, so robot 1's are aON1 / oAN1 in its scene sRobot-1 (scenes are named after
         the roles rRobot-i). A transition is addressed by its scene, so the number is not needed for
         uniqueness; it keeps logs and messages unambiguous. -->
    <r:contextual-specification>
        <!-- §4.1.4: NSupervision holds in sSupervision/life. The supervisor lives as long as the run:
             life is initial and final at once, so this scene never holds the end of the run back;
             the run ends when every robot has arrived. -->
        <r:scene id="sSupervision">
            <r:context id="life" initial="true" final="true"/>
        </r:scene>

        <r:scene id="sRobot-1">
            <r:context id="PlanningMode" initial="true"/>
            <r:context id="ReactiveMode"/>
            <r:context id="ReplanningMode"/>
            <r:context id="Arrived" final="true"/>
            <r:transition id="aON1"       from="PlanningMode"   to="ReactiveMode"/>
            <r:transition id="oAN1"       from="ReactiveMode"   to="ReplanningMode"/>
            <r:transition id="replanned1" from="ReplanningMode" to="PlanningMode"/>
            <r:transition id="arrived1"   from="PlanningMode"   to="Arrived"/>
        </r:scene>

        <r:scene id="sRobot-2">
            <r:context id="PlanningMode" initial="true"/>
            <r:context id="ReactiveMode"/>
            <r:context id="ReplanningMode"/>
            <r:context id="Arrived" final="true"/>
            <r:transition id="aON2"       from="PlanningMode"   to="ReactiveMode"/>
            <r:transition id="oAN2"       from="ReactiveMode"   to="ReplanningMode"/>
            <r:transition id="replanned2" from="ReplanningMode" to="PlanningMode"/>
            <r:transition id="arrived2"   from="PlanningMode"   to="Arrived"/>
        </r:scene>

        <r:scene id="sRobot-3">
            <r:context id="PlanningMode" initial="true"/>
            <r:context id="ReactiveMode"/>
            <r:context id="ReplanningMode"/>
            <r:context id="Arrived" final="true"/>
            <r:transition id="aON3"       from="PlanningMode"   to="ReactiveMode"/>
            <r:transition id="oAN3"       from="ReactiveMode"   to="ReplanningMode"/>
            <r:transition id="replanned3" from="ReplanningMode" to="PlanningMode"/>
            <r:transition id="arrived3"   from="PlanningMode"   to="Arrived"/>
        </r:scene>
    </r:contextual-specification>

    <!-- §4.1.4 names the norms NSupervision, NPlanningMode, NReactiveMode (and NFormationMode, not used
         here); one per robot: NPlanningMode-1 binds rRobot-1. Chapter 6 separates re-planning (mCalc)
         from planning, so the re-planning context has its own norm, NReplanningMode-i (§5.4 counts it
         under NPlanningMode: "refaire une deuxième planification"). -->
    <normative-specification>
        <norm id="NSupervision"      type="obligation" role="rSupervisor" mission="mSupervisor" r:context="sSupervision/life"/>

        <norm id="NPlanningMode-1"   type="obligation" role="rRobot-1" mission="mPlan"  r:context="sRobot-1/PlanningMode"/>
        <norm id="NReactiveMode-1"   type="obligation" role="rRobot-1" mission="mReact" r:context="sRobot-1/ReactiveMode"/>
        <norm id="NReplanningMode-1" type="obligation" role="rRobot-1" mission="mCalc"  r:context="sRobot-1/ReplanningMode"/>

        <norm id="NPlanningMode-2"   type="obligation" role="rRobot-2" mission="mPlan"  r:context="sRobot-2/PlanningMode"/>
        <norm id="NReactiveMode-2"   type="obligation" role="rRobot-2" mission="mReact" r:context="sRobot-2/ReactiveMode"/>
        <norm id="NReplanningMode-2" type="obligation" role="rRobot-2" mission="mCalc"  r:context="sRobot-2/ReplanningMode"/>

        <norm id="NPlanningMode-3"   type="obligation" role="rRobot-3" mission="mPlan"  r:context="sRobot-3/PlanningMode"/>
        <norm id="NReactiveMode-3"   type="obligation" role="rRobot-3" mission="mReact" r:context="sRobot-3/ReactiveMode"/>
        <norm id="NReplanningMode-3" type="obligation" role="rRobot-3" mission="mCalc"  r:context="sRobot-3/ReplanningMode"/>
    </normative-specification>
</organisational-specification>
