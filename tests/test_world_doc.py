"""docs/wire.md, section World: every world key is named and every schema is the model's own."""

from __future__ import annotations

import json
import re

from robotopia.wire_doc import DOC
from world import keys as wkeys
from world.models import DOCUMENTED


def world_section() -> str:
    text = DOC.read_text()
    start = text.index("\n## World\n")
    end = text.find("\n## ", start + 1)
    return text[start:] if end < 0 else text[start:end]


def test_every_documented_schema_is_the_models_own():
    section = world_section()
    for heading, model in DOCUMENTED.items():
        match = re.search(r"#### " + re.escape(heading) + r"\n\n```json\n(.*?)\n```", section, re.S)
        assert match, f"docs/wire.md, section World, lacks the schema of {heading}"
        assert json.loads(match.group(1)) == model.model_json_schema(), f"{heading}: the document is out of date"


def test_every_world_key_is_in_the_table():
    section = world_section()
    run, robot = "<run>", "<robot>"
    built = [wkeys.command("R", "B"), wkeys.join("R"), wkeys.poses("R"), wkeys.perception("R", "B"),
             wkeys.obstacles_add("R"), wkeys.obstacles_remove("R"), wkeys.paths("R", "B"), wkeys.mode("R", "B"),
             wkeys.conflicts("R"), wkeys.unexpected("R"), "robotopia/R/presence/world"]
    for key in built:
        documented = key.replace("robotopia/R/", f"robotopia/{run}/").replace("/B", f"/{robot}")
        assert f"`{documented}`" in section, documented
