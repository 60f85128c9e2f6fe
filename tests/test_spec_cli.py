"""``validate FILE``: exit 0 and a summary when valid, 2 and every problem on stderr otherwise."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from institution.spec.cli import EXIT_INVALID, EXIT_VALID, add_validate_command
from tests.test_spec_validate import NORMS, document, write

PROJECT = Path(__file__).resolve().parents[1]
CHAPTER6 = PROJECT / "specs" / "chapter6-planning.xml"


def run_in_parser(argv: list[str]) -> int:
    """Through a parser of our own, as launch.py will wire it."""
    parser = argparse.ArgumentParser(prog="launch.py")
    add_validate_command(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


def test_a_valid_file_exits_0_with_a_summary(capsys):
    assert run_in_parser(["validate", str(CHAPTER6)]) == EXIT_VALID == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert out.strip() == (f"{CHAPTER6}: valid organisation 'chapter6-planning': 5 roles, 1 groups; "
                           "1 schemes, 15 goals, 4 missions; 4 scenes, 13 contexts, 12 transitions; 10 norms")


def test_an_invalid_file_exits_2_with_every_problem(tmp_path, capsys):
    norms = (NORMS.replace('role="rWorker"', 'role="rX"') + "\n"
             + NORMS.replace('id="n1"', 'id="n2"').replace('mission="mWork"', 'mission="mY"'))
    path = write(tmp_path, document(norms=norms))
    assert run_in_parser(["validate", str(path)]) == EXIT_INVALID == 2
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 3 and lines[-1] == f"{path}: 2 problem(s)"
    assert lines[0].startswith(f"{path}:") and "norm 'n1' names role 'rX'" in lines[0]
    assert "norm 'n2' names mission 'mY'" in lines[1]
    assert all(line.split(":")[1].isdigit() and line.split(":")[2].isdigit() for line in lines[:2])


@pytest.mark.parametrize("make, code", [
    (lambda tmp: CHAPTER6, EXIT_VALID),
    (lambda tmp: write(tmp, "<organisational-specification"), EXIT_INVALID),
], ids=["valid", "malformed"])
@pytest.mark.process
def test_the_module_runs_as_a_program(tmp_path, make, code):
    done = subprocess.run([sys.executable, "-m", "institution.spec.cli", "validate", str(make(tmp_path))],
                          cwd=PROJECT, capture_output=True, text=True, timeout=60)
    assert done.returncode == code, done.stderr
    assert ("valid organisation" in done.stdout) == (code == EXIT_VALID)
    assert ("XML syntax error" in done.stderr) == (code == EXIT_INVALID)
