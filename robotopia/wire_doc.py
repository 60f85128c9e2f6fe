"""The JSON schemas of the wire, generated from the models, and kept in ``docs/wire.md``.

    python -m robotopia.wire_doc          # print the schemas
    python -m robotopia.wire_doc --write  # refresh the generated block of docs/wire.md

A test fails when the document and the models disagree.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from agents.acl import BusError, Message, NotUnderstoodContent
from agents.directory import ServiceDescription
from institution.ontology import PathGrant, PathRequest
from robot.formation import SlotDistances
from world.models import FormationSlots

DOC = Path(__file__).resolve().parent.parent / "docs" / "wire.md"
BEGIN = "<!-- BEGIN GENERATED SCHEMAS: python -m robotopia.wire_doc --write -->"
END = "<!-- END GENERATED SCHEMAS -->"
MODELS = {
    "ACL message (robotopia/<run>/acl/<agent>)": Message,
    "Rejected payload report (robotopia/<run>/errors)": BusError,
    "not-understood content": NotUnderstoodContent,
    "Service description (answer of robotopia/<run>/df/<type>/<agent>/<name>)": ServiceDescription,
    "path-request content (ontology robotopia.institution, robot -> supervisor)": PathRequest,
    "path-grant content (ontology robotopia.institution, supervisor -> robot)": PathGrant,
    "Formation slots (robotopia/<run>/formation/<group>/slots)": FormationSlots,
    "slot-distances content (ontology robotopia.formation, follower -> group)": SlotDistances,
}


def generated_block() -> str:
    parts = [BEGIN]
    for title, model in MODELS.items():
        schema = json.dumps(model.model_json_schema(), indent=2, sort_keys=True)
        parts += [f"### {title}", "", "```json", schema, "```", ""]
    parts.append(END)
    return "\n".join(parts)


def documented_block(text: str) -> str:
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < 0:
        raise ValueError(f"{DOC} lacks the generated-schema markers {BEGIN!r} ... {END!r}")
    return text[start : end + len(END)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m robotopia.wire_doc", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--write", action="store_true", help=f"refresh the generated block in {DOC}")
    args = parser.parse_args(argv)
    if not args.write:
        print(generated_block())
        return 0
    text = DOC.read_text()
    DOC.write_text(text.replace(documented_block(text), generated_block()))
    print(f"updated {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
