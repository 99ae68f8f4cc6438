import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skidsteer.model.dynamics import forward_dynamics, gravity_torques, inverse_dynamics, mass_matrix, resistance_torques
from skidsteer.model.kinematics import body_velocity
from skidsteer.model.params import G


def test_mass_matrix_is_newton_euler_with_eq3(p3at, vinyl):
    # Eq (7) from first principles: the net wheel forces tau/r act at +-B/2, so
    # m dv/dt = (tau_l + tau_r)/r and I dyaw/dt = (tau_r - tau_l) B/(2 r), with v and the yaw
    # rate from eq (3). Check M against that for random wheel accelerations.
    M = mass_matrix(p3at, vinyl.alpha)
    assert np.allclose(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)
    rng = np.random.default_rng(1)
    for al, ar in rng.normal(size=(20, 2)) * 5:
        tau_l, tau_r = M @ np.array([al, ar])
        vdot, yawdd = body_velocity(al, ar, p3at.r, p3at.B, vinyl.alpha)
        assert p3at.m * vdot == pytest.approx((tau_l + tau_r) / p3at.r, rel=1e-12, abs=1e-12)
        assert p3at.I * yawdd == pytest.approx((tau_r - tau_l) * p3at.B / (2 * p3at.r), rel=1e-12, abs=1e-12)


@settings(max_examples=50, deadline=None)
@given(wl=st.floats(-8, 8), wr=st.floats(-8, 8), al=st.floats(-5, 5), ar=st.floats(-5, 5), pitch=st.floats(-0.3, 0.3))
def test_forward_inverts_inverse_dynamics(p3at, vinyl, wl, wr, al, ar, pitch):
    tl, tr = inverse_dynamics(np.array([wl]), np.array([wr]), al, ar, p3at, vinyl, pitch=pitch)
    a = forward_dynamics(np.array([wl]), np.array([wr]), tl, tr, p3at, vinyl, pitch=pitch)
    assert a[0][0] == pytest.approx(al, abs=1e-9)
    assert a[1][0] == pytest.approx(ar, abs=1e-9)


def test_steady_state_torque_is_the_resistance(p3at, vinyl):
    # eq (48): at constant wheel speeds the motor torques equal the resistance torques
    wl, wr = np.array([3.0]), np.array([5.0])
    tl, tr = inverse_dynamics(wl, wr, 0.0, 0.0, p3at, vinyl)
    rl, rr = resistance_torques(wl, wr, p3at, vinyl)
    assert (tl[0], tr[0]) == (rl[0], rr[0])


def test_linear_acceleration_needs_m_r_over_2_per_side(p3at, vinyl):
    # straight line, both wheels accelerating at a: each side supplies r * m * (r a)/2 extra
    a = 2.0
    w = np.array([4.0])
    tl, tr = inverse_dynamics(w, w, a, a, p3at, vinyl)
    rl, rr = resistance_torques(w, w, p3at, vinyl)
    assert tl[0] - rl[0] == pytest.approx(p3at.m * p3at.r**2 * a / 2, rel=1e-12)
    assert tr[0] - rr[0] == pytest.approx(p3at.m * p3at.r**2 * a / 2, rel=1e-12)


@pytest.mark.parametrize("pitch", [0.05, 0.2, -0.1])
def test_grade_adds_gravity_and_reduces_normal_load(p3at, vinyl, pitch):
    wl, wr = np.array([2.0, 4.0]), np.array([2.0, 6.0])
    flat = resistance_torques(wl, wr, p3at, vinyl)
    slope = resistance_torques(wl, wr, p3at, vinyl, pitch=pitch)
    # every normal-load term (sliding friction, rolling resistance) scales with cos(pitch)
    assert slope[0] == pytest.approx(flat[0] * math.cos(pitch), rel=1e-12)
    assert slope[1] == pytest.approx(flat[1] * math.cos(pitch), rel=1e-12)
    g = gravity_torques(p3at, pitch)
    assert g[0] == g[1] == pytest.approx(p3at.r * p3at.m * G * math.sin(pitch) / 2)
    tl, tr = inverse_dynamics(wl, wr, 0, 0, p3at, vinyl, pitch=pitch)
    # uphill costs more torque on both sides, downhill less
    assert np.all(np.sign(pitch) * (tl - flat[0]) > 0)


def test_alpha_changes_inertia_and_friction_but_not_the_straight_line(p3at, vinyl):
    stiff = replace(vinyl, alpha=2.0)
    w = np.array([5.0])
    assert resistance_torques(w, w, p3at, stiff)[0] == pytest.approx(resistance_torques(w, w, p3at, vinyl)[0])
    M1, M2 = mass_matrix(p3at, 1.5), mass_matrix(p3at, 2.0)
    assert M1[0, 0] + M1[0, 1] == pytest.approx(M2[0, 0] + M2[0, 1])  # m r^2/2 either way
