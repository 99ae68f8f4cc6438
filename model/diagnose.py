"""Diagnosis of a model failure on measurement logs: *where* the one-step prediction fails,
and *which physical effect* is missing.

Method
------
1. **Baseline**: the one-step prediction (``skidsteer.model.predict.one_step``: measured
   wheel speeds and accelerations through the chapter's inverse dynamics and motor model)
   of the currents and, where logged, the voltages. The base model assumes flat ground (the
   logged ``pitch`` is used by the ``grade`` effect only, as in ``compare``). Residuals are scaled per
   channel by their *noise level*: the white part of the baseline residual, estimated from
   its second differences (``noise_level``), which includes the noise the prediction
   inherits from the measured speeds. Optional chapter symbols (``free``) are refitted in
   every model, the baseline included.
2. **Where it fails**: the scaled residuals binned by turning radius, speed, acceleration,
   pitch, motoring vs generating, time, position and terrain label; a bin stands out when
   its rms exceeds the overall rms by ``1.5x`` (or its mean is far from zero) with at least
   3 % of the samples.
3. **Which effect**: every candidate (``skidsteer.model.effects``, plus users' files) is
   added in turn and its parameters fitted (``skidsteer.model.fitting.fit``) together with
   those already added. Candidates are ranked by the change in BIC (``n log(rss/n) + k log
   n``). The best one is kept only if it also lowers the *held-out* error (two-fold cross
   validation over alternating time blocks, each half fitted and scored on the other) by at
   least ``min_gain`` of the residual above the noise level (and by at least ``min_abs_gain``
   of the noise floor), so a parameter that only fits noise does not win. It must also
   hold from one contiguous half of each log to the other (the *stability check*): an
   effect of the vehicle holds all run long, while a change during the run (a payload put
   on board) fitted on one half fails on the other; the check also splits each log where
   the current model's residual shifts most (``change_split``), so that a change early or
   late in a log is tested before any global effect is accepted. The search repeats while
   a candidate pays; when none pays alone, a pair that pays together (each member adding
   to the other, the set stable) is added (``_lookahead``), and a final backward check
   removes any effect that no longer pays once the others are in (``_prune``).
4. **Verdict**: the model explains the logs to their noise level when the final residual's
   rms is within ``1.2x`` its noise level and that noise level is itself reliable (below
   half the channel's spread; else the verdict is *inconclusive*); otherwise the failure is
   *unexplained* and the report says where: the bins and time windows that stand out, and
   first the spans of a log where it fails while the rest of the log is explained
   (``change_periods``: something changed during the run). The rms counts each sample at
   most ``CAP_Z`` (3) noise levels (``capped_rms``, also in the held-out scores): at a
   6.5 Hz log's rate a handful of transients the derivative filter cannot follow must not
   decide the verdict. Candidates that these logs could not reveal at their typical size
   (their signature is in a channel the logs lack, or below the noise) are named, so
   their absence is not read as evidence.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .predict import Prepared, one_step, prepare
from .compare import channel_metrics
from .effect_api import effect_params
from .errors import InputError
from .fitting import FitResult, fit
from .logfit import fit_parameters
from .kinematics import commanded_radius
from .logs import MeasurementLog
from .signals import noise_level
from .status import Verdict
from .params import PARAMETER_SPEC, Terrain, Vehicle
from .parameter import Parameter
from .robot import DriveModel

CURRENT_CHANNELS = ("i_l", "i_r")
VOLTAGE_CHANNELS = ("u_l", "u_r")
UNITS = {"i_l": "A", "i_r": "A", "u_l": "V", "u_r": "V"}


# ---------------------------------------------------------------------------------------
# Data


@dataclass(frozen=True)
class LogData:
    """One log prepared for diagnosis: the one-step inputs (flat ground) and the measured
    channels over the predicted samples.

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
    logs: Sequence[MeasurementLog], vehicle: Vehicle, terrain: Terrain, block_s: float = 10.0, seed: int = 0, filt: Any = None, v_still: float | None = None
) -> list[LogData]:
    """One-step inputs of each log and the expected residual of each sample when the model is right.

    Parameters
    ----------
    logs : sequence of MeasurementLog
        The measured logs.
    vehicle : Vehicle
        The chapter's vehicle parameters.
    terrain : Terrain
        The chapter's terrain parameters.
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
        prep = prepare(log, vehicle, **kw)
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
        out.append(replace(d, scale=noise_floor(d, vehicle, terrain, seed=seed, filt=filt)))
    return out


def _wide_smooth(log: MeasurementLog, y: np.ndarray, window_s: float = 0.5) -> np.ndarray:
    from .signals import DerivativeFilter, smooth_derivative

    sm = smooth_derivative(log.t, y, log.segments, DerivativeFilter(window_s=window_s))
    return np.where(sm.valid, sm.y, y)


def noise_floor(d: LogData, vehicle: Vehicle, terrain: Terrain, seed: int = 0, window: int = 25, filt: Any = None) -> dict[str, np.ndarray]:
    """Expected std of each channel's one-step residual at each sample if the model were
    exact: the channel's own measurement noise plus the noise the prediction inherits from
    the measured wheel speeds (the sliding friction depends on their ratio, steeply near
    straight motion). The latter is measured by predicting twice with the speeds perturbed
    by fresh noise of the logged level and smoothing the squared difference over ``window``
    samples.

    Parameters
    ----------
    d : LogData
    vehicle : Vehicle
    terrain : Terrain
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
        pp = replace(prepare(lg, vehicle, **({"filt": filt} if filt is not None else {})), mask=d.prep.mask, log=lg)
        p = one_step(pp, vehicle, terrain, [], {})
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
    from .predict import Exclusion

    ex = Exclusion("transient", n, "excluded", f"at kinks of the wheel acceleration (jerk above {k_sigma:g}x its noise level and {floor:g} rad/s^3): the derivative filter lags there")
    return replace(prep, mask=m & ~bad, exclusions=prep.exclusions + (ex,), weights=np.where(m & ~bad, prep.weights, 0.0))


# ---------------------------------------------------------------------------------------
# Model evaluation


class Problem:
    """Residuals of a set of effects on prepared logs, scaled by each channel's noise.

    Parameters
    ----------
    data : sequence of LogData
    vehicle : Vehicle
    terrain : Terrain
    sigma : mapping of str to float, optional
        Noise level per channel [A] or [V].
    """

    def __init__(self, data: Sequence[LogData], vehicle: Vehicle, terrain: Terrain, sigma: Mapping[str, float] | None = None) -> None:
        self.data = list(data)
        self.vehicle = vehicle
        self.terrain = terrain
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
        out = []
        for d in self.data:
            p = one_step(d.prep, self.vehicle, self.terrain, effects, values)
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


