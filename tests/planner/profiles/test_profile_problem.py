"""A profile problem's setup: its settings checked, and the constants of the NLP at the
evaluation points (``node_data``) against the model re-evaluated by hand: gravity, the
mirror symmetry of the two motors, the wheel-speed cap, and the knots kept as nodes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.planner.routes.ground_path import from_pieces
from skidsteer.planner.profiles import profile as pr, profile_problem as pq

VEH = P.vehicle("pioneer3at")
VINYL = P.terrain("vinyl")
G = 9.80665  # standard gravity [m/s^2]


def test_bad_problem_values_are_input_errors():
    path = from_pieces([2.0], [0.0])
    for kw in ({"objective": "fast"}, {"v_start": -1.0}, {"nodes": 2}, {"deadline_s": -1.0}, {"accel_max": 0.0}):
        with pytest.raises(InputError):
            pr.solve_profile(pq.ProfileProblem(path, VEH, **kw))


def test_a_grade_adds_its_gravity_torque_to_both_wheels():
    # along a straight on a grade p the wheels together hold m g sin(p) (force) at radius r,
    # and the resistance scales with the normal load m g cos(p)
    flat = pq.node_data(pq.ProfileProblem(from_pieces([2.0], [0.0]), VEH, nodes=10))
    p = 0.1
    hill = pq.node_data(pq.ProfileProblem(from_pieces([2.0], [0.0], pitches=p), VEH, nodes=10))
    expected = (flat.e_res_l + flat.e_res_r) * math.cos(p) + VEH.m * G * math.sin(p) * VEH.r
    np.testing.assert_allclose(hill.e_res_l + hill.e_res_r, expected, rtol=1e-9)
    np.testing.assert_allclose(hill.e_pitch, p)


def test_a_mirrored_arc_swaps_the_two_motors_torques():
    left = pq.node_data(pq.ProfileProblem(from_pieces([1.0, 1.5], [0.0, 1.0]), VEH, nodes=12))
    right = pq.node_data(pq.ProfileProblem(from_pieces([1.0, 1.5], [0.0, -1.0]), VEH, nodes=12))
    np.testing.assert_allclose(left.e_res_l, right.e_res_r, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(left.e_res_r, right.e_res_l, rtol=1e-12, atol=1e-12)
    # turning left, the inner (left) wheel is braked by the outer one's pull: less torque
    arc = left.e_kc > 0.5
    assert np.all(left.e_res_l[arc] < left.e_res_r[arc])


def test_the_wheel_speed_cap_puts_the_outer_wheel_at_its_limit():
    nd = pq.node_data(pq.ProfileProblem(from_pieces([1.0, 1.5], [0.0, 1.25]), VEH, nodes=12))
    # eq 3 with the commanded curvature kc: omega = v (1 +- kc B / 2) / r
    outer = nd.e_cap * (1 + np.abs(nd.e_kc) * VEH.B / 2) / VEH.r
    np.testing.assert_allclose(outer, VEH.v_max / VEH.r, rtol=1e-12)
    straight = nd.e_kc == 0
    np.testing.assert_allclose(nd.e_cap[straight], VEH.v_max, rtol=1e-12)


def test_the_paths_knots_are_nodes_and_the_evaluation_points_are_ends_and_middles():
    nd = pq.node_data(pq.ProfileProblem(from_pieces([1.0, 1.5, 0.7], [0.0, 1.0, 0.0], transition_m=0.2), VEH, nodes=7))
    for knot in (0.9, 1.1, 2.4, 2.6):  # each curvature ramp's two ends (0.2 m centred on the joins)
        assert np.min(np.abs(nd.s - knot)) < 1e-9
    assert np.all(np.diff(nd.s) > 0) and nd.s[0] == 0.0 and nd.s[-1] == pytest.approx(3.2)
    np.testing.assert_allclose(nd.e_s[0::3], nd.s[:-1])
    np.testing.assert_allclose(nd.e_s[2::3], nd.s[1:])
    np.testing.assert_allclose(nd.e_s[1::3], 0.5 * (nd.s[:-1] + nd.s[1:]))
