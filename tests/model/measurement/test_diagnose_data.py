"""diagnose_data: the prepared logs, the noise floor of an exact model, the predictions of a
Problem (against an independent evaluation) and the capped rms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model.measurement.diagnose_data import CAP_Z, Problem, capped_rms, noise_floor, prepare_logs
from skidsteer.model.effects import library
from skidsteer.model.errors import InputError
from skidsteer.model.measurement.logs import read_log, write_log
from skidsteer.model.measurement.predict import one_step
from skidsteer.model.robot import DriveModel


def test_diagnose_predicts_with_compare_one_step(simulated_log, pioneer):
    """diagnose's predictions (predict.one_step with the cached per-patch friction) equal an
    independent evaluation through dynamics.inverse_dynamics (full quadrature with each
    effect's load split) and the motor model, for every effect of the library."""
    from skidsteer.model import dynamics as D
    from skidsteer.model import power as PW
    from skidsteer.model.effect_api import StepContext
    from skidsteer.model.effects import apply_electrical, combined_loads, extra_torques

    path, _, _ = simulated_log("load-split")
    v, t = pioneer
    d = prepare_logs([read_log(path, vehicle=v)], DriveModel(v, t))[0]
    prob = Problem([d], DriveModel(v, t))
    p, m = d.prep, d.prep.mask
    extra = {c: np.asarray(p.log[c])[m] for c in p.log.data if c not in ("t", "omega_l", "omega_r", "pitch")}
    ctx = StepContext(p.t[m], p.omega_l[m], p.omega_r[m], p.domega_l[m], p.domega_r[m], p.pitch[m], v, t, extra)
    for name, e in library().items():
        vals = {k: p_.value * 1.3 + 0.01 for k, p_ in e.params.items()}
        got = prob.predict([e], vals)[0]
        loads = combined_loads([e], ctx, vals)
        tl, tr = D.inverse_dynamics(ctx.omega_l, ctx.omega_r, ctx.domega_l, ctx.domega_r, v, t, contact=D.Contact(loads=loads))
        dl, dr = extra_torques([e], ctx, vals)
        tl, tr = tl + dl, tr + dr
        il, ir = PW.current(tl, v), PW.current(tr, v)
        ul, ur = PW.voltage(tl, ctx.omega_l, v), PW.voltage(tr, ctx.omega_r, v)
        want = dict(zip(("i_l", "i_r", "u_l", "u_r"), apply_electrical([e], ctx, vals, il, ir, ul, ur)))
        for c in ("i_l", "i_r", "u_l", "u_r"):
            np.testing.assert_allclose(got[c], np.broadcast_to(want[c], got[c].shape), rtol=1e-9, atol=1e-9, err_msg=name)


def _exact_log(tmp_path, vehicle, terrain, sigma_i, sigma_w=0.0, seed=0):
    """A 60 s turn at 50 Hz with smooth wheel speeds (plus ``sigma_w`` of noise) and the
    chapter model's own currents and voltages plus white noise ``sigma_i`` [A] / [V]."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 60.0, 0.02)
    cols = {"t": t, "omega_l": 6.0 + np.sin(0.2 * t), "omega_r": 4.0 + np.sin(0.2 * t), "i_l": 1.0 + 0.1 * np.sin(t), "i_r": 1.0 + 0.1 * np.cos(t)}
    p = one_step(read_log(write_log(tmp_path / "speeds.csv", cols, {}), vehicle=vehicle), DriveModel(vehicle, terrain))
    m = p.mask
    cols = {k: x[m] for k, x in cols.items()}
    for side, s in ((p.left, "l"), (p.right, "r")):
        cols[f"omega_{s}"] = cols[f"omega_{s}"] + rng.normal(0.0, sigma_w, m.sum())
        cols[f"i_{s}"] = s_i = side.i[m] + rng.normal(0.0, sigma_i, m.sum())
        cols[f"u_{s}"] = side.U[m] + rng.normal(0.0, sigma_i, m.sum())
        assert np.all(np.isfinite(s_i))
    return read_log(write_log(tmp_path / f"exact_{sigma_w:g}.csv", cols, {}), vehicle=vehicle)


def test_the_noise_floor_of_an_exact_model_is_the_measurement_noise(tmp_path, pioneer):
    """Smooth wheel speeds, the model's own currents and voltages plus 0.2 A / 0.2 V of white
    noise: the exact model's residual is that noise alone, so the floor is 0.2 at every
    sample and the scaled residual is at the noise level; noisy speeds raise the floor (the
    friction responds to the speed ratio), never lower it."""
    v, t = pioneer
    d = prepare_logs([_exact_log(tmp_path, v, t, 0.2)], DriveModel(v, t))[0]
    for c in ("i_l", "i_r", "u_l", "u_r"):
        assert np.median(d.scale[c]) == pytest.approx(0.2, rel=0.1)
    prob = Problem([d], DriveModel(v, t))
    assert capped_rms(prob.vector(prob.raw_residuals([], {}))) == pytest.approx(1.0, abs=0.1)
    # a model 20 % off in friction shows far above the floor
    assert capped_rms(prob.vector(prob.raw_residuals([], {"mu": 1.2 * t.mu}))) > 2.0
    dn = prepare_logs([_exact_log(tmp_path, v, t, 0.2, sigma_w=0.05)], DriveModel(v, t))[0]
    again = noise_floor(dn, DriveModel(v, t), seed=1)
    for c in ("i_l", "i_r"):
        assert np.median(dn.scale[c]) > np.median(d.scale[c])
        # a fresh draw of the perturbation gives the same floor
        assert np.median(again[c]) == pytest.approx(np.median(dn.scale[c]), rel=0.1)


def test_a_log_with_too_few_predicted_samples_is_refused(simulated_log, pioneer, tmp_path):
    v, t = pioneer
    path, _, _ = simulated_log("")
    log = read_log(path, vehicle=v)
    cols = {c: log[c][:12] for c in ("t", "omega_l", "omega_r", "i_l", "i_r")}
    short = read_log(write_log(tmp_path / "short.csv", cols, {}), vehicle=v)
    with pytest.raises(InputError, match="short.csv: only .* samples can be predicted"):
        prepare_logs([short], DriveModel(v, t))


def test_capped_rms_is_the_rms_of_gaussian_noise_and_ignores_a_few_outliers():
    rng = np.random.default_rng(0)
    z = rng.normal(0.0, 1.0, 200000)
    # E[min(z^2, 9)] = 1 - 6 phi(3) + 16 P(z > 3) = 0.99501 for a standard normal
    assert capped_rms(z) ** 2 == pytest.approx(0.99501, abs=0.007)
    z[:1000] = 50.0  # 0.5 % of single-sample outliers
    assert math.sqrt(np.mean(z**2)) > 3.0
    assert capped_rms(z) < 1.05
    assert capped_rms(np.full(100, 2.0)) == pytest.approx(2.0)
    assert capped_rms(np.full(100, 100.0)) == pytest.approx(CAP_Z)
