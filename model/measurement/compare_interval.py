"""What a comparison adds to a log's charge error when a calibration is given: the log's
coverage by the calibration's operating region and the 95 % prediction interval of its
measured charge (parameters, correlated noise, run-to-run discrepancy, and the predicted
charge outside the coverage)."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, Sequence

import numpy as np

from .coverage import coverage, features
from ..errors import InputError
from ..params import Vehicle
from .predict import Prediction, Prepared, one_step, split_values
from ..robot import DriveModel
from ..status import IntervalStatus
from .uncertainty import ChargeInterval, charge_variance, interval_from_parts


def log_features(prep: Prepared, pred: Prediction, vehicle: Vehicle) -> dict[str, np.ndarray]:
    """Coverage labels (``coverage.features``) of a log's predicted samples.

    The braking side comes from the one-step wheel torques.

    Parameters
    ----------
    prep : Prepared
        The prepared log (wheel speeds [rad/s], accelerations [rad/s^2], pitch [rad], mask).
    pred : Prediction
        Its one-step prediction (wheel torques [N m]).
    vehicle : Vehicle
        The vehicle parameters.

    Returns
    -------
    dict str -> ndarray
        Feature name to its values over the predicted samples, ndarray (n_pred,).
    """
    m = prep.mask
    pitch = prep.pitch[m] if prep.log.has("pitch") else None
    return features(prep.omega_l[m], prep.omega_r[m], prep.domega_l[m], prep.domega_r[m], vehicle, pitch=pitch, tau_l=pred.left.tau[m], tau_r=pred.right.tau[m])


def log_coverage(prep: Prepared, pred: Prediction, vehicle: Vehicle, region: Any) -> Any:
    """The share of a log's predicted samples outside a calibration's region.

    Parameters
    ----------
    prep : Prepared
        The prepared log.
    pred : Prediction
        Its one-step prediction (wheel torques [N m]).
    vehicle : Vehicle
        The vehicle parameters.
    region : coverage.Region
        The calibration's operating region.

    Returns
    -------
    coverage.Coverage
        Its ``outside`` mask is over the predicted samples.
    """
    return coverage(region, log_features(prep, pred, vehicle), prep.weights[prep.mask])


def predicted_charge(pred: Prediction, weights: np.ndarray) -> float:
    """Predicted charge: the integral of ``|i_l| + |i_r|`` over the predicted samples.

    Parameters
    ----------
    pred : Prediction
        The prediction (currents [A], ``mask``).
    weights : ndarray (N,)
        Time each sample represents [s].

    Returns
    -------
    float
        Charge [C].
    """
    m = pred.mask
    return float(np.sum(weights[m] * (np.abs(pred.left.i[m]) + np.abs(pred.right.i[m]))))


def charge_sensitivity(prep: Prepared, model: DriveModel, names: Sequence[str], cov: np.ndarray) -> np.ndarray:
    """dQ_hat/dtheta of the predicted charge, by central differences of the one-step prediction.

    The steps are a tenth of each parameter's standard error (one-sided where a step leaves
    the physical range).

    Parameters
    ----------
    prep : Prepared
        The prepared log.
    model : DriveModel
        The model, its values (chapter symbols and effect parameters) those around which
        to differentiate.
    names : sequence of str (k,)
        The parameters.
    cov : ndarray (k, k)
        Their covariance.

    Returns
    -------
    ndarray (k,)
        [C per unit of each parameter].
    """
    values = dict(model.values or {})
    defaults = {k: p.value for e in model.effects for k, p in dict(getattr(e, "params", {}) or {}).items()}
    _, _, full = split_values({**defaults, **values}, model.vehicle, model.terrain)
    g = np.zeros(len(names))
    for j, k in enumerate(names):
        sd = math.sqrt(cov[j, j]) if np.isfinite(cov[j, j]) else 0.0
        x = float(full.get(k, 0.0))
        h = 0.1 * sd if sd > 0 else 1e-6 * max(abs(x), 1e-3)
        q = []
        for xx in (x - h, x, x + h):
            try:
                q.append(predicted_charge(one_step(prep, model.replace(values={**values, k: xx})), prep.weights))
            except InputError:  # a step outside the physical range (c_rr at 0): one-sided
                q.append(math.nan)
        d = [(q[2] - q[0]) / (2 * h), (q[2] - q[1]) / h, (q[1] - q[0]) / h]
        g[j] = next((x for x in d if math.isfinite(x)), 0.0)
    return g


def log_charge_interval(prep: Prepared, pred: Prediction, model: DriveModel, unc: Any, outside: np.ndarray | None = None) -> Any:
    """The 95 % prediction interval of a log's measured charge relative to the predicted one.

    It combines the parameters, correlated noise, run-to-run discrepancy, and the predicted
    charge outside the coverage.

    Parameters
    ----------
    prep : Prepared
        The prepared log (sample weights [s]).
    pred : Prediction
        Its one-step prediction (currents [A]).
    model : DriveModel
        The model predicted with.
    unc : uncertainty.Uncertainty
        The calibration's parameter covariance and noise model.
    outside : ndarray of bool (n_pred,), optional
        Over the predicted samples: outside the calibration's coverage.

    Returns
    -------
    uncertainty.ChargeInterval
        Relative interval [%] of the measured charge around the predicted one [C]; its
        ``note`` keeps the interval's own note and adds the widening outside the coverage.
    """
    Q = predicted_charge(pred, prep.weights)
    if getattr(unc, "not_identified", None):
        # the covariance of unidentified parameters is a pseudo-inverse's: finite along what
        # the data fixed, silent on the rest; an interval from it would look fine and mean nothing
        return ChargeInterval(IntervalStatus.NOT_IDENTIFIED, Q, None, math.inf, {}, unc.advice())
    m = pred.mask
    T = float(prep.weights[m].sum())
    g = charge_sensitivity(prep, model, unc.names, unc.cov)
    Q_out = 0.0
    if outside is not None and outside.any():
        rate = (np.abs(pred.left.i[m]) + np.abs(pred.right.i[m])) * prep.weights[m]
        Q_out = float(rate[outside].sum())
    ci = interval_from_parts(Q, charge_variance(Q, T, g, unc, Q_out), unc.noise)
    if getattr(unc, "held", None):
        ci = replace(ci, note="; ".join(n for n in (ci.note, unc.held_note()) if n))
    if Q_out > 0 and ci.interval_pct is not None:
        widened = (f"widened for the {100 * Q_out / Q:.0f} % of the predicted charge outside the calibration's coverage "
                   f"(relative sd {unc.noise.unseen_rel_sd:g} assumed there)")
        ci = replace(ci, note="; ".join(n for n in (ci.note, widened) if n))
    return ci


__all__ = ["log_features", "log_coverage", "predicted_charge", "charge_sensitivity", "log_charge_interval"]
