"""compare: one log compared with the model (metrics per channel, charge and energy errors,\neffects, magnitudes) against logs made by exact physics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.measurement.compare import compare_log
from skidsteer.model.measurement.signals import DerivativeFilter, quantum, smooth_derivative

V = P.vehicle("pioneer3at")
T = P.terrain("vinyl")


def test_one_step_reproduces_exact_inverse_dynamics(tmp_path, exact_log):
    log = exact_log(tmp_path)
    c = compare_log(log, V, T, rollout=False)
    for k in ("i_l", "i_r", "u_l", "u_r", "P_l", "P_r"):
        assert c.channels[k].fit_pct > 99.0, (k, c.channels[k])
    assert abs(c.charge_error_pct) < 0.3
    assert abs(c.energy_error_pct) < 0.5
    # voltage identity of the motor model, re-evaluated here: u = K_T gear omega + R_e i
    p = c.one_step
    m = p.mask
    np.testing.assert_allclose(p.left.U[m], V.K_T * V.gear * p.left.omega[m] + V.R_e * p.left.i[m], rtol=1e-12)
    np.testing.assert_allclose(p.right.P[m], p.right.U[m] * p.right.i[m], rtol=1e-12)


def test_magnitude_logs_compare_absolute_values(tmp_path, exact_log):
    signed = exact_log(tmp_path, name="s.csv")
    mag = exact_log(tmp_path, magnitude=True, name="m.csv")
    assert mag.current_magnitude
    assert (signed["i_l"] < 0).any()  # the inner side brakes: magnitudes differ from values
    a = compare_log(signed, V, T, rollout=False)
    b = compare_log(mag, V, T, rollout=False)
    assert b.channels["i_l"].fit_pct > 99.0
    assert b.charge_error_pct == pytest.approx(a.charge_error_pct, abs=1e-9)


class _Gain:
    """A test effect: the drive reports k times the model's current."""

    name = "gain"
    explain = "test"
    params = {"g_k": P.Parameter("g_k", 1.1, "1")}

    def electrical(self, ctx, values, i_l, i_r, u_l, u_r):
        return values["g_k"] * i_l, values["g_k"] * i_r, u_l, u_r


class _Visc:
    name = "visc"
    explain = "test"
    params = {"v_c": P.Parameter("v_c", 0.3, "N m s/rad")}

    def torques(self, ctx, values):
        return values["v_c"] * ctx.omega_l, values["v_c"] * ctx.omega_r


def test_effect_hooks_change_the_prediction_as_declared(tmp_path, exact_log):
    log = exact_log(tmp_path)
    base = compare_log(log, V, T, rollout=False)
    g = compare_log(log, V, T, [_Gain()], rollout=False)
    assert g.charge_error_pct == pytest.approx(1.1 * (100 + base.charge_error_pct) - 100, rel=1e-9)
    # a log with a speed-proportional loss: the model without it under-predicts, with it fits
    vlog = exact_log(tmp_path, extra_torque=0.3, name="visc.csv")
    without = compare_log(vlog, V, T, rollout=False)
    with_ = compare_log(vlog, V, T, [_Visc()], rollout=False)
    assert without.channels["i_l"].bias < -0.1
    assert with_.channels["i_l"].fit_pct > 99.0
    assert with_.channels["i_l"].fit_pct > without.channels["i_l"].fit_pct + 5


def test_derivative_filter_exact_on_polynomials_and_respects_segments():
    t = np.linspace(0, 4, 201)
    y = 1.0 + 2.0 * t - 0.7 * t**2
    s = smooth_derivative(t, y, [(0, 100), (100, 201)], DerivativeFilter(0.1, 2))
    np.testing.assert_allclose(s.y, y, atol=1e-10)
    np.testing.assert_allclose(s.dy, 2.0 - 1.4 * t, atol=1e-9)
    # a step between two segments does not leak into either
    y2 = np.where(np.arange(201) < 100, 0.0, 5.0)
    s2 = smooth_derivative(t, y2, [(0, 100), (100, 201)])
    assert np.max(np.abs(s2.dy)) < 1e-9
    # a segment shorter than the window gives no estimate
    s3 = smooth_derivative(t, y, [(0, 3), (3, 201)])
    assert not s3.valid[:3].any() and s3.valid[3:].all()


def test_filter_on_quantised_speeds_like_the_husky():
    # 6.5 Hz, steps of 1/127 m/s on r = 0.165 m, a 1 rad/s^2 ramp
    q = 1 / 127 / 0.165
    t = np.arange(0, 30, 1 / 6.5)
    w = np.round((0.5 + 1.0 * np.minimum(t, 3.0) + 0.2 * np.sin(t)) / q) * q
    assert abs(quantum(w) - q) < 1e-9
    s = smooth_derivative(t, w, [(0, t.size)])
    true = np.where(t < 3.0, 1.0, 0.0) + 0.2 * np.cos(t)
    inner = (np.abs(t - 3.0) > 0.8) & (t > 0.8) & (t < 29.2)
    # the derivative error is bounded by the quantisation through the 5-point fit
    bound = 2 * q / (t[1] - t[0]) / math.sqrt(10) + 0.02
    assert np.max(np.abs(s.dy[inner] - true[inner])) < bound
