"""The figures of `skidsteer simulate` (skidsteer/figures/simulate_figures.py): a run's signals
(wheel speeds against their commands, currents, power against the limit, voltages) and
its path, both readable, the power panel marking where a drive is at its limit."""

from __future__ import annotations

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.chapter import fig18_run
from skidsteer.figures.plots import figure_problems
from skidsteer.figures.simulate_figures import plot_run


@pytest.fixture(scope="module")
def run():
    v = P.vehicle("pioneer3at")
    return fig18_run(v, P.terrain("vinyl", vehicle=v))  # the outer drive at its power limit


def test_signals_and_path_are_drawn_from_the_run(tmp_path, saved, run):
    files = plot_run(run, tmp_path, "r")
    assert files == [str(tmp_path / "r_signals.png"), str(tmp_path / "r_path.png")]
    sig, path = saved["r_signals.png"], saved["r_path.png"]
    assert figure_problems(sig) == [] and figure_problems(path) == []
    speed, current, power, volt = sig.get_axes()[:4]
    lines = {ln.get_label(): ln.get_ydata() for ln in power.get_lines()}
    assert np.array_equal(lines["left"], run.P_l) and np.array_equal(lines["right"], run.P_r)
    assert f"P_max {run.vehicle.P_max:g} W" in lines
    assert any(c.get_label() == "a drive at its limit" for c in power.collections)  # the run saturates
    xy = path.get_axes()[0].get_lines()[0].get_xydata()
    assert np.array_equal(xy[:, 0], run.x) and np.array_equal(xy[:, 1], run.y)
