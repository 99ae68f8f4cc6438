"""The model against a measurement log: metrics of the one-step prediction
(``skidsteer.model.predict``) and of the closed-loop rollout, charge and energy errors,
coverage and prediction intervals of a log.

**Rollout** (the closed-loop simulation from the logged commands) lives in
``skidsteer.model.simulate``; ``compare_log`` calls it when the log has commands.

Metrics per channel (on the included samples): NRMSE fit % = 100 (1 - ||y - yhat|| /
||y - mean(y)||), RMSE, bias = mean(yhat - y). When the log's currents are magnitudes the
predicted currents are compared as ``|i|``. Charge error = relative error of the integral
of ``|i_l| + |i_r|`` over the included samples; energy error (when voltages are logged) of
the integral of the power drawn (``sigma(u_l i_l) + sigma(u_r i_r)``, eq 47).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from . import power as PW
from .errors import InputError
from .logs import MeasurementLog
from .params import PARAMETER_SPEC, Terrain, Vehicle
from .signals import DerivativeFilter

from .predict import V_STILL, CHANNELS, Prepared, Prediction, prepare, split_values, one_step


# ---------------------------------------------------------------------------------------
# metrics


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


# one sign for every charge and energy error the reports state (text and JSON), and for the
# interval printed beside it
SIGN_CONVENTION = ("errors are predicted relative to measured, 100 (predicted / measured - 1) %: positive when the model "
                   "predicts more than the robot drew; charge_error_interval_pct is the 95 % interval of that error "
                   "(charge_interval_pct and measured_vs_predicted_pct state the same interval as measured relative to predicted)")


@dataclass(frozen=True)
class LogComparison:
    """One log's comparison: one-step, and rollout when available.

    Attributes
    ----------
    log : MeasurementLog
    vehicle, terrain : Vehicle, Terrain
        The parameters the prediction used.
    one_step : Prediction
    channels : dict str -> ChannelMetrics
        One-step metrics per measured channel.
    charge_error_pct : float
        Relative error of the predicted charge over the predicted samples [%].
    charge_excluded_pct : float
        Share of the measured charge in excluded samples [%].
    energy_error_pct : float or None
        Relative error of the drawn energy [%] (None without logged voltages).
    windows : dict
        Charge errors over consecutive windows (``window_errors``).
    rollout : Prediction or None
    rollout_channels : dict str -> ChannelMetrics
    rollout_note : str
    effects : tuple of str
        Names of the effects applied.
    coverage : Coverage or None
        Against the calibration's region (None: no region given).
    charge_interval : ChargeInterval or None
        The 95 % interval of the measured charge (None: no uncertainty given).
    sanity : SanityReport or None
        The log's sanity checks (``skidsteer.model.sanity``).
    """

    log: MeasurementLog
    vehicle: Vehicle
    terrain: Terrain
    one_step: Prediction
    channels: dict[str, ChannelMetrics]
    charge_error_pct: float
    charge_excluded_pct: float
    energy_error_pct: float | None
    windows: dict[str, Any]
    rollout: Prediction | None = None
    rollout_channels: dict[str, ChannelMetrics] = field(default_factory=dict)
    rollout_note: str = ""
    effects: tuple[str, ...] = ()
    coverage: Any = None  # coverage.Coverage against the calibration's region (None: no region given)
    charge_interval: Any = None  # uncertainty.ChargeInterval (None: no uncertainty given)
    sanity: Any = None  # sanity.SanityReport of the log (None: not checked)

    @property
    def measured_vs_predicted_pct(self) -> float:
        """100 (Q / Q_hat - 1): the measured charge relative to the predicted one [%] (the
        quantity ``charge_interval_pct`` bounds)."""
        e = self.charge_error_pct
        return -e / (1 + e / 100) if math.isfinite(e) and e > -100 else math.nan

    @property
    def charge_error_interval_pct(self) -> tuple[float, float] | None:
        """The 95 % interval of ``charge_error_pct``, ``100 (Q_hat / Q - 1)`` [%], in the
        same sign as the charge error (positive: the model predicts more than was drawn);
        None without a reported interval. It is ``charge_interval``'s interval of
        ``100 (Q / Q_hat - 1)`` mapped through ``x -> -x / (1 + x/100)`` (decreasing)."""
        ci = self.charge_interval
        if ci is None or ci.interval_pct is None:
            return None
        lo, hi = ci.interval_pct

        def err(x: float) -> float:
            return -x / (1 + x / 100) if x > -100 else math.inf

        return (err(hi), err(lo))

    @property
    def charge_inside(self) -> bool | None:
        """Whether the measured charge lies in its 95 % interval (None: no interval reported)."""
        iv = self.charge_error_interval_pct
        e = self.charge_error_pct
        if iv is None or not math.isfinite(e):
            return None
        return bool(iv[0] <= e <= iv[1])

    @property
    def ground(self) -> str:
        """How the ground enters the prediction (reported: gravity is counted once)."""
        if "grade" in self.effects:
            return "logged pitch: gravity along the heading by the grade effect"
        if self.log.has("pitch"):
            return "flat: the logged pitch is not used (add the grade effect to use it)"
        return "flat (no pitch logged)"

    def to_dict(self) -> dict[str, Any]:
        """The ``compare --json`` object of one log.

        Returns
        -------
        dict
        """
        d: dict[str, Any] = {
            "file": self.log.path,
            "vehicle": self.vehicle.name,
            "terrain": self.terrain.name,
            "kind": "one-step",
            "channels": {k: m.to_dict() for k, m in self.channels.items()},
            "charge_error_pct": self.charge_error_pct,
            "charge_excluded_pct": self.charge_excluded_pct,
            "energy_error_pct": self.energy_error_pct,
            "windows": self.windows,
            "samples": {"rows": len(self.log), "used": int(self.one_step.mask.sum())},
            "filter": self.one_step.filter_text,
            "exclusions": [e.to_dict() for e in self.one_step.exclusions],
            "repairs": [r.to_dict() for r in self.log.repairs],
            "current": "magnitude" if self.log.current_magnitude else "signed",
            "effects": list(self.effects),
            "ground": self.ground,
            "coverage": self.coverage.to_dict() if self.coverage is not None else {"outside_pct": None, "by": {}, "note": "no calibration region (--params from `skidsteer fit`)"},
            "charge_interval_pct": list(self.charge_interval.interval_pct) if self.charge_interval is not None and self.charge_interval.interval_pct else None,
            # the same interval in the sign of charge_error_pct (predicted relative to measured)
            "charge_error_interval_pct": list(self.charge_error_interval_pct) if self.charge_error_interval_pct is not None else None,
            "charge_inside": self.charge_inside,
            "sign_convention": SIGN_CONVENTION,
            "sanity": self.sanity.to_dict() if self.sanity is not None else None,
        }
        if self.charge_interval is not None:
            d["charge_interval"] = self.charge_interval.to_dict() | {"measured_vs_predicted_pct": self.measured_vs_predicted_pct,
                                                                     "charge_error_interval_pct": d["charge_error_interval_pct"],
                                                                     "inside": self.charge_inside}
        if self.rollout is not None:
            d["rollout"] = {"kind": "rollout", "channels": {k: m.to_dict() for k, m in self.rollout_channels.items()}}
            if self.rollout_note:
                d["rollout"]["note"] = self.rollout_note
        elif self.rollout_note:
            d["rollout"] = {"kind": "rollout", "skipped": self.rollout_note}
        return d


UNIT = {"i_l": "A", "i_r": "A", "u_l": "V", "u_r": "V", "P_l": "W", "P_r": "W", "omega_l": "rad/s", "omega_r": "rad/s"}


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
    predq = np.abs(pred.i_l) + np.abs(pred.i_r)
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
    predq = np.abs(pred.i_l) + np.abs(pred.i_r)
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


def compare_log(
    log: MeasurementLog,
    vehicle: Vehicle,
    terrain: Terrain,
    effects: Sequence[Any] = (),
    values: Mapping[str, float] | None = None,
    *,
    filt: DerivativeFilter = DerivativeFilter(),
    v_still: float = V_STILL,
    window_s: float = 10.0,
    rollout: bool = True,
    region: Any = None,
    uncertainty: Any = None,
) -> LogComparison:
    """Compare the model with one log.

    One-step metrics, charge/energy errors, windows, and a rollout when the log has commands
    (``cmd_v``).

    Parameters
    ----------
    log : MeasurementLog
        The measured log.
    vehicle, terrain : Vehicle, Terrain
        The chapter's vehicle and terrain parameters.
    effects : sequence of effects
        Effects included in the model (``effect_api``), applied in order.
    values : mapping, optional
        Parameter values (chapter symbols and effect parameters).
    filt : DerivativeFilter
        The derivative filter of the one-step prediction.
    v_still : float
        Standstill threshold on the wheel surface speed [m/s].
    window_s : float
        Window of the windowed charge errors [s].
    rollout : bool
        Also simulate the logged commands in closed loop.
    region : coverage.Region, optional
        Adds the log's coverage.
    uncertainty : uncertainty.Uncertainty, optional
        Adds the 95 % interval of the measured charge, widened by the predicted charge
        outside the region.

    Returns
    -------
    LogComparison
        The one-step prediction, per-channel metrics, charge and energy errors [%], windowed
        charge errors, the rollout (if any), the coverage and the charge interval.
    """
    from .sanity import require_sane

    # patterns that are not motion, units that disagree with the other channels: refused
    # before any number is computed from them (model.sanity)
    sanity = require_sane([log], vehicle, terrain)[0]
    prep = prepare(log, vehicle, filt=filt, v_still=v_still)
    if prep.n_used < 3:  # refused as fit and diagnose do: no metric exists without samples
        raise InputError(f"{log.path}: only {prep.n_used} samples can be predicted ({'; '.join(f'{e.count} {e.rule}' for e in prep.exclusions if e.action == 'excluded') or 'none moving'}): nothing to compare")
    pred = one_step(prep, vehicle, terrain, effects, values)
    cov = log_coverage(prep, pred, vehicle, region) if region is not None else None
    ci = None
    if uncertainty is not None:
        ci = log_charge_interval(prep, pred, vehicle, terrain, effects, values, uncertainty, None if cov is None else cov.outside)
    veh, ter, _ = split_values({k: v for k, v in dict(values or {}).items() if k in PARAMETER_SPEC}, vehicle, terrain)
    meas = measured_channels(log)
    chans: dict[str, ChannelMetrics] = {}
    for name in CHANNELS:
        if name not in meas or name.startswith("omega"):
            continue  # one-step uses the measured speeds: no omega prediction to score
        yhat = predicted_for_comparison(pred, log, name)
        chans[name] = channel_metrics(np.where(pred.mask, meas[name], np.nan), yhat, UNIT[name])
    q_err, q_excl = charge_error(pred, log, prep.weights)
    e_err = None
    if "P_l" in meas and "P_r" in meas:
        Pm = np.fmax(meas["P_l"], 0) + np.fmax(meas["P_r"], 0)
        Ph = np.fmax(pred.P_l, 0) + np.fmax(pred.P_r, 0)
        ok = pred.mask & np.isfinite(Pm) & np.isfinite(Ph)
        e_err = _integral_error(np.where(ok, Pm, 0.0), np.where(ok, Ph, 0.0), np.where(ok, prep.weights, 0.0))
    win = window_errors(pred, log, prep.weights, window_s)
    ro, ro_ch, note = None, {}, ""
    if rollout:
        ro, ro_ch, note = _rollout(log, veh, ter, effects, values, meas)
    return LogComparison(log, veh, ter, pred, chans, q_err, q_excl, e_err, win, ro, ro_ch, note, tuple(getattr(e, "name", str(e)) for e in effects), cov, ci,
                         sanity)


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
    from .coverage import features

    m = prep.mask
    pitch = prep.pitch[m] if prep.log.has("pitch") else None
    return features(prep.omega_l[m], prep.omega_r[m], prep.domega_l[m], prep.domega_r[m], vehicle, pitch=pitch, tau_l=pred.tau_l[m], tau_r=pred.tau_r[m])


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
    from .coverage import coverage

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
    return float(np.sum(weights[m] * (np.abs(pred.i_l[m]) + np.abs(pred.i_r[m]))))


def charge_sensitivity(prep: Prepared, vehicle: Vehicle, terrain: Terrain, effects: Sequence[Any], values: Mapping[str, float] | None,
                       names: Sequence[str], cov: np.ndarray) -> np.ndarray:
    """dQ_hat/dtheta of the predicted charge, by central differences of the one-step prediction.

    The steps are a tenth of each parameter's standard error (one-sided where a step leaves
    the physical range).

    Parameters
    ----------
    prep : Prepared
        The prepared log.
    vehicle, terrain : Vehicle, Terrain
        The chapter's vehicle and terrain parameters.
    effects : sequence of effects
        Effects included in the model.
    values : mapping or None
        Parameter values (chapter symbols and effect parameters) around which to differentiate.
    names : sequence of str (k,)
        The parameters.
    cov : ndarray (k, k)
        Their covariance.

    Returns
    -------
    ndarray (k,)
        [C per unit of each parameter].
    """
    defaults = {k: p.value for e in effects for k, p in dict(getattr(e, "params", {}) or {}).items()}
    _, _, full = split_values({**defaults, **dict(values or {})}, vehicle, terrain)
    g = np.zeros(len(names))
    for j, k in enumerate(names):
        sd = math.sqrt(cov[j, j]) if np.isfinite(cov[j, j]) else 0.0
        x = float(full.get(k, 0.0))
        h = 0.1 * sd if sd > 0 else 1e-6 * max(abs(x), 1e-3)
        q = []
        for xx in (x - h, x, x + h):
            try:
                q.append(predicted_charge(one_step(prep, vehicle, terrain, effects, {**dict(values or {}), k: xx}), prep.weights))
            except InputError:  # a step outside the physical range (c_rr at 0): one-sided
                q.append(math.nan)
        d = [(q[2] - q[0]) / (2 * h), (q[2] - q[1]) / h, (q[1] - q[0]) / h]
        g[j] = next((x for x in d if math.isfinite(x)), 0.0)
    return g


def log_charge_interval(prep: Prepared, pred: Prediction, vehicle: Vehicle, terrain: Terrain, effects: Sequence[Any],
                        values: Mapping[str, float] | None, unc: Any, outside: np.ndarray | None = None) -> Any:
    """The 95 % prediction interval of a log's measured charge relative to the predicted one.

    It combines the parameters, correlated noise, run-to-run discrepancy, and the predicted
    charge outside the coverage.

    Parameters
    ----------
    prep : Prepared
        The prepared log (sample weights [s]).
    pred : Prediction
        Its one-step prediction (currents [A]).
    vehicle, terrain : Vehicle, Terrain
        The chapter's vehicle and terrain parameters.
    effects : sequence of effects
        Effects included in the model.
    values : mapping or None
        Parameter values (chapter symbols and effect parameters).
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
    from .status import IntervalStatus
    from .uncertainty import ChargeInterval, charge_variance, interval_from_parts

    Q = predicted_charge(pred, prep.weights)
    if getattr(unc, "not_identified", None):
        # the covariance of unidentified parameters is a pseudo-inverse's: finite along what
        # the data fixed, silent on the rest; an interval from it would look fine and mean nothing
        return ChargeInterval(IntervalStatus.NOT_IDENTIFIED, Q, None, math.inf, {}, unc.advice())
    m = pred.mask
    T = float(prep.weights[m].sum())
    g = charge_sensitivity(prep, vehicle, terrain, effects, values, unc.names, unc.cov)
    Q_out = 0.0
    if outside is not None and outside.any():
        rate = (np.abs(pred.i_l[m]) + np.abs(pred.i_r[m])) * prep.weights[m]
        Q_out = float(rate[outside].sum())
    ci = interval_from_parts(Q, charge_variance(Q, T, g, unc, Q_out), unc.noise)
    if getattr(unc, "held", None):
        from dataclasses import replace as _replace

        ci = _replace(ci, note="; ".join(n for n in (ci.note, unc.held_note()) if n))
    if Q_out > 0 and ci.interval_pct is not None:
        from dataclasses import replace as _replace

        widened = (f"widened for the {100 * Q_out / Q:.0f} % of the predicted charge outside the calibration's coverage "
                   f"(relative sd {unc.noise.unseen_rel_sd:g} assumed there)")
        ci = _replace(ci, note="; ".join(n for n in (ci.note, widened) if n))
    return ci


