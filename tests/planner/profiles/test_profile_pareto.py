"""The time-energy front (``pareto_front``) against the weighted objective's definition: no
point of the front beats the weighted optimum E + c T, and more time never costs more
energy along it."""

from __future__ import annotations

import math

import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.planner.routes.ground_path import from_pieces
from skidsteer.planner.profiles import profile as pr, profile_problem as pq
from skidsteer.planner.profiles.profile_pareto import pareto_front

VEH = P.vehicle("pioneer3at")
PATH = from_pieces([1.5, 0.8 * math.pi / 2, 1.0], [0, 1 / 0.8, 0])
NODES = 80


def _problem(**kw):
    return pq.ProfileProblem(PATH, VEH, nodes=NODES, **kw)


def test_pareto_front_points_never_beat_the_weighted_optimum():
    """The CLI's front (``pareto_front``) against the same definition, for the default price."""
    c = 10.0
    w = pr.solve_profile(_problem(objective="weighted", weight_w=c))
    J = w.total_energy_J + c * w.total_time_s
    front = pareto_front(_problem(objective="energy"), points=6)
    pts = [p for p in front.points if p.success]
    assert len(pts) >= 4
    for p in pts:
        assert p.total_energy_J + c * p.total_time_s >= J - 1e-6 * J
    # the front is non-increasing in time (more time never costs more energy)
    E = [p.total_energy_J for p in sorted(pts, key=lambda p: p.total_time_s)]
    assert all(b <= a * (1 + 1e-6) for a, b in zip(E, E[1:]))


def test_a_front_needs_two_points():
    with pytest.raises(InputError, match="points 1"):
        pareto_front(_problem(objective="energy"), points=1)
