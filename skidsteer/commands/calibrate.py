"""`skidsteer calibrate`: fit unpublished parameters to the chapter's characteristic numbers."""

from __future__ import annotations

import argparse

from skidsteer.model.chapter import CALIBRATION_BOUNDS, calibrate
from skidsteer.model.params import DEFAULT_FREE
from skidsteer.model.errors import InputError

from ._common import add_model_arguments, emit, load_model

NAME = "calibrate"
HELP = "fit unpublished vehicle/terrain parameters (default mu,K,c_rr) to the chapter's published characteristics"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the command's flags to its parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    add_model_arguments(p)
    p.add_argument("--free", default=",".join(DEFAULT_FREE), help=f"comma-separated parameters to fit (default {','.join(DEFAULT_FREE)}; any of {','.join(CALIBRATION_BOUNDS)},b)")
    p.add_argument("--json", action="store_true", help="print one JSON object")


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
    vehicle, terrain = load_model(args)
    free = [f.strip() for f in args.free.split(",") if f.strip()]
    allowed = set(CALIBRATION_BOUNDS) | {"b"}
    bad = [f for f in free if f not in allowed]
    if bad or not free:
        raise InputError(f"--free: {', '.join(bad) or '(empty)'} cannot be calibrated to the chapter's numbers; choose from {', '.join(sorted(allowed))}")
    bounds = {k: CALIBRATION_BOUNDS.get(k, (0.05, 0.25)) for k in free}
    cal = calibrate(vehicle, terrain, bounds)
    report = cal.to_dict() | {"vehicle": vehicle.name, "terrain": terrain.name, "free": free}

    def text() -> str:
        lines = [f"calibration of {', '.join(free)} for {vehicle.name} on {terrain.name} to the chapter's numbers", cal.fit.report(), ""]
        lines.append(f"{'quantity':44s} {'chapter':>8s} {'before':>9s} {'after':>9s} {'residual':>9s}")
        for b, a, res in zip(cal.before.comparison(), cal.after.comparison(), cal.fit.residuals):
            lines.append(f"{a['quantity']:44s} {a['published']:8.3g} {b['model']:9.4g} {a['model']:9.4g} {res:+9.3f}  {'ok' if a['within'] else 'MISSED'}")
        lines.append("(residual = error / published tolerance: |residual| <= 1 meets the target)")
        return "\n".join(lines)

    emit(args, report, text)
    return 0