def log_program(log: MeasurementLog) -> Any:
    """The logged commands as a ``Program`` for the closed-loop simulation.

    Segment k runs from sample k to sample k+1 with the target speed ``cmd_v[k+1]`` and the
    radius ``cmd_radius[k]``; the program's ramp rate is the largest logged rate of change of
    ``cmd_v``, so a logged ramp is reproduced, and a step in the log becomes that ramp.

    Parameters
    ----------
    log : MeasurementLog
        With ``cmd_v`` (and optionally ``cmd_radius``).

    Returns
    -------
    programs.Program

    Raises
    ------
    InputError
        Empty ``cmd_v`` cells (a rollout needs a command at every sample).
    """
    from .programs import Program, Segment

    t = log.t - log.t[0]
    v = log["cmd_v"]
    if np.isnan(v).any():
        j = int(np.flatnonzero(np.isnan(v))[0])
        raise InputError(f"{log.path}: line {log.lines[j]}: cmd_v is empty; a rollout needs a command at every sample")
    rad = log["cmd_radius"] if "cmd_radius" in log.data else np.full(t.size, math.inf)
    dt = np.diff(t)
    rate = float(np.max(np.abs(np.diff(v)) / dt)) if t.size > 1 else 1.0
    segs = [Segment(float(dt[k]), float(v[k + 1]), float(rad[k])) for k in range(t.size - 1)]
    segs.append(Segment(float(np.median(dt)) if dt.size else 0.02, float(v[-1]), float(rad[-1])))
    return Program(f"commands of {log.name}", tuple(segs), max(rate, 1e-6), "from a measurement log")


