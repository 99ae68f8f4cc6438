"""The outcome of a diagnosis: the ranked candidates, the result object with its JSON
form, and the readable report."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

from .diagnose_data import UNITS
from .diagnose_where import Bin, describe_bins
from ..parameter import Parameter
from ..status import Verdict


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
        Each log's sanity checks (``skidsteer.model.measurement.sanity``), made before any fit.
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


def gain_text(gain: float) -> str:
    """A held-out gain as the share of the baseline's held-out excess over the noise it
    removes; above 1 the excess is at the floor the gain is scaled by, so a percentage (2859 %)
    would mislead: said as such."""
    if not math.isfinite(gain) or gain <= 1.0:
        return f"{100 * gain:.0f} %"
    return f"> 100 % (ratio {gain:.3g}: it removes more than the baseline's held-out excess over the noise, or that excess is below the floor it is scaled by)"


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
    so = describe_bins(res.where_baseline)
    if so:
        L.append("where the baseline fails:")
        L += [f"  - {s}" for s in so]
    else:
        L.append("where the baseline fails: no operating range stands out")
    for k, rnd in enumerate(res.rounds):
        L.append(f"round {k + 1}: candidates ranked by BIC change (held-out gain where scored)")
        for c in rnd[:10]:
            g = "" if c.heldout_gain is None else f", held-out gain {gain_text(c.heldout_gain)}"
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


__all__ = ["Candidate", "DiagnoseResult", "report_text"]
