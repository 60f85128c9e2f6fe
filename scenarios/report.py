"""What a run measured, as the report's fields (:func:`measured`): the metrics of the world's keys
(:class:`scenarios.metrics.Metrics`: ``pose_messages``, ``robots``, ``makespan_s``, the run-wide fields,
``ignored_messages`` when some did not parse; ``unexpected``, the obstacles the world put down), the ACL counts and
the institution's part, from the Supervisor's :class:`~institution.ontology.InstitutionReport`.

Institution, top level (:func:`institution_fields`): ``institution`` (the Supervisor's report as it is, or
``None``), ``transitions`` (the context transition log: ``[{"time", "sim_time", "scene", "from", "to",
"transition"}]``; ``time`` on the ContextManager's clock, ``sim_time`` the requester's simulated time),
``distribution`` (``[{"agent", "role", "group"}]``), ``obligations`` (the
obligations sent), ``violations`` and ``departures``. Per robot (:func:`robot_fields`): ``replans``
(its authorisations with ``replan`` true) and ``granted_speeds`` (the ``speed`` of each of its
authorisations, in order).
"""

from __future__ import annotations

from typing import Any

from institution.ontology import InstitutionReport
from scenarios.metrics import Metrics
from scenarios.observer import AclCounter


def measured(metrics: Metrics, acl: AclCounter,
             institution: InstitutionReport | None) -> dict[str, Any]:
    robots = metrics.robots()
    for name, robot in robots.items():
        robot.update(robot_fields(institution, name))
    times = [r["time_to_goal_s"] for r in robots.values() if r["time_to_goal_s"] is not None]
    out: dict[str, Any] = {"pose_messages": metrics.messages, "robots": robots,
                           "makespan_s": max(times) if times and metrics.all_arrived else None,
                           **metrics.run_wide(), "acl_messages": acl.as_dict(),
                           **institution_fields(institution)}
    if metrics.ignored_count:
        out["ignored_messages"] = {"count": metrics.ignored_count, "first": metrics.ignored}
    return out


def institution_fields(report: InstitutionReport | None) -> dict[str, Any]:
    if report is None:
        return {"institution": None, "transitions": [], "distribution": [], "obligations": [], "violations": [],
                "departures": [], "coordination": None}
    dump = report.model_dump(mode="json")
    return {
        "institution": dump,
        "transitions": [{"time": c.time, "sim_time": c.sim_time, "scene": c.scene, "from": c.source, "to": c.target,
                         "transition": c.transition} for c in report.transitions],
        "distribution": dump["distribution"]["assignment"] if report.distribution is not None else [],
        "obligations": dump["obligations_sent"],
        "violations": dump["violations"],
        "departures": dump["departures"],
        "coordination": dump["coordination"],
    }


def coordination_why(report: InstitutionReport | None) -> str:
    """Why robots stand, from the Supervisor: a cycle of waits, who waits for whom and since when (under
    the thesis' scheme too: whose refused path others stand on), a joint plan that could not be solved.
    Empty when there is nothing to say."""
    if report is None:
        return ""
    c, parts = report.coordination, []
    if c.deadlock:
        parts.append("deadlock: " + " -> ".join(c.deadlock + c.deadlock[:1]) + " (each waits for the next)")
    failed = [s for s in c.solves if not s.solved]
    if c.solves and not c.solves[-1].solved:
        parts.append(f"the last joint plan ({c.solves[-1].plan}, t={c.solves[-1].t:.2f}) was not solved: "
                     f"{c.solves[-1].reason}")
    elif failed:
        parts.append(f"{len(failed)} joint plan(s) not solved (first: {failed[0].reason})")
    waits = [w for w in c.waiting if w.waiting_for]
    if waits:
        parts.append("waiting: " + "; ".join(f"{w.robot} for {', '.join(w.waiting_for)} since t={w.since:.2f}"
                                             for w in waits[:10]) + (" ..." if len(waits) > 10 else ""))
    return "; ".join(parts)


def robot_fields(report: InstitutionReport | None, robot: str) -> dict[str, Any]:
    mine = [a for a in report.authorisations if a.agent == robot] if report is not None else []
    return {"replans": sum(1 for a in mine if a.replan), "granted_speeds": [a.speed for a in mine]}
