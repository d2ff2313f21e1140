"""Checks of optimiser settings shared by the settings dataclasses and the pymoo adapters: each returns the
problem line (``name = value: must be ...; fix``) or None. A value of the wrong type is a problem, not a crash."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["bool_problem", "distribution_index_problem", "int_problem", "number_problem", "probability_problem"]


def _is_int(v: Any) -> bool:
    return isinstance(v, int | np.integer) and not isinstance(v, bool | np.bool_)


def _is_real(v: Any) -> bool:
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool | np.bool_)


def int_problem(name: str, v: Any, lo: int, hint: str = "") -> str | None:
    """None if ``v`` is an integer >= ``lo``."""
    if _is_int(v) and v >= lo:
        return None
    return f"{name} = {v!r}: must be an integer >= {lo}" + (f"; {hint}" if hint else "")


def probability_problem(name: str, v: Any) -> str | None:
    """None if ``v`` is a number in [0, 1]."""
    if _is_real(v) and 0.0 <= v <= 1.0:
        return None
    return f"{name} = {v!r}: must be a probability in [0, 1]"


def distribution_index_problem(name: str, eta: Any) -> str | None:
    """None if ``eta`` is a finite number >= 0 (the distribution index of SBX or of the polynomial mutation)."""
    if _is_real(eta) and math.isfinite(eta) and eta >= 0.0:
        return None
    return (f"{name} = {eta!r}: must be a finite number >= 0 (a distribution index: 0 spreads the children widely, "
            "larger keeps them closer to their parents; the usual values are 5 to 30)")


def number_problem(name: str, v: Any) -> str | None:
    """None if ``v`` is a number (a bool is not one); the range is checked by the caller."""
    return None if _is_real(v) else f"{name} = {v!r}: must be a number"


def bool_problem(name: str, v: Any) -> str | None:
    """None if ``v`` is true or false (a string such as "no" is not: it would count as true)."""
    return None if isinstance(v, bool | np.bool_) else f"{name} = {v!r}: must be true or false"
