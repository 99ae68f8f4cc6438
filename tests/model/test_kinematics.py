import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skidsteer.model import kinematics as K


@given(wl=st.floats(-10, 10), wr=st.floats(-10, 10), alpha=st.floats(1.0, 3.0))
def test_symmetric_form_equals_icr_model(wl, wr, alpha):
    # eq (1) with a symmetric vehicle (x_ICRl = -x_ICRr = alpha B/2, y_ICR = 0) is eq (3)
    r, B = 0.1, 0.4
    vx, vy, w = K.icr_velocities(wl, wr, r, -alpha * B / 2, alpha * B / 2)
    vy3, w3 = K.body_velocity(wl, wr, r, B, alpha)
    assert vx == 0
    assert vy == pytest.approx(vy3, abs=1e-12)
    assert w == pytest.approx(w3, abs=1e-12)


@given(wl=st.floats(0.1, 10), wr=st.floats(0.1, 10), alpha=st.floats(1.01, 3.0))
def test_slip_ratios_of_eq5_make_eq4_equal_eq3(wl, wr, alpha):
    if abs(wl - wr) < 1e-3:
        return
    r, B = 0.1075, 0.39
    il, ir = K.equivalent_slip_ratios(wl, wr, alpha)
    # the left-hand condition of (5)
    assert il / ir == pytest.approx(-wr / wl, rel=1e-9)
    # the right-hand condition of (5)
    assert 1.0 / (1.0 - 2 * il * ir / (il + ir)) == pytest.approx(alpha, rel=1e-9)
    v4, w4 = K.slip_velocity(wl, wr, r, B, il, ir)
    v3, w3 = K.body_velocity(wl, wr, r, B, alpha)
    assert v4 == pytest.approx(v3, rel=1e-9, abs=1e-12)
    assert w4 == pytest.approx(w3, rel=1e-9, abs=1e-12)


def test_alpha_one_is_differential_drive():
    vy, w = K.body_velocity(1.0, 2.0, 0.1, 0.4, 1.0)
    assert vy == pytest.approx(0.15)
    assert w == pytest.approx(0.1 * 1.0 / 0.4)


@given(v=st.floats(0.01, 1.0), rc=st.floats(0.2, 1e4), sign=st.sampled_from([-1.0, 1.0]))
def test_commanded_radius_round_trip_and_actual_radius(v, rc, sign):
    r, B, alpha = 0.1075, 0.39, 1.5
    wl, wr = K.commanded_wheel_speeds(v, sign * rc, r, B)
    assert float(K.commanded_radius(wl, wr, B)) == pytest.approx(sign * rc, rel=1e-9)
    assert float(K.commanded_speed(wl, wr, r)) == pytest.approx(v, rel=1e-12)
    # actual radius of eq (3) is alpha times the commanded one: skid-steering turns wider
    vy, w = K.body_velocity(wl, wr, r, B, alpha)
    assert vy / w == pytest.approx(alpha * sign * rc, rel=1e-9)


def test_straight_and_point_turn():
    wl, wr = K.commanded_wheel_speeds(0.5, math.inf, 0.1, 0.4)
    assert wl == wr == pytest.approx(5.0)
    assert K.commanded_radius(wl, wr, 0.4) == math.inf
    pl, pr = K.point_turn_wheel_speeds(1.0, 0.1, 0.4)
    assert pl == -pr
    assert K.commanded_radius(pl, pr, 0.4) == 0.0


def test_pose_integration_closes_a_circle():
    R, v = 2.0, 0.5
    T = 2 * math.pi * R / v
    t = np.linspace(0, T, 2001)
    x, y, h = K.integrate_pose(t, np.full_like(t, v), np.full_like(t, v / R))
    assert x[-1] == pytest.approx(0.0, abs=1e-9)
    assert y[-1] == pytest.approx(0.0, abs=1e-9)
    assert h[-1] == pytest.approx(2 * math.pi)
    assert np.max(np.hypot(x, y - R)) == pytest.approx(R, rel=1e-9)
