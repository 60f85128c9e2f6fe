"""The runner's view of the organisation: ACL traffic counts and the Supervisor's report, over ACL.

* :class:`AclCounter` counts every ACL message of a run by performative: it subscribes to
  ``robotopia/<run>/acl/**`` (each payload is one message or a JSON array of them; only the
  ``performative`` field is read).
  A message sent to several receivers is delivered, and counted, once per receiver (as the sniffer
  shows it); payloads that are not messages are counted under ``"invalid"``.
* :class:`RunObserver` is the in-process agent (name ``run-observer``) the runner talks to the
  institution with; :class:`InstitutionWatch` follows the Supervisor's
  :class:`~institution.ontology.InstitutionReport` (FIPA-Subscribe to its topic), queries it
  (query-ref ``report-query``) and asks the ContextManager which scenes are not final
  (query-ref ``contexts-query``).
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Callable

from agents import Agent, Performative
from agents.keys import run_prefix
from agents.protocols import ProtocolError, request, subscribe
from institution.ontology import ContextsQuery, CurrentContexts, InstitutionReport, ReportQuery, institution
from institution.spec.model import ContextualSpec, Scene

PERFORMATIVES = frozenset(p.value for p in Performative)
SUPERVISOR = "supervisor"
CONTEXT_MANAGER = "context-manager"


class AclCounter:
    """Counts of the run's ACL messages by performative (see the module docstring)."""

    def __init__(self, run_id: str):
        self.key = f"{run_prefix(run_id)}/acl/**"
        self.counts: Counter[str] = Counter()

    def on_batch(self, batch: list[tuple[str, bytes]]) -> None:
        # Only the performative is wanted: parsing JSON is enough, validating every message (some carry
        # a Supervisor report of hundreds of kB) would make the runner fall behind the run.
        for _key, payload in batch:
            try:
                data = json.loads(payload)
            except ValueError:
                self.counts["invalid"] += 1
                continue
            for item in data if isinstance(data, list) else [data]:
                performative = item.get("performative") if isinstance(item, dict) else None
                self.counts[performative if performative in PERFORMATIVES else "invalid"] += 1

    def as_dict(self) -> dict[str, int]:
        return dict(sorted(self.counts.items()))


class RunObserver(Agent):
    """The runner's own agent: it only asks and listens (it plays no role)."""

    ontologies = (institution,)


class InstitutionWatch:
    """The Supervisor's report as it streams it, and the questions a runner asks at the end of a run."""

    def __init__(self, agent: Agent, on_change: Callable[[], None] = lambda: None):
        self.agent = agent
        self.on_change = on_change
        self.report: InstitutionReport | None = None
        self.error: str | None = None  # why the stream stopped, if it did

    @property
    def finished(self) -> bool:
        return self.report is not None and self.report.finished

    def departed(self, agent: str) -> bool:
        return self.report is not None and any(d.agent == agent for d in self.report.departures)

    async def follow(self, timeout: float) -> None:
        """Subscribe to the Supervisor's report and keep the latest, until cancelled."""
        try:
            async with subscribe(self.agent, SUPERVISOR, timeout=timeout) as reports:
                async for inform in reports:
                    if isinstance(inform.content, InstitutionReport):
                        self.report = inform.content
                        self.on_change()
        except ProtocolError as exc:
            self.error = f"the subscription to the Supervisor's report ended: {exc}"
            self.on_change()

    async def query_report(self, timeout: float) -> InstitutionReport | None:
        """The Supervisor's report now (query-ref); None with :attr:`error` set if it does not answer."""
        try:
            answer = await request(self.agent, SUPERVISOR, ReportQuery(), performative=Performative.QUERY_REF,
                                   timeout=timeout)
        except ProtocolError as exc:
            self.error = f"the Supervisor did not answer report-query: {exc}"
            return None
        if not isinstance(answer.content, InstitutionReport):
            self.error = f"the Supervisor answered report-query with {answer.content_type!r}, not a report"
            return None
        self.report = answer.content
        return self.report

    async def scenes_not_final(self, spec: ContextualSpec | None, timeout: float) -> dict[str, str]:
        """Scene -> its current context, for every running scene whose context is not final
        (query-ref ``contexts-query`` to the ContextManager). Raises :class:`ProtocolError` if it does not answer."""
        answer = await request(self.agent, CONTEXT_MANAGER, ContextsQuery(), performative=Performative.QUERY_REF,
                               timeout=timeout)
        contexts: CurrentContexts = answer.content
        finals = final_contexts(spec)
        return {scene: context for scene, context in sorted(contexts.current.items())
                if context not in finals.get(scene, set())}


def final_contexts(spec: ContextualSpec | None) -> dict[str, set[str]]:
    """Scene id -> the ids of its final contexts, nested scenes included (scene ids are unique)."""
    out: dict[str, set[str]] = {}

    def walk(scene: Scene) -> None:
        out[scene.id] = {c.id for c in scene.contexts if c.final}
        for context in scene.contexts:
            for inner in context.scenes:
                walk(inner)

    for scene in spec.scenes if spec is not None else []:
        walk(scene)
    return out
