"""agents.commands.standalone: a feature's sub-command run on its own answers bad input like argparse does."""

from __future__ import annotations

import pytest

from agents.commands import standalone


def add_greet(subparsers):
    parser = subparsers.add_parser("greet")
    parser.add_argument("name")

    def greet(args):
        if not args.name.isalpha():
            raise ValueError(f"name {args.name!r}: letters only")
        print(f"hello {args.name}")
        return 0

    parser.set_defaults(func=greet)


def test_a_good_input_runs_the_command(capsys):
    assert standalone("python -m greeter", add_greet, argv=["greet", "ann"]) == 0
    assert capsys.readouterr().out == "hello ann\n"


def test_a_value_error_is_one_line_and_exit_2(capsys):
    assert standalone("python -m greeter", add_greet, argv=["greet", "a/b"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err == "python -m greeter: error: name 'a/b': letters only\n"


def test_argparse_usage_errors_are_unchanged():
    with pytest.raises(SystemExit) as exit_info:
        standalone("python -m greeter", add_greet, argv=["wave"])
    assert exit_info.value.code == 2
