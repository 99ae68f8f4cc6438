"""compare_metrics: the metrics' definitions, and the charge and energy errors against
integrals evaluated by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.measurement.compare_metrics import channel_metrics, charge_error, energy_error, measured_channels, window_errors
from skidsteer.model.measurement.predict import one_step, prepare
from skidsteer.model.robot import DriveModel

V = P.vehicle("pioneer3at")
T = P.terrain("vinyl")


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


def test_a_metric_that_is_not_a_number_says_why():
    import numpy as np

    from skidsteer.model.measurement.compare_metrics import channel_metrics

    m = channel_metrics(np.full(10, 2.0), np.linspace(1, 3, 10), "A")
    assert np.isnan(m.fit_pct) and "constant (2 A)" in m.note and m.to_dict()["note"] == m.note
    m = channel_metrics(np.full(3, np.nan), np.ones(3), "A")
    assert m.n == 0 and "no sample" in m.note
    assert channel_metrics(np.arange(5.0), np.arange(5.0)).note == ""


def test_charge_and_energy_errors_are_the_relative_errors_of_the_integrals(exact_log, tmp_path):
    """The exact model's charge and energy errors are near 0; a prediction scaled by 1.1
    (currents and power) errs by +10 % exactly, in every window too."""
    log = exact_log(tmp_path)
    prep = prepare(log, V)
    p = one_step(prep, DriveModel(V, T))
    q, excl = charge_error(p, log, prep.weights)
    assert abs(q) < 0.3 and 0.0 <= excl < 10.0
    from dataclasses import replace

    from skidsteer.model import power as PW

    def scaled(s):
        return PW.motor_state(s.tau, s.omega, V, i=1.1 * s.i, U=s.U, P=1.1 * s.P)

    big = replace(p, left=scaled(p.left), right=scaled(p.right))
    meas = {k: v for k, v in measured_channels(log).items()}
    # against the model's own prediction as the measurement: exactly +10 %
    own = {"P_l": np.nan_to_num(p.left.P), "P_r": np.nan_to_num(p.right.P)}
    assert energy_error(big, own, prep.weights) == pytest.approx(10.0, rel=1e-9)
    assert energy_error(p, {"i_l": meas["i_l"]}, prep.weights) is None  # no voltage logged, no energy
    w = window_errors(p, log, prep.weights, 5.0)
    assert w["count"] == 4 and w["charge_error_pct_max_abs"] < 1.0
