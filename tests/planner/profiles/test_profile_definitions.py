"""The weighted velocity-profile objective against its definition.

``objective="weighted"`` minimises J = E + c T over the feasible profiles (c = weight_w,
[W]). Two consequences that any correct implementation must satisfy and that the
time-energy ordering alone does not test:

* no profile beats it: the minimum-energy profile under ANY deadline D (the epsilon-constraint
  solve of the Pareto front) has E(D) + c T(D) >= J*;
* it sits on the Pareto front where the front's slope dE/dT is -c (first-order optimality of
  E(T) + c T in T), and the minimum-energy solve at its own time reproduces its energy.

A weighted objective with a wrong factor (e.g. 2E + cT, i.e. the price c/2) lands where
the slope is -c/2, and some deadline beats it.
"""

from __future__ import annotations

import math

import pytest

from skidsteer.model import params as P
from skidsteer.planner.routes.ground_path import from_pieces
from skidsteer.planner.profiles import profile as pr, profile_problem as pq

VEH = P.vehicle("pioneer3at")
PATH = from_pieces([1.5, 0.8 * math.pi / 2, 1.0], [0, 1 / 0.8, 0])
NODES = 80


def _problem(**kw):
    return pq.ProfileProblem(PATH, VEH, nodes=NODES, **kw)


@pytest.fixture(scope="module")
def ends():
    tmin = pr.solve_profile(_problem(objective="time"))
    emin = pr.solve_profile(_problem(objective="energy"))
    assert tmin.success and emin.success
    return tmin, emin


@pytest.mark.parametrize("c", [5.0, 20.0])
def test_weighted_optimum_is_not_beaten_by_any_deadline(ends, c):
    tmin, emin = ends
    w = pr.solve_profile(_problem(objective="weighted", weight_w=c))
    assert w.success, w.message
    J = w.total_energy_J + c * w.total_time_s
    # strictly inside the front: the price matters
    assert tmin.total_time_s * 1.02 < w.total_time_s < emin.total_time_s * 0.98
    deadlines = [tmin.total_time_s, emin.total_time_s] + [w.total_time_s * f for f in (0.9, 0.97, 0.99, 1.01, 1.03, 1.1)]
    for D in deadlines:
        if D < tmin.total_time_s:
            continue
        r = pr.solve_min_energy_at_time(_problem(), D)
        assert r.success, r.message
        assert r.total_energy_J + c * r.total_time_s >= J - 1e-6 * J, f"deadline {D:.4f} s beats the weighted optimum"


@pytest.mark.parametrize("c", [5.0, 20.0])
def test_pareto_slope_at_the_weighted_optimum_is_minus_c(c):
    w = pr.solve_profile(_problem(objective="weighted", weight_w=c))
    T = w.total_time_s
    at = pr.solve_min_energy_at_time(_problem(), T)
    assert at.total_energy_J == pytest.approx(w.total_energy_J, rel=1e-6)  # on the front
    lo = pr.solve_min_energy_at_time(_problem(), T * 0.99)
    hi = pr.solve_min_energy_at_time(_problem(), T * 1.01)
    slope = (hi.total_energy_J - lo.total_energy_J) / (hi.total_time_s - lo.total_time_s)
    assert slope == pytest.approx(-c, rel=0.03)
