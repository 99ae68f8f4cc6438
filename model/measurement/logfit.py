"""Calibrating the model on measurement logs: least squares over one or many logs, with a
held-out score, and the parameter file that carries the result to the other commands.

The fit minimises the one-step current residuals ``(i_hat - i)`` [A] over the included
samples of every training log (``|i_hat| - i`` for logs whose currents are magnitudes),
with ``skidsteer.model.measurement.fitting.fit`` (trust-region least squares with bounds; standard
errors and correlations from the Jacobian; warnings for parameters at a bound or poorly
identified). The derivative filter and the exclusion mask are computed once per log from
the starting parameters (so freeing the wheel radius ``r`` does not move the standstill
threshold).

The parameter file that carries the result to the other commands (``skidsteer fit --out``)
is read and written by ``skidsteer.model.params_file``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .. import params as P
from ..parameter import Parameter
from . import uncertainty as U
from .compare import LogComparison, compare_log
from .compare_interval import charge_sensitivity, log_features, predicted_charge
from .coverage import region_of
from ..effect_api import effect_params
from ..effects import candidates
from ..errors import InputError
from .fitting import FitResult, fit
from .logs import MeasurementLog
from .predict import Prepared, V_STILL, one_step, prepare
from ..robot import DriveModel
from .sanity import require_sane
from .signals import DerivativeFilter
from ..status import FitStatus

# Practical search bounds for the chapter's symbols (the physical ranges of PARAMETER_SPEC
# are open-ended); a symbol not listed is searched within [value/20, 20 value].
FIT_BOUNDS: dict[str, tuple[float, float]] = {
    "mu": (1e-3, 3.0),
    "K": (1e-5, 0.5),
    "c_rr": (0.0, 0.5),
    "alpha": (1.0, 10.0),
    "eta": (0.05, 1.0),
}


@dataclass(frozen=True)
class LogFitResult:
    """A calibration over logs.

    Attributes
    ----------
    fit : FitResult
        The least-squares result (values, stderr, correlations, warnings).
    free : tuple of str
        The parameters fitted.
    vehicle : Vehicle
    terrain : Terrain
        The models with the fitted values.
    effects : tuple of effects
        The effects in the model.
    values : dict of str to float
        Every parameter value after the fit (chapter symbols and effects' parameters).
    train, held_out : tuple of LogComparison
        Scores of the fitted model on the training logs and on the held-out logs.
    exclusions : dict of str to int
        Samples excluded/smoothed over the training logs, by rule.
    initial_train : tuple of LogComparison
        Scores of the starting model on the training logs.
    region : coverage.Region or None
        The operating region of the training samples.
    uncertainty : uncertainty.Uncertainty or None
        The parameters' covariance and the charge residual's noise model.
    """

    fit: FitResult
    free: tuple[str, ...]
    vehicle: P.Vehicle
    terrain: P.Terrain
    effects: tuple[Any, ...]
    values: dict[str, float]
    train: tuple[LogComparison, ...]
    held_out: tuple[LogComparison, ...] = ()
    exclusions: dict[str, int] = field(default_factory=dict)
    initial_train: tuple[LogComparison, ...] = ()
    region: Any = None  # coverage.Region of the training samples
    uncertainty: Any = None  # uncertainty.Uncertainty: parameter covariance and residual noise model

    @property
    def status(self) -> FitStatus:
        """The least-squares fit's status."""
        return self.fit.status

    @staticmethod
    def _current_fit(cs: Sequence[LogComparison]) -> float | None:
        """Pooled one-step current fit % over logs (both sides, all included samples)."""
        y, yh = [], []
        for c in cs:
            m = c.one_step.mask
            for side, col in ((c.one_step.left, "i_l"), (c.one_step.right, "i_r")):
                y.append(c.log[col][m])
                pred = side.i[m]
                yh.append(np.abs(pred) if c.log.current_magnitude else pred)
        if not y:
            return None
        y, yh = np.concatenate(y), np.concatenate(yh)
        spread = np.linalg.norm(y - y.mean())
        return float(100 * (1 - np.linalg.norm(yh - y) / spread)) if spread > 0 else None

    def summary(self) -> dict[str, Any]:
        """Pooled one-step current fit [%] on the training logs (before and after) and held-out logs."""
        return {
            "train_current_fit_pct": self._current_fit(self.train),
            "held_out_current_fit_pct": self._current_fit(self.held_out),
            "initial_train_current_fit_pct": self._current_fit(self.initial_train),
        }

    def to_dict(self) -> dict[str, Any]:
        """The calibration as a JSON-ready dict (``skidsteer fit --json``)."""
        f = self.fit
        # the values are this fit's, not the shipped calibration's the fit started from
        src = "fit: skidsteer fit on " + ", ".join(str(getattr(c.log, "path", "?")) for c in self.train)
        return {
            "status": str(f.status),
            "message": f.message,
            "identification": {"status": str(f.identification), "not_identified": f.not_identified, "advice": f.identification_advice()},
            "free": list(self.free),
            "params": {k: f.params[k].to_dict() | {"vary": True, "source": src} for k in self.free},
            "correlations": [{"a": a, "b": b, "rho": r} for (a, b), r in f.correlations.items()],
            "warnings": list(f.warnings),
            "n_data": f.n_data,
            "rss": f.rss,
            "nfev": f.nfev,
            "effects": [getattr(e, "name", str(e)) for e in self.effects],
            "summary": self.summary(),
            "train": [c.to_dict() for c in self.train],
            "held_out": [c.to_dict() for c in self.held_out],
            "exclusions": dict(self.exclusions),
            "uncertainty": None if self.uncertainty is None else {"names": list(self.uncertainty.names), "covariance": np.asarray(self.uncertainty.cov).tolist(),
                                                                 "noise": self.uncertainty.noise.to_dict()},
            "coverage_region": None if self.region is None else {"terrain": self.region.terrain, "min_time_s": self.region.min_time_s, "time_s": self.region.time_s},
        }


def fit_parameters(model: DriveModel, free: Sequence[str]) -> dict[str, Parameter]:
    """All parameters (chapter and effects) as ``Parameter`` with ``vary`` set for ``free``.

    Parameters
    ----------
    model : DriveModel
        The starting model: vehicle, terrain, the effects in it, and starting values
        (chapter symbols or effects' parameters) overriding the vehicle's, the terrain's and
        the effects' defaults.
    free : sequence of str
        Chapter symbols, effect parameters, or effect names (an effect's name frees its
        parameters with ``vary``). Another name, or a limit (``U_max``, ``i_max``,
        ``v_max``, ``P_max``), is an ``InputError``.

    Returns
    -------
    dict of str to Parameter
        Every parameter with its search bounds (``FIT_BOUNDS``, or ``[v/20, 20 v]`` for an
        open-ended symbol).
    """
    vehicle, effects = model.vehicle, model.effects
    ps = {**P.vehicle_parameters(vehicle), **P.terrain_parameters(model.terrain)}
    eff = effect_params(effects)
    names = {getattr(e, "name", ""): e for e in effects}
    want: set[str] = set()
    for k in free:
        if k in ps or k in eff:
            want.add(k)
        elif k in names:
            want |= {n for n, p in names[k].params.items() if p.vary}
        else:
            known = list(ps) + list(eff)
            raise InputError(f"free: {k!r} is not a parameter; known: {', '.join(known)}", param="free")
    for k in ("U_max", "i_max", "v_max", "P_max"):
        if k in want:
            raise InputError(f"free: {k} is a limit, not a model parameter; the logs do not identify it", param="free")
    out: dict[str, Parameter] = {}
    vals = dict(model.values)
    for k, p in {**ps, **{n: replace(q, name=n) for n, q in eff.items()}}.items():
        v = float(vals.get(k, p.value))
        lo, hi = p.min, p.max
        if k in FIT_BOUNDS:
            lo, hi = max(lo, FIT_BOUNDS[k][0]), min(hi, FIT_BOUNDS[k][1])
        elif k in ps and (not math.isfinite(lo) or not math.isfinite(hi) or lo == 0.0):
            lo, hi = max(lo, abs(v) / 20.0), min(hi, max(abs(v) * 20.0, 1e-9))
        out[k] = replace(p, value=v, min=lo, max=hi, vary=k in want)
    if "L" in want or "C" in want:
        # the patches lie between C/2 and L/2: keep L > C inside the search
        if "L" in want and "C" not in want:
            out["L"] = replace(out["L"], min=max(out["L"].min, vehicle.C * 1.02))
        elif "C" in want and "L" not in want:
            out["C"] = replace(out["C"], max=min(out["C"].max, vehicle.L * 0.98))
    return out


def _residuals(preps: Sequence[Prepared], model: DriveModel) -> np.ndarray:
    """The one-step current residuals ``i_hat - i`` [A] of every prepared log, both sides
    stacked (``|i_hat| - i`` for a log of current magnitudes)."""
    parts = []
    for prep in preps:
        pred = one_step(prep, model)
        m = pred.mask
        for side, col in ((pred.left, "i_l"), (pred.right, "i_r")):
            ih = side.i[m]
            if prep.log.current_magnitude:
                ih = np.abs(ih)
            parts.append(ih - prep.log[col][m])
    return np.concatenate(parts) if parts else np.zeros(0)


def _guarded_residuals(preps: Sequence[Prepared], model: DriveModel, n_used: int, progress: Any = None) -> Callable[[dict[str, float]], np.ndarray]:
    """The least-squares residual of ``model`` at the values ``fit`` tries: parameters
    outside the model's admissible set (e.g. L <= C) give a large residual, not an error.
    ``progress.update(count, what)`` is told of each evaluation."""
    calls = [0]

    def residual(vals: dict[str, float]) -> np.ndarray:
        calls[0] += 1
        if progress is not None:
            progress.update(calls[0], "model evaluations")
        try:
            return _residuals(preps, model.replace(values=vals))
        except InputError:
            return np.full(2 * n_used, 1e3)

    return residual


def _scorer(filt: DerivativeFilter, v_still: float, stage: "_Stages") -> Callable[..., LogComparison]:
    """``scored(log, what, model, **compare_log options)``: a log's one-step scores under a
    model with the fit's derivative filter and standstill threshold, told as a step of the
    scoring phase."""

    def scored(L: MeasurementLog, what: str, model: DriveModel, **k: Any) -> LogComparison:
        c = compare_log(L, model.vehicle, model.terrain, model.effects, model.values, filt=filt, v_still=v_still, rollout=False, **k)
        stage("scoring", f"{what} {_name(L)}")
        return c

    return scored


def _exclusions(preps: Sequence[Prepared]) -> dict[str, int]:
    """Samples excluded or smoothed over the prepared logs, by ``"rule (action)"``."""
    excl: dict[str, int] = {}
    for p in preps:
        for e in p.exclusions:
            excl[f"{e.rule} ({e.action})"] = excl.get(f"{e.rule} ({e.action})", 0) + e.count
    return excl


def _with_values(start: DriveModel, vals: Mapping[str, float]) -> DriveModel:
    """``start`` with the chapter's symbols among ``vals`` applied to its vehicle and terrain
    and the rest (the effects' parameters) as its values."""
    veh, ter = P.with_values(start.vehicle, start.terrain, {k: v for k, v in vals.items() if k in P.PARAMETER_SPEC})
    return start.replace(vehicle=veh, terrain=ter, values={k: v for k, v in vals.items() if k not in P.PARAMETER_SPEC})


def fit_logs(
    train_logs: Sequence[MeasurementLog],
    vehicle: P.Vehicle,
    terrain: P.Terrain,
    free: Sequence[str] = P.DEFAULT_FREE,
    effects: Sequence[Any] = (),
    values: Mapping[str, float] | None = None,
    *,
    held_out: Sequence[MeasurementLog] = (),
    filt: DerivativeFilter = DerivativeFilter(),
    v_still: float = V_STILL,
    max_nfev: int = 200,
    progress: Any = None,
    stages: Any = None,
) -> LogFitResult:
    """Least-squares calibration of parameters over logs, scored on held-out logs.

    Minimises the one-step current residuals [A] of every training log (see the module
    docstring).

    Parameters
    ----------
    train_logs : sequence of MeasurementLog
        The logs fitted (all of one vehicle on one terrain).
    vehicle : Vehicle
    terrain : Terrain
        The starting models.
    free : sequence of str
        Chapter symbols, effect parameters or effect names to fit (:func:`fit_parameters`).
    effects : sequence of effects
        Effects (``effect_api``) included in the model.
    values : mapping of str to float, optional
        Starting values overriding the models and the effects' defaults.
    held_out : sequence of MeasurementLog
        Logs not used by the fit, only scored.
    filt : DerivativeFilter
        The wheel-speed derivative filter.
    v_still : float
        Standstill threshold [m/s] of the exclusion rule.
    max_nfev : int
        Most residual evaluations of the least-squares solver.
    progress : object, optional
        Anything with ``update(count, what)``, told of each model evaluation.
    stages : callable, optional
        Told ``stages(phase, k, n, what)`` as a phase begins (``k = 0``) and as each of its
        steps ends (``k`` of the phase's ``n`` steps, each one a long log makes take seconds):
        phase ``"checking"`` (the data checks, preparing each training log) before the
        solver, ``"scoring"`` (each log's scores, the cross-validated refits, the
        uncertainty) after it.

    Returns
    -------
    LogFitResult
        The fit, the fitted models, train and held-out scores, exclusions, operating region
        and uncertainty.

    Raises
    ------
    InputError
        No training logs, nothing to fit, or too few usable samples (fewer than 10 per free
        parameter).
    """
    if not train_logs:
        raise InputError("fit: no training logs")
    start = DriveModel(vehicle, terrain, tuple(effects))
    stage = _Stages(stages, len(train_logs), len(held_out))
    params, preps, n_used = _checked_and_prepared(train_logs, held_out, start, free, values, filt, v_still, stage)
    res = fit(_guarded_residuals(preps, start, n_used, progress), params, max_nfev=max_nfev)
    stage("scoring", "scoring the training logs", begins=True)
    fitted = _with_values(start, res.values)
    scored = _scorer(filt, v_still, stage)
    train = tuple(scored(L, "scored", fitted) for L in train_logs)
    initial = _with_values(start, {k: p.value for k, p in params.items()})
    initial_train = tuple(scored(L, "scored the start on", initial) for L in train_logs)
    free_names = tuple(k for k, p in params.items() if p.vary)
    region, unc, test = _record_and_held_out(res, params, preps, held_out, start, fitted, free_names, n_used, max_nfev, filt, v_still, stage, scored)
    return LogFitResult(res, free_names, fitted.vehicle, fitted.terrain, fitted.effects, dict(res.values), train, test, _exclusions(preps), initial_train, region, unc)


def _checked_and_prepared(train_logs: Sequence[MeasurementLog], held_out: Sequence[MeasurementLog], start: DriveModel, free: Sequence[str],
                          values: Mapping[str, float] | None, filt: DerivativeFilter, v_still: float,
                          stage: "_Stages") -> tuple[dict[str, Parameter], list[Prepared], int]:
    """``fit_logs``' checking phase: the data checks (``model.sanity``, before any fit), the
    parameters to fit, each training log prepared, and the count of usable samples (at
    least 10 per free parameter)."""
    stage("checking", "data checks", begins=True)
    require_sane(list(train_logs) + list(held_out), start.vehicle, start.terrain)
    stage("checking", "data checks")
    params = fit_parameters(start.replace(values=dict(values or {})), free)
    if not any(p.vary for p in params.values()):
        raise InputError("free: no parameter to fit", param="free")
    preps = []
    for L in train_logs:
        preps.append(prepare(L, start.vehicle, filt=filt, v_still=v_still))
        stage("checking", f"prepared {_name(L)}")
    n_used = sum(p.n_used for p in preps)
    if n_used < 10 * max(1, sum(p.vary for p in params.values())):
        per = ", ".join(f"{getattr(L, 'path', '?')}: {p.n_used}" for L, p in zip(train_logs, preps))
        raise InputError(f"fit: only {n_used} usable samples in the training logs ({per}) for {sum(p.vary for p in params.values())} free parameter(s)")
    return params, preps, n_used


class _Stages:
    """``fit_logs``'s steps besides the model evaluations, told to its ``stages`` callback
    with their count per phase (``checking``: the data checks and each training log
    prepared; ``scoring``: each log's scores, the refits, the records)."""

    def __init__(self, tell: Any, n_train: int, n_held: int) -> None:
        cv = n_train >= 3  # cross-validated refits, and a second record with the held-out errors
        self.tell, self.done = tell, {"checking": 0, "scoring": 0}
        self.n = {"checking": 1 + n_train, "scoring": 2 * n_train + (n_train if cv else 0) + 1 + 2 * n_held + (1 if n_held and cv else 0)}

    def __call__(self, phase: str, what: str, begins: bool = False) -> None:
        self.done[phase] += 0 if begins else 1
        if self.tell is not None:
            self.tell(phase, self.done[phase], self.n[phase], what)


def _name(L: Any) -> str:
    return str(getattr(L, "name", None) or getattr(L, "path", "?"))


def _record_and_held_out(res: FitResult, params: Mapping[str, Parameter], preps: Sequence[Prepared], held_out: Sequence[MeasurementLog],
                         start: DriveModel, fitted: DriveModel, free_names: tuple[str, ...], n_used: int, max_nfev: int,
                         filt: DerivativeFilter, v_still: float, stage: _Stages, scored: Any) -> tuple[Any, Any, tuple[LogComparison, ...]]:
    """The fit's operating region and uncertainty (cross-validated over the training logs
    when there are 3 or more), and the held-out logs scored with them (``start``: the model
    the fit started from, its values those ``fit`` varies; ``fitted``: the fitted model)."""
    vals = res.values
    cv_err = _cross_validated_charge_errors(preps, start, {k: replace(p, value=vals[k]) for k, p in params.items()}, n_used, max_nfev,
                                            lambda k: stage("scoring", f"refit without training log {k + 1}"))
    region, unc = calibration_record(preps, fitted, free_names, res.covariance, cv_err)
    stage("scoring", "uncertainty and operating region")
    # the parameters the data do not identify travel with the uncertainty: no interval rests on them
    unc = replace(unc, not_identified=dict(res.not_identified), held=res.held_at)
    # held-out logs are scored with the training runs' coverage and charge interval (their
    # own errors must not widen the interval they are judged by) ...
    test = tuple(scored(L, "scored held-out", fitted, region=region, uncertainty=unc) for L in held_out)
    held_preps = []
    for L in held_out:
        held_preps.append(prepare(L, start.vehicle, filt=filt, v_still=v_still) if cv_err is not None else None)
        stage("scoring", f"prepared held-out {_name(L)}")
    if held_out and cv_err is not None:
        # ... while the parameter file's run-to-run spread uses their out-of-sample errors too
        _, unc = calibration_record(preps, fitted, free_names, res.covariance, cv_err, held_out=held_preps)
        stage("scoring", "uncertainty with the held-out runs")
        unc = replace(unc, not_identified=dict(res.not_identified), held=res.held_at)
    return region, unc, test


def _cross_validated_charge_errors(preps: Sequence[Prepared], start: DriveModel, params: Mapping[str, Parameter], n_used: int, max_nfev: int,
                                   refitted: Any = None) -> list[float] | None:
    """Relative charge error (Q_hat - Q)/Q_hat of each training log predicted by a fit on the
    other training logs (started at the full fit), when there are 3 or more: in-sample
    errors understate a run's discrepancy, most for the runs that dominate the fit.
    ``start``'s values are those the refits vary (its vehicle and terrain unfitted)."""
    if len(preps) < 3:
        return None
    out = []
    for k, prep in enumerate(preps):
        rest = [p for j, p in enumerate(preps) if j != k]
        f = fit(_guarded_residuals(rest, start, n_used), params, max_nfev=min(max_nfev, 60))
        m_k = start.replace(values=f.values)
        pred = one_step(prep, m_k)
        m = pred.mask
        Qh = predicted_charge(pred, prep.weights)
        Q = float(np.sum(prep.weights[m] * (np.abs(prep.log["i_l"][m]) + np.abs(prep.log["i_r"][m]))))
        out.append((Qh - Q) / Qh if Qh > 0 else math.nan)
        if refitted is not None:
            refitted(k)
    return out


def calibration_record(preps: Sequence[Prepared], model: DriveModel, names: Sequence[str], cov: np.ndarray, cv_errors: Sequence[float] | None = None,
                       held_out: Sequence[Prepared] = ()) -> tuple[Any, Any]:
    """What a fit records besides its values: its operating region and its uncertainty.

    Parameters
    ----------
    preps : sequence of Prepared
        The training logs, prepared for one-step prediction.
    model : DriveModel
        The fitted model: vehicle and terrain with the fitted values, the effects and their
        parameter values.
    names : sequence of str
        The free parameters, in the order of ``cov``.
    cov : ndarray (k, k)
        Their covariance from the fit.
    cv_errors : sequence of float, optional
        Each training log's relative charge error when left out of the fit
        (``_cross_validated_charge_errors``); without them the in-sample errors are used.
    held_out : sequence of Prepared
        Logs the fit did not use: their relative charge errors are out of sample too and
        join the cross-validated ones in the run-to-run spread (more runs, a narrower
        Student quantile); their samples do not enter the region or the noise model.

    Returns
    -------
    region : coverage.Region
        The operating region of the training samples.
    uncertainty : uncertainty.Uncertainty
        The parameters' covariance (grown for correlated residuals) and the charge
        residual's noise model (see ``skidsteer.model.measurement.uncertainty``).
    """
    feats, wts, runs = [], [], []
    cov = np.asarray(cov, float).reshape(len(names), len(names))
    for prep in preps:
        pred, s, w, Q, gCg = _charge_terms(prep, model, names, cov)
        m = pred.mask
        feats.append(log_features(prep, pred, model.vehicle))
        wts.append(w)
        # pairs for the autocorrelation only within a segment of predicted samples
        idx = np.flatnonzero(m)
        cut = np.flatnonzero(np.diff(idx) > 1) + 1
        segs = list(zip(np.r_[0, cut], np.r_[cut, idx.size]))
        q, sig, rho = U.long_run_variance(s, w, prep.t[m], segs)
        runs.append((Q, float(w.sum()), float(np.sum(w * s)), q, sig, rho, gCg))
    Tt = sum(r[1] for r in runs)
    q = sum(r[3] * r[1] for r in runs) / Tt if Tt > 0 else 0.0
    sig = math.sqrt(sum(r[4] ** 2 * r[1] for r in runs) / Tt) if Tt > 0 else 0.0
    rho = sum(r[5] * r[1] for r in runs) / Tt if Tt > 0 else 0.0
    # run-to-run discrepancy by moments (uncertainty.run_variance): each run's relative charge
    # error beyond what its noise and the parameters explain
    cv = cv_errors is not None and all(math.isfinite(e) for e in cv_errors)
    errs = list(cv_errors) if cv else [r[2] / r[0] if r[0] > 0 else math.nan for r in runs]
    sel = [(e, (q * r[1] + r[6]) / r[0] ** 2) for e, r in zip(errs, runs) if r[0] > 0 and math.isfinite(e)]
    if cv:
        sel += _held_out_errors(held_out, model, names, cov, q)
    n = len(sel)
    run_var = U.run_variance([e for e, _ in sel], [v for _, v in sel], cross_validated=cv)
    r_i = _residuals(preps, model)
    noise = U.NoiseModel(sig, rho, q, math.sqrt(run_var), n, (1 - rho) / (1 + rho), sigma_i_a=float(np.sqrt(np.mean(r_i**2))) if r_i.size else math.nan)
    region = region_of(feats, wts, model.terrain.name, pitch_logged=any(p.log.has("pitch") for p in preps))
    # the Jacobian covariance assumes white residuals; correlated ones carry fewer effective
    # samples, (1 - rho)/(1 + rho) per sample (AR(1)): the covariance grows by the inverse
    return region, U.Uncertainty(tuple(names), cov / noise.ess_fraction if rho > 0 else cov, noise)


def _charge_terms(prep: Prepared, model: DriveModel, names: Sequence[str], cov: np.ndarray) -> tuple[Any, np.ndarray, np.ndarray, float, float]:
    """One log's one-step prediction, its charge residual ``s`` and time weights ``w`` at the
    predicted samples, its predicted charge ``Q`` [C] and the parameters' variance of ``Q``
    (``g^T C g``, C^2)."""
    pred = one_step(prep, model)
    m = pred.mask
    s = U.charge_residual(pred.left.i[m], pred.right.i[m], prep.log["i_l"][m], prep.log["i_r"][m])
    g = charge_sensitivity(prep, model, names, cov) if len(names) else np.zeros(0)
    C = np.where(np.isfinite(cov), cov, 0.0)
    return pred, s, prep.weights[m], predicted_charge(pred, prep.weights), float(g @ C @ g) if g.size else 0.0


def _held_out_errors(preps: Sequence[Prepared], model: DriveModel, names: Sequence[str], cov: np.ndarray, q: float) -> list[tuple[float, float]]:
    """(relative charge error, its expected variance from noise and parameters) of each log
    the fit did not use, as ``calibration_record`` pairs them for ``run_variance``."""
    out = []
    for prep in preps:
        _, s, w, Q, gCg = _charge_terms(prep, model, names, cov)
        e = float(np.sum(w * s)) / Q if Q > 0 else math.nan
        if math.isfinite(e):
            out.append((e, (q * float(w.sum()) + gCg) / Q**2))
    return out


def split_holdout(logs: Sequence[MeasurementLog], holdout: int | None) -> tuple[list[MeasurementLog], list[MeasurementLog]]:
    """Training and held-out logs: the last ``holdout`` logs in the given order are held out.

    Parameters
    ----------
    logs : sequence of MeasurementLog
        The logs, in the order given.
    holdout : int or None
        How many to hold out; None: a third of them, at least one, when two or more logs
        are given.

    Returns
    -------
    train, held_out : list of MeasurementLog
    """
    n = len(logs)
    if holdout is None:
        holdout = max(1, n // 3) if n >= 2 else 0
    if holdout < 0 or holdout >= max(n, 1) and n > 0:
        raise InputError(f"holdout {holdout}: must be between 0 and {n - 1} for {n} log(s)", param="holdout")
    return list(logs[: n - holdout]), list(logs[n - holdout:])


def effects_from_names(names: Sequence[str], effects_from: Sequence[str] = ()) -> list[Any]:
    """Effect objects for names from the library (and users' files).

    Parameters
    ----------
    names : sequence of str
        Effect names (an unknown one is an ``InputError``).
    effects_from : sequence of str
        Python files of users' effects (``--effects-from``).

    Returns
    -------
    list of effects
        In the order named, each once.
    """
    if not names:
        return []
    known = candidates(effects_from)
    out = []
    for n in names:
        if n not in known:
            raise InputError(f"unknown effect {n!r}; known: {', '.join(known)}")
        if known[n] not in out:
            out.append(known[n])
    return out


__all__ = [
    "FIT_BOUNDS", "LogFitResult", "fit_parameters", "fit_logs", "split_holdout", "effects_from_names",
]
