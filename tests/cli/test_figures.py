"""Every PNG the commands write is looked at (issue 25, item 5): each panel has labelled axes
with units (or named categories) and shows something, or a note saying why it is empty.

The figures are checked as matplotlib objects at the moment they are saved
(``skidsteer.figures.plots.figure_problems``), for every command that writes plots.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")
from matplotlib.figure import Figure  # noqa: E402

from skidsteer.cli import main  # noqa: E402
from skidsteer.figures.plots import figure_problems  # noqa: E402


@pytest.fixture
def seen(monkeypatch):
    """Figures saved while a command runs: name -> problems."""
    out: dict[str, list[str]] = {}
    orig = Figure.savefig

    def check(self, fname, *a, **k):
        name = Path(str(fname)).name.lstrip(".").split(".png")[0] + ".png"
        out[name] = figure_problems(self)
        return orig(self, fname, *a, **k)

    monkeypatch.setattr(Figure, "savefig", check)
    return out


def _run(*argv):
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return main([str(a) for a in argv])


def test_every_plot_of_every_command(seen, tmp_path):
    d = tmp_path
    log = d / "log.csv"
    runs = [
        ("plan", "narrow", "--planner", "lattice", "--compare", "--out", d / "plan"),
        ("simulate", "--program", "fig18", "--out", log, "--plots", d / "sim"),
        ("experiment", "--budget-s", "20", "--out", d / "exp"),
        ("compare", log, "--out", d / "cmp"),
        ("fit", log, "--plots", d / "fit", "--out", d / "fit.toml"),
        ("diagnose", log, "--out", d / "diag"),
        ("profile", "lab", "--nodes", "40", "--out", d / "prof"),
        ("pareto", "lab", "--nodes", "30", "--points", "3", "--out", d / "par"),
        ("check", log, "--out", d / "chk"),
    ]
    for argv in runs:
        assert _run(*argv) in (0, 1), argv
    written = sorted(p.name for p in d.rglob("*.png"))
    assert len(written) >= 15 and set(written) <= set(seen)  # every PNG on disk was checked
    bad = {k: v for k, v in seen.items() if v}
    assert not bad, bad
    assert {"plan_compare.png", "diagnose_where.png", "calibration_drive.png", "check.png", "pareto.png"} <= set(seen)

