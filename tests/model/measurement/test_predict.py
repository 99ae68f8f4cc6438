"""predict: the one-step prediction against independent evaluations of the physics (exact
inverse dynamics, the full friction quadrature, the motor identities), its symmetries, the
ground it assumes, and the samples it excludes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import dynamics as D
from skidsteer.model import params as P
from skidsteer.model.measurement.compare import compare_log
from skidsteer.model.measurement.logs import read_log, write_log
from skidsteer.model.measurement.predict import one_step, prepare, resistance, sample_weights
from skidsteer.model.robot import DriveModel

V = P.vehicle("pioneer3at")
T = P.terrain("vinyl")


def test_left_right_mirror_symmetry(tmp_path, exact_log):
    log = exact_log(tmp_path)
    cols = {"t": log.t, "omega_l": log["omega_r"], "omega_r": log["omega_l"], "i_l": log["i_r"], "i_r": log["i_l"]}
    mirrored = read_log(write_log(tmp_path / "mirror.csv", cols))
    a, b = one_step(log, DriveModel(V, T)), one_step(mirrored, DriveModel(V, T))
    np.testing.assert_allclose(a.left.i[a.mask], b.right.i[b.mask], rtol=1e-9, atol=1e-9)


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
            exact = D.resistance_torques(wl, wr, V, terr, contact=D.Contact(loads=loads))
            for f, e in zip(fast, exact):
                np.testing.assert_allclose(f, e, rtol=1e-10, atol=1e-12)


def test_gravity_is_counted_once(tmp_path, exact_log):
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
    np.testing.assert_array_equal(base.left.i[m], flat.left.i[m])
    grade = library()["grade"]
    g = one_step(plog, DriveModel(V, T, [grade], {"grade_k": 1.0}))
    gl, _ = D.gravity_torques(V, plog["pitch"])
    res_l, res_r = resistance(flat.left.omega, flat.right.omega, V, T)
    cos1 = np.cos(plog["pitch"]) - 1.0
    np.testing.assert_allclose((g.left.tau - flat.left.tau)[m], (gl + cos1 * res_l)[m], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose((g.right.i - flat.right.i)[m], ((gl + cos1 * res_r) / V.motor_constant)[m], rtol=1e-9, atol=1e-12)
    c = compare_log(plog, V, T, [grade], {"grade_k": 1.0}, rollout=False)
    assert c.to_dict()["ground"].startswith("logged pitch")
    assert compare_log(plog, V, T, rollout=False).to_dict()["ground"].startswith("flat: the logged pitch is not used")


def test_standstill_excluded_and_counted(tmp_path, exact_log):
    log = exact_log(tmp_path, stop=True)
    prep = prepare(log, V)
    still = (log.t > 8.0) & (log.t < 10.0)
    ex = {e.rule: e for e in prep.exclusions}
    assert ex["standstill"].count == int(still.sum())
    assert ex["near-standstill"].count == 2 * (prep.window // 2)
    assert not prep.mask[still].any()
    assert prep.n_used == len(log) - ex["standstill"].count - ex["near-standstill"].count
    assert ex["derivative-filter"].action == "smoothed" and ex["derivative-filter"].count == len(log)


def test_one_step_with_the_grade_effect_is_the_models_inverse_dynamics_on_a_grade():
    # the grade effect makes the one-step prediction exactly model.dynamics with pitch:
    # gravity along the heading and every normal load times cos(pitch)
    from skidsteer.model import params as P
    from skidsteer.model.dynamics import Contact, inverse_dynamics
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
    ref_l, ref_r = inverse_dynamics(wl, wr, al, ar, v, t, contact=Contact(pitch=pitch))
    assert tl == pytest.approx(ref_l, rel=1e-9, abs=1e-12)
    assert tr == pytest.approx(ref_r, rel=1e-9, abs=1e-12)


def test_prediction_holds_left_and_right_motor_states(tmp_path, exact_log):
    """``Prediction`` keeps one MotorState per side; the per-side names read them, and the
    states obey the motor model's identities (U = E + R_e i, P = U i = P_m + P_e)."""
    from skidsteer.model.power import MotorState

    p = one_step(exact_log(tmp_path), DriveModel(V, T))
    assert isinstance(p.left, MotorState) and isinstance(p.right, MotorState)
    assert p.left.i is p.left.i and p.right.U is p.right.U and p.left.P is p.left.P and p.right.omega is p.right.omega
    assert p.channel("tau_r") is p.right.tau
    m = p.mask
    for s in (p.left, p.right):
        np.testing.assert_allclose(s.U[m], V.K_T * V.gear * s.omega[m] + V.R_e * s.i[m], rtol=1e-12)
        np.testing.assert_allclose(s.P[m], s.U[m] * s.i[m], rtol=1e-12)
        np.testing.assert_allclose(s.P_m[m] + s.P_e[m], s.P[m], rtol=1e-12)
        np.testing.assert_allclose(s.P_e[m], V.R_e * s.i[m] ** 2, rtol=1e-9, atol=1e-12)


def test_sample_weights_integrate_by_the_trapezoidal_rule_within_each_segment(tmp_path):
    t = np.r_[np.linspace(0.0, 2.0, 21), np.linspace(5.0, 5.2, 3), [9.0]]
    cols = {"t": t, "omega_l": 2.0 + np.sin(t), "omega_r": 3.0 + np.cos(t), "i_l": 1.0 + 0.1 * t, "i_r": 1.0 + 0.2 * t}
    log = read_log(write_log(tmp_path / "gaps.csv", cols, {"vehicle": "pioneer3at"}))
    assert [tuple(x) for x in log.segments] == [(0, 21), (21, 24), (24, 25)]
    w = sample_weights(log)
    y = 3.0 * t + 1.0  # linear: the trapezoidal rule is exact
    assert np.sum((w * y)[:21]) == pytest.approx(3.0 * 2.0**2 / 2 + 2.0)
    assert np.sum((w * y)[21:24]) == pytest.approx(3.0 * (5.2**2 - 5.0**2) / 2 + 0.2)
    assert w[24] == 0.0  # a lone sample stands for no time


def test_the_drive_model_values_override_the_terrain(exact_log, tmp_path):
    """A chapter symbol in the model's values is the same prediction as the terrain with it."""
    log = exact_log(tmp_path)
    a = one_step(log, DriveModel(V, T, (), {"mu": 0.9, "c_rr": 0.03}))
    b = one_step(log, DriveModel(V, P.with_values(V, T, {"mu": 0.9, "c_rr": 0.03})[1]))
    m = a.mask
    np.testing.assert_array_equal(a.left.i[m], b.left.i[m])
    assert not np.allclose(a.left.i[m], one_step(log, DriveModel(V, T)).left.i[m])
