"""The command line speaks to a shell user: plain-text help (a terminal renders no markup) and
errors naming what can be typed (names, not the Python objects the API also takes)."""

from __future__ import annotations

import re

import pytest
from usvcore.cli import build_parser, main

COMMANDS = ("simulate", "reproduce", "robustness", "pathfollow")

#: Markup a terminal would print as is: reStructuredText roles and literals, Markdown code.
MARKUP = re.compile(r"``|`|:(class|func|meth|mod|data|attr|exc):")


def _help(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit) as exit_:
        main([*argv, "--help"])
    assert exit_.value.code == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("argv", [[], *([c] for c in COMMANDS)])
def test_help_is_plain_text(argv, capsys) -> None:
    text = _help(argv, capsys)
    assert text.startswith("usage: usvcore")
    assert MARKUP.findall(text) == []
    assert "usvcore._" not in text  # no private module


def test_top_level_help_describes_the_product(capsys) -> None:
    text = _help([], capsys)
    description = text.split("\n\n")[1]
    assert description == (
        "Simulate and control unmanned surface vessels: the closed loops of the DOB-SMC paper\n"
        "(C1, C2, C3 on SET1 and SET2), its comparison, a Monte Carlo robustness study and a\n"
        "path-following study."
    )
    assert "exit status: 0 ok, 2 bad input, 3 the run diverged, 130 interrupted (Ctrl-C)." in text
    # Every command of the parser is in the examples.
    for command in COMMANDS:
        assert f"\n  usvcore {command} " in text


def test_every_command_has_a_description() -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert sorted(sub.choices) == sorted(COMMANDS)
    for command, p in sub.choices.items():
        assert p.description, command
        assert not MARKUP.search(p.description), command


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["simulate", "SET1", "--controller", "foo"],
            "--controller: unknown controller 'foo'; expected one of adsc, c1, c2, c3, dobsmc, "
            "pid (case-insensitive)",
        ),
        (
            ["simulate", "SET1", "--vessel", "titanic"],
            "--vessel: unknown vessel 'titanic'; expected one of cybership2, paper "
            "(case-insensitive)",
        ),
        (
            ["simulate", "SET1", "--disturbance", "storm"],
            "--disturbance: unknown disturbance 'storm'; expected one of none, paper "
            "(case-insensitive)",
        ),
        (
            ["robustness", "--n", "1", "--rate-limits", "1", "-2", "1", "--out", "/nonexistent/x"],
            "--rate-limits: Y must be > 0, got -2",
        ),
        (
            ["robustness", "--n", "1", "--control-period", "0.0015", "--out", "/nonexistent/x"],
            "--control-period: must be a whole multiple of dt = 0.001, got 0.0015 (1.5 dt)",
        ),
        (
            ["pathfollow", "--quick", "--dt", "0.07", "--out", "/nonexistent/x"],
            "--dt: must divide the study's control period of 0.05 s into a whole number of "
            "steps, got 0.07",
        ),
        (
            ["simulate", "SET9"],
            "TRAJECTORY: unknown trajectory 'SET9'; expected one of SET1, SET2 (case-insensitive)",
        ),
    ],
)
def test_a_bad_option_is_refused_in_the_shell_users_words(argv, message, capsys) -> None:
    assert main(argv) == 2
    assert capsys.readouterr().err == f"usvcore: error: {message}\n"


def test_the_python_api_keeps_its_own_message() -> None:
    """The API also takes controller objects, and says so."""
    import usvcore

    with pytest.raises(
        usvcore.ConfigurationError,
        match="or a DobSmc, Pid, Adsc, OpenLoop, PathFollowing, PythonLaw or CompiledLaw instance",
    ):
        usvcore.get_controller("foo")


def test_names_are_case_insensitive_on_the_command_line(capsys) -> None:
    argv = ["simulate", "set1", "--controller", "C3", "--vessel", "Paper", "--t-final", "0.5"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.startswith("trajectory SET1, controller dobsmc, vessel paper, disturbance paper\n")
