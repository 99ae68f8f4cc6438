"""The figures' shared helpers (skidsteer/figures/plots.py): a figure is saved whole or not at all
and closed; the checker finds what a reader would miss (panels without labelled axes and
units, empty panels without a note)."""

from __future__ import annotations

import os

import pytest

from skidsteer.figures.plots import figure_problems, savefig, use_agg

use_agg()


def test_the_checker_finds_what_a_reader_would_miss():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2)
    ax[0].plot([0, 1], [0, 1])
    ax[0].set_xlabel("t [s]")
    ax[0].set_ylabel("speed")
    probs = figure_problems(fig)
    assert "figure: panel 0 (untitled): y label 'speed' has no unit" in probs
    assert any("panel 1" in p and "nothing drawn" in p for p in probs)
    ax[1].text(0.5, 0.5, "no turns on this route")
    ax[1].set_xlabel("x [m]")
    ax[1].set_ylabel("y [m]")
    ax[0].set_ylabel("speed [m/s]")
    assert figure_problems(fig) == []
    plt.close(fig)


def test_a_categorical_axis_needs_no_unit_and_a_colorbar_is_no_panel():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    im = ax.imshow([[0, 1], [2, 3]])
    fig.colorbar(im, ax=ax)  # its own axes: not a data panel
    ax.set_xticks([0, 1], ["vinyl", "asphalt"])
    ax.set_xlabel("terrain")
    ax.set_ylabel("count")
    assert figure_problems(fig) == []
    plt.close(fig)


def test_savefig_writes_the_file_whole_closes_the_figure_and_leaves_no_temporary(tmp_path):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    n = len(plt.get_fignums())
    out = savefig(fig, tmp_path / "a.png")
    assert out == str(tmp_path / "a.png") and (tmp_path / "a.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(plt.get_fignums()) == n - 1  # closed
    assert os.listdir(tmp_path) == ["a.png"]
    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    savefig(fig, tmp_path / "b.svg")  # the suffix names the format
    assert (tmp_path / "b.svg").read_text().lstrip().startswith("<?xml")


def test_a_failed_save_leaves_the_earlier_file_as_it_was(tmp_path):
    import matplotlib.pyplot as plt

    target = tmp_path / "a.png"
    target.write_bytes(b"earlier")
    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    with pytest.raises(ValueError):
        savefig(fig, target.with_suffix(".nosuchformat"))
    fig2, ax2 = plt.subplots()

    def boom(*a, **k):
        raise RuntimeError("renderer died")

    fig2.savefig = boom
    with pytest.raises(RuntimeError):
        savefig(fig2, target)
    assert target.read_bytes() == b"earlier" and sorted(os.listdir(tmp_path)) == ["a.png"]
    plt.close("all")
