"""Kinematic limits the other tests do not reach (found by the mutation run, docs/testing.md):
the point turn (eq 3 with v = 0) and the pose integration from a non-zero initial pose."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.kinematics import commanded_radius, commanded_speed, integrate_pose, point_turn_wheel_speeds

VEH = P.vehicle("pioneer3at")


def test_point_turn_is_equal_and_opposite_wheel_speeds_at_the_commanded_yaw_rate():
    wl, wr = point_turn_wheel_speeds(0.8, VEH.r, VEH.B)
    assert wr == pytest.approx(-wl) and wr > 0  # CCW: the right wheels forward
    # differential drive: yaw rate r (w_r - w_l) / B, linear speed 0
    assert VEH.r * (wr - wl) / VEH.B == pytest.approx(0.8, rel=1e-12)
    assert commanded_speed(wl, wr, VEH.r) == pytest.approx(0.0, abs=1e-15)
    assert float(commanded_radius(np.array([wl]), np.array([wr]), VEH.B)[0]) == 0.0


def test_pose_integration_starts_at_the_initial_pose_and_moves_along_its_heading():
    t = np.linspace(0.0, 2.0, 5)
    x, y, h = integrate_pose(t, np.full(5, 0.5), np.zeros(5), x0=1.0, y0=-2.0, heading0=math.pi / 3)
    assert (x[0], y[0], h[0]) == (1.0, -2.0, math.pi / 3)
    assert x[-1] == pytest.approx(1.0 + 1.0 * math.cos(math.pi / 3))
    assert y[-1] == pytest.approx(-2.0 + 1.0 * math.sin(math.pi / 3))
    assert h == pytest.approx(np.full(5, math.pi / 3))
    # a circle of radius v/w from the same start returns to it after one revolution
    w = 0.5
    T = 2 * math.pi / w
    t = np.linspace(0.0, T, 9)
    x, y, h = integrate_pose(t, np.full(9, 0.4), np.full(9, w), x0=1.0, y0=-2.0, heading0=0.3)
    assert (x[-1], y[-1]) == pytest.approx((1.0, -2.0), abs=1e-12)
    # half way round it is a diameter 2 v / w away from the start
    assert math.hypot(x[4] - 1.0, y[4] + 2.0) == pytest.approx(2 * 0.4 / w, rel=1e-12)
    assert h[-1] == pytest.approx(0.3 + 2 * math.pi)


def test_actual_radius_is_alpha_times_the_commanded_one():
    """Eq (3): R = alpha r_c (the chapter's vinyl: alpha = 1.5)."""
    from skidsteer.model.kinematics import actual_radius, commanded_wheel_speeds

    wl, wr = commanded_wheel_speeds(0.4, 2.0, VEH.r, VEH.B)
    assert float(actual_radius(wl, wr, VEH.B, 1.5)) == pytest.approx(3.0, rel=1e-12)
    assert float(actual_radius(wr, wl, VEH.B, 1.5)) == pytest.approx(-3.0, rel=1e-12)
