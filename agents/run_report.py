"""The institution's part of a run's report, from the Supervisor's :class:`~institution.ontology.InstitutionReport`.

Top level (:func:`institution_fields`): ``institution`` (the Supervisor's report as it is, or
``None``), ``transitions`` (the context transition log: ``[{"time", "scene", "from", "to",
"transition"}]``), ``distribution`` (``[{"agent", "role", "group"}]``), ``obligations`` (the
obligations sent), ``violations`` and ``departures``. Per robot (:func:`robot_fields`): ``replans``
(its authorisations with ``replan`` true) and ``granted_speeds`` (the ``speed`` of each of its
authorisations, in order).
"""

from __future__ import annotations

from typing import Any

from institution.ontology import InstitutionReport


def institution_fields(report: InstitutionReport | None) -> dict[str, Any]:
    if report is None:
        return {"institution": None, "transitions": [], "distribution": [], "obligations": [], "violations": [],
                "departures": []}
    dump = report.model_dump(mode="json")
    return {
        "institution": dump,
        "transitions": [{"time": c.time, "scene": c.scene, "from": c.source, "to": c.target,
                         "transition": c.transition} for c in report.transitions],
        "distribution": dump["distribution"]["assignment"] if report.distribution is not None else [],
        "obligations": dump["obligations_sent"],
        "violations": dump["violations"],
        "departures": dump["departures"],
    }


def robot_fields(report: InstitutionReport | None, robot: str) -> dict[str, Any]:
    mine = [a for a in report.authorisations if a.agent == robot] if report is not None else []
    return {"replans": sum(1 for a in mine if a.replan), "granted_speeds": [a.speed for a in mine]}