def _rollout(log, vehicle, terrain, effects, values, meas):
    """Closed-loop simulation from the logged commands, via ``skidsteer.model.simulate``."""
    if not log.has("cmd_v"):
        return None, {}, "no commands (cmd_v) logged"
    try:
        from . import simulate as S  # the closed-loop simulator
    except ImportError:
        return None, {}, "skidsteer.model.simulate is not available"
    if len(log.segments) > 1:
        return None, {}, "the log has gaps: a rollout from commands needs one contiguous run"
    prog = log_program(log)
    rate = 1.0 / log.dt_median
    dt = 1e-3
    n_sub = max(1, int(round(1.0 / (rate * dt))))
    dt = 1.0 / (rate * n_sub)
    try:
        # a logged pitch drives the simulated plant in time (gravity through the grade effect,
        # as in the one-step prediction); otherwise the ground is flat
        series = (log.t - log.t[0], log["pitch"]) if log.has("pitch") else None  # the run starts at 0
        sim = S.simulate(vehicle, terrain, prog, effects=effects, values=values, dt=dt, rate_hz=rate, ground=S.Ground(), pitch_series=series)
    except InputError:
        raise
    except Exception as e:  # a failing simulation is reported, not hidden
        return None, {}, f"rollout failed: {type(e).__name__}: {e}"
    pred = _as_prediction(sim, log, vehicle)
    ch: dict[str, ChannelMetrics] = {}
    for name in CHANNELS:
        if name in meas:
            ch[name] = channel_metrics(np.where(pred.mask, meas[name], np.nan), predicted_for_comparison(pred, log, name), UNIT[name])
    note = ""
    if log.has("pitch") and np.nanmax(np.abs(log["pitch"])) > 0:
        graded = any(getattr(e, "name", "") == "grade" for e in effects)
        note = "the logged pitch drives the rollout in time; " + ("gravity acts through the grade effect" if graded else "without the grade effect it adds no gravity (flat-ground base model)")
    return pred, ch, note