# ---------------------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class Candidate:
    """One candidate effect fitted on top of the effects already added.

    Attributes
    ----------
    effect : str
        Its name.
    delta_bic : float
        Change in BIC against the current model (negative: evidence for it).
    fit_after : dict of float
        One-step NRMSE fit % per channel with it.
    params : dict of Parameter
        Its fitted parameters.
    heldout_gain : float or None
        Fraction of the excess held-out error it removes (None: not scored).
    status : str
        The fit's status.
    warnings : tuple of str
        The fit's warnings.
    pays : bool
        True for the candidate added in its round.
    added_with : str or None
        The other effect of a pair added together (the look-ahead: neither paid alone).
    """

    effect: str
    delta_bic: float
    fit_after: dict[str, float]
    params: dict[str, Parameter]
    heldout_gain: float | None
    status: str
    warnings: tuple[str, ...] = ()
    pays: bool = False
    added_with: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (``diagnose --json``'s ``ranking`` and ``rounds``)."""
        return {
            "added_with": self.added_with,
            "effect": self.effect,
            "delta_bic": self.delta_bic,
            "fit_after": self.fit_after,
            "params": {k: {"value": p.value, "unit": p.unit, "stderr": p.stderr} for k, p in self.params.items()},
            "heldout_gain": self.heldout_gain,
            "pays": self.pays,
            "fit_status": self.status,
            "warnings": list(self.warnings),
        }


@dataclass(frozen=True)
class Bin:
    """The scaled residual in one bin of one operating variable.

    Attributes
    ----------
    variable : str
        ``"turning radius"``, ``"speed"``, ``"left motor"``, ...
    label : str
        The bin (``"0 to 1 m"``, ``"generating"``, ...).
    n : int
        Samples in it.
    rms : float
        Rms of the scaled residual there (1 = the noise level).
    mean : float
        Its mean (positive: over-predicted).
    stands_out : bool
        True when the failure is concentrated there (``where_it_fails``).
    """

    variable: str
    label: str
    n: int
    rms: float
    mean: float
    stands_out: bool = False

    def to_dict(self) -> dict[str, Any]:
        """The JSON form."""
        return {"variable": self.variable, "bin": self.label, "n": self.n, "rms": self.rms, "mean": self.mean, "stands_out": self.stands_out}


@dataclass(frozen=True)
class DiagnoseResult:
    """Outcome of ``diagnose``.

    Attributes
    ----------
    status : Verdict
        ``"explained"`` (the final model explains the logs to their noise level),
        ``"inconclusive"`` (the rms is at the noise level, but the noise estimate is not
        reliable: at or above ``unreliable_noise`` of a channel's spread) or
        ``"unexplained"`` (a failure remains that no candidate explains; ``unexplained``
        says where).
    baseline, final : dict of float
        One-step NRMSE fit % per channel of the baseline and of the final model.
    ranking : list of Candidate
        The first round's ranking.
    rounds : list of list of Candidate
        Every round's ranking, best BIC first.
    added : list of str
        The effects added, in order.
    added_params : dict of Parameter
        Their fitted parameters.
    free : list of str
        The chapter symbols refitted in every model.
    sigma : dict of float
        Noise level per channel [A] or [V].
    rms_baseline, rms_final : float
        Rms of the scaled residual (1 = the noise level), each sample counted at most
        ``CAP_Z`` noise levels (``capped_rms``).
    where_baseline, where_final : list of Bin
        Every bin of both models (``stands_out`` marks the failures).
    unexplained : dict or None
        Where the unexplained failure is (rms, bins, time windows, text).
    base_params : dict of Parameter
        The refitted chapter symbols and included effects' parameters.
    effects_explained : dict of dict of str
        Each candidate's ``explain`` and ``physics`` text.
    residual_series : dict
        Residuals per log before and after, with their times (for plots).
    messages : list of str
        Notes for the report.
    detectability : dict of str to dict
        Per candidate not added, whether these logs could have revealed it at its typical
        size (``_detectability``).
    sanity : list of SanityReport
        Each log's sanity checks (``skidsteer.model.sanity``), made before any fit.
    """

    status: Verdict
    baseline: dict[str, float]
    final: dict[str, float]
    ranking: list[Candidate]
    rounds: list[list[Candidate]]
    added: list[str]
    added_params: dict[str, Parameter]
    free: list[str]
    sigma: dict[str, float]
    rms_baseline: float
    rms_final: float
    where_baseline: list[Bin]
    where_final: list[Bin]
    unexplained: dict[str, Any] | None
    base_params: dict[str, Parameter]
    effects_explained: dict[str, dict[str, str]]
    residual_series: dict[str, Any] = field(default_factory=dict, repr=False)
    messages: list[str] = field(default_factory=list)
    detectability: dict[str, dict[str, Any]] = field(default_factory=dict)
    sanity: list[Any] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (``diagnose --json``)."""
        return {
            "sanity": [r.to_dict() for r in self.sanity],
            "status": self.status,
            "baseline": self.baseline,
            "ranking": [c.to_dict() for c in self.ranking],
            "rounds": [[c.to_dict() for c in r] for r in self.rounds],
            "added": list(self.added),
            "added_params": {k: {"value": p.value, "unit": p.unit, "stderr": p.stderr, "description": p.description} for k, p in self.added_params.items()},
            "final": self.final,
            "unexplained": self.unexplained,
            "noise_level": self.sigma,
            "rms_over_noise": {"baseline": self.rms_baseline, "final": self.rms_final},
            "where": {
                "baseline": [b.to_dict() for b in self.where_baseline if b.stands_out],
                "final": [b.to_dict() for b in self.where_final if b.stands_out],
                "bins_baseline": [b.to_dict() for b in self.where_baseline],
            },
            "free": list(self.free),
            "base_params": {k: {"value": p.value, "unit": p.unit, "stderr": p.stderr} for k, p in self.base_params.items()},
            "effects": self.effects_explained,
            "messages": list(self.messages),
            "detectability": self.detectability,
        }


# ---------------------------------------------------------------------------------------
# Where it fails


def _bins_for(d: LogData, vehicle: Vehicle) -> dict[str, np.ndarray]:
    """Per-sample labels of every binning variable (arrays of str over the used samples)."""
    p = d.prep
    m = p.mask
    wl, wr = p.omega_l[m], p.omega_r[m]
    r = vehicle.r
    out: dict[str, np.ndarray] = {}
    rc = np.abs(commanded_radius(wl, wr, vehicle.B))
    out["turning radius"] = _cut(rc, [0.0, 1.0, 2.5, 6.0, 15.0, math.inf], "m", inf_label="straight (> 15 m)")
    v = np.abs(r * (wl + wr) / 2)
    out["speed"] = _cut(v, [0.0, 0.15, 0.3, 0.45, math.inf], "m/s")
    a = r * (p.domega_l[m] + p.domega_r[m]) / 2
    out["acceleration"] = _cut(a, [-math.inf, -0.3, -0.05, 0.05, 0.3, math.inf], "m/s^2")
    if np.any(d.pitch != 0):
        out["pitch"] = _cut(d.pitch, [-math.inf, -0.05, -0.015, 0.015, 0.05, math.inf], "rad")
    t = p.t[m]
    edges = np.linspace(t[0], t[-1], 7)
    out["time"] = _cut(t, list(edges[:-1]) + [math.inf], "s")
    log = d.log
    if log.has("x") and log.has("y"):
        x, y = np.asarray(log["x"], float)[m], np.asarray(log["y"], float)[m]
        if np.isfinite(x).all() and np.isfinite(y).all() and (np.ptp(x) > 0.5 or np.ptp(y) > 0.5):
            qx = np.quantile(x, [1 / 3, 2 / 3])
            qy = np.quantile(y, [1 / 3, 2 / 3])
            ix = np.searchsorted(qx, x)
            iy = np.searchsorted(qy, y)
            nx = np.array(["west", "centre", "east"])[ix]
            ny = np.array(["south", "middle", "north"])[iy]
            out["position"] = np.char.add(np.char.add(ny, "-"), nx)
    labels = log.text.get("terrain") if log.text else None
    if labels:
        lab = np.asarray(labels, dtype=object)[m]
        if len(set(lab)) > 1:
            out["terrain"] = lab.astype(str)
    return out


def _cut(x: np.ndarray, edges: Sequence[float], unit: str, inf_label: str | None = None) -> np.ndarray:
    idx = np.clip(np.searchsorted(np.asarray(edges), x, side="right") - 1, 0, len(edges) - 2)
    names = []
    for k in range(len(edges) - 1):
        a, b = edges[k], edges[k + 1]
        if math.isinf(b) and inf_label:
            names.append(inf_label)
        elif math.isinf(a):
            names.append(f"< {b:g} {unit}")
        elif math.isinf(b):
            names.append(f">= {a:g} {unit}")
        else:
            names.append(f"{a:.3g} to {b:.3g} {unit}")
    return np.asarray(names, dtype=object)[idx].astype(str)


def where_it_fails(problem: Problem, res: list[dict[str, np.ndarray]], min_share: float = 0.03, ratio: float = 1.5) -> list[Bin]:
    """Scaled residuals (current and voltage channels pooled per sample) binned by each variable.

    Bins whose rms exceeds ``ratio`` times the overall rms, or whose mean lies beyond half
    the overall rms, with at least ``min_share`` of the samples, stand out.

    Parameters
    ----------
    problem : Problem
        The prepared logs, the model and the noise level per channel.
    res : list of dict of ndarray (n_used,)
        Raw residuals per log and channel (``Problem.raw_residuals``).
    min_share : float
        Smallest fraction of the samples a bin that stands out must hold.
    ratio : float
        Rms over the overall rms above which a bin stands out.

    Returns
    -------
    list of Bin
        Every bin of every variable.
    """
    per_var: dict[str, dict[str, list[np.ndarray]]] = {}
    allr = []
    # per sample: rms over the channels, signed mean over the channels
    for d, r in zip(problem.data, res):
        z = np.vstack([r[c] / d.scale[c] for c in d.channels])
        e2 = np.mean(z**2, axis=0)
        mu = np.mean(z, axis=0)
        allr.append(e2)
        # motoring vs generating, per side (from the measured current and speed)
        labels = _bins_for(d, problem.vehicle)
        m = d.prep.mask
        for side in ("l", "r"):
            i = d.measured.get(f"i_{side}")
            w = d.prep.omega_l[m] if side == "l" else d.prep.omega_r[m]
            zc = r[f"i_{side}"] / d.scale[f"i_{side}"]
            lab = np.where(i * w < 0, "generating", "motoring")
            for L in ("motoring", "generating"):
                sel = lab == L
                per_var.setdefault(f"{'left' if side == 'l' else 'right'} motor", {}).setdefault(L, []).append(np.vstack([zc[sel] ** 2, zc[sel]]))
        for var, lab in labels.items():
            for L in np.unique(lab):
                sel = lab == L
                per_var.setdefault(var, {}).setdefault(str(L), []).append(np.vstack([e2[sel], mu[sel]]))
    tot = np.concatenate(allr)
    overall = math.sqrt(float(np.mean(tot))) if tot.size else math.nan
    n_all = tot.size
    out: list[Bin] = []
    for var, groups in per_var.items():
        for L, arrs in groups.items():
            a = np.hstack(arrs)
            n = a.shape[1]
            if n == 0:
                continue
            rms = math.sqrt(float(np.mean(a[0])))
            mean = float(np.mean(a[1]))
            big = n >= min_share * n_all and (rms > ratio * overall or abs(mean) > 0.5 * overall) and rms > 1.3
            out.append(Bin(var, L, n, rms, mean, bool(big)))
    return out


def _describe_bins(bins: Sequence[Bin], limit: int = 5) -> list[str]:
    so = sorted((b for b in bins if b.stands_out), key=lambda b: -b.rms)[:limit]
    out = []
    for b in so:
        bias = "over-predicted" if b.mean > 0 else "under-predicted"
        out.append(f"{b.variable} {b.label}: rms {b.rms:.2f}x noise, {bias} on average ({b.mean:+.2f}x), {b.n} samples")
    return out


def _windows(t: np.ndarray, e2: np.ndarray, window_s: float) -> list[tuple[float, float, float, int]]:
    """(start [s], end [s], rms, samples) of consecutive ``window_s`` windows of the
    squared scaled residual ``e2`` over the times ``t``."""
    k = np.floor((t - t[0]) / window_s).astype(int)
    out = []
    for j in np.unique(k):
        sel = k == j
        out.append((float(t[sel][0]), float(t[sel][-1]), math.sqrt(float(np.mean(e2[sel]))), int(sel.sum())))
    return out


def _worst_windows(problem: Problem, res: list[dict[str, np.ndarray]], window_s: float = 10.0, top: int = 3) -> list[dict[str, Any]]:
    out = []
    for d, r in zip(problem.data, res):
        t = d.prep.t[d.prep.mask]
        z = np.vstack([r[c] / d.scale[c] for c in d.channels])
        out += [{"file": d.log.path, "start_s": w0, "end_s": w1, "rms": rms}
                for w0, w1, rms, n in _windows(t, np.mean(z**2, axis=0), window_s) if n >= 10]
    return sorted(out, key=lambda w: -w["rms"])[:top]


# ---------------------------------------------------------------------------------------
# The search


def _edge(t: np.ndarray, e2: np.ndarray, t0: float, t1: float, rising: bool) -> float:
    """The time in [t0, t1] that best splits ``e2`` into a low and a high level (the
    low level first when ``rising``): the first sample of the high part, or the last one
    when falling."""
    idx = np.flatnonzero((t >= t0) & (t <= t1))
    if idx.size < 4:
        return float(t[idx[0]] if rising and idx.size else t[idx[-1]] if idx.size else t0)
    y = e2[idx]
    c = np.cumsum(y)
    n = y.size
    k = np.arange(1, n)
    m1, m2 = c[k - 1] / k, (c[-1] - c[k - 1]) / (n - k)
    score = k * (n - k) / n * (m2 - m1 if rising else m1 - m2)
    j = int(k[int(np.argmax(score))])
    return float(t[idx[j]] if rising else t[idx[j - 1]])


def change_periods(problem: Problem, res: list[dict[str, np.ndarray]], threshold: float = 2.0, window_s: float = 5.0,
                   gap_s: float = 20.0, min_s: float = 20.0, max_share: float = 0.9, min_shift: float = 1.0,
                   confirm: Callable[[int, int], bool] | None = None) -> list[dict[str, Any]]:
    """The spans of each log where the one-step prediction changes during the run.

    Something changed there (a payload put on board, a tyre, the terrain) that one set of
    parameters for the whole log cannot follow. Two signatures are looked for, per log:

    1. the model fails in a span while the rest of the log is explained: the scaled
       residual's rms in consecutive ``window_s`` windows is above ``threshold`` noise
       levels there (gaps of at most ``gap_s``, at least ``min_s`` long, at most
       ``max_share`` of the log, its rms at least ``CONTRAST`` times the rest's) and
       below it elsewhere;
    2. otherwise, when refitted parameters make a compromise between the two conditions
       (neither part is explained), a shift of the residual's mean: binary segmentation
       by the sup-Wald statistic of a mean shift in every channel, with the long-run
       variance of correlated residuals (Bartlett, lags up to 10 s), above
       ``CHANGE_STAT``, segments of at least ``min_s`` and a shift of at least
       ``min_shift`` noise levels, confirmed by ``confirm`` (a Chow test: the model
       refitted on each side of the change explains both); the span is what follows
       each change. Without ``confirm`` this signature is not looked for: a model error
       that depends on the maneuvers shifts the residual's mean too.

    Parameters
    ----------
    problem : Problem
        The prepared logs.
    res : list of dict of ndarray (n_used,)
        Raw residuals per log and channel (``Problem.raw_residuals``).
    threshold : float
        Window rms [noise levels] above which a window fails.
    window_s, gap_s, min_s : float
        Window length, largest gap within a span and shortest span [s].
    max_share : float
        Largest share of a log's duration a span may cover.
    min_shift : float
        Smallest shift of a channel's mean residual [noise levels] that counts as a change.
    confirm : callable(log index, sample index) -> bool, optional
        Whether refitting on each side of a change at that used sample explains both.

    Returns
    -------
    list of dict
        One per span: ``file``, ``start_s``, ``end_s``, ``rms`` (noise levels), ``rms_rest``
        (the rest of the log) and ``shift`` (per channel, the mean residual in the span
        minus the rest's [A] or [V]; negative: the log draws more than predicted there).
    """
    out = []
    for i, (d, r) in enumerate(zip(problem.data, res)):
        spans = _level_spans(d, r, threshold, window_s, gap_s, min_s, max_share)
        if not spans and confirm is not None:
            spans = _shift_spans(d, r, min_s, min_shift, lambda k, i=i: confirm(i, k))
        out += spans
    return out


def _long_run_var(x: np.ndarray, lag_max: int) -> float:
    """Long-run variance of a zero-mean series (Bartlett-weighted autocovariances up to
    ``lag_max``): its mean's variance times its length, for correlated residuals."""
    n = x.size
    v = float(x @ x) / n
    for k in range(1, min(lag_max, n - 1) + 1):
        v += 2.0 * (1.0 - k / (lag_max + 1)) * float(x[k:] @ x[:-k]) / n
    return max(v, 1e-12)


# a span's rms against the rest of its log for the first signature of change_periods
CONTRAST = 2.0
# a change of the second signature is confirmed when each side, refitted alone, is within
# this factor of the explained ratio
CHOW_EXPLAINED = 1.25

# the sup-Wald test of a mean shift with 15 % trimming has 1 % critical values of 12.2 (one
# channel) and 15.6 (two) (Andrews 1993); a change is claimed well beyond them
CHANGE_STAT = 30.0


def _shift_spans(d: Any, r: Mapping[str, np.ndarray], min_s: float, min_shift: float, confirm: Callable[[int], bool],
                 max_changes: int = 2) -> list[dict[str, Any]]:
    """The spans after each significant shift of the mean scaled residual (``change_periods``, 2)."""
    t = d.prep.t[d.prep.mask]
    if t.size < 20:
        return []
    dt = max(float(np.median(np.diff(t))), 1e-9)
    z = np.vstack([r[c] / d.scale[c] for c in d.channels])
    trim, lag = max(int(min_s / dt), 5), max(int(10.0 / dt), 1)
    cuts: list[int] = []
    pending = [(0, t.size)]
    while pending and len(cuts) < max_changes:
        lo, hi = pending.pop(0)
        n = hi - lo
        if n < 2 * trim + 2:
            continue
        seg = z[:, lo:hi]
        c = np.cumsum(seg, axis=1)
        k = np.arange(trim, n - trim)
        dm = c[:, k - 1] / k - (c[:, -1:] - c[:, k - 1]) / (n - k)
        j = int(np.argmax(np.sum(k * (n - k) / n * dm**2 / (np.var(seg, axis=1)[:, None] + 1e-12), axis=0)))
        kk = int(k[j])
        stat = sum(kk * (n - kk) / n * (x[:kk].mean() - x[kk:].mean()) ** 2
                   / _long_run_var(np.r_[x[:kk] - x[:kk].mean(), x[kk:] - x[kk:].mean()], lag) for x in seg)
        if stat < CHANGE_STAT or float(np.max(np.abs(dm[:, j]))) < min_shift or not confirm(lo + kk):
            continue
        cuts.append(lo + kk)
        pending += [(lo, lo + kk), (lo + kk, hi)]
    if not cuts:
        return []
    # a later cut between two segments that differ from the first one in the same direction
    # splits one condition by the maneuvers driven in it: keep one span
    cuts = sorted(cuts)
    bounds = [0] + cuts + [t.size]
    means = [z[:, a:b].mean(axis=1) for a, b in zip(bounds[:-1], bounds[1:])]
    keep = [cuts[0]] + [cuts[j - 1] for j in range(2, len(means)) if np.any(np.sign(means[j] - means[0]) != np.sign(means[j - 1] - means[0]))]
    out = []
    edges = keep + [t.size]
    e2 = np.minimum(np.mean(z**2, axis=0), OUTLIER_Z**2)
    for a, b in zip(edges[:-1], edges[1:]):
        inside = np.zeros(t.size, bool)
        inside[a:b] = True
        out.append({"file": d.log.path, "start_s": float(t[a]), "end_s": float(t[b - 1]), "rms": math.sqrt(float(np.mean(e2[inside]))),
                    "rms_rest": math.sqrt(float(np.mean(e2[~inside]))),
                    "shift": {c: float(np.mean(r[c][inside]) - np.mean(r[c][~inside])) for c in d.channels}})
    return out


def _level_spans(d: Any, r: Mapping[str, np.ndarray], threshold: float, window_s: float, gap_s: float, min_s: float,
                 max_share: float) -> list[dict[str, Any]]:
    """Spans where the windowed rms of the scaled residual exceeds ``threshold`` while
    the rest of the log stays below it (see ``change_periods``)."""
    out: list[dict[str, Any]] = []
    t = d.prep.t[d.prep.mask]
    if t.size < 20:
        return out
    z = np.vstack([r[c] / d.scale[c] for c in d.channels])
    e2 = np.minimum(np.mean(z**2, axis=0), OUTLIER_Z**2)  # a lone outlier is not a change
    spans: list[list[float]] = []
    for w0, w1, rms, _ in _windows(t, e2, window_s):
        if rms <= threshold:
            continue
        if spans and w0 - spans[-1][1] <= gap_s:
            spans[-1][1] = w1
        else:
            spans.append([w0, w1])
    for s0, s1 in spans:
        # the edges to the sample: the best single split of the squared residual's level
        # within a window either side of each edge
        # (a span that reaches the log's start or end keeps it)
        s0 = s0 if s0 <= t[0] else _edge(t, e2, s0 - window_s, s0 + window_s, rising=True)
        s1 = s1 if s1 >= t[-1] else _edge(t, e2, s1 - window_s, s1 + window_s, rising=False)
        inside = (t >= s0) & (t <= s1)
        if s1 - s0 < min_s or (s1 - s0) > max_share * (t[-1] - t[0]) or inside.all():
            continue
        rest = math.sqrt(float(np.mean(e2[~inside])))
        rms = math.sqrt(float(np.mean(e2[inside])))
        # the rest must be near the noise level and the span far above it: a failure
        # spread over the log is merely larger where the driving excites it more
        if rest > threshold or rms < CONTRAST * rest:
            continue
        out.append({
            "file": d.log.path, "start_s": s0, "end_s": s1, "rms": rms, "rms_rest": rest,
            "shift": {c: float(np.mean(r[c][inside]) - np.mean(r[c][~inside])) for c in d.channels},
        })
    return out


def _params_of(effects: Sequence[Any]) -> dict[str, Parameter]:
    return {k: replace(p, name=k) for k, p in effect_params(effects).items()}


class _Models:
    """Fits of the baseline plus a set of effects on prepared logs.

    Every model holds the ``include``d effects first, refits the chapter symbols ``free``
    (``base_free``) and starts the included effects at ``inc_params``; the residual is the
    one-step residual scaled by each channel's noise (``Problem.vector``).
    """

    def __init__(self, prob: Problem, include: list[Any], base_free: dict[str, Parameter], inc_params: dict[str, Parameter]) -> None:
        self.prob, self.include, self.base_free, self.inc_params = prob, include, base_free, inc_params
        self.change_times: list[float] = []  # per log, the stability split of ``change_split`` [s] (NaN: none)

    def effects(self, effects: Sequence[Any]) -> list[Any]:
        """The model's effects: the included ones, then ``effects`` (without repeats)."""
        return self.include + [e for e in effects if e not in self.include]

    def fit(self, effects: Sequence[Any], start: Mapping[str, Parameter], select: Callable[[LogData], np.ndarray] | None = None) -> FitResult:
        """Fit the model with ``effects`` from ``start`` (clipped into the bounds), on the
        samples ``select`` picks (all by default)."""
        effects = self.effects(effects)
        params = {**self.base_free, **_params_of(effects)}
        for k, p in self.inc_params.items():
            params[k] = replace(params[k], value=p.value)
        for k, p in start.items():
            if k in params:
                params[k] = replace(params[k], value=min(max(p.value, params[k].min), params[k].max))
        prob = self.prob

        def residual(vals: dict[str, float]) -> np.ndarray:
            return prob.vector(prob.raw_residuals(effects, vals), select)

        return fit(residual, params, max_nfev=60)

    def heldout(self, effects: Sequence[Any], start: Mapping[str, Parameter], folds: str = "block") -> float:
        """Two-fold cross-validated rss (scaled) of a model: each fold fitted, scored on
        the other. ``folds`` is ``"block"`` (alternating time blocks) or ``"half"`` (the
        contiguous halves of each log). Each scaled residual counts at most
        ``CAP_Z`` noise levels."""
        total = 0.0
        for fold in (0, 1):
            f = self.fit(effects, start, select=lambda d, fold=fold: getattr(d, folds) == fold)
            r = self.prob.vector(self.prob.raw_residuals(self.effects(effects), f.values), lambda d, fold=fold: getattr(d, folds) != fold)
            # scored as the verdict is (``capped_rms``): a few outliers must not hide a gain
            total += float(np.sum(np.minimum(r * r, CAP_Z**2)))
        return total


@dataclass(frozen=True)
class _Scored:
    """A fitted model on all samples: raw residuals per log, rms of the scaled residual
    (``capped_rms``), fit % per channel, the bins of ``where_it_fails`` and the number of
    scaled residuals beyond ``OUTLIER_Z``."""

    fit: FitResult
    residuals: list[dict[str, np.ndarray]]
    n: int
    rms: float
    fit_pct: dict[str, float]
    where: list[Bin]
    outliers: int = 0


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


def _score(models: _Models, f: FitResult, effects: Sequence[Any]) -> _Scored:
    prob = models.prob
    effs = models.effects(effects)
    res = prob.raw_residuals(effs, f.values)
    z = prob.vector(res)
    return _Scored(f, res, int(z.size), capped_rms(z), prob.fit_percent(effs, f.values), where_it_fails(prob, res),
                   int(np.sum(np.abs(z) > OUTLIER_Z)))


@dataclass(frozen=True)
class _Thresholds:
    """When a candidate pays (see ``diagnose``'s parameters)."""

    min_gain: float
    min_abs_gain: float
    bic_threshold: float


def change_split(prob: Problem, res: list[dict[str, np.ndarray]], trim: float = 0.15, min_offset: float = 0.1) -> list[np.ndarray | None]:
    """Per log, the folds before (0) and after (1) the time where the residual's mean shifts most.

    The split is the argmax over the split sample ``k`` of ``sum_c k (n - k) / n
    (mean_before - mean_after)^2 / var_c`` (the sup-Wald statistic of a mean shift of the
    scaled residual), with at least ``trim`` of the samples on either side.

    A global effect holds across any split, so the stability check can use this one
    whether or not something changed; when something did (a payload put on board at 20 %
    of the log), a candidate fitted on one side of it does not hold on the other, which the
    split at the log's middle may not show.

    Parameters
    ----------
    prob : Problem
    res : list of dict of ndarray (n_used,)
        Raw residuals of the current model per log and channel.
    trim : float
        Smallest share of a log's samples on each side.
    min_offset : float
        A split within this share of the log's duration of its middle is the halves'
        split already: None then.

    Returns
    -------
    list of (ndarray (n_used,) of int, or None)
    """
    out: list[np.ndarray | None] = []
    for d, r in zip(prob.data, res):
        z = np.vstack([r[c] / d.scale[c] for c in d.channels])
        n = z.shape[1]
        lo = max(int(trim * n), 20)
        t = d.prep.t[d.prep.mask]
        if n - lo <= lo:
            out.append(None)
            continue
        c = np.cumsum(z, axis=1)
        k = np.arange(lo, n - lo)
        dm = c[:, k - 1] / k - (c[:, -1:] - c[:, k - 1]) / (n - k)
        stat = np.sum(k * (n - k) / n * dm**2 / (np.var(z, axis=1)[:, None] + 1e-12), axis=0)
        kk = int(k[int(np.argmax(stat))])
        tc = float(t[kk])
        if abs(tc - 0.5 * (t[0] + t[-1])) < min_offset * (t[-1] - t[0]):
            out.append(None)
            continue
        out.append((np.arange(n) >= kk).astype(int))
    return out


def _with_change_split(models: _Models, res: list[dict[str, np.ndarray]]) -> list[float]:
    """Set each log's ``change`` folds from the current model's residuals; returns the split
    times [s] (NaN where there is none)."""
    prob = models.prob
    folds = change_split(prob, res)
    times = [float(d.prep.t[d.prep.mask][int(np.argmax(f))]) if f is not None else math.nan for d, f in zip(prob.data, folds)]
    # a log without a split of its own is split at its middle (every log takes part in each fold)
    prob.data = [replace(d, change=f if f is not None else d.half) for d, f in zip(prob.data, folds)]
    models.change_times = times
    return times


def _fit_candidates(models: _Models, candidates: Mapping[str, Any], added: list[Any], current: FitResult, round_no: int,
                    say: Callable[[str], None], messages: list[str]) -> list[tuple[Candidate, Any, FitResult]]:
    """Every candidate fitted on top of ``added``, best BIC first."""
    current_bic = current.bic()
    cands: list[tuple[Candidate, Any, FitResult]] = []
    for name, e in candidates.items():
        if e in added:
            continue
        say(f"round {round_no}: {name}")
        try:
            f = models.fit(added + [e], current.params)
        except InputError:
            raise
        except Exception as ex:  # a user's effect that fails is reported, not fatal
            messages.append(f"candidate {name} failed: {type(ex).__name__}: {ex}")
            continue
        fit_after = models.prob.fit_percent(models.effects(added + [e]), f.values)
        cp = {k: f.params[k] for k in e.params}
        cands.append((Candidate(effect=name, delta_bic=float(f.bic() - current_bic), fit_after=fit_after, params=cp,
                                heldout_gain=None, status=f.status, warnings=tuple(f.warnings)), e, f))
    cands.sort(key=lambda c: c[0].delta_bic)
    return cands


def _unidentified(f: FitResult, e: Any) -> dict[str, str]:
    """The parameters of effect ``e`` that the fit ``f`` does not identify (``FitResult.not_identified``)."""
    bad = f.not_identified
    return {k: bad[k] for k in getattr(e, "params", {}) if k in bad}


def _gain(before: float, after: float, n: int, th: _Thresholds) -> float:
    """The fraction of the held-out excess error (above the noise floor) a change removes;
    at or below the floor it is measured against the smallest change that counts."""
    return (before - after) / max(before - n, th.min_abs_gain * n)


def _pays(before: float, after: float, n: int, th: _Thresholds) -> bool:
    return _gain(before, after, n, th) >= th.min_gain and (before - after) >= th.min_abs_gain * n


def _search_round(models: _Models, candidates: Mapping[str, Any], added: list[Any], current: FitResult, current_cv: float | None,
                  n: int, th: _Thresholds, round_no: int, say: Callable[[str], None], messages: list[str], greedy: bool = False):
    """One round of the forward search: fit every candidate on top of ``added``, rank by
    the change in BIC, and score the best three on held-out data, in order, until one pays
    (and holds across the stability splits).

    Returns
    -------
    ranked : list of Candidate
        Every candidate fitted (empty when none could be), best BIC first.
    chosen : (effect, FitResult, held-out rss) or None
        The candidate that pays.
    current_cv : float or None
        The current model's held-out rss (computed once it is needed).
    cands : list of (Candidate, effect, FitResult)
        The fits, best BIC first (for the look-ahead).
    cvs : dict of str to float
        The held-out rss of each candidate scored.
    """
    cands = _fit_candidates(models, candidates, added, current, round_no, say, messages)
    chosen = None
    scored: dict[str, float] = {}
    cvs: dict[str, float] = {}
    for cand, e, f in cands[:3]:
        if cand.delta_bic > th.bic_threshold:
            break
        if current_cv is None:
            say("held-out score of the current model")
            current_cv = models.heldout(added, current.params)
        say(f"held-out score: {cand.effect}")
        cv = models.heldout(added + [e], f.params)
        cvs[cand.effect] = cv
        gain = _gain(current_cv, cv, n, th)
        scored[cand.effect] = gain
        bad = _unidentified(f, e)
        if bad and _pays(current_cv, cv, n, th):
            # a degenerate direction (i_0 on top of i_0l and i_0r) "gains" only what the
            # solver had not finished: not evidence of physics
            messages.append(f"round {round_no}: {cand.effect} is not added: with the model's other parameters its "
                            f"{', '.join(bad)} {'is' if len(bad) == 1 else 'are'} not identified ({'; '.join(bad.values())})")
            continue
        if _pays(current_cv, cv, n, th):
            stable, where = _stability_gain(models, added, [e], current, f, n, th, say, greedy=greedy)
            if stable < th.min_gain:
                messages.append(f"round {round_no}: {cand.effect} pays on alternating time blocks but not from one "
                                f"{'part' if where else 'half'} of a log to the other{where} (held-out gain {_gain_text(stable)}): "
                                "what it fits changes during the log")
                scored[cand.effect] = gain
                continue
            chosen = (cand.effect, e, f, cv)
            break
    ranked = [replace(c, heldout_gain=scored.get(c.effect), pays=chosen is not None and c.effect == chosen[0]) for c, _, _ in cands]
    return ranked, (chosen[1:] if chosen else None), current_cv, cands, cvs


def _stability_gain(models: _Models, added: list[Any], new: list[Any], current: FitResult, f: FitResult, n: int, th: _Thresholds,
                    say: Callable[[str], None], greedy: bool = False) -> tuple[float, str]:
    """The held-out gain of adding the effects ``new`` when each contiguous part of every
    log is fitted and scored on the other: an effect of the vehicle holds in both, while a
    change during the run (a payload added, a tyre going flat) fitted on one part does not
    hold on the other. The parts are the halves and, where the current model's residual
    shifts most away from the middle, the two sides of that time (``change_split``): a
    change early or late in a log is tested as one half-way is. Returns the smaller gain
    and where it was measured (text; "" for the halves)."""
    say(f"stability check: {', '.join(getattr(e, 'name', str(e)) for e in new)}")
    times = [x for x in getattr(models, "change_times", []) if math.isfinite(x)]
    splits = ["half"] + ([] if greedy or not times else ["change"])
    worst, where = math.inf, ""
    for folds in splits:
        cur = models.heldout(added, current.params, folds=folds)
        cv = models.heldout(added + new, f.params, folds=folds)
        g = _gain(cur, cv, n, th)
        if g < worst:
            worst = g
            if folds == "change":
                where = " (before and after t = " + ", ".join(f"{x:.1f}" for x in times) + " s, where the residual shifts most)"
            else:
                where = ""
        if worst < th.min_gain:
            break
    return worst, where


def _lookahead(models: _Models, candidates: Mapping[str, Any], added: list[Any], current: FitResult, current_cv: float, n: int,
               th: _Thresholds, round_no: int, say: Callable[[str], None], messages: list[str],
               cands: list[tuple[Candidate, Any, FitResult]], cvs: dict[str, float], top: int = 2):
    """When no candidate pays alone, a pair may: the truth can need two effects whose
    held-out gain shows only together (a grade and a viscous loss: the viscous term fits
    part of the grade's signature, so alone it does not carry to held-out blocks). For each
    of the ``top`` candidates by BIC with evidence, the next round is run as if it were
    added; the pair of it and that round's best by BIC is added when the pair pays on
    held-out data against the current model, each member adds a held-out gain on top of
    the other, and the set holds across the stability splits.

    Returns
    -------
    (first Candidate, next round's ranking, effects, FitResult, held-out rss) or None
    """
    tried: set[frozenset[str]] = set()
    for cand, e, f in [c for c in cands if c[0].delta_bic < th.bic_threshold][:top]:
        say(f"look-ahead: {cand.effect} and one more")
        nxt = _fit_candidates(models, candidates, added + [e], f, round_no + 1, say, messages)
        for cand2, e2, f2 in nxt[:2]:
            key = frozenset((cand.effect, cand2.effect))
            if cand2.delta_bic > th.bic_threshold or key in tried:
                continue
            tried.add(key)
            if _unidentified(f2, e) or _unidentified(f2, e2):
                continue
            cv_pair = models.heldout(added + [e, e2], f2.params)
            if not _pays(current_cv, cv_pair, n, th):
                continue
            # each must add to the other: a partner that only rides along is not added
            cv_a = cvs.get(cand.effect)
            if cv_a is None:
                cv_a = cvs[cand.effect] = models.heldout(added + [e], f.params)
            f_b = next((fb for cb, eb, fb in cands if eb is e2), None)
            cv_b = cvs.get(cand2.effect)
            if cv_b is None:
                cv_b = cvs[cand2.effect] = models.heldout(added + [e2], (f_b or current).params)
            if not (_pays(cv_a, cv_pair, n, th) and _pays(cv_b, cv_pair, n, th)):
                continue
            stable, where = _stability_gain(models, added, [e, e2], current, f2, n, th, say)
            if stable < th.min_gain:
                messages.append(f"round {round_no}: {cand.effect} and {cand2.effect} pay together on alternating time blocks but not "
                                f"from one {'part' if where else 'half'} of a log to the other{where} (held-out gain {_gain_text(stable)}): "
                                "what they fit changes during the log")
                continue
            messages.append(f"round {round_no}: neither {cand.effect} nor {cand2.effect} pays alone on held-out data, together they do "
                            f"(held-out gain {_gain_text(_gain(current_cv, cv_pair, n, th))}; {cand2.effect} adds "
                            f"{100 * _gain(cv_a, cv_pair, n, th):.0f} % to {cand.effect}, {cand.effect} "
                            f"{100 * _gain(cv_b, cv_pair, n, th):.0f} % to {cand2.effect}): both added")
            ranked2 = [replace(c, pays=c.effect == cand2.effect, added_with=cand.effect if c.effect == cand2.effect else None,
                               heldout_gain=_gain(cv_a, cv_pair, n, th) if c.effect == cand2.effect else None) for c, _, _ in nxt]
            return cand.effect, cand2.effect, ranked2, [e, e2], f2, cv_pair
    return None


def _gain_text(gain: float) -> str:
    """A held-out gain as the share of the baseline's held-out excess over the noise it
    removes; above 1 the excess is at the floor the gain is scaled by, so a percentage (2859 %)
    would mislead: said as such."""
    if not math.isfinite(gain) or gain <= 1.0:
        return f"{100 * gain:.0f} %"
    return f"> 100 % (ratio {gain:.3g}: it removes more than the baseline's held-out excess over the noise, or that excess is below the floor it is scaled by)"


def _forward_search(models: _Models, candidates: Mapping[str, Any], base: FitResult, n: int, max_effects: int, th: _Thresholds,
                    say: Callable[[str], None], messages: list[str], greedy: bool = False) -> tuple[list[list[Candidate]], list[Any], FitResult]:
    """Add the candidate that pays, round after round, until none does or ``max_effects``
    are added; when none pays alone, look ahead for a pair that pays together
    (``_lookahead``). Each round's stability check also splits each log where the current
    model's residual shifts most (``change_split``). ``greedy`` is the previous search (no
    look-ahead, halves only), kept for the benchmark. Returns the rounds' rankings, the
    effects added and the final fit."""
    added: list[Any] = []
    current, current_cv = base, None
    rounds: list[list[Candidate]] = []
    while len(added) < max_effects:
        if not greedy:
            _with_change_split(models, _score_residuals(models, current, added))
        ranked, chosen, current_cv, cands, cvs = _search_round(models, candidates, added, current, current_cv, n, th, len(rounds) + 1, say,
                                                               messages, greedy=greedy)
        if not ranked:
            break
        if chosen is None and not greedy and current_cv is not None and len(added) + 2 <= max_effects:
            pair = _lookahead(models, candidates, added, current, current_cv, n, th, len(rounds) + 1, say, messages, cands, cvs)
            if pair is not None:
                first, second, ranked2, effs, current, current_cv = pair
                rounds.append([replace(c, pays=c.effect == first, added_with=second if c.effect == first else None) for c in ranked])
                rounds.append(ranked2)
                added += effs
                continue
        rounds.append(ranked)
        if chosen is None:
            break
        e, current, current_cv = chosen
        added.append(e)
    if not greedy and len(added) >= 2:
        added, current = _prune(models, added, current, current_cv, n, th, say, messages)
        merged = _merge(models, candidates, added, current, n, th, say, messages)
        if merged is not None:
            added, current = _prune(models, *merged, None, n, th, say, messages)
    return rounds, added, current


def _merge(models: _Models, candidates: Mapping[str, Any], added: list[Any], current: FitResult, n: int, th: _Thresholds,
           say: Callable[[str], None], messages: list[str]) -> tuple[list[Any], FitResult] | None:
    """Two effects added that one other candidate replaces: over a log's range of speeds a
    constant current plus a loss growing with the square of the speed mimic a loss
    proportional to it (no-load-current + rolling-speed for viscous), and the forward
    search, one step at a time, may take the two. For each pair added, the candidate that
    fits best (BIC) in their place is scored on held-out data; when the pair does not pay
    on top of it, the one effect replaces the two (the simpler explanation that predicts as
    well). Returns the new effects and fit, or None."""
    from itertools import combinations

    full = models.heldout(added, current.params)
    best = None
    for a, b in combinations(added, 2):
        rest = [x for x in added if x is not a and x is not b]
        fits = []
        for name, c in candidates.items():
            if c in added:
                continue
            say(f"merge check: {name} for {getattr(a, 'name', a)} + {getattr(b, 'name', b)}")
            try:
                f = models.fit(rest + [c], current.params)
            except InputError:
                raise
            except Exception:  # a user's effect that fails is reported by the search
                continue
            if not _unidentified(f, c):
                fits.append((f.bic(), name, c, f))
        if not fits:
            continue
        _, name, c, f = min(fits, key=lambda x: x[0])
        cv = models.heldout(rest + [c], f.params)
        if not _pays(cv, full, n, th) and (best is None or cv < best[0]):
            best = (cv, name, c, f, a, b, rest)
    if best is None:
        return None
    cv, name, c, f, a, b, rest = best
    messages.append(f"{getattr(a, 'name', a)} + {getattr(b, 'name', b)} were replaced by {name}: it predicts held-out data as well "
                    f"(the two gain {100 * _gain(cv, full, n, th):.0f} % on top of it) with fewer parameters")
    return rest + [c], f


def _prune(models: _Models, added: list[Any], current: FitResult, current_cv: float | None, n: int, th: _Thresholds,
           say: Callable[[str], None], messages: list[str]) -> tuple[list[Any], FitResult]:
    """Backward elimination over the effects added: one that no longer pays on held-out
    data once the others are in (an early pick that stood in for a pair found later) is
    removed and the rest refitted, until each pays on top of the others."""
    while len(added) >= 2:
        full = current_cv if current_cv is not None else models.heldout(added, current.params)
        for e in added:
            rest = [x for x in added if x is not e]
            say(f"backward check: {getattr(e, 'name', e)}")
            f_rest = models.fit(rest, current.params)
            cv_rest = models.heldout(rest, f_rest.params)
            if not _pays(cv_rest, full, n, th):
                messages.append(f"{getattr(e, 'name', e)} was removed: with {', '.join(getattr(x, 'name', str(x)) for x in rest)} it no longer "
                                f"pays on held-out data (held-out gain {_gain_text(_gain(cv_rest, full, n, th))})")
                added, current, current_cv = rest, f_rest, cv_rest
                break
        else:
            break
    return added, current


def _score_residuals(models: _Models, f: FitResult, effects: Sequence[Any]) -> list[dict[str, np.ndarray]]:
    return models.prob.raw_residuals(models.effects(effects), f.values)


def _noise_sigma(data: Sequence[LogData]) -> dict[str, float]:
    """Noise level per channel: the rms over all logs of the expected residual std of an
    exact model (``LogData.scale``), in the channel's unit."""
    sigma = {}
    for c in CURRENT_CHANNELS + VOLTAGE_CHANNELS:
        parts = [d.scale[c] for d in data if c in d.channels]
        if parts:
            sigma[c] = float(np.sqrt(np.mean(np.concatenate(parts) ** 2)))
    return sigma


def _detectability(models: _Models, final: FitResult, added: Sequence[Any], candidates: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Whether each candidate not added could have shown in these logs at its typical size.

    The expected change of the scaled chi-square if the effect were present at its
    ``typical`` values on top of the final model, ``sum(((pred_with - pred_without) /
    scale)^2)``, against what the search needs to see it: the BIC penalty of its free
    parameters plus ``|bic_threshold|`` (10). An effect whose signature lies in a channel
    the logs lack (the voltage, the pitch) or that is too small at this noise level and
    rate is *not detectable*: that it was not added says nothing about it.

    Parameters
    ----------
    models : _Models
        The search's models.
    final : FitResult
        The final fit.
    added : sequence of effects
        The effects added.
    candidates : mapping of str to effect
        The candidates.

    Returns
    -------
    dict of str to dict
        Per candidate not added: ``expected_chi2`` and ``needed`` (dimensionless) and
        ``detectable`` (bool).
    """
    prob = models.prob
    base = prob.vector(prob.raw_residuals(models.effects(added), final.values))
    n = max(base.size, 2)
    out: dict[str, dict[str, Any]] = {}
    for name, e in candidates.items():
        if e in added or getattr(e, "name", name) in {getattr(a, "name", None) for a in added}:
            continue
        vals = dict(final.values)
        for k, p in e.params.items():
            vals[k] = float(e.typical.get(k, p.value))
        try:
            z = prob.vector(prob.raw_residuals(models.effects(list(added) + [e]), vals))
        except Exception:  # a user's effect that fails here is reported by the search
            continue
        chi2 = float(np.sum((z - base) ** 2))
        k = sum(1 for p in e.params.values() if p.vary)
        needed = k * math.log(n) + 10.0
        out[name] = {"expected_chi2": chi2, "needed": needed, "detectable": bool(chi2 >= needed)}
    return out


def _quality_notes(final: _Scored, detect: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Notes on what the logs' quality hides: the outliers the verdict caps, the candidates
    the logs could not reveal."""
    out = []
    if final.outliers:
        share = 100 * final.outliers / max(final.n, 1)
        head = f"{final.outliers} of {final.n} scaled residuals ({share:.1f} %) lie beyond {OUTLIER_Z:g}x the noise level"
        if share <= 2.0:
            out.append(head + f"; the verdict's rms counts each at {CAP_Z:g}x: a few samples, typically accelerations "
                       "the derivative filter cannot follow at the log's rate")
        else:
            out.append(head + f": the failure is large (the verdict's rms, which counts each sample at most {CAP_Z:g}x, is a lower bound)")
    hidden = [k for k, v in detect.items() if not v["detectable"]]
    if hidden:
        out.append("these logs could not reveal, at their typical size on top of the final model: " + ", ".join(
            f"{k} (expected chi-square change {detect[k]['expected_chi2']:.3g}, {detect[k]['needed']:.0f} needed)" for k in hidden)
            + "; that they were not added says nothing about them")
    return out


def _chow(models: _Models, final: _Scored, added: Sequence[Any], explained: float) -> Callable[[int, int], bool]:
    """A change at used sample ``k`` of log ``i`` is confirmed when the model, refitted on
    each side of it alone, explains both sides (capped rms at most ``explained``)."""
    prob = models.prob

    def confirm(i: int, k: int) -> bool:
        for side in (0, 1):
            def select(d: LogData, side: int = side) -> np.ndarray:
                sel = np.zeros(d.measured[d.channels[0]].size, bool)
                if d is prob.data[i]:
                    sel[(np.arange(sel.size) >= k) == bool(side)] = True
                return sel
            f = models.fit(added, final.fit.params, select=select)
            if capped_rms(prob.vector(prob.raw_residuals(models.effects(added), f.values), select)) > explained:
                return False
        return True

    return confirm


def _verdict(final: _Scored, prob: Problem, explained_ratio: float, unreliable_noise: float, messages: list[str],
             confirm: Callable[[int, int], bool] | None = None) -> tuple[Verdict, dict[str, Any] | None]:
    """The verdict on the final model: explained when its rms is within ``explained_ratio``
    of the noise level, but inconclusive when that noise level is at or above
    ``unreliable_noise`` of a channel's spread; otherwise unexplained, with where (the bins
    and time windows that stand out)."""
    status, unexplained = Verdict.EXPLAINED, None
    if final.rms > explained_ratio:
        status = Verdict.UNEXPLAINED
        unexplained = {
            "rms_over_noise": final.rms,
            "where": [b.to_dict() for b in sorted((b for b in final.where if b.stands_out), key=lambda b: -b.rms)],
            "windows": _worst_windows(prob, final.residuals),
            "text": _describe_bins(final.where) or ["spread over the whole log (no bin stands out)"],
        }
        periods = change_periods(prob, final.residuals, confirm=confirm)
        if periods:
            # the span where it fails comes first; the worst 10 s windows follow
            unexplained["periods"] = periods
            unexplained["windows"] = [{k: p[k] for k in ("file", "start_s", "end_s", "rms")} | {"kind": "change"} for p in periods] + [
                w | {"kind": "worst 10 s"} for w in unexplained["windows"]]
            for p in periods:
                more = "more" if sum(p["shift"].values()) < 0 else "less"
                unexplained["text"].insert(0, (
                    f"{p['file']} t = {p['start_s']:.1f} to {p['end_s']:.1f} s: the residual shifts there (rms {p['rms']:.2f}x the noise, "
                    f"{p['rms_rest']:.2f}x in the rest of the log; the log draws {more} than predicted): something changed during the run "
                    "(a payload, a tyre, the terrain) that one set of parameters for the whole log cannot follow"))
        else:
            unexplained["windows"] = [w | {"kind": "worst 10 s"} for w in unexplained["windows"]]
    sigma, data = prob.sigma, prob.data
    unreliable: list[str] = []
    for c in sigma:
        spread = float(np.std(np.concatenate([d.measured[c] for d in data if c in d.channels])))
        if spread > 0 and sigma[c] >= unreliable_noise * spread:
            unreliable.append(f"{c} ({sigma[c]:.3g} {UNITS[c]}, {100 * sigma[c] / spread:.0f} % of its spread)")
        elif spread > 0 and sigma[c] > 0.3 * spread:
            messages.append(
                f"the noise level of {c} ({sigma[c]:.3g} {UNITS[c]}) is {100 * sigma[c] / spread:.0f} % of its spread: "
                "'explained' then only means that what is left varies from sample to sample, which a one-step model cannot follow"
            )
    if unreliable and status == Verdict.EXPLAINED:
        # the yardstick itself is not reliable: an rms "at the noise level" then says nothing
        status = Verdict.INCONCLUSIVE
        messages.append(
            "the noise estimate is not reliable: the white part of the residual of " + ", ".join(unreliable)
            + " is not noise one can trust, it holds model error that changes from sample to sample; "
            "diagnose cannot say whether the model explains the logs"
        )
    return status, unexplained


def diagnose(
    logs: Sequence[MeasurementLog],
    vehicle: Vehicle,
    terrain: Terrain,
    candidates: Mapping[str, Any],
    *,
    free: Sequence[str] = (),
    include: Sequence[Any] = (),
    include_values: Mapping[str, float] | None = None,
    max_effects: int = 3,
    min_gain: float = 0.1,
    min_abs_gain: float = 0.01,
    bic_threshold: float = -10.0,
    explained_ratio: float = 1.2,
    unreliable_noise: float = 0.5,
    block_s: float = 10.0,
    filt: Any = None,
    v_still: float | None = None,
    progress: Callable[[str], None] | None = None,
    search: str = "lookahead",
) -> DiagnoseResult:
    """Find where the one-step prediction fails on ``logs`` and which candidate effects explain it.

    See the module docstring.

    Parameters
    ----------
    logs : sequence of MeasurementLog
        The measured logs.
    vehicle : Vehicle
        The chapter's vehicle parameters.
    terrain : Terrain
        The chapter's parameters (starting values of ``free``).
    candidates : mapping of str to effect
        The effects to try, by name.
    free : sequence of str
        Chapter symbols refitted in every model (baseline included).
    include : sequence of effects
        Effects known to be present: part of the baseline, their parameters refitted in
        every model.
    include_values : mapping of str to float, optional
        Starting values of the included effects' parameters.
    max_effects : int
        Stop after adding this many effects.
    min_gain : float
        Smallest fraction of the held-out excess error (above the noise level) a candidate
        must remove to be added.
    min_abs_gain : float
        ... and the smallest reduction of the held-out error, as a fraction of the noise
        floor (``n`` scaled residuals): below it a "gain" is within what the noise level
        estimate can tell apart.
    bic_threshold : float
        Largest BIC change that counts as evidence (more negative is stronger).
    explained_ratio : float
        Final rms over noise level at or below which the logs count as explained.
    unreliable_noise : float
        A noise level at or above this fraction of a channel's spread (std) is not a
        reliable yardstick: the verdict is then ``"inconclusive"``, never "explained".
    block_s : float
        Length [s] of the alternating blocks of the two-fold cross validation.
    filt, v_still : DerivativeFilter, float, optional
        Derivative filter and standstill threshold [m/s] of ``predict.prepare``.
    progress : callable(str), optional
        Called with a short line at each step of the search.
    search : str
        ``"lookahead"`` (default): forward selection that, when no candidate pays alone,
        looks ahead for a pair that pays together, with the stability check also across
        the time where the residual shifts most; ``"greedy"``: the earlier search (one
        candidate at a time, halves only), for comparison (``benchmarks/bench_fit.py``).

    Returns
    -------
    DiagnoseResult
        The verdict (``Verdict``), the baseline and final fits, every round's ranking, the
        effects added with their parameters, and where the failure is.

    Raises
    ------
    InputError
        For a ``free`` name that is not a chapter symbol, or a log with too few samples.
    """
    sanity = _checked_inputs(logs, vehicle, terrain, free, search)
    say = progress or (lambda s: None)
    data = prepare_logs(logs, vehicle, terrain, block_s=block_s, filt=filt, v_still=v_still)
    include = list(include)
    models = _models(Problem(data, vehicle, terrain, _noise_sigma(data)), vehicle, terrain, free, include, include_values)
    prob = models.prob

    say("baseline")
    base = _score(models, models.fit([], {}), [])
    # an effect already in the baseline is not a candidate (by name: the caller's instances
    # and the library's are different objects)
    in_base = {getattr(e, "name", None) for e in include}
    candidates = {k: e for k, e in candidates.items() if k not in in_base and getattr(e, "name", k) not in in_base}
    messages: list[str] = []
    th = _Thresholds(min_gain=min_gain, min_abs_gain=min_abs_gain, bic_threshold=bic_threshold)
    rounds, added, final_fit = _forward_search(models, candidates, base.fit, base.n, max_effects, th, say, messages, greedy=search == "greedy")
    final = _score(models, final_fit, added)
    status, unexplained = _verdict(final, prob, explained_ratio, unreliable_noise, messages,
                                   confirm=_chow(models, final, added, CHOW_EXPLAINED * explained_ratio))
    detect = _detectability(models, final_fit, added, candidates)
    messages += _quality_notes(final, detect)
    if not free and any("time blocks but not from one" in m for m in messages):
        # with the terrain's symbols fixed, an effect may be compensating a wrong mu or K
        # differently in each half: refitting them is the first thing to try
        messages.append("with the chapter's symbols fixed at the terrain's values, a candidate that does not hold across a log's "
                        "halves may be making up for a wrong mu or K; if the terrain was not calibrated on these logs, refit them "
                        "(free: mu, K, c_rr; --free mu,K,c_rr on the command line) before reading this as a change during the run")
    sep = _not_separated(rounds, bic_threshold)
    if sep:
        messages.append("could not separate: " + "; ".join(sep))
    if base.rms <= explained_ratio and not added and status == Verdict.EXPLAINED:
        messages.append(f"the baseline explains the logs to their noise level (rms {base.rms:.2f}x the noise)")
    if include:
        messages.append("included in the baseline: " + ", ".join(e.name for e in include))
    return replace(_result(models, candidates, free, base, final, rounds, added, status, unexplained, messages), detectability=detect,
                   sanity=sanity)


def _checked_inputs(logs: Sequence[MeasurementLog], vehicle: Vehicle, terrain: Terrain, free: Sequence[str], search: str) -> list[Any]:
    """Refuse a bad ``search`` or ``free`` name, and any log the sanity checks refuse
    (patterns that are not motion, inconsistent units: before any fit); returns the logs'
    ``SanityReport``."""
    from .sanity import require_sane

    if search not in ("lookahead", "greedy"):
        raise InputError(f"search {search!r}: must be 'lookahead' or 'greedy'", param="search")
    for k in free:
        if k not in PARAMETER_SPEC:
            raise InputError(f"free {k!r}: not a parameter of the chapter's model; known: {', '.join(PARAMETER_SPEC)}", param="free")
    return require_sane(logs, vehicle, terrain)


def _models(prob: Problem, vehicle: Vehicle, terrain: Terrain, free: Sequence[str], include: list[Any],
            include_values: Mapping[str, float] | None) -> _Models:
    """The search's models: the refitted symbols within their physical bounds, as ``fit``'s
    (``logfit.fit_parameters``: an open range lets a symbol run off where the data do not
    hold it, mu = 47412 +- inf on a log that fixes only mu*K), the included effects started
    at ``include_values``."""
    base_spec = fit_parameters(DriveModel(vehicle, terrain), free)
    inc_params = _params_of(include)
    for k, x in dict(include_values or {}).items():
        if k in inc_params:
            inc_params[k] = replace(inc_params[k], value=float(x))
    return _Models(prob, include, {k: base_spec[k] for k in free}, inc_params)


def _result(models: _Models, candidates: Mapping[str, Any], free: Sequence[str], base: _Scored, final: _Scored,
            rounds: list[list[Candidate]], added: list[Any], status: Verdict, unexplained: dict[str, Any] | None,
            messages: list[str]) -> DiagnoseResult:
    """The ``DiagnoseResult`` of a search."""
    params = final.fit.params
    base_params = {k: params[k] for k in free}
    base_params.update({k: params[k] for e in models.include for k in e.params})
    data = models.prob.data
    return DiagnoseResult(
        status=status, baseline=base.fit_pct, final=final.fit_pct, ranking=rounds[0] if rounds else [], rounds=rounds,
        added=[e.name for e in added], added_params={k: params[k] for e in added for k in e.params}, free=list(free),
        sigma=models.prob.sigma, rms_baseline=base.rms, rms_final=final.rms, where_baseline=base.where, where_final=final.where,
        unexplained=unexplained, base_params=base_params,
        effects_explained={e.name: {"explain": getattr(e, "explain", ""), "physics": getattr(e, "physics", "")}
                           for e in list(candidates.values()) + models.include},
        residual_series={
            "t": [d.prep.t[d.prep.mask] for d in data], "files": [d.log.path for d in data], "before": base.residuals,
            "after": final.residuals, "measured": [d.measured for d in data], "data": data,
        },
        messages=messages,
    )


def _not_separated(rounds: Sequence[Sequence[Candidate]], bic_threshold: float) -> list[str]:
    """Pairs of candidates the data could not tell apart: in a round, the added one (or,
    when none paid, the best by BIC) and any other whose BIC change is within 10 % of it,
    or a best candidate with evidence (BIC) that did not pay on held-out data."""
    out: list[str] = []
    for k, rnd in enumerate(rounds):
        if not rnd:
            continue
        best = next((c for c in rnd if c.pays), rnd[0])
        if best.delta_bic >= bic_threshold:
            continue
        close = [c.effect for c in rnd if c is not best and c.delta_bic < bic_threshold and abs(c.delta_bic - best.delta_bic) <= 0.1 * abs(best.delta_bic)]
        if close:
            out.append(f"round {k + 1}: {best.effect} and {', '.join(close)} fit about equally well (BIC within 10 %)")
        if not best.pays and best.heldout_gain is not None:
            out.append(f"round {k + 1}: {best.effect} lowers the BIC by {-best.delta_bic:.0f} but does not pay on held-out data")
    return out


def report_text(res: DiagnoseResult, files: Sequence[str]) -> str:
    """The readable report of ``diagnose``.

    Parameters
    ----------
    res : DiagnoseResult
        The result of ``diagnose``.
    files : sequence of str
        The logs' names, as the report lists them.

    Returns
    -------
    str
        Lines for people, ending with the verdict and the notes.
    """
    L: list[str] = []
    L.append(f"diagnose: {len(files)} log(s): {', '.join(files)}")
    for r in res.sanity:
        L += [f"{r.file}: {x}" for x in r.lines()]
    L.append("noise level of the one-step residual: " + ", ".join(f"{c} {s:.3g} {UNITS[c]}" for c, s in res.sigma.items()))
    L.append("baseline fit (one-step fit % = 100 (1 - NRMSE), higher is better): " + ", ".join(f"{c} {v:.1f}" for c, v in res.baseline.items()) + f"; rms {res.rms_baseline:.2f}x noise")
    so = _describe_bins(res.where_baseline)
    if so:
        L.append("where the baseline fails:")
        L += [f"  - {s}" for s in so]
    else:
        L.append("where the baseline fails: no operating range stands out")
    for k, rnd in enumerate(res.rounds):
        L.append(f"round {k + 1}: candidates ranked by BIC change (held-out gain where scored)")
        for c in rnd[:10]:
            g = "" if c.heldout_gain is None else f", held-out gain {_gain_text(c.heldout_gain)}"
            ps = ", ".join(f"{n} = {p.value:.4g} {p.unit}" for n, p in c.params.items() if p.vary)
            mark = "  <- added" if c.pays else ""
            L.append(f"  {c.effect:20s} dBIC {c.delta_bic:10.1f}{g}; {ps}{mark}")
    if res.added:
        L.append("effects added: " + ", ".join(res.added))
        for name in res.added:
            info = res.effects_explained.get(name, {})
            L.append(f"  {name}: {info.get('explain', '')}")
            if info.get("physics"):
                L.append(f"    physics: {info['physics']}")
        for k, p in res.added_params.items():
            if p.vary:
                se = "" if p.stderr is None else (f" +- {p.stderr:.2g}" if math.isfinite(p.stderr) else " +- (not identified)")
                L.append(f"    {k} = {p.value:.5g}{se} {p.unit}  ({p.description})")
    else:
        L.append("effects added: none")
    for k, p in res.base_params.items():
        se = "" if p.stderr is None else f" +- {p.stderr:.2g}"
        L.append(f"  refitted {k} = {p.value:.5g}{se} {p.unit}")
    L.append("final fit (one-step fit %, higher is better): " + ", ".join(f"{c} {v:.1f} (was {res.baseline.get(c, math.nan):.1f})" for c, v in res.final.items()) + f"; rms {res.rms_final:.2f}x noise")
    if res.status == Verdict.EXPLAINED:
        if res.added:
            L.append("verdict: with " + " + ".join(res.added) + " the model explains the log(s) to their noise level")
        else:
            L.append("verdict: the model explains the log(s) to their noise level; no candidate effect pays")
    elif res.status == Verdict.INCONCLUSIVE:
        L.append("verdict: inconclusive: the noise estimate is not reliable (see the note), so diagnose cannot say whether the model"
                 + (" with " + " + ".join(res.added) if res.added else "") + f" explains the log(s) (rms {res.rms_final:.2f}x that estimate)")
    else:
        L.append(f"verdict: the failure is not explained by any candidate (rms {res.rms_final:.2f}x noise); it is at:")
        for s in res.unexplained["text"]:
            L.append(f"  - {s}")
        for w in res.unexplained["windows"]:
            if w.get("kind") != "change":  # the change spans are in the text above
                L.append(f"  - {w['file']} t = {w['start_s']:.1f} to {w['end_s']:.1f} s: rms {w['rms']:.2f}x noise")
    for m in res.messages:
        L.append(f"note: {m}")
    return "\n".join(L)


__all__ = ["diagnose", "DiagnoseResult", "Candidate", "Bin", "prepare_logs", "where_it_fails", "report_text", "Problem",
           "change_periods", "change_split", "capped_rms", "CAP_Z", "OUTLIER_Z"]
