"""Changes during a run: the spans of a log where the one-step prediction shifts
(``change_periods``) and the time where the residual's mean shifts most
(``change_split``, the second split of the search's stability check)."""

from __future__ import annotations

import math
from typing import Any, Callable, Mapping

import numpy as np

from .diagnose_data import OUTLIER_Z, Problem
from .diagnose_where import windows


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
    for w0, w1, rms, _ in windows(t, e2, window_s):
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


__all__ = ["change_periods", "change_split", "CONTRAST", "CHOW_EXPLAINED", "CHANGE_STAT"]
