"""One-step prediction and metrics, tested against independent evaluations of the physics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import dynamics as D
from skidsteer.model import params as P
from skidsteer.model.predict import one_step, prepare, resistance
from skidsteer.model.robot import DriveModel
from skidsteer.model.compare import compare_log
from skidsteer.model.compare_metrics import channel_metrics
from skidsteer.model.logs import read_log, write_log
from skidsteer.model.signals import DerivativeFilter, quantum, smooth_derivative

V = P.vehicle("pioneer3at")
T = P.terrain("vinyl")


def exact_log(tmp_path, *, rate=50.0, duration=20.0, extra_torque=None, magnitude=False, stop=False, name="exact.csv"):
    """A log whose currents are the chapter's inverse dynamics evaluated exactly (full
    quadrature, analytic derivatives) on smooth wheel speeds: arcs of changing curvature."""
    t = np.arange(0.0, duration, 1.0 / rate)
    wl = 3.0 + 1.5 * np.sin(2 * np.pi * t / 7.0)
    wr = 3.0 + 1.5 * np.sin(2 * np.pi * t / 5.0 + 1.0)
    dwl = 1.5 * 2 * np.pi / 7.0 * np.cos(2 * np.pi * t / 7.0)
    dwr = 1.5 * 2 * np.pi / 5.0 * np.cos(2 * np.pi * t / 5.0 + 1.0)
    if stop:  # a 2 s stop in the middle
        s = (t > 8.0) & (t < 10.0)
        wl, wr, dwl, dwr = (np.where(s, 0.0, a) for a in (wl, wr, dwl, dwr))
    tl, tr = D.inverse_dynamics(wl, wr, dwl, dwr, V, T)
    if extra_torque is not None:
        tl, tr = tl + extra_torque * wl, tr + extra_torque * wr
    il, ir = tl / V.motor_constant, tr / V.motor_constant
    ke = V.K_T * V.gear
    ul, ur = ke * wl + V.R_e * il, ke * wr + V.R_e * ir
    cols = {"t": t, "omega_l": wl, "omega_r": wr, "i_l": np.abs(il) if magnitude else il, "i_r": np.abs(ir) if magnitude else ir}
    if not magnitude:
        cols |= {"u_l": ul, "u_r": ur}
    meta = {"vehicle": "pioneer3at", "terrain": "vinyl"} | ({"current": "magnitude"} if magnitude else {})
    return read_log(write_log(tmp_path / name, cols, meta))


def test_one_step_reproduces_exact_inverse_dynamics(tmp_path):
    log = exact_log(tmp_path)
    c = compare_log(log, V, T, rollout=False)
    for k in ("i_l", "i_r", "u_l", "u_r", "P_l", "P_r"):
        assert c.channels[k].fit_pct > 99.0, (k, c.channels[k])
    assert abs(c.charge_error_pct) < 0.3
    assert abs(c.energy_error_pct) < 0.5
    # voltage identity of the motor model, re-evaluated here: u = K_T gear omega + R_e i
    p = c.one_step
    m = p.mask
    np.testing.assert_allclose(p.u_l[m], V.K_T * V.gear * p.omega_l[m] + V.R_e * p.i_l[m], rtol=1e-12)
    np.testing.assert_allclose(p.P_r[m], p.u_r[m] * p.i_r[m], rtol=1e-12)


def test_left_right_mirror_symmetry(tmp_path):
    log = exact_log(tmp_path)
    cols = {"t": log.t, "omega_l": log["omega_r"], "omega_r": log["omega_l"], "i_l": log["i_r"], "i_r": log["i_l"]}
    mirrored = read_log(write_log(tmp_path / "mirror.csv", cols))
    a, b = one_step(log, DriveModel(V, T)), one_step(mirrored, DriveModel(V, T))
    np.testing.assert_allclose(a.i_l[a.mask], b.i_r[b.mask], rtol=1e-9, atol=1e-9)


def test_resistance_is_the_quadrature_for_any_load_split():
    """predict.resistance (per-patch friction, cached, scaled by pressure and mu) against
    the full quadrature of dynamics.resistance_torques, even and uneven loads."""
    rng = np.random.default_rng(1)
    n = 2000
    th = rng.uniform(-math.pi, math.pi, n)
    lam = rng.uniform(0.05, 8.0, n)
    wl, wr = lam * np.cos(th), lam * np.sin(th)
    uneven = D.Loads(0.3 + 0.05 * np.sin(th), 0.2 * np.ones(n), 0.27 - 0.05 * np.sin(th), 0.23 * np.ones(n))
    for terr in (T, P.with_values(V, T, {"mu": 0.9, "K": 0.02, "c_rr": 0.01})[1]):
        for loads in (D.EVEN_LOADS, uneven):
            fast = resistance(wl, wr, V, terr, loads)
            exact = D.resistance_torques(wl, wr, V, terr, loads=loads)
            for f, e in zip(fast, exact):
                np.testing.assert_allclose(f, e, rtol=1e-10, atol=1e-12)


def test_gravity_is_counted_once(tmp_path):
    """The base model is flat: a logged pitch changes nothing until the grade effect is
    added, and then exactly the gravity r m g sin(pitch)/2 per side (not twice) and the
    cos(pitch) reduction of the normal load, as in model.dynamics."""
    from skidsteer.model.effects import library

    log = exact_log(tmp_path)
    pitch = 0.08 * np.sin(2 * np.pi * log.t / 9.0)
    cols = {c: log[c] for c in ("t", "omega_l", "omega_r", "i_l", "i_r", "u_l", "u_r")} | {"pitch": pitch}
    plog = read_log(write_log(tmp_path / "pitched.csv", cols, {"vehicle": "pioneer3at"}))
    flat, base = one_step(log, DriveModel(V, T)), one_step(plog, DriveModel(V, T))
    m = flat.mask
    np.testing.assert_array_equal(base.i_l[m], flat.i_l[m])
    grade = library()["grade"]
    g = one_step(plog, DriveModel(V, T, [grade], {"grade_k": 1.0}))
    gl, _ = D.gravity_torques(V, plog["pitch"])
    res_l, res_r = resistance(flat.omega_l, flat.omega_r, V, T)
    cos1 = np.cos(plog["pitch"]) - 1.0
    np.testing.assert_allclose((g.tau_l - flat.tau_l)[m], (gl + cos1 * res_l)[m], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose((g.i_r - flat.i_r)[m], ((gl + cos1 * res_r) / V.motor_constant)[m], rtol=1e-9, atol=1e-12)
    c = compare_log(plog, V, T, [grade], {"grade_k": 1.0}, rollout=False)
    assert c.to_dict()["ground"].startswith("logged pitch")
    assert compare_log(plog, V, T, rollout=False).to_dict()["ground"].startswith("flat: the logged pitch is not used")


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


def test_standstill_excluded_and_counted(tmp_path):
    log = exact_log(tmp_path, stop=True)
    prep = prepare(log, V)
    still = (log.t > 8.0) & (log.t < 10.0)
    ex = {e.rule: e for e in prep.exclusions}
    assert ex["standstill"].count == int(still.sum())
    assert ex["near-standstill"].count == 2 * (prep.window // 2)
    assert not prep.mask[still].any()
    assert prep.n_used == len(log) - ex["standstill"].count - ex["near-standstill"].count
    assert ex["derivative-filter"].action == "smoothed" and ex["derivative-filter"].count == len(log)


def test_metrics_definitions():
    rng = np.random.default_rng(0)
    y = rng.normal(size=500)
    assert channel_metrics(y, y).fit_pct == pytest.approx(100.0)
    assert channel_metrics(y, np.full_like(y, y.mean())).fit_pct == pytest.approx(0.0, abs=1e-9)
    m = channel_metrics(y, y + 0.3)
    assert m.bias == pytest.approx(0.3) and m.rmse == pytest.approx(0.3)
    assert m.fit_pct == pytest.approx(100 * (1 - 0.3 * math.sqrt(500) / np.linalg.norm(y - y.mean())))
    nan_y = y.copy()
    nan_y[:10] = np.nan
    assert channel_metrics(nan_y, y).n == 490


def test_magnitude_logs_compare_absolute_values(tmp_path):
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


def test_effect_hooks_change_the_prediction_as_declared(tmp_path):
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


def test_rollout_runs_and_is_labelled_when_commands_are_logged():
    from pathlib import Path

    log = read_log(Path(__file__).resolve().parents[1] / "data" / "badlogs" / "clean.csv")
    c = compare_log(log, V, T)
    d = c.to_dict()
    assert d["kind"] == "one-step"
    assert d["rollout"]["kind"] == "rollout" and "channels" in d["rollout"]
    # the fixture was made by the same closed-loop simulator: the rollout reproduces it
    assert c.rollout_channels["omega_l"].fit_pct > 95.0


def test_one_step_with_the_grade_effect_is_the_models_inverse_dynamics_on_a_grade():
    # the grade effect makes the one-step prediction exactly model.dynamics with pitch:
    # gravity along the heading and every normal load times cos(pitch)
    from skidsteer.model import params as P
    from skidsteer.model.dynamics import inverse_dynamics
    from skidsteer.model.effect_api import StepContext
    from skidsteer.model.effects import combined_loads, extra_torques, library

    v, t = P.vehicle("pioneer3at"), P.terrain("vinyl")
    rng = np.random.default_rng(4)
    wl, wr = rng.uniform(0.5, 8, 50), rng.uniform(0.5, 8, 50)
    al, ar = rng.normal(size=50), rng.normal(size=50)
    pitch = rng.uniform(-0.3, 0.3, 50)
    ctx = StepContext(t=np.arange(50.0), omega_l=wl, omega_r=wr, domega_l=al, domega_r=ar, pitch=pitch, vehicle=v, terrain=t, extra={})
    grade = [library()["grade"]]
    vals = {"grade_k": 1.0}
    loads = combined_loads(grade, ctx, vals)
    rl, rr = resistance(wl, wr, v, t, loads)
    from skidsteer.model.dynamics import mass_matrix

    M = mass_matrix(v, t.alpha)
    gl, gr = extra_torques(grade, ctx, vals)
    tl = M[0, 0] * al + M[0, 1] * ar + rl + gl
    tr = M[1, 0] * al + M[1, 1] * ar + rr + gr
    ref_l, ref_r = inverse_dynamics(wl, wr, al, ar, v, t, pitch=pitch)
    assert tl == pytest.approx(ref_l, rel=1e-9, abs=1e-12)
    assert tr == pytest.approx(ref_r, rel=1e-9, abs=1e-12)


def test_prediction_holds_left_and_right_motor_states(tmp_path):
    """``Prediction`` keeps one MotorState per side; the per-side names read them, and the
    states obey the motor model's identities (U = E + R_e i, P = U i = P_m + P_e)."""
    from skidsteer.model.power import MotorState

    p = one_step(exact_log(tmp_path), DriveModel(V, T))
    assert isinstance(p.left, MotorState) and isinstance(p.right, MotorState)
    assert p.i_l is p.left.i and p.u_r is p.right.U and p.P_l is p.left.P and p.omega_r is p.right.omega
    assert p.channel("tau_r") is p.right.tau
    m = p.mask
    for s in (p.left, p.right):
        np.testing.assert_allclose(s.U[m], V.K_T * V.gear * s.omega[m] + V.R_e * s.i[m], rtol=1e-12)
        np.testing.assert_allclose(s.P[m], s.U[m] * s.i[m], rtol=1e-12)
        np.testing.assert_allclose(s.P_m[m] + s.P_e[m], s.P[m], rtol=1e-12)
        np.testing.assert_allclose(s.P_e[m], V.R_e * s.i[m] ** 2, rtol=1e-9, atol=1e-12)


def test_a_metric_that_is_not_a_number_says_why():
    import numpy as np

    from skidsteer.model.compare_metrics import channel_metrics

    m = channel_metrics(np.full(10, 2.0), np.linspace(1, 3, 10), "A")
    assert np.isnan(m.fit_pct) and "constant (2 A)" in m.note and m.to_dict()["note"] == m.note
    m = channel_metrics(np.full(3, np.nan), np.ones(3), "A")
    assert m.n == 0 and "no sample" in m.note
    assert channel_metrics(np.arange(5.0), np.arange(5.0)).note == ""
