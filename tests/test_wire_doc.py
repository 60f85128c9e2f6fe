"""docs/wire.md is a public interface: its schemas must be the models' own."""

from __future__ import annotations

from agents.acl import Performative
from robotopia.wire_doc import DOC, documented_block, generated_block


def test_the_documented_schemas_are_the_generated_ones():
    assert documented_block(DOC.read_text()) == generated_block(), (
        "docs/wire.md is out of date: run `python -m robotopia.wire_doc --write`")


def test_the_document_names_every_key_and_performative():
    text = DOC.read_text()
    for key in ("robotopia/<run>/acl/<agent>", "robotopia/<run>/errors", "robotopia/<run>/presence/<agent>",
                "robotopia/<run>/df/<type>/<agent>/<name>", "robotopia/<run>/sniffer/<id>"):
        assert key in text
    for performative in Performative:
        assert f"`{performative.value}`" in text
