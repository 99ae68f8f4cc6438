"""Metrics of a prediction against a measurement log, per channel and of the charge.

Per channel (on the included samples): NRMSE fit % = 100 (1 - ||y - yhat|| / ||y -
mean(y)||), RMSE, bias = mean(yhat - y). When the log's currents are magnitudes the
predicted currents are compared as ``|i|``. Charge error = relative error of the integral
of ``|i_l| + |i_r|`` over the included samples; energy error (when voltages are logged) of
the integral of the power drawn (``sigma(u_l i_l) + sigma(u_r i_r)``, eq 47).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .logs import MeasurementLog
from .predict import Prediction

UNIT = {"i_l": "A", "i_r": "A", "u_l": "V", "u_r": "V", "P_l": "W", "P_r": "W", "omega_l": "rad/s", "omega_r": "rad/s"}


@dataclass(frozen=True)
class ChannelMetrics:
    """Agreement of one channel, over ``n`` samples.

    Attributes
    ----------
    fit_pct : float
        NRMSE fit [%], ``100 (1 - ||y - yhat|| / ||y - mean y||)``.
    rmse : float
        Root-mean-square error, in the channel's unit.
    bias : float
        Mean of predicted minus measured, in the channel's unit.
    n : int
        Samples compared.
    unit : str
    note : str
        Why a metric is not a number (no sample compared, a constant measurement), else "".
    """

    fit_pct: float
    rmse: float
    bias: float
    n: int
    unit: str = ""
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The metrics as the ``compare --json`` channel object.

        Returns
        -------
        dict
            ``fit_pct``, ``rmse``, ``bias``, ``n``, ``unit``, and ``note`` (why a metric is
            missing, "" when none is).
        """
        return {"fit_pct": self.fit_pct, "rmse": self.rmse, "bias": self.bias, "n": self.n, "unit": self.unit, "note": self.note}


def channel_metrics(y: np.ndarray, yhat: np.ndarray, unit: str = "") -> ChannelMetrics:
    """Metrics of prediction ``yhat`` against measurement ``y`` over their finite samples.

    Parameters
    ----------
    y, yhat : array_like (N,)
        Measured and predicted values (NaN where absent).
    unit : str
        Unit of the channel (e.g. "A", "V"), for the report.

    Returns
    -------
    ChannelMetrics
    """
    y = np.asarray(y, float)
    yhat = np.asarray(yhat, float)
    ok = np.isfinite(y) & np.isfinite(yhat)
    n = int(ok.sum())
    if n == 0:
        return ChannelMetrics(math.nan, math.nan, math.nan, 0, unit, "no sample has both a measured and a predicted value")
    e = yhat[ok] - y[ok]
    spread = float(np.linalg.norm(y[ok] - y[ok].mean()))
    fit = 100.0 * (1.0 - float(np.linalg.norm(e)) / spread) if spread > 0 else math.nan
    note = "" if spread > 0 else f"fit % undefined: the measurement is constant ({float(y[ok][0]):g} {unit}) over the {n} samples"
    return ChannelMetrics(fit, float(np.sqrt(np.mean(e**2))), float(np.mean(e)), n, unit, note)


def measured_channels(log: MeasurementLog) -> dict[str, np.ndarray]:
    """Measured channels of a log by name (power only where voltages are logged).

    Parameters
    ----------
    log : MeasurementLog
        The measured log.

    Returns
    -------
    dict str -> ndarray (N,)
        ``i_l``, ``i_r`` [A], ``omega_l``, ``omega_r`` [rad/s], and ``u_l``, ``u_r`` [V],
        ``P_l``, ``P_r`` [W] when logged.
    """
    out = {"i_l": log["i_l"], "i_r": log["i_r"], "omega_l": log["omega_l"], "omega_r": log["omega_r"]}
    for s in ("l", "r"):
        if log.has(f"u_{s}"):
            out[f"u_{s}"] = log[f"u_{s}"]
            out[f"P_{s}"] = log[f"u_{s}"] * log[f"i_{s}"]
    return out


def predicted_for_comparison(pred: Prediction, log: MeasurementLog, name: str) -> np.ndarray:
    """A predicted channel as the log measures it (magnitudes for ``current: magnitude``).

    Parameters
    ----------
    pred : Prediction
        The prediction of the log (one-step or rollout).
    log : MeasurementLog
        The measured log.
    name : str
        One of ``CHANNELS``.

    Returns
    -------
    ndarray (N,)
    """
    y = pred.channel(name)
    if log.current_magnitude and name in ("i_l", "i_r", "P_l", "P_r"):
        return np.abs(y)
    return y


