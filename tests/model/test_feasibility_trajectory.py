"""Timed trajectories (``model.feasibility_trajectory``) against the model evaluated on its
own: a steady straight is the steady state, poses on a circle give eq (3)'s wheel speeds,
the wheel accelerations of motion along a path are the time derivative of the wheel speeds,
and unusable samples are refused with the sample named."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.feasibility_trajectory import check_poses, check_wheel_trajectory, path_wheel_accelerations
from skidsteer.model.steady import steady_state

VEH = P.vehicle("pioneer3at")
VINYL = P.terrain("vinyl")


def test_a_steady_straight_is_the_steady_state():
    v = 0.5
    t = np.linspace(0.0, 2.0, 5)
    w = np.full(t.size, v / VEH.r)
    res = check_wheel_trajectory(VEH, VINYL, t, w, w)
    st = steady_state(VEH, VINYL, v, math.inf)
    np.testing.assert_allclose(res.left.P, float(np.ravel(st.left.P)[0]), rtol=1e-9)
    np.testing.assert_allclose(res.right.P, float(np.ravel(st.right.P)[0]), rtol=1e-9)
    assert res.feasible and res.points > t.size  # evaluated between the samples too
    # 0.5 m/s for 2 s in steps of at most 5 mm of rim travel
    assert res.spacing_m <= 0.005 + 1e-12


def test_poses_on_a_circle_give_eq_3s_wheel_speeds():
    R, v = 1.5, 0.4
    t = np.linspace(0.0, 6.0, 61)
    h = v / R * t
    res = check_poses(VEH, VINYL, t, R * np.sin(h), R * (1 - np.cos(h)), h)
    yaw = v / R
    inner = (v - VINYL.alpha * VEH.B * yaw / 2) / VEH.r
    outer = (v + VINYL.alpha * VEH.B * yaw / 2) / VEH.r
    mid = slice(res.left.omega.size // 4, 3 * res.left.omega.size // 4)  # away from the spline's ends
    np.testing.assert_allclose(res.left.omega[mid], inner, rtol=1e-4)
    np.testing.assert_allclose(res.right.omega[mid], outer, rtol=1e-4)


def test_path_wheel_accelerations_are_the_time_derivative_of_the_wheel_speeds():
    b0, a, k0, dk = 0.09, 0.3, 0.5, 0.8  # v^2 = b0 + 2 a s, kc = k0 + dk s
    s, h = 0.7, 1e-6

    def omega(x):
        vv = math.sqrt(b0 + 2 * a * x)
        kc = k0 + dk * x
        return vv * (1 - kc * VEH.B / 2) / VEH.r, vv * (1 + kc * VEH.B / 2) / VEH.r

    v = math.sqrt(b0 + 2 * a * s)
    num = [(p - m) / (2 * h) * v for p, m in zip(omega(s + h), omega(s - h))]  # d/dt = v d/ds
    got = path_wheel_accelerations(a, v * v, k0 + dk * s, dk, VEH.r, VEH.B)
    np.testing.assert_allclose(got, num, rtol=1e-7)


def test_unusable_samples_are_refused_with_the_sample_named():
    t, w = np.array([0.0, 1.0, 1.0]), np.ones(3)
    with pytest.raises(InputError, match="sample 2"):
        check_wheel_trajectory(VEH, VINYL, t, w, w)
    with pytest.raises(InputError, match="sample 1: omega_l"):
        check_wheel_trajectory(VEH, VINYL, [0.0, 1.0, 2.0], [1.0, math.nan, 1.0], w)
    with pytest.raises(InputError, match="pitch"):
        check_wheel_trajectory(VEH, VINYL, [0.0, 1.0], [1.0, 1.0], [1.0, 1.0], pitch=[0.0, 1.5])
