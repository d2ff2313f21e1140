"""One place that configures matplotlib for files (Agg, no display)."""

from __future__ import annotations

from typing import Any

__all__ = ["legend_outside", "pyplot", "save"]


def pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    plt.rcParams.update({"figure.dpi": 110, "savefig.dpi": 130, "font.size": 9, "axes.grid": True,
                         "grid.alpha": 0.3})
    return plt


def save(fig: Any, path: Any) -> Any:
    """Write ``fig`` atomically (format from the suffix, PNG by default), cropped to its artists so that a legend
    outside the axes is kept; returns the path."""
    from pathlib import Path

    from ..io import atomic_write

    p = Path(path)
    fmt = p.suffix.lstrip(".").lower() or "png"
    return atomic_write(p, lambda fh: fig.savefig(fh, format=fmt, bbox_inches="tight"))


def legend_outside(ax: Any, fontsize: float = 7.5, **kwargs: Any) -> Any:
    """A legend to the right of ``ax``, off the data; save the figure with ``bbox_inches="tight"`` to keep it."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=fontsize,
                     frameon=False, **kwargs)
