"""The search for the missing effects: every candidate fitted on top of those already
added, ranked by BIC, kept when it pays on held-out data and holds from one part of each
log to the other; a look-ahead for pairs, a merge and a backward check (the method is in
``skidsteer.model.measurement.diagnose``'s docstring)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .diagnose_changes import change_split
from .diagnose_data import CAP_Z, OUTLIER_Z, LogData, Problem, capped_rms
from .diagnose_report import Candidate, gain_text
from .diagnose_where import Bin, where_it_fails
from ..effect_api import effect_params
from ..errors import InputError
from .fitting import FitResult, fit
from ..parameter import Parameter


def params_of(effects: Sequence[Any]) -> dict[str, Parameter]:
    return {k: replace(p, name=k) for k, p in effect_params(effects).items()}


class Models:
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
        params = {**self.base_free, **params_of(effects)}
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
class Scored:
    """A fitted model scored on all samples.

    Its raw residuals per log, rms of the scaled residual (``capped_rms``), fit % per
    channel, the bins of ``where_it_fails`` and the number of scaled residuals beyond
    ``OUTLIER_Z``.
    """

    fit: FitResult
    residuals: list[dict[str, np.ndarray]]
    n: int
    rms: float
    fit_pct: dict[str, float]
    where: list[Bin]
    outliers: int = 0


def score(models: Models, f: FitResult, effects: Sequence[Any]) -> Scored:
    prob = models.prob
    effs = models.effects(effects)
    res = prob.raw_residuals(effs, f.values)
    z = prob.vector(res)
    return Scored(f, res, int(z.size), capped_rms(z), prob.fit_percent(effs, f.values), where_it_fails(prob, res),
                   int(np.sum(np.abs(z) > OUTLIER_Z)))


@dataclass(frozen=True)
class Thresholds:
    """When a candidate pays (see ``diagnose``'s parameters)."""

    min_gain: float
    min_abs_gain: float
    bic_threshold: float


def _with_change_split(models: Models, res: list[dict[str, np.ndarray]]) -> list[float]:
    """Set each log's ``change`` folds from the current model's residuals; returns the split
    times [s] (NaN where there is none)."""
    prob = models.prob
    folds = change_split(prob, res)
    times = [float(d.prep.t[d.prep.mask][int(np.argmax(f))]) if f is not None else math.nan for d, f in zip(prob.data, folds)]
    # a log without a split of its own is split at its middle (every log takes part in each fold)
    prob.data = [replace(d, change=f if f is not None else d.half) for d, f in zip(prob.data, folds)]
    models.change_times = times
    return times


def _fit_candidates(models: Models, candidates: Mapping[str, Any], added: list[Any], current: FitResult, round_no: int,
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


def _gain(before: float, after: float, n: int, th: Thresholds) -> float:
    """The fraction of the held-out excess error (above the noise floor) a change removes;
    at or below the floor it is measured against the smallest change that counts."""
    return (before - after) / max(before - n, th.min_abs_gain * n)


def _pays(before: float, after: float, n: int, th: Thresholds) -> bool:
    return _gain(before, after, n, th) >= th.min_gain and (before - after) >= th.min_abs_gain * n


def _search_round(models: Models, candidates: Mapping[str, Any], added: list[Any], current: FitResult, current_cv: float | None,
                  n: int, th: Thresholds, round_no: int, say: Callable[[str], None], messages: list[str], greedy: bool = False):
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
                                f"{'part' if where else 'half'} of a log to the other{where} (held-out gain {gain_text(stable)}): "
                                "what it fits changes during the log")
                scored[cand.effect] = gain
                continue
            chosen = (cand.effect, e, f, cv)
            break
    ranked = [replace(c, heldout_gain=scored.get(c.effect), pays=chosen is not None and c.effect == chosen[0]) for c, _, _ in cands]
    return ranked, (chosen[1:] if chosen else None), current_cv, cands, cvs


def _stability_gain(models: Models, added: list[Any], new: list[Any], current: FitResult, f: FitResult, n: int, th: Thresholds,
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


def _lookahead(models: Models, candidates: Mapping[str, Any], added: list[Any], current: FitResult, current_cv: float, n: int,
               th: Thresholds, round_no: int, say: Callable[[str], None], messages: list[str],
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
                                f"from one {'part' if where else 'half'} of a log to the other{where} (held-out gain {gain_text(stable)}): "
                                "what they fit changes during the log")
                continue
            messages.append(f"round {round_no}: neither {cand.effect} nor {cand2.effect} pays alone on held-out data, together they do "
                            f"(held-out gain {gain_text(_gain(current_cv, cv_pair, n, th))}; {cand2.effect} adds "
                            f"{100 * _gain(cv_a, cv_pair, n, th):.0f} % to {cand.effect}, {cand.effect} "
                            f"{100 * _gain(cv_b, cv_pair, n, th):.0f} % to {cand2.effect}): both added")
            ranked2 = [replace(c, pays=c.effect == cand2.effect, added_with=cand.effect if c.effect == cand2.effect else None,
                               heldout_gain=_gain(cv_a, cv_pair, n, th) if c.effect == cand2.effect else None) for c, _, _ in nxt]
            return cand.effect, cand2.effect, ranked2, [e, e2], f2, cv_pair
    return None


def forward_search(models: Models, candidates: Mapping[str, Any], base: FitResult, n: int, max_effects: int, th: Thresholds,
                    say: Callable[[str], None], messages: list[str], greedy: bool = False) -> tuple[list[list[Candidate]], list[Any], FitResult]:
    """The forward search: add the candidate that pays, round after round.

    It stops when none does or ``max_effects`` are added; when none pays alone, it looks
    ahead for a pair that pays together (``_lookahead``). Each round's stability check also
    splits each log where the current model's residual shifts most (``change_split``). With
    two effects or more, a merge and a backward check follow (``_merge``, ``_prune``).

    Parameters
    ----------
    models : Models
        The fits on the prepared logs.
    candidates : mapping of str to effect
        The effects to try, by name.
    base : FitResult
        The baseline's fit.
    n : int
        Number of scaled residuals (the noise floor of the held-out rss).
    max_effects : int
        Stop after adding this many effects.
    th : Thresholds
        When a candidate pays.
    say : callable(str)
        Called with a short line at each step.
    messages : list of str
        The report's notes, appended to.
    greedy : bool
        The previous search (no look-ahead, halves only), kept for the benchmark.

    Returns
    -------
    rounds : list of list of Candidate
        Every round's ranking, best BIC first.
    added : list of effects
        The effects added, in order.
    fit : FitResult
        The final fit.
    """
    added: list[Any] = []
    current, current_cv = base, None
    rounds: list[list[Candidate]] = []
    while len(added) < max_effects:
        if not greedy:
            _with_change_split(models, score_residuals(models, current, added))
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


def _merge(models: Models, candidates: Mapping[str, Any], added: list[Any], current: FitResult, n: int, th: Thresholds,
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


def _prune(models: Models, added: list[Any], current: FitResult, current_cv: float | None, n: int, th: Thresholds,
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
                                f"pays on held-out data (held-out gain {gain_text(_gain(cv_rest, full, n, th))})")
                added, current, current_cv = rest, f_rest, cv_rest
                break
        else:
            break
    return added, current


def score_residuals(models: Models, f: FitResult, effects: Sequence[Any]) -> list[dict[str, np.ndarray]]:
    return models.prob.raw_residuals(models.effects(effects), f.values)


__all__ = ["Models", "Scored", "Thresholds", "forward_search"]
