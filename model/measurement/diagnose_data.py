"""The prepared logs of a diagnosis and their one-step residual scaled by the noise.

Each log is prepared once (``predict.prepare``, flat ground, transients excluded) with the
expected std of every sample's residual if the model were exact (``noise_floor``: the
channel's own noise plus what the prediction inherits from the measured speeds). A
:class:`Problem` evaluates a set of effects on those logs and scales the residuals by that
floor; :func:`capped_rms` is the yardstick the verdict and the held-out scores use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .compare_metrics import channel_metrics
from ..errors import InputError
from .logs import MeasurementLog
from .predict import Exclusion, Prepared, one_step, prepare
from ..robot import DriveModel
from .signals import DerivativeFilter, noise_level, smooth_derivative

CURRENT_CHANNELS = ("i_l", "i_r")
VOLTAGE_CHANNELS = ("u_l", "u_r")
UNITS = {"i_l": "A", "i_r": "A", "u_l": "V", "u_r": "V"}


@dataclass(frozen=True)
class LogData:
    """One log prepared for diagnosis.

    The one-step inputs (flat ground) and the measured channels over the predicted samples.

    Attributes
    ----------
    log : MeasurementLog
    prep : Prepared
        The one-step inputs (``predict.prepare``), transients excluded.
    channels : tuple of str
        The channels compared (``i_l``, ``i_r``, and ``u_l``, ``u_r`` where logged).
    measured : dict of ndarray (n_used,)
        Each channel at the predicted samples [A] or [V].
    pitch : ndarray (n_used,)
        Logged pitch at those samples [rad] (zeros when not logged).
    block : ndarray (n_used,) of int
        Cross-validation fold (0 or 1) of each sample: alternating time blocks.
    scale : dict of ndarray (n_used,)
        Expected residual std per channel and sample if the model were exact
        (``noise_floor``) [A] or [V].
    half : ndarray (n_used,) of int
        The contiguous half of the log (0: before its middle time, 1: after) of each
        sample: the folds of the stability check (an effect must hold from one half to
        the other).
    change : ndarray (n_used,) of int or None
        Before (0) or after (1) the time where the current model's residual shifts most
        (``change_split``): the second split of the stability check, so that a change
        early or late in the log is tested as one half-way is (None: no such split).
    """

    log: MeasurementLog
    prep: Prepared
    channels: tuple[str, ...]
    measured: dict[str, np.ndarray]  # (n_used,) per channel
    pitch: np.ndarray  # logged pitch at the used samples [rad] (zeros when not logged)
    block: np.ndarray  # cross-validation fold (0/1) of each used sample
    scale: dict = field(default_factory=dict)  # expected residual std per channel and sample (n_used,)
    half: np.ndarray | None = None  # contiguous half (0/1) of each used sample
    change: np.ndarray | None = None  # before (0) / after (1) the current model's likeliest change (``change_split``)


def prepare_logs(
    logs: Sequence[MeasurementLog], model: DriveModel, block_s: float = 10.0, seed: int = 0, filt: Any = None, v_still: float | None = None
) -> list[LogData]:
    """One-step inputs of each log and the expected residual of each sample when the model is right.

    Parameters
    ----------
    logs : sequence of MeasurementLog
        The measured logs.
    model : DriveModel
        The model whose prediction's inherited noise ``noise_floor`` measures (diagnose:
        the chapter's vehicle on its terrain, no effect).
    block_s : float
        Length [s] of the alternating cross-validation blocks.
    seed : int
        Seed of the noise of ``noise_floor``.
    filt, v_still : DerivativeFilter, float, optional
        Derivative filter and standstill threshold [m/s] of ``predict.prepare`` (the base
        model is on flat ground; the logged pitch is used by the ``grade`` effect only).

    Returns
    -------
    list of LogData
        One per log, with ``scale`` from ``noise_floor``.

    Raises
    ------
    InputError
        When a log has fewer than 20 samples that can be predicted.
    """
    out = []
    kw: dict[str, Any] = {}
    if filt is not None:
        kw["filt"] = filt
    if v_still is not None:
        kw["v_still"] = v_still
    for log in logs:
        prep = prepare(log, model.vehicle, **kw)
        prep = _exclude_transients(prep)
        if prep.n_used < 20:
            raise InputError(f"{log.path}: only {prep.n_used} samples can be predicted (standstill or too short): nothing to diagnose")
        m = prep.mask
        chans = tuple(c for c in CURRENT_CHANNELS + VOLTAGE_CHANNELS if log.has(c))
        measured = {c: np.asarray(log[c], float)[m] for c in chans}
        t = log.t[m]
        block = (np.floor((t - t[0]) / block_s).astype(int) % 2).astype(int)
        half = (t >= 0.5 * (t[0] + t[-1])).astype(int)
        d = LogData(log, prep, chans, measured, prep.pitch[m], block, half=half)
        out.append(replace(d, scale=noise_floor(d, model, seed=seed, filt=filt)))
    return out


def _wide_smooth(log: MeasurementLog, y: np.ndarray, window_s: float = 0.5) -> np.ndarray:
    sm = smooth_derivative(log.t, y, log.segments, DerivativeFilter(window_s=window_s))
    return np.where(sm.valid, sm.y, y)


def noise_floor(d: LogData, model: DriveModel, seed: int = 0, window: int = 25, filt: Any = None) -> dict[str, np.ndarray]:
    """Expected std of each channel's one-step residual at each sample if the model were exact.

    It is the channel's own measurement noise plus the noise the prediction inherits from
    the measured wheel speeds (the sliding friction depends on their ratio, steeply near
    straight motion). The latter is measured by predicting twice with the speeds perturbed
    by fresh noise of the logged level and smoothing the squared difference over ``window``
    samples.

    Parameters
    ----------
    d : LogData
    model : DriveModel
        The model predicted with (its vehicle, terrain, effects and values).
    seed : int
        Seed of the fresh noise.
    window : int
        Samples over which the squared difference is smoothed.
    filt : DerivativeFilter, optional

    Returns
    -------
    dict of ndarray (n_used,)
        Per channel, the expected residual std at each used sample [A] or [V].
    """
    log = d.log
    rng = np.random.default_rng(seed)
    preds = []
    for _ in range(2):
        data = dict(d.prep.log.data)
        for c in ("omega_l", "omega_r"):
            y = np.asarray(log[c], float)
            s = noise_level(y)
            # a noise-free proxy of the speeds (a wide local fit), then fresh noise: the
            # friction's response to the speed ratio is far from linear near straight
            # motion, so the perturbation must start from clean speeds, not noisy ones
            clean = _wide_smooth(log, y)
            data[c] = clean + rng.normal(0.0, s, len(log))
        lg = replace(d.prep.log, data=data)
        pp = replace(prepare(lg, model.vehicle, **({"filt": filt} if filt is not None else {})), mask=d.prep.mask, log=lg)
        p = one_step(pp, model)
        mag = log.current_magnitude
        preds.append({c: (np.abs if mag and c in CURRENT_CHANNELS else np.asarray)(np.asarray(p.channel(c), float)[d.prep.mask]) for c in d.channels})
    out = {}
    kern = np.ones(window) / window
    for c in d.channels:
        diff2 = (preds[0][c] - preds[1][c]) ** 2 / 2.0
        prop = np.convolve(diff2, kern, mode="same")
        meas = noise_level(d.measured[c])
        out[c] = np.sqrt(meas**2 + prop)
    return out


def _exclude_transients(prep: Prepared, k_sigma: float = 5.0, floor: float = 20.0) -> Prepared:
    """Drop the samples at kinks of the wheel accelerations (a step in the command, a drive
    reaching its limit): there the derivative filter lags the true acceleration by a
    fraction of its window, an error of the filter, not of the physics. A kink shows as a
    jerk (the derivative of the filtered acceleration) far above its noise level (and above
    ``floor`` [rad/s^3], so that noise-free data do not make every ripple a kink)."""
    m = prep.mask.copy()
    bad = np.zeros_like(m)
    t = prep.t
    for dw in (prep.domega_l, prep.domega_r):
        for a, b in prep.log.segments:
            if b - a < 5:
                continue
            j = np.gradient(dw[a:b], t[a:b])
            ok = m[a:b]
            if ok.sum() < 10:
                continue
            s = noise_level(j[ok]) if ok.any() else 0.0
            hit = np.abs(j) > max(k_sigma * s, floor)
            # the filter's window spreads a kink over its neighbours
            grow = hit.copy()
            grow[1:] |= hit[:-1]
            grow[:-1] |= hit[1:]
            bad[a:b] |= grow
    n = int((bad & m).sum())
    if n == 0:
        return prep
    ex = Exclusion("transient", n, "excluded", f"at kinks of the wheel acceleration (jerk above {k_sigma:g}x its noise level and {floor:g} rad/s^3): the derivative filter lags there")
    return replace(prep, mask=m & ~bad, exclusions=prep.exclusions + (ex,), weights=np.where(m & ~bad, prep.weights, 0.0))


# the verdict's rms and the held-out scores count a scaled residual at most CAP_Z noise
# levels: one or two samples of a transient the derivative filter cannot follow (a 6.5 Hz
# log) must not decide them; a sample beyond OUTLIER_Z is counted as an outlier in the report
CAP_Z = 3.0
OUTLIER_Z = 5.0


def capped_rms(z: np.ndarray, cap: float = CAP_Z) -> float:
    """Rms of scaled residuals with each sample counted at most ``cap`` noise levels.

    For Gaussian residuals at the noise level it is 0.998 of the plain rms (at ``cap`` 3);
    a failure of the model spread over many samples raises it as the plain rms does (up
    to ``cap``), while a handful of outliers cannot.

    Parameters
    ----------
    z : ndarray (M,)
        Residuals scaled by their noise level.
    cap : float
        Largest |z| a sample counts with.

    Returns
    -------
    float
        In noise levels (1: at the noise level).
    """
    z = np.asarray(z, float)
    return math.sqrt(float(np.mean(np.minimum(z * z, cap * cap)))) if z.size else math.nan


def noise_sigma(data: Sequence[LogData]) -> dict[str, float]:
    """Noise level per channel: the rms over all logs of the expected residual std of an
    exact model (``LogData.scale``), in the channel's unit."""
    sigma = {}
    for c in CURRENT_CHANNELS + VOLTAGE_CHANNELS:
        parts = [d.scale[c] for d in data if c in d.channels]
        if parts:
            sigma[c] = float(np.sqrt(np.mean(np.concatenate(parts) ** 2)))
    return sigma


