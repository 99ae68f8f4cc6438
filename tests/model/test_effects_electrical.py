"""Effects inside the motors: regeneration, winding heat (causal, settling) and per-motor
no-load currents, and the exact causal low-pass."""

from __future__ import annotations

import numpy as np
import pytest
from effect_ctx import step_context as _ctx

from skidsteer.model.effects import library

from skidsteer.model.effects_electrical import causal_lowpass


def test_regen_efficiency_multiplies_when_generating(pioneer):
    v, _ = pioneer
    e = library()["regen-efficiency"]
    w = np.array([5.0, 5.0])
    tau = np.array([2.0, -2.0])  # motoring, generating
    i = tau / v.motor_constant
    u = v.K_T * v.gear * w + v.R_e * i
    ctx = _ctx(pioneer, w, w)
    i2, _, u2, _ = e.electrical(ctx, {"eta_gen": 0.6}, i, i, u, u)
    assert i2[0] == i[0]
    # generating: the electrical power of the shaft is eta_gen tau omega, i = tau eta_gen/(K_T gear)
    np.testing.assert_allclose(i2[1], tau[1] * 0.6 / (v.K_T * v.gear))
    np.testing.assert_allclose(u2 - v.R_e * i2, v.K_T * v.gear * w)  # the back-EMF is unchanged


def test_winding_temperature_is_causal_and_settles(pioneer):
    v, _ = pioneer
    e = library()["winding-temperature"]
    t = np.arange(0, 200, 0.02)
    i = np.where(t > 10, 4.0, 0.0)
    i_future = i.copy()
    i_future[t > 100] = 8.0
    ctx = _ctx(pioneer, np.ones(t.size), np.ones(t.size), t=t, extra={"i_l": i, "i_r": i})
    ctx_f = _ctx(pioneer, np.ones(t.size), np.ones(t.size), t=t, extra={"i_l": i_future, "i_r": i_future})
    vals = {"wt_k": 0.03, "wt_tau": 20.0}
    hl, _ = e.heat(ctx, vals, i, i)
    hf, _ = e.heat(ctx_f, vals, i_future, i_future)
    past = t <= 100
    np.testing.assert_array_equal(hl[past], hf[past])  # the future does not heat the past
    assert hl[t <= 10].max() == 0.0
    # after 4.5 time constants the filtered copper loss is R_e i^2 to 1 %
    assert hl[np.searchsorted(t, 100.0)] == pytest.approx(v.R_e * 16.0, rel=0.012)
    _, _, u2, _ = e.electrical(ctx, vals, i, i, np.zeros_like(i), np.zeros_like(i))
    k = np.searchsorted(t, 100.0)
    assert u2[k] == pytest.approx(v.R_e * 0.03 * hl[k] * 4.0)


def test_causal_lowpass_is_exact_for_ramps_and_over_gaps():
    """A piecewise-linear input through the filter, against the ODE's exact solution."""
    from scipy.integrate import solve_ivp

    t = np.r_[np.arange(0, 10, 0.02), np.arange(12, 20, 0.02)]
    x = np.interp(t, [0, 5, 11, 20], [0.0, 8.0, 2.0, 6.0])  # kinks on sample times or in the gap
    y = causal_lowpass(t, x, 3.0)
    ref = solve_ivp(lambda s, yy: (np.interp(s, t, x) - yy) / 3.0, (0, t[-1]), [0.0], t_eval=t, max_step=0.01, rtol=1e-10, atol=1e-12).y[0]
    np.testing.assert_allclose(y, ref, atol=1e-6)
    # causal: changing the future does not change the past
    x2 = x.copy()
    x2[t > 15] = 0.0
    np.testing.assert_array_equal(causal_lowpass(t, x2, 3.0)[t <= 15], y[t <= 15])


def test_side_no_load_current_is_per_motor(pioneer):
    """Each side gets its own constant current along its rotation, and the voltage its R_e drop."""
    v, _ = pioneer
    e = library()["side-no-load-current"]
    ctx = _ctx(pioneer, [3.0, -3.0], [-2.0, 2.0])
    z = np.zeros(2)
    il, ir, ul, ur = e.electrical(ctx, {"i_0l": 0.3, "i_0r": 0.8}, z, z, z, z)
    np.testing.assert_allclose(il, [0.3, -0.3], rtol=1e-6)
    np.testing.assert_allclose(ir, [-0.8, 0.8], rtol=1e-6)
    np.testing.assert_allclose(ul, v.R_e * il)
    np.testing.assert_allclose(ur, v.R_e * ir)
    # equal per-motor currents are the shared no-load current
    a = e.electrical(ctx, {"i_0l": 0.4, "i_0r": 0.4}, z, z, z, z)
    b = library()["no-load-current"].electrical(ctx, {"i_0": 0.4}, z, z, z, z)
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y)
