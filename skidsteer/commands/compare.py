"""`skidsteer compare`: the model's predictions against measurement logs.

One-step (inverse dynamics from the measured wheel speeds and their filtered derivatives:
currents, torques, voltages and per-motor power) for every log; rollout (the closed-loop
simulation from the logged commands: wheel speeds and currents) where commands are logged.
"""

from __future__ import annotations

import argparse
from typing import Sequence

from skidsteer.figures.log_figures import plot_comparison
from skidsteer.model.measurement.compare import LogComparison
from skidsteer.model.errors import InputError

from ._io import add_html_argument, html_path
from ._common import Progress, emit, finite_arg, fmt, out_dir, use_agg
from ._logmodel import LOG_FLAGS, add_log_model_arguments, effects_and_values, filter_from

FLAGS = LOG_FLAGS
#: outputs checked against the inputs before the run (``_common.check_io``)
WRITES = {"out": ("*.png",), "html": None}  # a folder; a file
NAME = "compare"
HELP = "compare the model with measurement logs: one-step and rollout fit %, RMSE, bias, charge error"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the command's flags to its parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    p.add_argument("logs", nargs="+", metavar="LOG", help="measurement log(s) (CSV, docs/measurement-log.md)")
    add_log_model_arguments(p)
    p.add_argument("--window", default="10", help="window length [s] for the windowed charge error (default 10)")
    p.add_argument("--no-rollout", action="store_true", help="skip the closed-loop rollout even where commands are logged")
    p.add_argument("--json", action="store_true", help="print one JSON object for machines instead of text")
    p.add_argument("--out", default=None, help="directory for PNG plots (time series, residuals, predicted vs measured)")
    add_html_argument(p, "each log's residuals over time; hover a --window window for its charge error and each channel's statistics")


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
    from skidsteer.model.measurement.log_models import compare_logs

    filt, v_still = filter_from(args)
    window = finite_arg(args.window, "--window")
    if window <= 0:  # before --out is created (the library refuses it too)
        raise InputError(f"--window {window}: must be positive")
    effects, vals = effects_and_values(args)
    d = out_dir(args)
    html = html_path(args, WRITES["out"])
    prog = Progress("compare", len(args.logs))
    cmp = compare_logs(args.logs, mapping=args.mapping, vehicle=args.vehicle, terrain=args.terrain, params=args.params, effects=effects,
                       values=vals, filt=filt, v_still=v_still, charge_window_s=window, rollout=not args.no_rollout, progress=prog.update)
    prog.done()
    results = cmp.results
    plots: dict[str, list[str]] = {}
    if d is not None:
        use_agg()
        for c in results:
            plots[c.log.path] = plot_comparison(c, d)
    report = cmp.to_dict(plots)
    if html is not None:
        from skidsteer.figures.html_view import comparison_view, write_view

        report["html"] = write_view(html, comparison_view(results))
    emit(args, report, lambda: text_report(results, plots) + "".join(f"\nnote: {n}" for n in cmp.notes) + (f"\nhtml: {report['html']}" if html else ""))
    return 0


def text_report(results: Sequence[LogComparison], plots: dict[str, list[str]] | None = None) -> str:
    """The text report of log comparisons.

    Parameters
    ----------
    results : sequence of LogComparison
        One per log.
    plots : dict of str to list of str, optional
        The plots written, per log file.

    Returns
    -------
    str
    """
    lines: list[str] = []
    for c in results:
        L = c.log
        lines.append(f"{L.path}: {c.vehicle.name} on {c.terrain.name}; {len(L)} rows ({L.n_rows_file} in file), "
                     f"{L.duration:.1f} s at {L.rate_hz:.3g} Hz; currents {'magnitudes (|predicted| compared)' if L.current_magnitude else 'signed'}"
                     + (f"; effects: {', '.join(c.effects)}" if c.effects else ""))
        for r in L.repairs:
            lines.append(f"  reader: {r.rule}{'/' + r.column if r.column else ''}: {r.detail}")
        if c.sanity is not None:
            lines += [f"  {x}" for x in c.sanity.lines()]
        for e in c.one_step.exclusions:
            lines.append(f"  {e.action} {e.count} samples ({e.rule}): {e.reason}")
        lines.append(f"  one-step (inverse dynamics from measured speeds), {int(c.one_step.mask.sum())} samples; ground {c.ground}:")
        lines.append(f"    {'channel':8s} {'fit %':>7s} {'RMSE':>9s} {'bias':>9s}")
        for k, m in c.channels.items():
            lines.append(f"    {k:8s} {fmt(m.fit_pct):>7s} {fmt(m.rmse, '.3g'):>9s} {fmt(m.bias, '+.3g'):>9s} {m.unit}" + (f"  ({m.note})" if m.note else ""))
        lines.append(f"    charge error (predicted relative to measured, integral of |i_l|+|i_r|): {fmt(c.charge_error_pct, '+.2f')} % "
                     f"(the excluded samples hold {fmt(c.charge_excluded_pct, '.1f')} % of the measured charge)")
        if c.energy_error_pct is not None:
            lines.append(f"    energy error (predicted relative to measured, sigma(u_l i_l)+sigma(u_r i_r)): {fmt(c.energy_error_pct, '+.2f')} %")
        ci = c.charge_interval
        if ci is not None:
            iv = c.charge_error_interval_pct
            if iv is not None:
                lines.append(f"    95 % interval of the charge error: {iv[0]:+.1f} to {iv[1]:+.1f} %; charge error {fmt(c.charge_error_pct, '+.1f')} % "
                             f"({'inside' if c.charge_inside else 'OUTSIDE'})" + (f"; {ci.note}" if ci.note else ""))
            else:
                lines.append(f"    charge interval: {ci.status} ({ci.note})")
        if c.coverage is not None:
            lines.append(f"    {c.coverage.text()}")
        w = c.windows
        if w.get("count"):
            lines.append(f"    over {w['count']} windows of {w['window_s']:g} s: charge error rms {fmt(w['charge_error_pct_rms'], '.1f')} %, max |{fmt(w['charge_error_pct_max_abs'], '.1f')}| %")
        if c.rollout is not None:
            lines.append("  rollout (closed-loop simulation from the logged commands)" + (f", {c.rollout_note}" if c.rollout_note else "") + ":")
            for k, m in c.rollout_channels.items():
                lines.append(f"    {k:8s} {fmt(m.fit_pct):>7s} {fmt(m.rmse, '.3g'):>9s} {fmt(m.bias, '+.3g'):>9s} {m.unit}" + (f"  ({m.note})" if m.note else ""))
        elif c.rollout_note:
            lines.append(f"  rollout: not run ({c.rollout_note})")
        for p in (plots or {}).get(L.path, []):
            lines.append(f"  plot: {p}")
    return "\n".join(lines)
