"""`skidsteer compare`: the model's predictions against measurement logs.

One-step (inverse dynamics from the measured wheel speeds and their filtered derivatives:
currents, torques, voltages and per-motor power) for every log; rollout (the closed-loop
simulation from the logged commands: wheel speeds and currents) where commands are logged.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from skidsteer.model import params as P
from skidsteer.model.compare import LogComparison, compare_log, measured_channels, predicted_for_comparison
from skidsteer.model.predict import V_STILL
from skidsteer.model.errors import InputError
from skidsteer.model.logfit import effects_from_names, read_params_effects
from skidsteer.model.logs import MeasurementLog, read_log, require_terrain_column, terrain_labels
from skidsteer.model.signals import DerivativeFilter, require_window_fits

from ._common import OUTSIDE, Progress, add_mapping_argument, bag_meta, emit, finite_arg, out_dir, read_log_for, savefig, use_agg

NAME = "compare"
HELP = "compare the model with measurement logs: one-step and rollout fit %, RMSE, bias, charge error"


def add_log_model_arguments(p: argparse.ArgumentParser) -> None:
    """Model options shared by `compare` and `fit`: the log's metadata names the vehicle and
    terrain unless these flags override it."""
    p.add_argument("--vehicle", default=None, help=f"vehicle name or TOML file (default: the log's '# vehicle:' line, else pioneer3at); known: {', '.join(P.available('vehicles'))}")
    p.add_argument("--terrain", default=None, help=f"terrain name or TOML file (default: the log's '# terrain:' line, else vinyl); known: {', '.join(P.available('terrains'))}")
    p.add_argument("--params", default=None, help="parameter file written by `skidsteer fit` (chapter values and effects)")
    p.add_argument("--effects", default=None, help="effects to include, comma-separated (see `skidsteer diagnose`); NAME=VALUE sets a value")
    p.add_argument("--effects-from", action="append", default=[], metavar="FILE.py", help="Python file defining more effects")
    p.add_argument("--filter-window", default="0.1", help="derivative filter window [s] (at least 5 samples are used; default 0.1)")
    p.add_argument("--v-still", default=str(V_STILL), help=f"standstill threshold on the wheel surface speed [m/s] (default {V_STILL})")
    add_mapping_argument(p)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("logs", nargs="+", metavar="LOG", help="measurement log(s) (CSV, docs/measurement-log.md)")
    add_log_model_arguments(p)
    p.add_argument("--window", default="10", help="window length [s] for the windowed charge error (default 10)")
    p.add_argument("--no-rollout", action="store_true", help="skip the closed-loop rollout even where commands are logged")
    p.add_argument("--json", action="store_true", help="print one JSON object for machines instead of text")
    p.add_argument("--out", default=None, help="directory for PNG plots (time series, residuals, predicted vs measured)")


def _resolve(kind: str, flag: str | None, meta_name: str | None, default: str, where: str) -> str:
    if flag:
        return flag
    if meta_name:
        try:
            P.resolve(kind, meta_name)
        except InputError:
            raise InputError(
                f"{where}: the log names {kind.rstrip('s')} {meta_name!r}, which is not known "
                f"({', '.join(P.available(kind))}); pass --{kind.rstrip('s')} NAME_OR_FILE"
            ) from None
        return meta_name
    return default


def models_for(args: argparse.Namespace, log_meta: dict[str, str], where: str) -> tuple[P.Vehicle, P.Terrain]:
    vname = _resolve("vehicles", args.vehicle, log_meta.get("vehicle"), "pioneer3at", where)
    tname = _resolve("terrains", args.terrain, log_meta.get("terrain"), "vinyl", where)
    return P.apply_params_file(P.vehicle(vname), P.terrain(tname), args.params)


def effects_and_values(args: argparse.Namespace) -> tuple[list[Any], dict[str, float]]:
    """Effects from --params ([effects]) and --effects, with their values."""
    names, vals = read_params_effects(args.params)
    effects = effects_from_names(names, args.effects_from)
    if args.effects:
        from skidsteer.model.effects import candidates, parse_effect_specs

        more, mv = parse_effect_specs([args.effects], candidates(args.effects_from))
        for e in more:
            if e not in effects:
                effects.append(e)
        for k, v in mv.items():
            vals.setdefault(k, v) if "=" not in args.effects else vals.__setitem__(k, v)
    return effects, vals


def filter_from(args: argparse.Namespace) -> tuple[DerivativeFilter, float]:
    w = finite_arg(args.filter_window, "--filter-window")
    if w <= 0:
        raise InputError(f"--filter-window {w}: must be positive")
    vs = finite_arg(args.v_still, "--v-still")
    if vs < 0:
        raise InputError(f"--v-still {vs}: must be >= 0")
    return DerivativeFilter(window_s=w), vs


def read_with_models(args: argparse.Namespace, path: str) -> tuple[MeasurementLog, P.Vehicle, P.Terrain]:
    # metadata first (cheap), so the rpm check can use the vehicle's top wheel speed
    pre = bag_meta(args, path) or read_log_meta(path)
    v, t = models_for(args, pre, path)
    log = read_log_for(args, path, v)
    runs = terrain_labels(log)
    if runs and not args.terrain and not pre.get("terrain") and len({lab for lab, _, _ in runs}) == 1:
        v, t = models_for(args, pre | {"terrain": runs[0][0]}, path)  # the column names the terrain
    require_terrain_column(log, t.name)
    require_window_fits(filter_from(args)[0], log.t, log.segments, path)
    return log, v, t


def read_log_meta(path: str) -> dict[str, str]:
    meta: dict[str, str] = {}
    try:
        with open(path, encoding="utf-8-sig", errors="replace") as fh:
            for line in fh:
                s = line.strip()
                if not s:
                    continue
                if not s.startswith("#"):
                    break
                k, sep, v = s[1:].partition(":")
                if sep:
                    meta[k.strip().lower()] = v.strip()
    except OSError:
        pass  # read_log reports the error with its own message
    return meta


def run(args: argparse.Namespace) -> int:
    filt, v_still = filter_from(args)
    window = finite_arg(args.window, "--window")
    if window <= 0:
        raise InputError(f"--window {window}: must be positive")
    effects, vals = effects_and_values(args)
    from skidsteer.model.coverage import read_region
    from skidsteer.model.uncertainty import read_uncertainty

    region, unc = read_region(args.params), read_uncertainty(args.params)
    d = out_dir(args)
    prog = Progress("compare", len(args.logs))
    results: list[LogComparison] = []
    for k, path in enumerate(args.logs):
        log, v, t = read_with_models(args, path)
        if window < 2.0 * log.dt_median:
            raise InputError(f"--window {window:g} s: shorter than two samples of {path} ({log.dt_median:.3g} s each); a charge error needs a longer window")
        results.append(compare_log(log, v, t, effects, vals, filt=filt, v_still=v_still, window_s=window, rollout=not args.no_rollout,
                                   region=region, uncertainty=unc))
        prog.update(k + 1, Path(path).name)
    prog.done()
    plots: dict[str, list[str]] = {}
    if d is not None:
        use_agg()
        for c in results:
            plots[c.log.path] = plot_comparison(c, d)
    report = {
        "command": "compare",
        "logs": [c.to_dict() | {"plots": plots.get(c.log.path, [])} for c in results],
        "effects": [{"name": e.name, "explain": getattr(e, "explain", "")} for e in effects],
        "values": {k: v for k, v in vals.items()},
        "parameters": [P.parameters_dict(c.vehicle, c.terrain) for c in results[:1]][0] if results else {},
    }
    emit(args, report, lambda: text_report(results, plots))
    return 0


def _fmt(x: Any, spec: str = ".1f") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, spec)


def text_report(results: Sequence[LogComparison], plots: dict[str, list[str]] | None = None) -> str:
    lines: list[str] = []
    for c in results:
        L = c.log
        lines.append(f"{L.path}: {c.vehicle.name} on {c.terrain.name}; {len(L)} rows ({L.n_rows_file} in file), "
                     f"{L.duration:.1f} s at {L.rate_hz:.3g} Hz; currents {'magnitudes (|predicted| compared)' if L.current_magnitude else 'signed'}"
                     + (f"; effects: {', '.join(c.effects)}" if c.effects else ""))
        for r in L.repairs:
            lines.append(f"  reader: {r.rule}{'/' + r.column if r.column else ''}: {r.detail}")
        for e in c.one_step.exclusions:
            lines.append(f"  {e.action} {e.count} samples ({e.rule}): {e.reason}")
        lines.append(f"  one-step (inverse dynamics from measured speeds), {int(c.one_step.mask.sum())} samples; ground {c.ground}:")
        lines.append(f"    {'channel':8s} {'fit %':>7s} {'RMSE':>9s} {'bias':>9s}")
        for k, m in c.channels.items():
            lines.append(f"    {k:8s} {_fmt(m.fit_pct):>7s} {_fmt(m.rmse, '.3g'):>9s} {_fmt(m.bias, '+.3g'):>9s} {m.unit}")
        lines.append(f"    charge error (integral of |i_l|+|i_r|): {_fmt(c.charge_error_pct, '+.2f')} % "
                     f"(the excluded samples hold {_fmt(c.charge_excluded_pct, '.1f')} % of the measured charge)")
        if c.energy_error_pct is not None:
            lines.append(f"    energy error (sigma(u_l i_l)+sigma(u_r i_r)): {_fmt(c.energy_error_pct, '+.2f')} %")
        ci = c.charge_interval
        if ci is not None:
            if ci.interval_pct is not None:
                meas = c.measured_vs_predicted_pct
                inside = ci.interval_pct[0] <= meas <= ci.interval_pct[1]
                lines.append(f"    95 % interval of the measured charge: {ci.interval_pct[0]:+.1f} to {ci.interval_pct[1]:+.1f} % of the predicted; "
                             f"measured {_fmt(meas, '+.1f')} % ({'inside' if inside else 'OUTSIDE'})" + (f"; {ci.note}" if ci.note else ""))
            else:
                lines.append(f"    charge interval: {ci.status} ({ci.note})")
        if c.coverage is not None:
            lines.append(f"    {c.coverage.text()}")
        w = c.windows
        if w.get("count"):
            lines.append(f"    over {w['count']} windows of {w['window_s']:g} s: charge error rms {_fmt(w['charge_error_pct_rms'], '.1f')} %, max |{_fmt(w['charge_error_pct_max_abs'], '.1f')}| %")
        if c.rollout is not None:
            lines.append("  rollout (closed-loop simulation from the logged commands)" + (f", {c.rollout_note}" if c.rollout_note else "") + ":")
            for k, m in c.rollout_channels.items():
                lines.append(f"    {k:8s} {_fmt(m.fit_pct):>7s} {_fmt(m.rmse, '.3g'):>9s} {_fmt(m.bias, '+.3g'):>9s} {m.unit}")
        elif c.rollout_note:
            lines.append(f"  rollout: not run ({c.rollout_note})")
        for p in (plots or {}).get(L.path, []):
            lines.append(f"  plot: {p}")
    return "\n".join(lines)


def _stem(log: MeasurementLog) -> str:
    p = Path(log.path)
    return (f"{p.parent.name}_{p.stem}" if p.parent.name else p.stem).replace(" ", "_")


def plot_comparison(c: LogComparison, d: Path) -> list[str]:
    """Time series (measured and predicted), residuals, predicted vs measured."""
    import matplotlib.pyplot as plt

    L = c.log
    meas = measured_channels(L)
    chans = [k for k in ("i_l", "i_r", "u_l", "u_r", "P_l", "P_r") if k in c.channels]
    mask = c.one_step.mask
    out = []
    n = len(chans) + 1
    fig, ax = plt.subplots(n, 1, figsize=(11, 2.0 * n), sharex=True)
    ax[0].plot(L.t, L["omega_l"], ".", ms=2, color="C0", label="omega_l measured")
    ax[0].plot(L.t, L["omega_r"], ".", ms=2, color="C3", label="omega_r measured")
    ax[0].plot(L.t, c.one_step.omega_l, "-", lw=0.8, color="C0", label="omega_l filtered")
    ax[0].plot(L.t, c.one_step.omega_r, "-", lw=0.8, color="C3", label="omega_r filtered")
    if c.rollout is not None:
        ax[0].plot(L.t, c.rollout.omega_l, "--", lw=0.8, color="C0", label="omega_l rollout")
        ax[0].plot(L.t, c.rollout.omega_r, "--", lw=0.8, color="C3", label="omega_r rollout")
    ax[0].set_ylabel("rad/s")
    ax[0].legend(fontsize=7, **OUTSIDE)
    for a, k in zip(ax[1:], chans):
        a.plot(L.t, meas[k], "-", lw=0.7, color="k", label=f"{k} measured")
        a.plot(L.t, predicted_for_comparison(c.one_step, L, k), "-", lw=0.8, color="C1", label=f"{k} one-step")
        if c.rollout is not None and k in c.rollout_channels:
            a.plot(L.t, predicted_for_comparison(c.rollout, L, k), "-", lw=0.6, color="C2", label=f"{k} rollout")
        ex = ~mask
        if ex.any():
            a.plot(L.t[ex], meas[k][ex], "x", ms=3, color="0.6", label="excluded")
        m = c.channels[k]
        a.set_ylabel(m.unit)
        a.set_title(f"{k}: one-step fit {_fmt(m.fit_pct)} %, RMSE {_fmt(m.rmse, '.3g')} {m.unit}", fontsize=8, loc="left")
        a.legend(fontsize=7, **OUTSIDE)
    ax[-1].set_xlabel("t [s]")
    fig.suptitle(f"{L.name}: {c.vehicle.name} on {c.terrain.name}; charge error {_fmt(c.charge_error_pct, '+.1f')} %", fontsize=9)
    out.append(savefig(fig, d / f"{_stem(L)}_timeseries.png"))

    fig, ax = plt.subplots(len(chans), 1, figsize=(11, 1.8 * len(chans)), sharex=True, squeeze=False)
    for a, k in zip(ax[:, 0], chans):
        res = predicted_for_comparison(c.one_step, L, k) - meas[k]
        a.plot(L.t, np.where(mask, res, np.nan), "-", lw=0.7, color="C1")
        a.axhline(0, color="k", lw=0.5)
        a.set_ylabel(f"{k} pred-meas [{c.channels[k].unit}]", fontsize=7)
    ax[-1, 0].set_xlabel("t [s]")
    fig.suptitle(f"{L.name}: one-step residuals (predicted - measured)", fontsize=9)
    out.append(savefig(fig, d / f"{_stem(L)}_residuals.png"))

    cols = min(len(chans), 3)
    rows = int(math.ceil(len(chans) / cols))
    fig, ax = plt.subplots(rows, cols, figsize=(4 * cols, 3.6 * rows), squeeze=False)
    for j, k in enumerate(chans):
        a = ax[j // cols, j % cols]
        y = meas[k][mask]
        yh = predicted_for_comparison(c.one_step, L, k)[mask]
        a.plot(y, yh, ".", ms=2, alpha=0.5)
        lo = float(np.nanmin(np.concatenate([y, yh]))) if y.size else 0.0
        hi = float(np.nanmax(np.concatenate([y, yh]))) if y.size else 1.0
        a.plot([lo, hi], [lo, hi], "k-", lw=0.6)
        a.set_xlabel(f"{k} measured [{c.channels[k].unit}]")
        a.set_ylabel(f"{k} one-step [{c.channels[k].unit}]")
        a.set_title(f"fit {_fmt(c.channels[k].fit_pct)} %", fontsize=8)
    for j in range(len(chans), rows * cols):
        ax[j // cols, j % cols].axis("off")
    fig.suptitle(f"{L.name}: predicted vs measured (one-step)", fontsize=9)
    out.append(savefig(fig, d / f"{_stem(L)}_scatter.png"))
    return out
