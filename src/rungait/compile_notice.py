"""Say once, before numba compiles anything, that the first run compiles the kernels.

rungait's kernels are compiled by numba on first use and cached on disk (``cache=True``), so only the first run on
a machine (or after an upgrade) pays for the compilation, which is most of a cold ``make run``. Whether the cache is
cold is not guessed from file names: numba raises a ``numba:compile`` event only when it really compiles (a cache
miss), and a listener on that event prints the notice once, just before the first compilation starts, whatever
the kernels are called. A warm run prints nothing.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

__all__ = ["COMPILE_NOTICE", "announce_first_compile"]

#: What a cold run prints. The duration was measured on this project's 2-core machine (see README, Quick start).
COMPILE_NOTICE = ("rungait: compiling the numba kernels (first run only: they are cached on disk for later runs); "
                  "this takes about a minute on a 2-core machine, longer when it is busy...")

_state: dict[str, Any] = {"listener": None, "said": False}


def _stderr(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def announce_first_compile(echo: Callable[[str], None] | None = None) -> None:
    """Print :data:`COMPILE_NOTICE` with ``echo`` (default: stderr) once per process, when numba first compiles.

    Idempotent: later calls only replace ``echo``. Cheap: it imports numba's event module, not the kernels.
    """
    _state["echo"] = echo or _stderr
    if _state["listener"] is not None:
        return
    from numba.core import event

    class _FirstCompile(event.Listener):
        def on_start(self, ev: Any) -> None:
            if not _state["said"]:
                _state["said"] = True
                _state["echo"](COMPILE_NOTICE)

        def on_end(self, ev: Any) -> None:
            pass

    listener = _FirstCompile()
    event.register("numba:compile", listener)
    _state["listener"] = listener