class Problem:
    """Residuals of a set of effects on prepared logs, scaled by each channel's noise.

    Parameters
    ----------
    data : sequence of LogData
    model : DriveModel
        The chapter's vehicle on its terrain; ``predict`` adds the effects and values.
    sigma : mapping of str to float, optional
        Noise level per channel [A] or [V].
    """

    def __init__(self, data: Sequence[LogData], model: DriveModel, sigma: Mapping[str, float] | None = None) -> None:
        self.data = list(data)
        self.model = model
        self.sigma = dict(sigma or {})

    def predict(self, effects: Sequence[Any], values: Mapping[str, float]) -> list[dict[str, np.ndarray]]:
        """The one-step prediction per log and channel at the used samples.

        Parameters
        ----------
        effects : sequence of effects
            The model's effects.
        values : mapping of str to float
            Every parameter's value (the chapter symbols and the effects').

        Returns
        -------
        list of dict of ndarray (n_used,)
            Per log and channel [A] or [V] (magnitudes for a log of unsigned currents).
        """
        model = self.model.replace(effects=tuple(effects), values=values)
        out = []
        for d in self.data:
            p = one_step(d.prep, model)
            m = d.prep.mask
            # a log of unsigned currents is compared with |predicted| (as compare and fit do)
            mag = d.log.current_magnitude
            out.append({c: (np.abs if mag and c in CURRENT_CHANNELS else np.asarray)(np.asarray(p.channel(c))[m]) for c in d.channels})
        return out

    def raw_residuals(self, effects: Sequence[Any], values: Mapping[str, float]) -> list[dict[str, np.ndarray]]:
        """Predicted minus measured, per log and channel, unscaled.

        Parameters
        ----------
        effects : sequence of effects
            The model's effects.
        values : mapping of str to float
            Every parameter's value (the chapter symbols and the effects').

        Returns
        -------
        list of dict of ndarray (n_used,)
            Per log and channel [A] or [V].
        """
        pred = self.predict(effects, values)
        return [{c: p[c] - d.measured[c] for c in d.channels} for p, d in zip(pred, self.data)]

    def vector(self, res: list[dict[str, np.ndarray]], select: Callable[[LogData], np.ndarray] | None = None) -> np.ndarray:
        """The residuals scaled by their expected std, all logs and channels in one vector.

        Parameters
        ----------
        res : list of dict of ndarray (n_used,)
            Raw residuals (``raw_residuals``).
        select : callable(LogData) -> index, optional
            The samples of each log to use (all by default).

        Returns
        -------
        ndarray (M,)
            Dimensionless (1 = the noise level).
        """
        parts = []
        for d, r in zip(self.data, res):
            sel = slice(None) if select is None else select(d)
            for c in d.channels:
                parts.append(r[c][sel] / d.scale[c][sel])
        return np.concatenate(parts) if parts else np.zeros(0)

    def fit_percent(self, effects: Sequence[Any], values: Mapping[str, float]) -> dict[str, float]:
        """NRMSE fit % per channel over all logs' predicted samples.

        Parameters
        ----------
        effects : sequence of effects
            The model's effects.
        values : mapping of str to float
            Every parameter's value (the chapter symbols and the effects').

        Returns
        -------
        dict of float
            Fit % per channel (100: perfect).
        """
        pred = self.predict(effects, values)
        out = {}
        for c in CURRENT_CHANNELS + VOLTAGE_CHANNELS:
            ys = [d.measured[c] for d in self.data if c in d.channels]
            if not ys:
                continue
            yh = [p[c] for p, d in zip(pred, self.data) if c in d.channels]
            out[c] = channel_metrics(np.concatenate(ys), np.concatenate(yh)).fit_pct
        return out


__all__ = ["LogData", "prepare_logs", "noise_floor", "Problem", "capped_rms", "CAP_Z", "OUTLIER_Z", "CURRENT_CHANNELS", "VOLTAGE_CHANNELS",
           "UNITS"]
