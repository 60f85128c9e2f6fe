"""The ContextManager: runs every scene of the SC, applies transitions, tells subscribers (thesis ch. 6).

    request  load-contextual  -> inform loaded
    request  transition       -> inform transition-done | refuse (why it is illegal now)
    query    contexts-query   -> inform contexts
    subscribe                 -> inform contexts on every change; the last one has finished=True

A transition is applied only if legal in the current contexts, at most once
per ``request_id``, and acknowledged: nothing is lost or applied twice.
"""

from __future__ import annotations

import asyncio

from agents import Agent, Message
from agents.protocols import Refuse
from institution.managers import Dispatch, Topic
from institution.ontology import (
    ContextChange,
    ContextsQuery,
    CurrentContexts,
    LoadContextual,
    Loaded,
    TransitionDone,
    TransitionRequest,
    institution,
)
from institution.scenes import Change, Contexts, IllegalTransition


def _wire(changes: list[Change]) -> list[ContextChange]:
    return [ContextChange(time=c.time, scene=c.scene, source=c.source, target=c.target, transition=c.transition,
                          sim_time=c.sim_time) for c in changes]


class ContextManager(Agent):
    ontologies = (institution,)

    async def setup(self) -> None:
        self.contexts: Contexts | None = None
        self._clock = asyncio.get_running_loop().time
        self._t0 = self._clock()
        self.topic = self.add_behaviour(Topic(lambda: self.snapshot()))
        self.add_behaviour(Dispatch({LoadContextual: self.load, TransitionRequest: self.transition,
                                     ContextsQuery: self.query}))
        self.directory.register("context-manager")

    def now(self) -> float:
        return round(self._clock() - self._t0, 6)

    def snapshot(self, changes: list[Change] | None = None) -> CurrentContexts | None:
        if self.contexts is None:
            return None
        finished = self.contexts.finished
        return CurrentContexts(current=self.contexts.current(), active=sorted(self.contexts.active()),
                               finished=finished, changes=_wire(changes or []),
                               log=_wire(self.contexts.log) if finished else [])

    async def load(self, content: LoadContextual, request: Message) -> Loaded:
        self.contexts = Contexts(content.spec)
        self._t0 = self._clock()
        changes = self.contexts.start(self.now())
        await self.topic.notify(self.snapshot(changes))
        return Loaded(part="contextual", summary=f"{len(content.spec.scenes)} root scenes running")

    async def transition(self, content: TransitionRequest, request: Message) -> TransitionDone:
        if self.contexts is None:
            raise Refuse("no contextual specification is loaded yet (the Supervisor sends it)")
        try:
            outcome = self.contexts.transition(content.scene, content.transition, self.now(), content.request_id,
                                               content.sim_time)
        except IllegalTransition as exc:
            raise Refuse(str(exc)) from None
        if outcome.applied and not outcome.duplicate:
            await self.topic.notify(self.snapshot(outcome.changes))
        return TransitionDone(applied=outcome.applied, duplicate=outcome.duplicate, changes=_wire(outcome.changes))

    async def query(self, content: ContextsQuery, request: Message) -> CurrentContexts:
        snapshot = self.snapshot()
        if snapshot is None:
            raise Refuse("no contextual specification is loaded yet")
        return snapshot
