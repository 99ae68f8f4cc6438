"""Steady circular motion (``model.steady``, eq 48): symmetry, the straight-line and
point-turn limits, the wheel-speed entry against the commanded-arc entry, and the grade."""

import numpy as np
import pytest

from skidsteer.model import power as pw
from skidsteer.model.kinematics import commanded_wheel_speeds
from skidsteer.model.steady import steady_state, steady_state_wheels, turn_in_place

RADII = np.array([0.3, 0.8, 2.0, 10.0])


@pytest.mark.parametrize("law", ["exponential", "coulomb"])
def test_a_cw_arc_mirrors_the_ccw_arc(p3at, vinyl, law):
    ccw = steady_state(p3at, vinyl, 0.5, RADII, law=law)
    cw = steady_state(p3at, vinyl, 0.5, -RADII, law=law)
    for f in ("tau", "omega", "i", "U", "P"):
        np.testing.assert_allclose(getattr(cw.left, f), getattr(ccw.right, f), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(getattr(cw.right, f), getattr(ccw.left, f), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(cw.P_total, ccw.P_total, rtol=1e-12)
    np.testing.assert_allclose(cw.yaw_rate, -ccw.yaw_rate, rtol=1e-12)


def test_straight_line_loads_both_sides_alike(p3at, vinyl):
    s = steady_state(p3at, vinyl, [0.2, 0.6, 0.9], np.inf)
    np.testing.assert_allclose(s.left.tau, s.right.tau, rtol=1e-12)
    np.testing.assert_allclose(s.left.P, s.right.P, rtol=1e-12)
    assert np.all(s.left.tau > 0) and np.allclose(s.yaw_rate, 0.0)
    np.testing.assert_allclose(s.P_total, pw.sigma(s.left.P) + pw.sigma(s.right.P), rtol=1e-12)


def test_point_turn_drives_the_sides_against_each_other(p3at, vinyl):
    t = turn_in_place(p3at, vinyl, np.array([0.5, 1.0, -1.0]))
    np.testing.assert_allclose(t.left.omega, -t.right.omega, rtol=1e-12)
    np.testing.assert_allclose(t.left.tau, -t.right.tau, rtol=1e-9)
    # the yaw rate's sign swaps the sides and nothing else
    np.testing.assert_allclose(t.P_total[1], t.P_total[2], rtol=1e-12)
    assert np.all(t.P_total > 0)


def test_wheel_speed_entry_equals_the_commanded_arc(p3at, vinyl):
    v, rc = 0.4, RADII
    wl, wr = commanded_wheel_speeds(v, rc, p3at.r, p3at.B)
    a = steady_state(p3at, vinyl, v, rc, pitch=0.05)
    b = steady_state_wheels(p3at, vinyl, wl, wr, pitch=0.05)
    for f in ("tau", "i", "P"):
        np.testing.assert_allclose(getattr(a.left, f), getattr(b.left, f), rtol=1e-12)
        np.testing.assert_allclose(getattr(a.right, f), getattr(b.right, f), rtol=1e-12)


def test_uphill_needs_more_torque_and_downhill_less(p3at, vinyl):
    flat, up, down = (steady_state(p3at, vinyl, 0.5, np.inf, pitch=th) for th in (0.0, 0.1, -0.1))
    assert up.left.tau[0] > flat.left.tau[0] > down.left.tau[0]
    # gravity per side is r m g sin(pitch) / 2; the friction changes only with cos(pitch)
    grav = p3at.r * p3at.m * 9.81 * np.sin(0.1) / 2
    assert (up.left.tau[0] - down.left.tau[0]) / 2 == pytest.approx(grav, rel=2e-3)
