"""The layers import only downwards: the platform stands alone, and no two top-level packages import each other.

Read from the source with ``ast`` (every import, at module level or inside a function), so an import added
anywhere that breaks the layering fails here, with the file that does it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent  # the repository

#: What each top-level package may import of the others (bottom up).
ALLOWED: dict[str, set[str]] = {
    "control": set(),
    "coordination": {"control"},
    "specs": set(),
    "agents": set(),
    "world": {"control", "agents"},
    "institution": {"control", "coordination", "agents", "world", "specs"},
    "robot": {"control", "coordination", "agents", "world", "institution"},
    "scenarios": {"control", "coordination", "agents", "world", "institution", "robot", "specs"},
    "robotopia": {"control", "coordination", "agents", "world", "institution", "robot", "scenarios", "specs"},
}


def imports_of(package: str) -> dict[str, set[str]]:
    """``{other top-level package: files of ``package`` importing it}``."""
    found: dict[str, set[str]] = {}
    for path in sorted((ROOT / package).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                if top in ALLOWED and top != package:
                    found.setdefault(top, set()).add(f"{path.relative_to(ROOT)}:{node.lineno}")
    return found


def test_every_top_level_package_is_in_the_layering():
    packages = {p.name for p in ROOT.iterdir() if (p / "__init__.py").is_file() and p.name != "tests"}
    assert packages == set(ALLOWED)


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_imports_go_only_downwards(package):
    wrong = {other: sorted(files) for other, files in imports_of(package).items() if other not in ALLOWED[package]}
    assert not wrong, f"{package} may import only {sorted(ALLOWED[package])}; it imports {wrong}"


def test_the_allowed_graph_has_no_cycle():
    order = list(ALLOWED)  # listed bottom up: each may import only what comes before it
    for package, below in ALLOWED.items():
        assert all(order.index(other) < order.index(package) for other in below), package
