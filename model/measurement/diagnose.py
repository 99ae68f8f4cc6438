"""Diagnosis of a model failure on measurement logs: *where* the one-step prediction fails,
and *which physical effect* is missing.

Method
------
1. **Baseline**: the one-step prediction (``skidsteer.model.measurement.predict.one_step``: measured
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
   added in turn and its parameters fitted (``skidsteer.model.measurement.fitting.fit``) together with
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

Where each step lives: the prepared logs, the noise floor and the scaled residual in
``diagnose_data`` (1), the bins and windows in ``diagnose_where`` (2), the search in
``diagnose_search`` (3), the changes during a run in ``diagnose_changes``, the result and
its text in ``diagnose_report``; this module runs them and gives the verdict (4).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .diagnose_changes import CHOW_EXPLAINED, change_periods
from .diagnose_data import CAP_Z, OUTLIER_Z, UNITS, LogData, Problem, capped_rms, noise_sigma, prepare_logs
from .diagnose_report import Candidate, DiagnoseResult
from .diagnose_search import Models, Scored, Thresholds, forward_search, params_of, score
from .diagnose_where import describe_bins, worst_windows
from ..errors import InputError
from .fitting import FitResult
from .logfit import fit_parameters
from .logs import MeasurementLog
from ..params import PARAMETER_SPEC, Terrain, Vehicle
from ..robot import DriveModel
from .sanity import require_sane
from ..status import Verdict


def _detectability(models: Models, final: FitResult, added: Sequence[Any], candidates: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Whether each candidate not added could have shown in these logs at its typical size.

    The expected change of the scaled chi-square if the effect were present at its
    ``typical`` values on top of the final model, ``sum(((pred_with - pred_without) /
    scale)^2)``, against what the search needs to see it: the BIC penalty of its free
    parameters plus ``|bic_threshold|`` (10). An effect whose signature lies in a channel
    the logs lack (the voltage, the pitch) or that is too small at this noise level and
    rate is *not detectable*: that it was not added says nothing about it.

    Parameters
    ----------
    models : Models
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


def _quality_notes(final: Scored, detect: Mapping[str, Mapping[str, Any]]) -> list[str]:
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


def _chow(models: Models, final: Scored, added: Sequence[Any], explained: float) -> Callable[[int, int], bool]:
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


def _verdict(final: Scored, prob: Problem, explained_ratio: float, unreliable_noise: float, messages: list[str],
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
            "windows": worst_windows(prob, final.residuals),
            "text": describe_bins(final.where) or ["spread over the whole log (no bin stands out)"],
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
    logs: Sequence[MeasurementLog], vehicle: Vehicle, terrain: Terrain, candidates: Mapping[str, Any], *, free: Sequence[str] = (),
    include: Sequence[Any] = (), include_values: Mapping[str, float] | None = None, max_effects: int = 3, min_gain: float = 0.1,
    min_abs_gain: float = 0.01, bic_threshold: float = -10.0, explained_ratio: float = 1.2, unreliable_noise: float = 0.5,
    block_s: float = 10.0, filt: Any = None, v_still: float | None = None, progress: Callable[[str], None] | None = None,
    search: str = "lookahead",
) -> DiagnoseResult:
    """Find where the one-step prediction fails on ``logs`` and which candidate effects explain it.

    Parameters
    ----------
    logs : sequence of MeasurementLog
        The measured logs.
    vehicle, terrain : Vehicle, Terrain
        The chapter's parameters (the terrain's are the starting values of ``free``).
    candidates : mapping of str to effect
        The effects to try, by name.
    free : sequence of str
        Chapter symbols refitted in every model (baseline included).
    include : sequence of effects
        Effects known to be present: in the baseline, their parameters refitted in every model.
    include_values : mapping of str to float, optional
        Starting values of the included effects' parameters.
    max_effects : int
        Stop after adding this many effects.
    min_gain : float
        Smallest fraction of the held-out excess error (above the noise level) a candidate
        must remove to be added.
    min_abs_gain : float
        ... and the smallest reduction of the held-out error, as a fraction of the noise floor
        (``n`` scaled residuals): below it a "gain" is within what the noise estimate can tell.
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
        ``"lookahead"`` (default): forward selection that, when no candidate pays alone, looks
        ahead for a pair that pays together, the stability check also across the time the residual
        shifts most; ``"greedy"``: one candidate at a time, halves only (``benchmarks/bench_fit.py``).

    Returns
    -------
    DiagnoseResult
        The verdict (``Verdict``), the baseline and final fits, every round's ranking, the
        effects added with their parameters, and where the failure is (method: module docstring).

    Raises
    ------
    InputError
        For a ``free`` name that is not a chapter symbol, or a log with too few samples.
    """
    sanity = _checked_inputs(logs, vehicle, terrain, free, search)
    say = progress or (lambda s: None)
    chapter = DriveModel(vehicle, terrain)
    data = prepare_logs(logs, chapter, block_s=block_s, filt=filt, v_still=v_still)
    models = _models(Problem(data, chapter, noise_sigma(data)), free, list(include), include_values)
    say("baseline")
    base = score(models, models.fit([], {}), [])
    candidates = _not_included(candidates, models.include)
    messages: list[str] = []
    th = Thresholds(min_gain=min_gain, min_abs_gain=min_abs_gain, bic_threshold=bic_threshold)
    rounds, added, final_fit = forward_search(models, candidates, base.fit, base.n, max_effects, th, say, messages, greedy=search == "greedy")
    final = score(models, final_fit, added)
    status, unexplained = _verdict(final, models.prob, explained_ratio, unreliable_noise, messages,
                                   confirm=_chow(models, final, added, CHOW_EXPLAINED * explained_ratio))
    detect = _detectability(models, final_fit, added, candidates)
    explains = base.rms <= explained_ratio and not added and status == Verdict.EXPLAINED
    messages += _quality_notes(final, detect)
    messages += _search_notes(rounds, free, models.include, messages, bic_threshold, explains, base.rms)
    return replace(_result(models, candidates, free, base, final, rounds, added, status, unexplained, messages), detectability=detect,
                   sanity=sanity)


def _not_included(candidates: Mapping[str, Any], include: Sequence[Any]) -> dict[str, Any]:
    """The candidates without the effects already in the baseline (by name: the caller's
    instances and the library's are different objects)."""
    in_base = {getattr(e, "name", None) for e in include}
    return {k: e for k, e in candidates.items() if k not in in_base and getattr(e, "name", k) not in in_base}


def _search_notes(rounds: Sequence[Sequence[Candidate]], free: Sequence[str], include: Sequence[Any], messages: Sequence[str],
                  bic_threshold: float, baseline_explains: bool, rms_baseline: float) -> list[str]:
    """The report's notes on the search: the symbols to refit when a candidate did not hold
    across the halves, the candidates it could not separate, a baseline that already
    explains the logs, the included effects."""
    out: list[str] = []
    if not free and any("time blocks but not from one" in m for m in messages):
        # with the terrain's symbols fixed, an effect may be compensating a wrong mu or K
        # differently in each half: refitting them is the first thing to try
        out.append("with the chapter's symbols fixed at the terrain's values, a candidate that does not hold across a log's "
                   "halves may be making up for a wrong mu or K; if the terrain was not calibrated on these logs, refit them "
                   "(free: mu, K, c_rr; --free mu,K,c_rr on the command line) before reading this as a change during the run")
    sep = _not_separated(rounds, bic_threshold)
    if sep:
        out.append("could not separate: " + "; ".join(sep))
    if baseline_explains:
        out.append(f"the baseline explains the logs to their noise level (rms {rms_baseline:.2f}x the noise)")
    if include:
        out.append("included in the baseline: " + ", ".join(e.name for e in include))
    return out


def _checked_inputs(logs: Sequence[MeasurementLog], vehicle: Vehicle, terrain: Terrain, free: Sequence[str], search: str) -> list[Any]:
    """Refuse a bad ``search`` or ``free`` name, and any log the sanity checks refuse
    (patterns that are not motion, inconsistent units: before any fit); returns the logs'
    ``SanityReport``."""
    if search not in ("lookahead", "greedy"):
        raise InputError(f"search {search!r}: must be 'lookahead' or 'greedy'", param="search")
    for k in free:
        if k not in PARAMETER_SPEC:
            raise InputError(f"free {k!r}: not a parameter of the chapter's model; known: {', '.join(PARAMETER_SPEC)}", param="free")
    return require_sane(logs, vehicle, terrain)


def _models(prob: Problem, free: Sequence[str], include: list[Any], include_values: Mapping[str, float] | None) -> Models:
    """The search's models: the refitted symbols within their physical bounds, as ``fit``'s
    (``logfit.fit_parameters``: an open range lets a symbol run off where the data do not
    hold it, mu = 47412 +- inf on a log that fixes only mu*K), the included effects started
    at ``include_values``."""
    base_spec = fit_parameters(DriveModel(prob.model.vehicle, prob.model.terrain), free)
    inc_params = params_of(include)
    for k, x in dict(include_values or {}).items():
        if k in inc_params:
            inc_params[k] = replace(inc_params[k], value=float(x))
    return Models(prob, include, {k: base_spec[k] for k in free}, inc_params)


def _result(models: Models, candidates: Mapping[str, Any], free: Sequence[str], base: Scored, final: Scored,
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


__all__ = ["diagnose"]