def _as_prediction(sim: Any, log: MeasurementLog, vehicle: Vehicle) -> Prediction:
    if isinstance(sim, Prediction):
        return sim
    t = log.t
    ts = np.asarray(sim.t, float) + log.t[0]
    get = lambda k: np.interp(t, ts, np.asarray(getattr(sim, k), float)) if hasattr(sim, k) else np.full(t.size, np.nan)  # noqa: E731
    ch = {k: get(k) for k in ("omega_l", "omega_r", "tau_l", "tau_r", "i_l", "i_r", "u_l", "u_r")}
    P_l = get("P_l") if hasattr(sim, "P_l") else ch["u_l"] * ch["i_l"]
    P_r = get("P_r") if hasattr(sim, "P_r") else ch["u_r"] * ch["i_r"]
    mask = np.isfinite(ch["i_l"]) & (t >= ts.min()) & (t <= ts.max())
    left = PW.motor_state(ch["tau_l"], ch["omega_l"], vehicle, i=ch["i_l"], U=ch["u_l"], P=P_l)
    right = PW.motor_state(ch["tau_r"], ch["omega_r"], vehicle, i=ch["i_r"], U=ch["u_r"], P=P_r)
    return Prediction("rollout", t, left, right, mask)


__all__ = [
    "ChannelMetrics", "channel_metrics", "measured_channels", "predicted_for_comparison", "charge_error", "window_errors", "LogComparison",
    "compare_log", "log_features", "log_coverage", "predicted_charge", "charge_sensitivity", "log_charge_interval", "log_program",
]
