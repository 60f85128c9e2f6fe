"""Which transition a robot asks for, read from the organisation (no I/O, nothing hard-coded).

A robot knows where it is in the contextual specification from the obligations it holds: each
comes from a norm, and a norm holds in a context ``scene/context``. When something happens to it,
it asks the ContextManager for a transition that leaves one of those contexts:

* ``"arrived"`` (at its goal; for a follower: its leader arrived) -> a transition to a *final*
  context (the thesis' ``arrivedN``, ``leaderArrived``);
* ``"blocked"`` (an unexpected obstacle ahead) -> a transition to a context where the norms give
  its role a mission of avoidance or re-planning (:func:`navigation_mode_of`: ``reactive`` / ``replanning``):
  ``aONN`` into ReactiveMode in the PRP spec, ``obstacleN`` into ReplanningMode in the centralised one;
* ``"cleared"`` (avoided, or re-planned) -> a transition to a context where its missions make it
  track a planned path again (``tracking``): ``oANN`` / ``replannedN`` back to PlanningMode.

Contexts that nest scenes are left by joins, which the Supervisor fires: they are never chosen.
When several transitions qualify, one whose id starts with the thesis' name of the event
(:data:`THESIS_NAMES`) wins, then document order. Change the spec, and the same robot asks for
other transitions, or for none (an event the spec has no transition for is simply not reported).
"""

from __future__ import annotations

from dataclasses import dataclass

from institution.spec.model import Context, OrganisationSpec, Scene, Transition

EVENTS = ("arrived", "blocked", "cleared")
#: The modes a transition for the event must lead to (``arrived``: a final context instead).
EVENT_MODES = {"blocked": {"reactive", "replanning", "follower"}, "cleared": {"tracking"}}

#: Mission -> the navigation mode it imposes (thesis chapters 4-6 spell them both ways).
MISSION_MODES: dict[str, str] = {
    "mReactif": "reactive", "mReact": "reactive",
    "mPlanification": "tracking", "mPlan": "tracking",
    "mCalc": "replanning",
    "mFormation": "formation",
}


def navigation_mode_of(missions: set[str], leader: bool = False) -> str:
    """The navigation mode missions impose: reactive avoidance pre-empts planning (it is what a spec
    switches to on an unexpected obstacle), a follower is reactive towards its slot, re-planning
    pre-empts tracking; no navigation mission: ``stop``."""
    modes = {MISSION_MODES.get(m) for m in missions}
    if "reactive" in modes:
        return "follower" if "formation" in modes and not leader else "reactive"
    for mode in ("replanning", "tracking"):
        if mode in modes:
            return mode
    return "stop"
THESIS_NAMES = {"arrived": ("arrived", "leaderArrived"), "blocked": ("aON", "obstacle"),
                "cleared": ("oAN", "replanned")}


@dataclass(frozen=True)
class Choice:
    scene: str
    transition: str
    target: str
    navigation_mode: str | None  # the navigation mode its missions will impose there (None for "arrived")


class Transitions:
    """The robot's reading of the SC and SN: contexts it is in (from norms), transitions out of them."""

    def __init__(self, spec: OrganisationSpec):
        self._norms = list(spec.normative.norms)
        self._norm_context = {n.id: n.context for n in self._norms if n.context}
        self._scenes: dict[str, Scene] = {}
        self._contexts: dict[tuple[str, str], Context] = {}
        for root in spec.contextual.scenes:
            self._index(root)

    def _index(self, scene: Scene) -> None:
        self._scenes[scene.id] = scene
        for c in scene.contexts:
            self._contexts[(scene.id, c.id)] = c
            for inner in c.scenes:
                self._index(inner)

    def contexts(self, norms: set[str]) -> set[tuple[str, str]]:
        """``(scene, context)`` in which the given norms hold (the robot's obligations' norms)."""
        out = set()
        for norm in norms:
            where = self._norm_context.get(norm)
            if where and "/" in where:
                scene, context = where.split("/", 1)
                out.add((scene, context))
        return out

    def choose(self, event: str, norms: set[str], roles: set[str] = frozenset(), leader: bool = False) -> Choice | None:
        """The transition to ask for on ``event`` (one of :data:`EVENTS`), or None if the spec has none.

        ``norms``: those of the obligations the robot holds; ``roles``: the roles it plays (which
        norms will hold for it after the transition)."""
        if event not in EVENTS:
            raise ValueError(f"unknown event {event!r}; expected one of {EVENTS}")
        held = {n.id: n for n in self._norms if n.id in norms}
        candidates: list[tuple[str, Transition, str | None]] = []
        for scene_id, context_id in sorted(self.contexts(norms)):
            context = self._contexts.get((scene_id, context_id))
            if context is None or context.scenes:
                continue  # unknown, or left by a join (the Supervisor's)
            for t in self._scenes[scene_id].transitions:
                target = self._contexts.get((scene_id, t.target))
                if t.source != context_id or t.interrupt or target is None:
                    continue
                if event == "arrived":
                    if target.final:
                        candidates.append((scene_id, t, None))
                    continue
                # The missions after it: those held elsewhere, plus the target's norms for its roles.
                after = {n.mission for n in held.values() if n.context != f"{scene_id}/{context_id}"}
                after |= {n.mission for n in self._norms if n.role in roles and n.context == f"{scene_id}/{t.target}"}
                navigation_mode = navigation_mode_of(after, leader)
                if navigation_mode in EVENT_MODES[event]:
                    candidates.append((scene_id, t, navigation_mode))
        if not candidates:
            return None
        named = [c for c in candidates if c[1].id.startswith(THESIS_NAMES[event])]
        scene_id, t, navigation_mode = (named or candidates)[0]
        return Choice(scene_id, t.id, t.target, navigation_mode)
