"""The figure of `skidsteer profile` and `pareto` (skidsteer/figures/profile_figures.py): speed,
each motor's power against its limit and the cumulative energy along the path, one line
per profile; the energy curve ends at the profile's total energy."""

from __future__ import annotations

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.planner.routes import ground_path as gp
from skidsteer.planner.profiles import profile as pr
from skidsteer.planner.profiles.profile_problem import ProfileProblem
from skidsteer.figures.plots import figure_problems
from skidsteer.figures.profile_figures import plot_profiles


@pytest.fixture(scope="module")
def profiles():
    v = P.vehicle("pioneer3at")
    path = gp.from_pieces([2.0, 1.5], [0.0, 1.0])  # a straight run, then a left arc of 1 m radius
    out = [pr.solve_profile(ProfileProblem(path, v, objective=o, nodes=30)) for o in ("time", "energy")]
    assert all(r.success for r in out), [r.message for r in out]
    return out


def test_one_line_per_profile_and_the_energy_ends_at_the_total(tmp_path, saved, profiles):
    out = plot_profiles(profiles, ["time", "energy"], tmp_path / "p.png")
    assert out == str(tmp_path / "p.png")
    fig = saved["p.png"]
    assert figure_problems(fig) == []
    speed, left, right, energy = fig.get_axes()
    for res, lab in zip(profiles, ("time", "energy")):
        lines = {ln.get_label(): ln for ln in energy.get_lines()}
        assert lines[lab].get_ydata()[-1] == pytest.approx(res.total_energy_J, rel=1e-9)
        assert np.array_equal({ln.get_label(): ln for ln in left.get_lines()}[lab].get_ydata(), res.left.P)
        assert np.array_equal({ln.get_label(): ln for ln in right.get_lines()}[lab].get_ydata(), res.right.P)
    limit = [ln for ln in left.get_lines() if ln.get_label().startswith("limit")]
    assert limit and limit[0].get_ydata()[0] == profiles[0].problem.vehicle.P_max
    # the energy-optimal profile spends no more energy than the time-optimal one
    assert profiles[1].total_energy_J <= profiles[0].total_energy_J * (1 + 1e-6)
