"""`skidsteer experiment`: design a short calibration drive that most reduces the standard
errors of the free parameters (D-optimal over candidate maneuvers, Fisher information of
the one-step model), and predict each parameter's stderr after it.

Writes a program file that `skidsteer simulate --program FILE` runs and a
`t,cmd_v,cmd_radius` CSV to send to the robot (`--out DIR`), plus a plot of the drive.
"""

from __future__ import annotations

import argparse
import math

from skidsteer.model.errors import InputError
from skidsteer.model.measurement.experiment import commands_csv, design, program_toml
from skidsteer.figures.experiment_figures import plot_drive
from skidsteer.model.fileio import write_text_atomic

from ._common import Progress, add_model_arguments, emit, finite_arg, load_model, out_dir

#: outputs checked against the inputs before the run (``_common.check_io``)
WRITES = {"out": ("calibration_program.toml", "calibration_commands.csv", "*.png")}
NAME = "experiment"
HELP = "design a calibration drive (program + command CSV) that most reduces the fit's stderrs, and predict them"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the command's flags to its parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    add_model_arguments(p)
    p.add_argument("--budget-s", default="120", help="length of the drive [s] (default 120)")
    p.add_argument("--free", default=None, help="parameters the fit will free, comma-separated (default: those of --params' [uncertainty], else mu,K,c_rr)")
    p.add_argument("--noise", default=None, help="the robot logger's noise: none, realistic or omega=..,i=.. (SI; default: with --params the calibration's own current residual, else realistic)")
    p.add_argument("--rate-hz", default=None, help="the robot's log rate [Hz] (default: with --params the rate of the logs it was fitted on, else 50)")
    p.add_argument("--json", action="store_true", help="print one JSON object for machines instead of text")
    p.add_argument("--out", default=None, help="directory for the program TOML, the command CSV, the Twist command bag and a plot")
    p.add_argument("--cmd-topic", default="/cmd_vel", help="topic of the Twist command bag (default /cmd_vel; a namespaced robot's, e.g. /a200_0000/cmd_vel)")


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
    from skidsteer.model.measurement.logfit import effects_from_names, fit_parameters
    from skidsteer.model.params_file import read_params_effects
    from skidsteer.model.robot import DriveModel
    from skidsteer.model.measurement.uncertainty_file import read_uncertainty

    import numpy as np

    vehicle, terrain = load_model(args)
    budget = finite_arg(args.budget_s, "--budget-s")
    unc = read_uncertainty(args.params)
    notes: list[str] = []
    rate = _rate(args, notes)
    noise = _noise(args, unc, notes)
    names, vals = read_params_effects(args.params)
    effects = effects_from_names(names)
    free = [s.strip() for s in args.free.split(",") if s.strip()] if args.free else (list(unc.names) if unc else ["mu", "K", "c_rr"])
    model = DriveModel(vehicle, terrain, tuple(effects), dict(vals or {}))
    fit_parameters(model, free)  # names are checked as `fit` checks them
    prog = Progress("experiment", 4)
    step = [0]

    def say(msg: str) -> None:
        step[0] += 1
        prog.update(step[0], msg)

    prior = _prior(args.params, unc, free, notes)
    d = design(model, free, budget_s=budget, noise=noise,
               ess_fraction=unc.noise.ess_fraction if unc else 1.0, rate_hz=rate, progress=say, prior_cov=prior)
    prog.done()
    from skidsteer.model.measurement.command_bag import drive_space, write_twist_bag

    files: list[str] = []
    od = out_dir(args)
    if od is not None:
        files.append(write_text_atomic(od / "calibration_program.toml", program_toml(d.program)))
        files.append(write_text_atomic(od / "calibration_commands.csv", commands_csv(d.program)))
        files.append(write_twist_bag(od / "calibration_commands", d.program, topic=args.cmd_topic))
        files.append(plot_drive(d.program, d.free, od / "calibration_drive.png"))
    space = drive_space(d.program, vehicle, terrain)
    report = d.to_dict() | {"command": "experiment", "vehicle": vehicle.name, "terrain": terrain.name, "budget_s": budget, "files": files,
                            "segments": [{"duration": s.duration, "speed": s.speed, "radius": s.radius} for s in d.program.segments],
                            "space": space.to_dict(), "rate_hz": rate, "notes": notes}
    if unc is not None:
        report["calibration_stderr"] = {k: float(math.sqrt(c)) if c >= 0 and math.isfinite(c) else math.inf
                                        for k, c in zip(unc.names, np.diag(np.asarray(unc.cov, float)))}
    emit(args, report, lambda: _text(d, files) + "\n" + _space_text(space) + "".join(f"\nnote: {n}" for n in notes))
    return 0


