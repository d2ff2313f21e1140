"""Exceptions raised by rungait.

Every error a user can cause carries a list of human-readable problems, one per bad field, so that the CLI can
print all of them at once and exit with code 2.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["RungaitError", "ConfigError", "FieldProblem", "ParamsError"]


@dataclass(frozen=True)
class FieldProblem:
    """One bad field: its name (dotted for nested settings, e.g. ``wbc.kp_com``), the value given and what is wrong
    with it. ``str()`` is the line users read: ``name = value: why``. A caller that names the field differently
    (the CLI names it by its option) builds its own line from the three parts."""

    field: str
    value: Any
    why: str

    def __str__(self) -> str:
        return f"{self.field} = {self.value!r}: {self.why}"


class RungaitError(Exception):
    """Base class of every rungait error."""


class ConfigError(RungaitError, ValueError):
    """A configuration (robot TOML, optimiser or campaign config) is invalid.

    Attributes:
        problems: one line per problem, each naming the field, the value and the fix.
        fields: per problem, its :class:`FieldProblem` when it was given as one, else None.
        source: the file or object the problems were found in.
    """

    def __init__(self, problems: Sequence[str | FieldProblem], source: str = "config") -> None:
        self.problems = [str(p) for p in problems]
        self.fields = [p if isinstance(p, FieldProblem) else None for p in problems]
        self.source = source
        lines = "\n".join(f"  - {p}" for p in self.problems)
        super().__init__(f"invalid {source}: {len(self.problems)} problem(s)\n{lines}")


class ParamsError(ConfigError):
    """A gait parameter vector is malformed (wrong count, not a number, outside the bounds)."""

    def __init__(self, problems: list[str], source: str = "--params") -> None:
        super().__init__(problems, source)
