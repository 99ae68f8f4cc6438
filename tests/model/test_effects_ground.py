"""Resistance effects at the wheels (viscous, speed-dependent rolling, unequal sides) against
the formulas they state."""

from __future__ import annotations

import numpy as np
from effect_ctx import step_context as _ctx

from skidsteer.model.effects import library
from skidsteer.model.params import G


def test_viscous_and_rolling_speed_scale_as_stated(pioneer):
    v, ter = pioneer
    lib = library()
    w = np.array([-3.0, 1.0, 2.0, 6.0])
    ctx = _ctx(pioneer, w, 2 * w)
    dl, dr = lib["viscous"].torques(ctx, {"visc_c": 0.25})
    np.testing.assert_allclose(dl, 0.25 * w)
    np.testing.assert_allclose(dr, 0.5 * w)
    # rolling-speed: the rolling torque r c_rr m g/2 grows by k (r omega)^2, against the motion
    dl, _ = lib["rolling-speed"].torques(ctx, {"crr_v2": 2.0})
    roll = v.r * ter.c_rr * v.m * G / 2
    np.testing.assert_allclose(dl, roll * 2.0 * (v.r * w) ** 2 * np.sign(w), rtol=1e-6)


def test_no_load_current_and_asymmetry(pioneer):
    v, ter = pioneer
    lib = library()
    ctx = _ctx(pioneer, [3.0, -3.0], [3.0, -3.0])
    i = np.zeros(2)
    u = np.zeros(2)
    i2, _, u2, _ = lib["no-load-current"].electrical(ctx, {"i_0": 0.4}, i, i, u, u)
    np.testing.assert_allclose(i2, [0.4, -0.4], rtol=1e-6)
    np.testing.assert_allclose(u2, v.R_e * i2)
    dl, dr = lib["side-asymmetry"].torques(ctx, {"asym_k": 0.3})
    roll = v.r * ter.c_rr * v.m * G / 2
    np.testing.assert_allclose(dr, [0.3 * roll, -0.3 * roll], rtol=1e-6)
    np.testing.assert_allclose(dl, -dr)  # what one side gains the other loses
