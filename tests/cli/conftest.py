"""Fixtures of the command-line tests: the figures a call saves, as matplotlib objects."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture
def saved(monkeypatch):
    """Figures saved while the test runs: file name -> the ``Figure`` (inspect its axes, or
    ``plots.figure_problems`` of it)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    out: dict[str, Figure] = {}
    orig = Figure.savefig

    def keep(self, fname, *a, **k):
        out[Path(str(fname)).name.lstrip(".").split(".png")[0] + ".png"] = self
        return orig(self, fname, *a, **k)

    monkeypatch.setattr(Figure, "savefig", keep)
    return out
