"""rungait: humanoid running-gait generation and opposition-based multi-objective PSO.

Read the package in the order the data flows::

    robot -> dynamics -> gait (splines, IK, momentum solve) -> objectives -> problems -> experiments
          -> sim -> plots -> report -> workflow/reproduce -> commands -> cli

``optim`` knows nothing of robots: it sits beside ``problems``. ``pyproject.toml`` holds these layers as import
contracts that ``make test`` checks with ``lint-imports``.

The top-level names are imported lazily so that ``import rungait`` (and ``rungait --help``) stays fast.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    "Robot": "rungait.robot",
    "load_robot": "rungait.robot",
    "default_robot": "rungait.robot",
    "param_bounds": "rungait.gait",
    "nominal_params": "rungait.gait",
    "generate_gaits": "rungait.gait",
    "GaitOptions": "rungait.gait",
    "GaitTrajectory": "rungait.gait",
    "PARAM_NAMES": "rungait.gait",
    "evaluate_gaits": "rungait.objectives",
    "GaitEvaluation": "rungait.objectives",
    "ConfigError": "rungait.errors",
    "ParamsError": "rungait.errors",
    "RungaitError": "rungait.errors",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'rungait' has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__
