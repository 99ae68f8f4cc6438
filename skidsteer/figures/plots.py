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


def _categorical(ax: Any, which: str) -> bool:
    """An axis of named categories (tick labels set by hand): no unit to give."""
    from matplotlib.ticker import FixedLocator

    axis = ax.xaxis if which == "x" else ax.yaxis
    labels = [t.get_text() for t in axis.get_ticklabels()]
    # ticks placed by hand, labelled with words (set_yticks(y, names))
    return isinstance(axis.get_major_locator(), FixedLocator) and any(any(c.isalpha() for c in t) for t in labels)


def figure_problems(fig: Any) -> list[str]:
    """What a reader of the figure would miss: panels without labelled axes, or empty.

    A data panel (not a colorbar) needs an x and a y label, each with its unit in brackets
    (``speed [m/s]``) or a ``%``, ``1`` or ``count`` for dimensionless ones (an axis of named
    categories needs only its label), and something
    drawn on it, or a text that says why it is empty. Hidden axes are not panels.

    Parameters
    ----------
    fig : matplotlib.figure.Figure

    Returns
    -------
    list of str
        One line per problem (empty: none).
    """
    out = []
    title = fig._suptitle.get_text() if getattr(fig, "_suptitle", None) is not None else ""
    for k, ax in enumerate(fig.get_axes()):
        if not ax.get_visible() or not ax.axison or getattr(ax, "_colorbar", None) is not None or ax.get_label() == "<colorbar>":
            continue
        name = f"{title or 'figure'}: panel {k} ({ax.get_title() or 'untitled'})"
        drawn = ax.lines or ax.collections or ax.images or ax.patches or ax.containers
        if not drawn and not any(t.get_text().strip() for t in ax.texts):
            out.append(f"{name}: nothing drawn and no note why")
        for which, label in (("x", ax.get_xlabel()), ("y", ax.get_ylabel())):
            shared = ax.get_shared_x_axes() if which == "x" else ax.get_shared_y_axes()
            if not label.strip():  # a stack of panels sharing an axis labels it once
                label = next((getattr(o, f"get_{which}label")() for o in shared.get_siblings(ax) if getattr(o, f"get_{which}label")().strip()), "")
            if not label.strip():
                out.append(f"{name}: no {which} label")
            elif not any(u in label for u in ("[", "%", "count", "(1)")) and not _categorical(ax, which):
                out.append(f"{name}: {which} label {label!r} has no unit")
    return out


__all__ = ["OUTSIDE", "use_agg", "savefig", "figure_problems"]
