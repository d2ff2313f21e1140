"""Exceptions raised by rungait.

Every error a user can cause carries a list of human-readable problems, one per bad field, so that the CLI can
print all of them at once and exit with code 2.
"""

from __future__ import annotations

__all__ = ["RungaitError", "ConfigError", "ParamsError"]


class RungaitError(Exception):
    """Base class of every rungait error."""


class ConfigError(RungaitError, ValueError):
    """A configuration (robot TOML, optimiser or campaign config) is invalid.

    Attributes:
        problems: one line per problem, each naming the field, the value and the fix.
        source: the file or object the problems were found in.
    """

    def __init__(self, problems: list[str], source: str = "config") -> None:
        self.problems = list(problems)
        self.source = source
        lines = "\n".join(f"  - {p}" for p in self.problems)
        super().__init__(f"invalid {source}: {len(self.problems)} problem(s)\n{lines}")


class ParamsError(ConfigError):
    """A gait parameter vector is malformed (wrong count, not a number, outside the bounds)."""

    def __init__(self, problems: list[str], source: str = "--params") -> None:
        super().__init__(problems, source)
