"""`skidsteer fit`: calibrate chosen parameters by least squares over measurement logs.

Minimises the one-step current residuals over the training logs; reports standard errors and
correlations, warns about parameters at a bound or poorly identified, scores the model on
held-out logs, and writes a parameter file the other commands accept through `--params`.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from skidsteer.figures.log_figures import plot_comparison
from skidsteer.model import params as P
from skidsteer.model.measurement.bags import any_log_meta, read_any_log
from skidsteer.model.errors import InputError
from skidsteer.model.measurement.logfit import LogFitResult, fit_logs, split_holdout
from skidsteer.model.measurement.logs import require_terrain_column
from skidsteer.model.params import DEFAULT_FREE
from skidsteer.model.params_file import write_params_file
from skidsteer.model.measurement.signals import require_window_fits
from skidsteer.progress import FirstUse, Phases

from ._common import Progress, emit, fmt, out_dir, say, use_agg
from ._logmodel import LOG_FLAGS, add_log_model_arguments, effects_and_values, filter_from, models_for

FLAGS = LOG_FLAGS | {"path": "--out"}
#: a log larger than this [bytes] is announced before it is read (~1e5 rows)
BIG_LOG_BYTES = 10_000_000
#: outputs checked against the inputs before the run (``_common.check_io``)
WRITES = {"out": None, "plots": ("*.png",)}  # a parameter file; a folder of plots
NAME = "fit"
HELP = "calibrate parameters (mu, K, c_rr, alpha, effects' ...) by least squares over logs, with a held-out score"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the command's flags to its parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    p.add_argument("logs", nargs="+", metavar="LOG", help="measurement log(s) of one vehicle on one terrain")
    add_log_model_arguments(p)
    p.add_argument("--free", default=None, help=f"parameters to fit, comma-separated: the chapter's symbols (mu, K, c_rr, alpha, m, I, b, L, C, R_e, K_T, eta, ...) and effects' parameters or effect names (default {','.join(DEFAULT_FREE)} and the parameters of each --effects effect given without a value)")
    p.add_argument("--holdout", type=int, default=None, help="how many of the last logs (in the order given) are held out and only scored (default: a third, at least one, when 2 or more logs are given; 0 for none)")
    p.add_argument("--max-nfev", type=int, default=200, help="largest number of model evaluations of the least-squares solver (default 200)")
    p.add_argument("--out", default=None, help="write the fitted parameters to this TOML file (for --params)")
    p.add_argument("--plots", default=None, help="directory for PNG plots of the fitted model on every log")
    p.add_argument("--json", action="store_true", help="print one JSON object for machines instead of text")


def default_free(spec: str | None, effects: list) -> list[str]:
    """The parameters ``fit`` fits when ``--free`` is not given: the chapter's default
    (``DEFAULT_FREE``) and the free parameters of every effect of ``--effects`` named
    without a value (``NAME=VALUE`` or ``NAME.PARAM=VALUE`` sets a value, which stays).

    Parameters
    ----------
    spec : str or None
        The ``--effects`` text.
    effects : list of effects
        The effects of the model.

    Returns
    -------
    list of str
    """
    tokens = [x.strip() for x in (spec or "").split(",") if x.strip()]
    named = {x.split("=")[0].split(".")[0].strip() for x in tokens}
    valued = {x.split("=")[0].split(".")[0].strip() for x in tokens if "=" in x}
    out = list(DEFAULT_FREE)
    for e in effects:
        if e.name in named and e.name not in valued:
            out += [k for k, p in e.params.items() if p.vary and k not in out]
    return out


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
    if args.max_nfev is not None and args.max_nfev < 1:
        raise InputError(f"--max-nfev {args.max_nfev}: must be at least 1")
    effects, vals = effects_and_values(args)
    free = default_free(args.effects, effects) if args.free is None else [s.strip() for s in str(args.free).split(",") if s.strip()]
    if not free:
        raise InputError("--free: no parameter named")
    # one vehicle and one terrain for all logs
    metas = [any_log_meta(p, args.mapping) for p in args.logs]
    if not args.terrain:
        names = sorted({m.get("terrain", "") for m in metas} - {""})
        if len(names) > 1:
            raise InputError(f"the logs are on different terrains ({', '.join(names)}): fit one terrain at a time, or pass --terrain")
    if not args.vehicle:
        names = sorted({m.get("vehicle", "") for m in metas} - {""})
        if len(names) > 1:
            raise InputError(f"the logs are of different vehicles ({', '.join(names)}): fit one vehicle at a time, or pass --vehicle")
    vehicle, terrain = models_for(args, metas[0], args.logs[0])
    every = None if sys.stderr.isatty() else 5.0  # off a terminal a line every 5 s (Progress's 30 s is for sweeps)
    logs = []
    for k, p in enumerate(args.logs):
        # each log's own bar (percent of its rows, numbers, checks): a 1e6-row log takes a minute
        reading = Progress(f"fit: reading log {k + 1} of {len(args.logs)} ({os.path.basename(p)})", 100, every_s=every, unit="%")
        if os.path.isfile(p) and os.path.getsize(p) > BIG_LOG_BYTES:
            say("fit")(f"reading {p} ({os.path.getsize(p) / 1e6:.0f} MB)")
        logs.append(read_any_log(p, args.mapping, vehicle=vehicle, progress=reading))
        reading.update(100, "read")
        reading.done()
    for L in logs:
        require_terrain_column(L, terrain.name)
        require_window_fits(filt, L.t, L.segments, L.path)
    train, held = split_holdout(logs, args.holdout)
    # the solver's bar starts at its first evaluation; the steps before and after it have their own
    prog = FirstUse(lambda: Progress("fit: solver", args.max_nfev * (1 + len(free)), every_s=every))
    stage = Phases("fit", every, before={"scoring": prog})
    res = fit_logs(train, vehicle, terrain, free, effects, vals, held_out=held, filt=filt, v_still=v_still, max_nfev=args.max_nfev,
                   progress=prog, stages=stage)
    prog.done()
    written = None
    if args.out:
        written = write_params_file(args.out, res, train_files=[L.path for L in train], held_out_files=[L.path for L in held])
    plots: list[str] = []
    if args.plots:
        d = out_dir(argparse.Namespace(out=args.plots))
        use_agg()
        for c in res.train + res.held_out:
            plots += plot_comparison(c, d)
    report = res.to_dict() | {
        "command": "fit",
        "vehicle": res.vehicle.name,
        "terrain": res.terrain.name,
        "train_files": [L.path for L in train],
        "held_out_files": [L.path for L in held],
        "params_file": written,
        "plots": plots,
        "parameters": P.parameters_dict(res.vehicle, res.terrain),
    }
    emit(args, report, lambda: _text(res, written, plots))
    return 0


def _run_line(c: Any) -> str:
    ch = c.channels
    line = (f"    {c.log.name:28s} i_l {fmt(ch['i_l'].fit_pct):>6s} %  i_r {fmt(ch['i_r'].fit_pct):>6s} %  "
            f"charge error {fmt(c.charge_error_pct, '+.1f'):>6s} %  ({int(c.one_step.mask.sum())} samples)")
    iv = c.charge_error_interval_pct
    if iv is not None:
        line += f"; 95 % interval of the charge error {iv[0]:+.1f} to {iv[1]:+.1f} % ({'inside' if c.charge_inside else 'OUTSIDE'})"
    elif c.charge_interval is not None:
        line += f"; charge interval {c.charge_interval.status}"
    if c.coverage is not None:
        line += f"; {c.coverage.outside_pct:.1f} % outside the coverage"
    if c.sanity is not None:
        line += "".join(f"\n      {x}" for x in c.sanity.lines())
    return line


def _text(res: LogFitResult, written: str | None, plots: list[str]) -> str:
    lines = [f"fit of {', '.join(res.free)} for {res.vehicle.name} on {res.terrain.name}"
             + (f" with effects {', '.join(e.name for e in res.effects)}" if res.effects else "")
             + " (one-step current residuals)"]
    lines.append(res.fit.report())
    for k, n in res.exclusions.items():
        lines.append(f"  training samples {k}: {n}")
    s = res.summary()
    lines.append(f"  one-step current fit over the training logs: {fmt(s['initial_train_current_fit_pct'])} % before, {fmt(s['train_current_fit_pct'])} % after")
    for c in res.train:
        lines.append(_run_line(c))
    if res.held_out:
        lines.append(f"  held out (not used by the fit): current fit {fmt(s['held_out_current_fit_pct'])} %")
        for c in res.held_out:
            lines.append(_run_line(c))
    else:
        lines.append("  no held-out logs (give two or more logs for a held-out score)")
    if res.uncertainty is not None:
        nz = res.uncertainty.noise
        lines.append(f"  uncertainty recorded: charge residual {nz.sigma_a:.3g} A per sample, lag-1 correlation {nz.rho1:.2f}, "
                     f"run-to-run charge discrepancy {100 * nz.run_rel_sd:.1f} % over {nz.n_runs} run(s)")
    if res.region is not None:
        seen = ", ".join(f"{k} {v:.0f} s" for k, v in sorted(res.region.time_s.get("maneuver", {}).items()))
        lines.append(f"  operating region recorded ({res.region.duration_s:.0f} s of training): {seen}")
    if written:
        lines.append(f"  wrote {written} (use with --params)")
    for p in plots:
        lines.append(f"  plot: {p}")
    return "\n".join(lines)
