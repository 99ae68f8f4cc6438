"""The model against a measurement log: metrics of the one-step prediction
(``skidsteer.model.measurement.predict``) and of the closed-loop rollout, charge and energy errors,
coverage and prediction intervals of a log.

**Rollout** (the closed-loop simulation from the logged commands) lives in
``skidsteer.model.simulate``; ``compare_log`` calls it when the log has commands.

The metrics are ``skidsteer.model.measurement.compare_metrics``'s; the coverage and the charge interval
``skidsteer.model.measurement.compare_interval``'s; the rollout ``skidsteer.model.measurement.compare_rollout``'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from .compare_interval import log_charge_interval, log_coverage
from .compare_metrics import (
    UNIT,
    ChannelMetrics,
    channel_metrics,
    charge_error,
    energy_error,
    measured_channels,
    predicted_for_comparison,
    window_errors,
)
from .compare_rollout import rollout as closed_loop
from ..errors import InputError
from .logs import MeasurementLog
from ..params import PARAMETER_SPEC, Terrain, Vehicle
from .predict import CHANNELS, V_STILL, Prediction, one_step, prepare, split_values
from ..robot import DriveModel
from .sanity import require_sane
from .signals import DerivativeFilter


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
        The log's sanity checks (``skidsteer.model.measurement.sanity``).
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
    # patterns that are not motion, units that disagree with the other channels: refused
    # before any number is computed from them (model.sanity)
    sanity = require_sane([log], vehicle, terrain)[0]
    prep = prepare(log, vehicle, filt=filt, v_still=v_still)
    if prep.n_used < 3:  # refused as fit and diagnose do: no metric exists without samples
        raise InputError(f"{log.path}: only {prep.n_used} samples can be predicted ({'; '.join(f'{e.count} {e.rule}' for e in prep.exclusions if e.action == 'excluded') or 'none moving'}): nothing to compare")
    model = DriveModel(vehicle, terrain, tuple(effects), dict(values or {}))
    pred = one_step(prep, model)
    cov = log_coverage(prep, pred, vehicle, region) if region is not None else None
    ci = None if uncertainty is None else log_charge_interval(prep, pred, model, uncertainty, None if cov is None else cov.outside)
    # the chapter's symbols among the values, applied: the parameters the comparison reports
    veh, ter, _ = split_values({k: v for k, v in model.values.items() if k in PARAMETER_SPEC}, vehicle, terrain)
    meas = measured_channels(log)
    chans: dict[str, ChannelMetrics] = {}
    for name in CHANNELS:
        if name not in meas or name.startswith("omega"):
            continue  # one-step uses the measured speeds: no omega prediction to score
        yhat = predicted_for_comparison(pred, log, name)
        chans[name] = channel_metrics(np.where(pred.mask, meas[name], np.nan), yhat, UNIT[name])
    q_err, q_excl = charge_error(pred, log, prep.weights)
    win = window_errors(pred, log, prep.weights, window_s)
    ro, ro_ch, note = closed_loop(log, model.replace(vehicle=veh, terrain=ter), meas) if rollout else (None, {}, "")
    return LogComparison(log, veh, ter, pred, chans, q_err, q_excl, energy_error(pred, meas, prep.weights), win, ro, ro_ch, note,
                         tuple(getattr(e, "name", str(e)) for e in effects), cov, ci, sanity)

__all__ = ["SIGN_CONVENTION", "LogComparison", "compare_log"]
