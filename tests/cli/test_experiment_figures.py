"""The figure of `skidsteer experiment` (skidsteer/figures/experiment_figures.py): a drive's
commanded speed and curvature over its duration, zero curvature on straight lines."""

from __future__ import annotations

import numpy as np

from skidsteer.figures.experiment_figures import plot_drive
from skidsteer.model.programs import program
from skidsteer.figures.plots import figure_problems


def test_the_drive_is_its_commands_with_curvature_one_over_the_radius(tmp_path, saved):
    prog = program("fig18")
    out = plot_drive(prog, ["mu", "K"], tmp_path / "drive.png")
    assert out == str(tmp_path / "drive.png") and (tmp_path / "drive.png").is_file()
    fig = saved["drive.png"]
    assert figure_problems(fig) == [] and "(mu, K)" in fig._suptitle.get_text()
    speed_ax, curv_ax = fig.get_axes()
    t, v = speed_ax.get_lines()[0].get_data()
    _, k = curv_ax.get_lines()[0].get_data()
    assert t[0] == 0.0 and t[-1] == prog.duration
    cv, cr = prog.commands(np.asarray(t))
    assert np.array_equal(v, cv)
    straight = ~np.isfinite(cr)
    assert np.all(k[straight] == 0.0) and np.allclose(k[~straight] * cr[~straight], 1.0)
