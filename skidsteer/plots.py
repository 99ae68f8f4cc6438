"""Matplotlib helpers shared by every figure of the package (commands, sweeps, the chapter's
figures): headless backend, one layout, atomic saving."""

from __future__ import annotations

from pathlib import Path
from typing import Any

OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0}  # a legend right of its axes


def use_agg() -> None:
    """Headless plots with one layout for every figure.

    Constrained layout (titles, labels and legends placed outside the data never collide)
    and legends where they hide least.
    """
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams["figure.constrained_layout.use"] = True
    matplotlib.rcParams["legend.loc"] = "best"
    matplotlib.rcParams["legend.framealpha"] = 0.85


def savefig(fig: Any, path: str | Path) -> str:
    """Save a figure whole or not at all (temporary file beside ``path``, then rename) and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path
        The file to write; its suffix names the format (PNG when it has none).

    Returns
    -------
    str
        ``path`` as a string.
    """
    from skidsteer.model.fileio import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format=path.suffix.lstrip(".") or "png")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return str(path)


__all__ = ["OUTSIDE", "use_agg", "savefig"]