def _integral_error(meas: np.ndarray, pred: np.ndarray, w: np.ndarray) -> float:
    Q = float(np.sum(w * meas))
    Qh = float(np.sum(w * pred))
    return 100.0 * (Qh - Q) / Q if Q > 0 else math.nan


def charge_error(pred: Prediction, log: MeasurementLog, weights: np.ndarray) -> tuple[float, float]:
    """Charge error of a prediction and the share of the charge it cannot predict.

    Parameters
    ----------
    pred : Prediction
        The prediction of the log (currents [A]).
    log : MeasurementLog
        The measured log (currents [A]).
    weights : ndarray (N,)
        Time each sample represents [s] (``Prepared.weights``).

    Returns
    -------
    error_pct : float
        Relative error of the integral of ``|i_l| + |i_r|`` over the predicted samples [%].
    excluded_pct : float
        Share of the measured charge that lies in excluded samples [%].
    """
    m = pred.mask
    meas = np.abs(log["i_l"]) + np.abs(log["i_r"])
    predq = np.abs(pred.left.i) + np.abs(pred.right.i)
    err = _integral_error(np.where(m, meas, 0.0), np.where(m, predq, 0.0), weights)
    wall = np.zeros(len(log))
    for a, b in log.segments:
        if b - a > 1:
            wall[a:b] = np.gradient(log.t[a:b]) if b - a > 2 else (log.t[b - 1] - log.t[a]) / 2
    tot = float(np.sum(wall * meas))
    excl = 100.0 * (1.0 - float(np.sum(np.where(m, wall * meas, 0.0))) / tot) if tot > 0 else math.nan
    return err, excl


def window_errors(pred: Prediction, log: MeasurementLog, weights: np.ndarray, window_s: float) -> dict[str, Any]:
    """Charge error [%] over consecutive windows of ``window_s`` seconds.

    Only windows at least half covered by predicted samples count.

    Parameters
    ----------
    pred : Prediction
        The one-step prediction of ``log`` (currents [A], ``mask``).
    log : MeasurementLog
        The measured log (times [s], currents [A]).
    weights : ndarray (N,)
        Time each sample represents [s].
    window_s : float
        Window length [s].

    Returns
    -------
    dict
        ``window_s``, ``count``, ``charge_error_pct_rms``, ``charge_error_pct_max_abs``,
        ``start_s`` and ``charge_error_pct`` (per window).
    """
    t = log.t
    meas = np.abs(log["i_l"]) + np.abs(log["i_r"])
    predq = np.abs(pred.left.i) + np.abs(pred.right.i)
    edges = np.arange(t[0], t[-1] + window_s, window_s)
    errs, starts = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (t >= a) & (t < b)
        cover = float(np.sum(weights[sel]))
        if cover < 0.5 * window_s:
            continue
        w = np.where(sel & pred.mask, weights, 0.0)
        e = _integral_error(np.where(pred.mask, meas, 0.0), np.nan_to_num(np.where(pred.mask, predq, 0.0)), w)
        if math.isfinite(e):
            errs.append(e)
            starts.append(float(a))
    arr = np.asarray(errs)
    return {
        "window_s": window_s,
        "count": int(arr.size),
        "charge_error_pct_rms": float(np.sqrt(np.mean(arr**2))) if arr.size else None,
        "charge_error_pct_max_abs": float(np.max(np.abs(arr))) if arr.size else None,
        "start_s": starts,
        "charge_error_pct": errs,
    }


def energy_error(pred: Prediction, meas: dict[str, np.ndarray], weights: np.ndarray) -> float | None:
    """Relative error of the drawn energy, ``sigma(u_l i_l) + sigma(u_r i_r)`` (eq 47) integrated [%].

    Parameters
    ----------
    pred : Prediction
        The prediction of the log (per-motor power [W], ``mask``).
    meas : dict str -> ndarray (N,)
        The measured channels (``measured_channels``).
    weights : ndarray (N,)
        Time each sample represents [s].

    Returns
    -------
    float or None
        None without logged voltages (no measured power).
    """
    if "P_l" not in meas or "P_r" not in meas:
        return None
    Pm = np.fmax(meas["P_l"], 0) + np.fmax(meas["P_r"], 0)
    Ph = np.fmax(pred.left.P, 0) + np.fmax(pred.right.P, 0)
    ok = pred.mask & np.isfinite(Pm) & np.isfinite(Ph)
    return _integral_error(np.where(ok, Pm, 0.0), np.where(ok, Ph, 0.0), np.where(ok, weights, 0.0))


__all__ = ["ChannelMetrics", "channel_metrics", "measured_channels", "predicted_for_comparison", "charge_error",
           "window_errors", "energy_error", "UNIT"]
