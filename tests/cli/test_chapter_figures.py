"""The chapter's figures (skidsteer/figures/chapter_figures.py): the ten figures `reproduce --out`
draws, each readable (labelled axes with units, something drawn), and the closed-loop
figure drawn from the run it is given."""

from __future__ import annotations

import pytest

from skidsteer.figures.chapter_figures import make_figures
from skidsteer.model import params as P
from skidsteer.model.chapter import fig18_run
from skidsteer.figures.plots import figure_problems

NAMES = ["fig04_resistance_torque.png", "fig06_torques.png", "fig07_wheel_speeds.png", "fig08_motor_power.png", "fig09_vehicle_power.png",
         "fig10_outer_power_parts.png", "fig11_inner_power_parts.png",
         "fig12_power_percentages.png", "fig17_power_limit_0p7.png", "fig18_closed_loop_0p7.png"]


@pytest.fixture(scope="module")
def model():
    v = P.vehicle("pioneer3at")
    t = P.terrain("vinyl", vehicle=v)
    return v, t, fig18_run(v, t)


def test_every_figure_of_the_chapter_is_drawn_and_readable(tmp_path, saved, model):
    v, t, run = model
    files = make_figures(v, t, tmp_path, 1.36, 12.2, fig18=run)
    assert sorted(p.rsplit("/", 1)[1] for p in files) == NAMES and all((tmp_path / n).is_file() for n in NAMES)
    bad = {n: figure_problems(saved[n]) for n in NAMES if figure_problems(saved[n])}
    assert not bad, bad


def test_the_closed_loop_figure_shows_the_run_it_is_given(tmp_path, saved, model):
    v, t, run = model
    make_figures(v, t, tmp_path, fig18=run)
    lines = [ln for ax in saved["fig18_closed_loop_0p7.png"].get_axes() for ln in ax.get_lines()]
    drawn = {ln.get_label(): ln.get_ydata() for ln in lines}
    assert list(drawn["outer simulated"]) == list(run.omega_r) and list(drawn["inner simulated"]) == list(run.omega_l)
