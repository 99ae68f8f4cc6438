"""`skidsteer reproduce`: the chapter's figures and characteristic numbers from the model."""

from __future__ import annotations

import argparse
import math

from ._common import add_model_arguments, add_output_arguments, emit, load_model, out_dir

#: outputs checked against the inputs before the run (``_common.check_io``)
WRITES = {"out": ("*.png",)}
NAME = "reproduce"
HELP = "regenerate the chapter's Figs. 4, 6-12, 17 and 18 and print its characteristic numbers beside the model's"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the command's flags to its parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    add_model_arguments(p)
    add_output_arguments(p)  # figures only when asked: --out DIR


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
    from skidsteer.figures.chapter_figures import make_figures
    from skidsteer.model.chapter import reproduce

    vehicle, terrain = load_model(args)
    rep = reproduce(vehicle, terrain)
    ch = rep.characteristics
    d = out_dir(args)
    files = make_figures(vehicle, terrain, d, ch.r_lower_m, ch.r_upper_m, fig18=rep.fig18) if d is not None else []
    report = rep.to_dict() | {"figures": files}
    emit(args, report, lambda: _text(report, ch))
    return 0


def _fmt(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{x:.3g}"


def _text(report: dict, ch) -> str:
    lines = [f"Chapter characteristics: {report['vehicle']} on {report['terrain']}", ""]
    lines.append(f"{'quantity':44s} {'chapter':>9s} {'model':>9s} {'error':>9s}  target")
    for r in report["comparison"]:
        err = f"{r['error']:+.3f} dec" if r["unit"] == "decade" else f"{100 * r['error']:+.1f} %"
        tol = f"{r['tolerance']} dec" if r["unit"] == "decade" else f"{100 * r['tolerance']:.0f} %"
        lines.append(f"{r['quantity']:44s} {r['published']:9.3g} {r['model']:9.3g} {err:>9s}  {'ok' if r['within'] else 'MISSED'} (within {tol})")
    lo, hi = ch.r_lower_m, ch.r_upper_m
    lines += [
        "",
        f"inner motor at 0.2 m/s: consumes above r_upper = {_fmt(hi)} m (10^{_fmt(math.log10(hi)) if hi > 0 else 'n/a'}),",
        f"  generates between r_lower = {_fmt(lo)} m (10^{_fmt(math.log10(lo)) if lo > 0 else 'n/a'}) and r_upper, consumes again below r_lower",
        f"outer motor at 10^4 m: {ch.outer_large_exponential_w:.2f} W exponential vs {ch.outer_large_coulomb_w:.2f} W Coulomb",
        f"0.7 m/s, 1.2 m: outer {ch.arc_outer_w:.1f} W, inner {ch.arc_inner_w:.1f} W, total {ch.arc_total_w:.1f} W;"
        f" per-side limit {ch.limit_w:g} W, total limit {ch.total_limit_w:g} W -> {'feasible' if ch.arc_feasible else 'INFEASIBLE (outer motor over its limit although the total is within)'}",
    ]
    cl = report["fig18_closed_loop"]
    lines.append(
        f"closed loop (Fig. 18): the outer wheel settles at {cl['outer_settled_rad_s']:.3f} rad/s against {cl['outer_commanded_rad_s']:.3f} commanded"
        f" ({cl['outer_shortfall_pct']:.1f} % short) with its drive at {cl['outer_power_w']:.1f} W; the inner wheel tracks"
        f" ({cl['inner_settled_rad_s']:.3f} vs {cl['inner_commanded_rad_s']:.3f} rad/s)"
    )
    for n in report["notes"]:
        lines.append(f"note: {n}")
    if report["figures"]:
        lines.append(f"figures: {len(report['figures'])} PNG files in {report['figures'][0].rsplit('/', 1)[0]}")
    return "\n".join(lines)

