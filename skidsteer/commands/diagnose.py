"""`skidsteer diagnose`: where the model fails on measurement logs, and which physical effect
is missing (a library of candidates plus the user's own, ranked by BIC and held-out error)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from skidsteer.model.measurement.diagnose import diagnose
from skidsteer.model.measurement.diagnose_report import DiagnoseResult, report_text
from skidsteer.model.effects import candidates as effect_candidates
from skidsteer.model.errors import InputError
from skidsteer.model.params import PARAMETER_SPEC

from ._io import add_html_argument, html_path
from ._common import OUTSIDE, Progress, emit, finite_arg, out_dir, savefig, use_agg
from ._logmodel import LOG_FLAGS, add_log_model_arguments, effects_and_values, filter_from, read_with_models

FLAGS = LOG_FLAGS
#: outputs checked against the inputs before the run (``_common.check_io``)
WRITES = {"out": ("*.png",), "html": None}  # a folder; a file
NAME = "diagnose"
HELP = "where the model fails on logs and which physical effect is missing (ranked candidates, BIC + held-out error)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the command's flags to its parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    p.add_argument("logs", nargs="+", metavar="LOG", help="measurement log(s) of one vehicle (docs/measurement-log.md)")
    add_log_model_arguments(p)
    p.add_argument("--free", default="", help=f"chapter symbols refitted in every model, comma-separated (default none); known: {', '.join(PARAMETER_SPEC)}")
    p.add_argument("--candidates", default=None, help="restrict the search to these effects, comma-separated (default: the library and --effects-from)")
    p.add_argument("--max-effects", default="3", help="stop after adding this many effects (default 3)")
    p.add_argument("--min-gain", default="0.1", help="smallest fraction of the held-out error above the noise level an effect must remove (default 0.1)")
    p.add_argument("--json", action="store_true", help="print one JSON object for machines instead of text")
    p.add_argument("--out", default=None, help="directory for PNG plots (residuals before/after, where it fails, ranking)")
    add_html_argument(p, "each log's residuals before and after; hover a 10 s window for each channel's rms, a marked one for where it fails")


def run(args: argparse.Namespace) -> int:
    """Run the command on its parsed flags and print the report (text, or JSON with ``--json``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags.

    Returns
    -------
    int
        The exit status: 0 done, 1 a negative answer (infeasible, no route, failed), 2 bad input.
    """
    filt, v_still = filter_from(args)
    logs = []
    vt = None
    for path in args.logs:
        log, v, t = read_with_models(args, path)
        if vt is None:
            vt = (v, t)
        elif (v, t) != vt:
            raise InputError(f"{path}: vehicle/terrain {v.name}/{t.name} differs from {vt[0].name}/{vt[1].name} of {args.logs[0]}: diagnose one vehicle on one terrain at a time")
        logs.append(log)
    vehicle, terrain = vt
    known = effect_candidates(args.effects_from)
    include, include_vals = effects_and_values(args)
    if args.candidates:
        names = [s.strip() for s in args.candidates.split(",") if s.strip()]
        bad = [n for n in names if n not in known]
        if bad:
            raise InputError(f"--candidates: unknown effect(s) {', '.join(bad)}; known: {', '.join(known)}")
        cands = {n: known[n] for n in names}
    else:
        cands = dict(known)
    free = [s.strip() for s in args.free.split(",") if s.strip()]
    max_eff = int(finite_arg(args.max_effects, "--max-effects"))
    if max_eff < 0:
        raise InputError(f"--max-effects {args.max_effects}: must be >= 0")
    min_gain = finite_arg(args.min_gain, "--min-gain")
    if not 0 < min_gain <= 1:
        raise InputError(f"--min-gain {args.min_gain}: must be in (0, 1]")
    html = html_path(args, WRITES["out"])  # checked before the search
    prog = Progress("diagnose", len(cands) * (max_eff + 1))
    count = [0]

    def say(msg: str) -> None:
        if msg.startswith("round"):
            count[0] += 1
        prog.update(count[0], msg)

    res = diagnose(logs, vehicle, terrain, cands, free=free, include=include, include_values=include_vals, max_effects=max_eff, min_gain=min_gain, filt=filt, v_still=v_still, progress=say)
    prog.done()
    plots: list[str] = []
    d = out_dir(args)
    if d is not None:
        plots = plot_diagnosis(res, d)
    report = res.to_dict() | {
        "files": list(args.logs),
        "vehicle": vehicle.name,
        "terrain": terrain.name,
        "candidates": list(cands),
        "samples": [{"file": l.path, "rows": len(l), "used": int(dd.prep.mask.sum()),
                     "exclusions": [e.to_dict() for e in dd.prep.exclusions]} for l, dd in zip(logs, res.residual_series["data"])],
        "plots": plots,
    }
    if html is not None:
        from skidsteer.figures.html_view import diagnosis_view, write_view

        report["html"] = write_view(html, diagnosis_view(res))
    text = report_text(res, list(args.logs)) + "".join(f"\nplot: {p}" for p in plots) + (f"\nhtml: {report['html']}" if html else "")
    emit(args, report, text)
    return 0


def plot_diagnosis(res: DiagnoseResult, d: Path) -> list[str]:
    """Residuals before and after the added effects, where the model fails, the ranking.

    Parameters
    ----------
    res : DiagnoseResult
        The diagnosis.
    d : Path
        The folder to write into.

    Returns
    -------
    list of str
        The files written.
    """
    use_agg()
    import matplotlib.pyplot as plt

    out: list[str] = []
    s = res.residual_series
    for k, (t, before, after, path) in enumerate(zip(s["t"], s["before"], s["after"], s["files"])):
        chans = list(before)
        fig, ax = plt.subplots(len(chans), 1, figsize=(10, 2.2 * len(chans)), sharex=True, squeeze=False)
        for j, c in enumerate(chans):
            a = ax[j, 0]
            a.plot(t, before[c], ".", ms=2, color="C3", label="baseline")
            a.plot(t, after[c], ".", ms=2, color="C0", label="final" + (" (+" + ", ".join(res.added) + ")" if res.added else ""))
            a.set_ylabel(f"{c} residual [{'A' if c.startswith('i') else 'V'}]")
            a.axhline(0, color="k", lw=0.5)
            for w in (res.unexplained or {}).get("periods", []):
                if w["file"] == path:  # where something changed during the run
                    a.axvspan(w["start_s"], w["end_s"], color="C1", alpha=0.15, label="changed during the run" if j == 0 else None)
        ax[0, 0].legend(fontsize=8, markerscale=4, **OUTSIDE)
        ax[-1, 0].set_xlabel("t [s]")
        fig.suptitle(f"one-step residuals (predicted - measured): {Path(path).name}")
        out.append(savefig(fig, d / f"diagnose_residuals_{k}_{Path(path).stem}.png"))
    # where it fails: rms per bin, baseline vs final
    bins = [b for b in res.where_baseline]
    if bins:
        fin = {(b.variable, b.label): b.rms for b in res.where_final}
        fig, ax = plt.subplots(figsize=(10, max(3, 0.22 * len(bins))))
        y = np.arange(len(bins))
        ax.barh(y - 0.2, [b.rms for b in bins], 0.4, color=["C3" if b.stands_out else "0.6" for b in bins], label="baseline")
        ax.barh(y + 0.2, [fin.get((b.variable, b.label), math.nan) for b in bins], 0.4, color="C0", label="final")
        ax.set_yticks(y, [f"{b.variable}: {b.label}" for b in bins], fontsize=7)
        ax.axvline(1.0, color="k", ls=":", lw=1)
        ax.set_xlabel("rms of the residual / noise level [1]")
        ax.set_ylabel("operating condition: bin")
        ax.legend(fontsize=8)
        ax.set_title("where the model fails (red: rms above 1.5 x the overall rms, or a mean offset,\n"
                     "in a bin with at least 3 % of the samples; a long grey bar is a small bin)", fontsize=9)
        out.append(savefig(fig, d / "diagnose_where.png"))
    if res.ranking:
        fig, ax = plt.subplots(figsize=(8, 0.4 * len(res.ranking) + 1))
        names = [c.effect for c in res.ranking]
        vals = [c.delta_bic for c in res.ranking]
        ax.barh(range(len(names)), vals, color=["C2" if c.pays else "0.6" for c in res.ranking])
        ax.set_yticks(range(len(names)), names)
        ax.invert_yaxis()
        ax.set_xscale("symlog")
        ax.set_xlabel("BIC change when added to the baseline [1] (negative: better)")
        ax.set_ylabel("candidate effect")
        ax.set_title("candidate effects, first round")
        out.append(savefig(fig, d / "diagnose_ranking.png"))
    return out
