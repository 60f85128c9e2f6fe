"""Scenes: recursive state machines of contexts, all running in parallel (thesis ch. 6, SC).

A :class:`SceneMachine` is one scene: it sits in one context at a time and
moves on a named transition. Entering a context starts the scenes nested in
it (at their initial contexts); leaving it requires them all to be final
(*join*), unless the transition is an ``interrupt``, which abandons them. A
scene is final when its context is final and every scene nested there is too.

:class:`Contexts` runs every root scene of a contextual specification at once
and is what the ContextManager wraps: it applies transitions only when legal,
never twice for one request id, and keeps the log of every change.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from institution.spec.model import Context, ContextualSpec, Scene


class IllegalTransition(ValueError):
    """A transition that cannot be applied now; the message says why."""


@dataclass(frozen=True)
class Change:
    """One entry of the transition log. ``source``/``transition`` are None when a scene starts."""

    time: float
    scene: str
    source: str | None
    target: str | None  # None when a nested scene is abandoned by an interrupt
    transition: str | None
    sim_time: float | None = None  # the requester's simulated time, if it gave one


class SceneMachine:
    def __init__(self, scene: Scene):
        self.scene = scene
        self._contexts = {c.id: c for c in scene.contexts}
        initial = [c.id for c in scene.contexts if c.initial]
        if len(initial) != 1:
            raise ValueError(f"scene {scene.id!r} needs exactly one initial context, has {initial}")
        self.current = initial[0]
        self.nested: list[SceneMachine] = []
        self._transitions = {t.id: t for t in scene.transitions}

    @property
    def id(self) -> str:
        return self.scene.id

    @property
    def is_final(self) -> bool:
        return self._contexts[self.current].final and all(n.is_final for n in self.nested)

    def walk(self) -> list[SceneMachine]:
        """This machine and every nested machine now running, depth first."""
        out = [self]
        for nested in self.nested:
            out += nested.walk()
        return out

    def start(self, time: float) -> list[Change]:
        """Enter the initial context (and start what it nests)."""
        return [Change(time, self.id, None, self.current, None), *self._enter(self.current, time)]

    def _enter(self, context: str, time: float) -> list[Change]:
        self.nested = [SceneMachine(s) for s in self._contexts[context].scenes]
        changes: list[Change] = []
        for nested in self.nested:
            changes += nested.start(time)
        return changes

    def check(self, transition: str) -> None:
        """Raise :class:`IllegalTransition` unless ``transition`` can be applied now."""
        t = self._transitions.get(transition)
        if t is None:
            raise IllegalTransition(f"scene {self.id!r} has no transition {transition!r} "
                                    f"(it has {sorted(self._transitions)})")
        if t.source != self.current:
            raise IllegalTransition(f"transition {transition!r} of scene {self.id!r} leaves {t.source!r}, "
                                    f"but the scene is in {self.current!r}")
        if not t.interrupt:
            pending = [n.id for n in self.nested if not n.is_final]
            if pending:
                raise IllegalTransition(f"transition {transition!r} of scene {self.id!r} must wait: nested "
                                        f"scenes {pending} of context {self.current!r} are not final yet")

    def apply(self, transition: str, time: float) -> list[Change]:
        self.check(transition)
        t = self._transitions[transition]
        changes = [Change(time, n.id, n.current, None, None) for machine in self.nested for n in machine.walk()
                   if not n.is_final] if t.interrupt else []
        source, self.current = self.current, t.target
        changes.append(Change(time, self.id, source, t.target, transition))
        return changes + self._enter(t.target, time)


@dataclass
class Outcome:
    """What a transition request came to: applied now, or already applied before (same request id)."""

    applied: bool
    changes: list[Change]
    duplicate: bool = False


@dataclass
class Contexts:
    """Every root scene of a contextual specification, running in parallel."""

    spec: ContextualSpec
    roots: list[SceneMachine] = field(init=False)
    log: list[Change] = field(default_factory=list)
    _done: dict[str, Outcome] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.roots = [SceneMachine(s) for s in self.spec.scenes]

    def start(self, time: float) -> list[Change]:
        changes: list[Change] = []
        for root in self.roots:
            changes += root.start(time)
        self.log += changes
        return changes

    def machines(self) -> dict[str, SceneMachine]:
        """The scenes running now, by id (nested ones only while their parent context is current)."""
        return {m.id: m for root in self.roots for m in root.walk()}

    def current(self) -> dict[str, str]:
        """Scene id -> its current context, for every scene running now."""
        return {scene: machine.current for scene, machine in self.machines().items()}

    def active(self) -> set[str]:
        """``scene/context`` of every current context (what norms are conditioned on)."""
        return {f"{scene}/{context}" for scene, context in self.current().items()}

    @property
    def finished(self) -> bool:
        return all(root.is_final for root in self.roots)

    def transition(self, scene: str, transition: str, time: float, request_id: str | None = None,
                   sim_time: float | None = None) -> Outcome:
        """Apply ``transition`` in ``scene``; the same ``request_id`` is never applied twice."""
        if request_id is not None and request_id in self._done:
            previous = self._done[request_id]
            return Outcome(previous.applied, previous.changes, duplicate=True)
        machine = self.machines().get(scene)
        if machine is None:
            raise IllegalTransition(f"scene {scene!r} is not running (running: {sorted(self.machines())})")
        changes = [replace(c, sim_time=sim_time) for c in machine.apply(transition, time)]
        self.log += changes
        outcome = Outcome(True, changes)
        if request_id is not None:
            self._done[request_id] = outcome
        return outcome


def joins_due(spec: ContextualSpec, current: dict[str, str]) -> list[tuple[str, str]]:
    """``(scene, transition)`` for every running scene whose current context nests scenes that are
    all final now, left by its first (non-interrupt) transition: the *join* nobody but the
    institution would ask for (e.g. ``allArrived`` once every robot's scene is final).

    ``current`` is :meth:`Contexts.current` (what :class:`~institution.ontology.CurrentContexts`
    carries); scenes not in it are not running.
    """
    contexts: dict[tuple[str, str], Context] = {}
    scenes: dict[str, Scene] = {}

    def index(scene: Scene) -> None:
        scenes[scene.id] = scene
        for c in scene.contexts:
            contexts[(scene.id, c.id)] = c
            for inner in c.scenes:
                index(inner)

    for root in spec.scenes:
        index(root)

    def final(scene: Scene) -> bool:
        here = current.get(scene.id)
        context = contexts.get((scene.id, here)) if here is not None else None
        return context is not None and context.final and all(final(n) for n in context.scenes)

    due = []
    for scene_id, here in current.items():
        context = contexts.get((scene_id, here))
        if context is None or not context.scenes or not all(final(n) for n in context.scenes):
            continue
        leaving = [t for t in scenes[scene_id].transitions if t.source == here and not t.interrupt]
        if leaving:
            due.append((scene_id, leaving[0].id))
    return due
