"""The robot agent: an :class:`~institution.member.OrgMember` that drives one robot of the world.

Run it like any agent (``python -m agents run agents.robot:RobotAgent --name robot-1 ...``); its
config (JSON):

* ``start`` / ``goal``: poses ``{"x", "y", "theta"?}`` (the start is informative: the world places the
  robot from its scenario); ``radius``, ``v_max``, ``omega_max``; ``goal_tolerance`` [m] (0.3);
* ``wants``: the roles it offers to play (``OrgMember``); ``role_manager``, ``context_manager``,
  ``world`` (the world's agent name, ``"world"``; ``setup()`` waits for its presence, ``world_timeout`` s);
* ``arrival``: ``[{"scene", "transition"}]``, the transitions it asks the ContextManager for once at
  its goal (the thesis' ``arrivedN``);
* ``danger_distance`` / ``clear_distance`` [m]: the avoidance hysteresis of :mod:`control.selection`.

**The organisation decides, the control level executes.** The robot has no navigation mode of its
own: the missions the Supervisor orders (through ``OrgMember``) give it one (:data:`MISSION_MODES`,
``mReactif`` / ``mReact`` -> ``reactive``). With no mission it stays still (mode ``stop``).

**Lock-step.** The world publishes ``world/perception/<robot>`` after every step; the perception
carries the robot's own pose and ``step`` (the step the world waits for). For each perception the
robot answers exactly one command ``{"v", "omega", "step"}`` on ``world/cmd/<robot>``, zero when it
waits or has arrived, so the world's clock never waits for it. It sends one step-less zero command
in ``setup()``, once the world is present and before its own presence is declared, so that the step the world is waiting for when it
goes live is already answered.

**Reactive mode** (thesis §5.3; Annex A): :class:`control.selection.ActionSelector` picks
``attraction`` (potential-field attraction to the goal, :func:`control.potential.pursuit_command`)
or ``avoidance``: limit cycles (:mod:`control.limit_cycle`) around the nearest other robot that
hinders, always clockwise (two robots meeting head on, even mirror-symmetrically, then both turn left
and pass; with algorithm 3's ``s = sign(y_O)`` they mirror each other and lock), else around the
perceived obstacles and wall points (:class:`~control.limit_cycle.LimitCycleAvoider`). The goal
reached -> ``stop``, latched. The pure core is :class:`ReactiveDriver` (no I/O). The robot's pose is
the one its perception carries (the world's pose for that very step), so it needs no ``world/poses``.

Not in this slice: ``tracking`` (supervised planning: ``mPlanification`` / ``mPlan``) and
``follower`` (formations). A mission that asks for them is accepted but the robot stops and reports
``unsupported mode`` on the errors key.
"""

from __future__ import annotations

import asyncio
import json
from agents.behaviours import CyclicBehaviour, OneShotBehaviour
from agents.protocols import request
from agents.robot.reactive import ReactiveDriver
from institution.member import OrgMember
from institution.ontology import ObligationOrder, TransitionRequest
from world import keys as wkeys
from world.models import Perception as WorldPerception

#: Mission -> the navigation mode it imposes (thesis chapters 4-6 spell them both ways).
MISSION_MODES: dict[str, str] = {
    "mReactif": "reactive", "mReact": "reactive",
    "mPlanification": "tracking", "mPlan": "tracking",
    "mFormation": "follower",
}
#: The modes this slice drives; the others stop the robot.
SUPPORTED = frozenset({"reactive", "stop"})


