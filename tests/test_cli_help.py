"""``rungait <command> --help`` shows the units and defaults of every option (Rich must not swallow ``[...]``)."""

from __future__ import annotations

import re
from typing import Any

import pytest
import typer
from typer.testing import CliRunner

from rungait.cli import app

#: command -> option -> text that its help line must contain (the unit, or the default for unitless options)
EXPECTED: dict[str, dict[str, list[str]]] = {
    "run": {"--out": ["directory", "results"], "--seed": ["else 0"], "--max-nfc": ["[gait evaluations]", "3000"],
            "--robot": ["Table 1"]},
    "optimize": {"--out": ["directory"], "--seed": ["else 0"], "--max-nfc": ["[gait evaluations]", "2000"],
                 "--algorithm": ["else oblmopso"]},
    "compare": {"--out": ["directory"], "--max-nfc": ["[gait evaluations]", "2000"], "--seed": ["20150901"],
                "--workers": ["[processes]", "else 1"], "--backend": ["else loky"], "--trials": ["60"]},
    "reproduce": {"--out": ["directory", "results/reproduce"], "--max-nfc": ["[gait evaluations]", "1500"],
                  "--backend": ["loky"], "--seed": ["20150901"], "--workers": ["[processes]", "all cores"]},
    "evaluate": {"--params": ["[m, m, m, rad, m, m/s]", "nominal"], "--model": ["full"],
                 "--friction-model": ["pivot"]},
    "simulate": {"--out": ["directory"], "--params": ["[m, m, m, rad, m, m/s]"], "--mu": ["[-]", "0.6"],
                 "--timestep": ["[s]", "0.001"], "--kp": ["[N·m/rad]", "30.0"], "--kv": ["[N·m·s/rad]", "0.75"],
                 "--torque-limit": ["[N·m]", "8.0"], "--sole-grid": ["8x5"], "--seed": ["[default: 0]"]},
    "export trajectory": {"--out": ["file", ".npz"], "--params": ["[m, m, m, rad, m, m/s]"],
                          "--sample-rate": ["[Hz]", "100.0"]},
    "export urdf": {"--out": ["file"]},
    "export mjcf": {"--out": ["file"]},
    "plot gait": {"--out": ["directory"], "--params": ["[m, m, m, rad, m, m/s]"]},
    "plot stability": {"--out": ["directory"], "--params": ["[m, m, m, rad, m, m/s]"]},
}


def _help(command: str, columns: int) -> str:
    res = CliRunner().invoke(app, [*command.split(), "--help"], env={"COLUMNS": str(columns), "TERMINAL_WIDTH": None})
    assert res.exit_code == 0, res.output
    return res.output


def _option_line(text: str, option: str) -> str:
    """The help row of ``option`` (the table cell is on one line at a wide terminal)."""
    rows = [ln for ln in text.splitlines() if re.match(rf"^[│|\s*]*{re.escape(option)}(?![\w-])", ln)]
    assert rows, f"{option} not in\n{text}"
    return rows[0]


def _commands() -> list[tuple[str, Any]]:
    """Every leaf command as (name, click command); typer vendors click, so go by attributes, not classes."""
    root: Any = typer.main.get_command(app)
    out: list[tuple[str, Any]] = []
    for name, cmd in root.commands.items():
        if hasattr(cmd, "commands"):
            out += [(f"{name} {sub}", c) for sub, c in cmd.commands.items()]
        else:
            out.append((name, cmd))
    return out


def test_every_command_is_covered() -> None:
    assert sorted(name for name, _ in _commands()) == sorted(EXPECTED)


@pytest.mark.parametrize("command", sorted(EXPECTED))
def test_help_shows_units_and_defaults(command: str) -> None:
    text = _help(command, 300)
    for option, needles in EXPECTED[command].items():
        line = _option_line(text, option)
        for needle in needles:
            assert needle in line, f"{command} {option}: {needle!r} missing from {line.strip()!r}"


@pytest.mark.parametrize("command", sorted(EXPECTED))
def test_every_option_has_help_and_nothing_is_cropped(command: str) -> None:
    cmd = dict(_commands())[command]
    for p in cmd.params:
        if p.param_type_name == "option" and "--help" not in p.opts:
            assert p.help and len(p.help) > 8, f"{command} {p.opts[0]} has no help text"
            if p.default is None and not p.is_flag:
                assert "default" in p.help.lower() or p.required, f"{command} {p.opts[0]}: say what the default is"
    # at a common 80-column terminal Rich wraps but never crops a word with an ellipsis
    assert "…" not in _help(command, 80)
