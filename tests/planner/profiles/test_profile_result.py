"""A solved profile's result: where the drawn energy goes (``energy_parts``) and each motor's
state at the evaluation points, against the model's identities."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.planner.routes.ground_path import GroundPath
from skidsteer.planner.routes.ground_path import from_pieces
from skidsteer.planner.profiles import profile as pr, profile_problem as pq

VEH = P.vehicle("pioneer3at")


def s_path(r1: float = 0.8) -> GroundPath:
    """Straight, left turn, straight, right turn: both inner/outer roles, ramps between."""
    return from_pieces([1.5, r1 * math.pi / 2, 1.0, 1.2 * math.pi / 3, 1.0], [0, 1 / r1, 0, -1 / 1.2, 0])


def test_kinetic_energy_telescopes_and_energy_parts_add_up():
    res = pr.solve_profile(pq.ProfileProblem(s_path(), VEH, objective="energy", nodes=80))
    ep = res.energy_parts
    # drawn = copper + work against resistance + inertia + discarded generation (eq 39, 47)
    assert ep["drawn"] == pytest.approx(ep["copper"] + ep["resistance"] + ep["inertia"] + ep["discarded_generation"], rel=1e-9)
    # rest to rest: the work of the inertial torques is the change of kinetic energy = 0
    # (exact on constant-curvature intervals, where the wheel speeds are linear in time; on
    # the curvature ramps they are not, and the two-half trapezoid in time is O(ds^2) there)
    assert abs(ep["inertia"]) < 1e-5 * ep["drawn"]
    assert res.total_energy_J == pytest.approx(ep["drawn"])


def test_profile_result_gives_left_and_right_motor_states():
    from skidsteer.model.power import MotorState

    veh = P.vehicle("pioneer3at")
    res = pr.solve_profile(pq.ProfileProblem(from_pieces([1.0, 1.0], [0.0, 1.0]), veh, objective="time", nodes=20), verify_refine=False)
    assert res.success
    for side, st in (("l", res.left), ("r", res.right)):
        assert isinstance(st, MotorState)
        np.testing.assert_array_equal(st.i, res.arrays[f"i_{side}"])
        # the motor model's identities at every evaluation point: P = U i, P_e = R_e i^2, U = E + R_e i
        np.testing.assert_allclose(st.P, st.U * st.i, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(st.P_e, veh.R_e * st.i**2, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(st.U, st.E + veh.R_e * st.i, rtol=1e-9, atol=1e-12)