class RobotAgent(OrgMember):
    async def setup(self) -> None:
        await super().setup()
        c = self.config
        goal = c.get("goal")
        self.context_manager = c.get("context_manager", "context-manager")
        self.world = c.get("world", "world")
        self.arrival = list(c.get("arrival", []))
        self.driver = ReactiveDriver(
            None if goal is None else (float(goal["x"]), float(goal["y"])),
            radius=float(c.get("radius", 0.2)), v_max=float(c.get("v_max", 1.0)),
            omega_max=float(c.get("omega_max", 2.0)), goal_tolerance=float(c.get("goal_tolerance", 0.3)),
            **{k: float(c[k]) for k in ("danger_distance", "clear_distance", "margin", "xi", "robot_margin") if k in c})
        self.mode = "stop"
        self.controller = "stop"
        self.arrived = False
        self.answered = -1  # the last step a command was sent for
        self.steps_driven = 0
        self._published_mode: str | None = None
        self._perceptions: asyncio.Queue[bytes] = asyncio.Queue()
        self._cmd_key = wkeys.command(self.run_id, self.name)
        self._subscription = self.bus.subscribe(
            wkeys.perception(self.run_id, self.name),
            lambda batch: [self._perceptions.put_nowait(payload) for _key, payload in batch])
        self.add_behaviour(_Drive(self))
        # The world's presence means it is subscribed to the commands: only then can the step-less command
        # (the answer to the step the world waits for when this robot goes live) be heard.
        await self.presence.wait_for(self.world, timeout=float(c.get("world_timeout", 30)))
        self._command(0.0, 0.0, None)
        self._publish_mode()

    async def takedown(self) -> None:
        self._subscription.undeclare()
        await super().takedown()

    # -- the organisation ------------------------------------------------------------

    async def on_mission(self, order: ObligationOrder) -> None:
        modes = {MISSION_MODES.get(m, "stop") for m in self.missions}
        mode = "reactive" if "reactive" in modes else next(iter(sorted(modes - {"stop"})), "stop")
        if mode not in SUPPORTED:
            self.report_error("unsupported-mode", f"mode {mode!r} (missions {sorted(self.missions)}) is not "
                                                  "driven yet: the robot stops")
        self.mode = mode if mode in SUPPORTED else "stop"
        self.log.info("missions %s -> mode %s", sorted(self.missions), self.mode)

    # -- the control loop ------------------------------------------------------------

    def _command(self, v: float, omega: float, step: int | None) -> None:
        self.bus.put(self._cmd_key, json.dumps({"v": v, "omega": omega, "step": step}).encode())

    def _publish_mode(self) -> None:
        shown = "arrived" if self.arrived else (self.controller if self.mode != "stop" else "waiting")
        if shown != self._published_mode:
            self._published_mode = shown
            self.bus.put(wkeys.mode(self.run_id, self.name), json.dumps({"mode": shown}).encode())

    def control(self, p: WorldPerception) -> tuple[float, float]:
        """One control period: the selected controller's bounded command for this perception."""
        if self.arrived or self.mode == "stop":
            self.controller = "stop"
            return 0.0, 0.0
        v, omega = self.driver.command(p, self.mode)
        self.controller = self.driver.controller
        if self.driver.arrived:
            self.arrived = True
            self.add_behaviour(_Arrive(self))
        return v, omega


class _Drive(CyclicBehaviour):
    """One command per perception (per lock-step step), in order; stale perceptions are skipped."""

    def __init__(self, robot: RobotAgent):
        super().__init__()
        self.robot = robot

    async def run(self) -> None:
        robot = self.robot
        payload = await robot._perceptions.get()
        while not robot._perceptions.empty():  # only the newest matters
            payload = robot._perceptions.get_nowait()
        p = WorldPerception.model_validate_json(payload)
        if p.step <= robot.answered:
            return
        v, omega = robot.control(p)
        robot.answered = p.step
        robot.steps_driven += 1
        robot._command(v, omega, p.step)
        robot._publish_mode()


class _Arrive(OneShotBehaviour):
    """At the goal: ask the ContextManager for the arrival transitions (e.g. ``arrived1``)."""

    def __init__(self, robot: RobotAgent):
        super().__init__()
        self.robot = robot

    async def run(self) -> None:
        robot = self.robot
        robot.log.info("arrived at the goal")
        for t in robot.arrival:
            await request(robot, robot.context_manager,
                          TransitionRequest(scene=t["scene"], transition=t["transition"],
                                            request_id=f"{robot.name}-{t['transition']}"), timeout=10)