def _rate(args: argparse.Namespace, notes: list[str]) -> float:
    """The log rate [Hz]: ``--rate-hz``, else the calibration's (at whole milliseconds), else 50."""
    from skidsteer.model.params_file import params_file_rate_hz

    if args.rate_hz is not None:
        rate = finite_arg(args.rate_hz, "--rate-hz")
        rate_text = f"--rate-hz {args.rate_hz}"
    else:
        fitted_rate = params_file_rate_hz(args.params) if args.params else None
        rate = 50.0 if fitted_rate is None else fitted_rate
        if fitted_rate is not None:
            # the simulator logs at whole milliseconds: the nearest such rate
            rate = 1000.0 / max(1, round(1000.0 / rate))
            notes.append(f"log rate {rate:.4g} Hz: the calibration's logs ({fitted_rate:.4g} Hz)")
        elif args.params:
            notes.append(f"{args.params} records no log rate ([fit] rate_hz, written by a newer `skidsteer fit`): 50 Hz assumed")
        rate_text = f"{rate:g} Hz"
    if not 1.0 <= rate <= 1000.0:
        raise InputError(f"--rate-hz {rate_text}: must be between 1 and 1000")
    if abs(1.0 / (rate * 1e-3) - round(1.0 / (rate * 1e-3))) > 1e-6:
        raise InputError(f"--rate-hz {rate_text}: 1/rate must be a whole number of milliseconds")
    return rate


def _noise(args: argparse.Namespace, unc, notes: list[str]):
    """The simulated logs' noise: ``--noise``, else the calibration's own current residual, else realistic."""
    from skidsteer.model.simulate import Noise

    if args.noise is not None:
        return Noise.parse(args.noise)
    if unc is not None and math.isfinite(unc.noise.sigma_i_a) and unc.noise.sigma_i_a > 0:
        # the calibration's own one-step current residual per channel: what a fit of these
        # logs leaves, model error included (the logger's noise alone is far smaller)
        base = Noise.realistic()
        notes.append(f"current residual {unc.noise.sigma_i_a:.3g} A per sample: the calibration's own (its [uncertainty])")
        return Noise(omega=base.omega, i=unc.noise.sigma_i_a, u=base.u, pitch=base.pitch)
    return Noise.realistic()


def _prior(params: str | None, unc, free: list[str], notes: list[str]):
    """The calibration's covariance of the free parameters (none unless it fitted exactly these)."""
    import numpy as np

    if unc is None or tuple(unc.names) != tuple(free):
        return None
    prior = np.array(unc.cov, float)
    # a value the calibration did not identify (stderr inf: at its bound, or traded off
    # against another) brings no information of its own
    for j, k in enumerate(free):
        if not math.isfinite(_file_stderr(params, k)):
            prior[j, :] = prior[:, j] = 0.0
            prior[j, j] = math.inf
    notes.append("predicted_stderr_with_calibration: a fit on the calibration's logs and this drive together (its covariance as prior)")
    return prior


def _space_text(sp) -> str:
    lx, ly = sp.size_m
    return (f"space the drive needs: {lx:.1f} m x {ly:.1f} m (x {sp.x_min_m:+.1f} .. {sp.x_max_m:+.1f} m ahead, "
            f"y {sp.y_min_m:+.1f} .. {sp.y_max_m:+.1f} m to the left of the start pose; wheel patches, alpha {sp.alpha:g}: "
            f"add the body's overhang and a margin)")


def _file_stderr(path: str, name: str) -> float:
    """The stderr a parameter file records for a parameter (``inf`` when not identified or absent)."""
    from skidsteer.model.params import read_toml

    data = read_toml(path)
    for table in (data.get("parameters", {}), data.get("effects", {}).get("values", {})):
        e = table.get(name) if isinstance(table, dict) else None
        if isinstance(e, dict) and isinstance(e.get("stderr"), (int, float)) and not isinstance(e.get("stderr"), bool):
            return float(e["stderr"])
    return math.inf


def _fmt_se(x: float, v: float) -> str:
    if not math.isfinite(x):
        return "not identified"
    return f"{x:.3g}" + (f" ({100 * x / abs(v):.2g} %)" if v else "")


def _text(d, files) -> str:
    lines = [f"calibration drive: {d.program.duration:.1f} s, {len(d.chosen)} maneuvers (status {d.status}):"]
    lines += [f"  - {c}" for c in d.chosen]
    lines.append(f"predicted standard errors after it (one-step residual {d.sigma_a:.3g} A per sample; naive = {d.naive_program.name} of the same length):")
    for k in d.free:
        lines.append(f"  {k:8s} = {d.values[k]:.5g}: {_fmt_se(d.stderr[k], d.values[k])}; with correlated residuals {_fmt_se(d.stderr_correlated[k], d.values[k])}; "
                     f"naive {_fmt_se(d.naive_stderr.get(k, math.nan), d.values[k])}"
                     + (f"; with the calibration's logs {_fmt_se(d.stderr_with_calibration[k], d.values[k])}" if k in d.stderr_with_calibration else ""))
    for f in files:
        lines.append(f"wrote {f}")
    return "\n".join(lines)
