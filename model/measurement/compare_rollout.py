"""The closed-loop rollout of a log: its logged commands simulated (``skidsteer.model.simulate``)
and the simulation read as a prediction of the log."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import power as PW
from .. import simulate as S
from .compare_metrics import UNIT, ChannelMetrics, channel_metrics, predicted_for_comparison
from ..errors import InputError
from .logs import MeasurementLog
from ..params import Vehicle
from .predict import CHANNELS, Prediction
from ..programs import Program, Segment
from ..robot import DriveModel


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


def rollout(log: MeasurementLog, model: DriveModel, meas: dict[str, np.ndarray]) -> tuple[Prediction | None, dict[str, ChannelMetrics], str]:
    """Closed-loop simulation from the logged commands, via ``skidsteer.model.simulate``.

    Parameters
    ----------
    log : MeasurementLog
        The measured log, with commands (``cmd_v``) and one contiguous segment.
    model : DriveModel
        The simulated plant (chapter values applied to its vehicle and terrain).
    meas : dict str -> ndarray (N,)
        The log's measured channels (``compare_metrics.measured_channels``).

    Returns
    -------
    pred : Prediction or None
        The rollout at the log's samples (None: not run).
    channels : dict str -> ChannelMetrics
        Its metrics per measured channel.
    note : str
        Why it was not run, or how the logged pitch entered it.
    """
    vehicle, effects = model.vehicle, model.effects
    if not log.has("cmd_v"):
        return None, {}, "no commands (cmd_v) logged"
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
        sim = S.simulate(vehicle, model.terrain, prog, effects=effects, values=model.values, dt=dt, rate_hz=rate, ground=S.Ground(), pitch_series=series)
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


__all__ = ["log_program", "rollout"]
