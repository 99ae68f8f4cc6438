"""compare_interval: the predicted charge is the integral of the predicted currents, its
sensitivity matches what the model's structure implies, and an interval resting on
parameters the calibration did not identify is not given."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.measurement.compare_interval import charge_sensitivity, log_charge_interval, predicted_charge
from skidsteer.model.measurement.predict import one_step, prepare
from skidsteer.model.robot import DriveModel
from skidsteer.model.status import IntervalStatus
from skidsteer.model.measurement.uncertainty import NoiseModel, Uncertainty

V = P.vehicle("pioneer3at")
T = P.terrain("vinyl")


class _Gain:
    """The drive reports g_k times the model's current: the charge is linear in g_k."""

    name = "gain"
    explain = "test"
    params = {"g_k": P.Parameter("g_k", 1.0, "1")}

    def electrical(self, ctx, values, i_l, i_r, u_l, u_r):
        return values["g_k"] * i_l, values["g_k"] * i_r, u_l, u_r


def test_the_predicted_charge_is_the_integral_of_the_currents(exact_log, tmp_path):
    log = exact_log(tmp_path)
    prep = prepare(log, V)
    p = one_step(prep, DriveModel(V, T))
    m = p.mask
    t = log.t
    # the trapezoidal integral over each contiguous run of predicted samples, by hand
    y = np.where(m, np.abs(p.left.i) + np.abs(p.right.i), 0.0)
    runs = np.flatnonzero(np.diff(np.r_[0, m.astype(int), 0]))
    want = sum(np.trapezoid(y[a:b], t[a:b]) for a, b in zip(runs[::2], runs[1::2]))
    assert predicted_charge(p, prep.weights) == pytest.approx(want, rel=1e-12)


def test_the_sensitivity_to_a_gain_on_the_current_is_the_charge_itself(exact_log, tmp_path):
    """Q(g_k) = g_k Q(1) exactly, so dQ/dg_k = Q(1); the friction's sensitivity has the sign
    of physics: more friction, more charge."""
    log = exact_log(tmp_path)
    prep = prepare(log, V)
    model = DriveModel(V, T, (_Gain(),), {"g_k": 1.0})
    q1 = predicted_charge(one_step(prep, model), prep.weights)
    g = charge_sensitivity(prep, model, ["g_k", "mu"], np.diag([0.01**2, 0.02**2]))
    assert g[0] == pytest.approx(q1, rel=1e-6)
    assert g[1] > 0


def test_no_interval_rests_on_unidentified_parameters(exact_log, tmp_path):
    log = exact_log(tmp_path)
    prep = prepare(log, V)
    model = DriveModel(V, T)
    p = one_step(prep, model)
    unc = Uncertainty(("mu", "K"), np.diag([1e-4, math.inf]), NoiseModel(0.3, 0.2, 0.02, 0.05, 3), {"K": "only mu*K is fixed"})
    ci = log_charge_interval(prep, p, model, unc)
    assert ci.status == IntervalStatus.NOT_IDENTIFIED and ci.interval_pct is None and "K" in ci.note
    ok = log_charge_interval(prep, p, model, Uncertainty(("mu",), np.diag([1e-4]), NoiseModel(0.3, 0.2, 0.02, 0.05, 3)))
    lo, hi = ok.interval_pct
    assert lo < 0 < hi
