"""The trajectories of a profile and of a constant arc, as the assessment takes them: the
wheel speeds the kinematics give, the samples' times and terrains, an arc without duration
without an interval."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.status import CoverageStatus, IntervalStatus
from skidsteer.planner.profiles import profile as pr
from skidsteer.planner.profiles.profile_problem import ProfileProblem
from skidsteer.planner.checks.assessment_routes import assess_arc, profile_trajectory
from skidsteer.planner.routes.ground_path import from_pieces

VEH = P.vehicle("pioneer3at")
TER = P.terrain("vinyl")

# a fit of the pioneer on vinyl from an older `skidsteer fit`: no [coverage], no [uncertainty]
OLD_FIT = """[fit]
vehicle = "pioneer3at"
terrain = "vinyl"

[parameters]
mu = { value = 0.8, unit = "1", source = "test" }
"""


@pytest.fixture(scope="module")
def straight():
    res = pr.solve_profile(ProfileProblem(from_pieces([1.5], [0.0], "vinyl"), VEH, objective="time", nodes=25))
    assert res.success
    return res


def test_a_straight_profiles_wheels_turn_at_its_speed_over_the_wheel_radius(straight):
    tr = profile_trajectory(straight)
    assert np.all(np.diff(tr.t) > 0) and tr.t[-1] == pytest.approx(straight.total_time_s, rel=1e-6)
    assert np.allclose(tr.omega_l, tr.omega_r, atol=1e-9)  # a straight: both sides alike
    v = np.interp(tr.t, straight.t, straight.v)
    assert np.allclose(tr.omega_l * VEH.r, v, atol=1e-6 + 1e-3 * float(np.max(v)))
    assert {t.name for t in tr.terrains} == {"vinyl"} and tr.energy_j == straight.total_energy_J


def test_an_arc_has_no_interval_and_an_older_fit_no_coverage(tmp_path):
    f = tmp_path / "old.toml"
    f.write_text(OLD_FIT)
    a = assess_arc(str(f), VEH, TER, 0.4, 1.5)
    assert a.status == CoverageStatus.NOT_COVERED and a.interval_status == IntervalStatus.NOT_COVERED
    assert a.interval_j is None and math.isnan(a.energy_j)
    assert any("no duration" in n for n in a.interval_notes)
