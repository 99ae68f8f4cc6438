"""Helpers shared by the sub-commands: model loading, --json / text output, plots, progress."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path
from typing import Any, Callable

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.reporting import fmt, jsonable
from skidsteer.figures.plots import OUTSIDE, savefig, use_agg
from skidsteer.progress import Progress

__all__ = ["OUTSIDE", "Progress", "add_mapping_argument", "add_model_arguments", "add_output_arguments", "emit", "finite_arg", "fmt",
           "jsonable", "load_model", "out_dir", "parse_float_list", "refuse_out", "savefig", "say", "seed_type", "use_agg"]


def add_model_arguments(p: argparse.ArgumentParser, vehicle: str | None = "pioneer3at", terrain: str | None = "vinyl") -> None:
    """Add ``--vehicle``, ``--terrain`` (with these defaults unless ``--params`` names them) and ``--params`` to parser ``p``."""
    p.set_defaults(_vehicle_default=vehicle, _terrain_default=terrain)
    p.add_argument("--vehicle", default=None, help=f"embedded vehicle name or TOML file (default: the one --params was fitted on, else {vehicle}); known: {', '.join(P.available('vehicles'))}")
    p.add_argument("--terrain", default=None, help=f"embedded terrain name or TOML file (default: the one --params was fitted on, else {terrain}); known: {', '.join(P.available('terrains'))}")
    p.add_argument("--params", default=None, help="parameter file written by `skidsteer fit` (overrides vehicle/terrain values; `check` and `profile` also report the calibration's coverage and a 95 %% energy interval)")


def add_output_arguments(p: argparse.ArgumentParser, out_default: str | None = None) -> None:
    """Add ``--json`` and ``--out DIR`` (plots; default ``out_default``) to parser ``p``."""
    p.add_argument("--json", action="store_true", help="print one JSON object for machines instead of text")
    p.add_argument("--out", default=out_default, help="directory for PNG plots" + (f" (default {out_default})" if out_default else " (none by default)"))


def load_model(args: argparse.Namespace) -> tuple[P.Vehicle, P.Terrain]:
    """The vehicle and terrain of ``--vehicle``, ``--terrain`` with ``--params`` applied.

    With ``--params`` they default to those the file was fitted on (``robot_files.params_vehicle``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags.

    Returns
    -------
    tuple of Vehicle, Terrain
    """
    from skidsteer.model.robot_files import resolve_models

    v, t, (args.vehicle, args.terrain), notes = resolve_models(getattr(args, "vehicle", None), getattr(args, "terrain", None), getattr(args, "params", None),
                                 getattr(args, "_vehicle_default", "pioneer3at"), getattr(args, "_terrain_default", "vinyl"))
    for n in notes:
        say(getattr(args, "command", None) or "model")(f"note: {n}")
    return v, t


def emit(args: argparse.Namespace, report: dict[str, Any], text: str | Callable[[], str]) -> None:
    """Print the report: JSON with --json, else the readable text (to the command's stdout,
    ``args._stdout``: the CLI sends everything else printed during the run to stderr)."""
    out = getattr(args, "_stdout", None) or sys.stdout
    if getattr(args, "json", False):
        # the whole text in one write: a reader of a pipe never sees half a report
        out.write(json.dumps(jsonable(report), indent=2, allow_nan=False) + "\n")
    else:
        out.write((text() if callable(text) else text).rstrip() + "\n")


def out_dir(args: argparse.Namespace) -> Path | None:
    """The ``--out`` folder, created and checked writable (None without ``--out``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags.

    Returns
    -------
    Path or None
    """
    d = getattr(args, "out", None)
    if not d:
        return None
    path = Path(d)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(f"--out {d}: cannot create directory: {e.strerror}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise InputError(f"--out {d}: the folder is not writable")
    return path


def refuse_out(args: argparse.Namespace, why: str) -> None:
    """Refuse ``--out`` where a command would write nothing (never a silent no-op)."""
    if getattr(args, "out", None):
        raise InputError(f"--out {args.out}: {why}")


def parse_float_list(text: str, name: str) -> list[float]:
    """Comma-separated numbers of flag ``name`` (``inf``, ``-inf``, ``straight`` allowed; NaN refused).

    Parameters
    ----------
    text : str
        The flag's value.
    name : str
        The flag, named in errors.

    Returns
    -------
    list of float
    """
    out = []
    for tok in str(text).split(","):
        tok = tok.strip()
        if not tok:
            continue
        low = tok.lower()
        if low in ("inf", "+inf", "straight"):
            out.append(math.inf)
            continue
        if low == "-inf":
            out.append(-math.inf)
            continue
        try:
            x = float(tok)
        except ValueError:
            raise InputError(f"{name}: {tok!r} is not a number") from None
        if math.isnan(x):
            raise InputError(f"{name}: NaN is not a value")
        out.append(x)
    if not out:
        raise InputError(f"{name}: no values given")
    return out


def finite_arg(value: str, name: str) -> float:
    """One finite number given to flag ``name``.

    Parameters
    ----------
    value : str
        The flag's value.
    name : str
        The flag, named in errors.

    Returns
    -------
    float
    """
    vals = parse_float_list(value, name)
    if len(vals) != 1 or not math.isfinite(vals[0]):
        raise InputError(f"{name}: expected one finite number, got {value!r}")
    return vals[0]


SEED_MAX = 2**32 - 1  # numpy's and OMPL's seeds are unsigned 32-bit


def seed_type(minimum: int = 0) -> Callable[[str], int]:
    """An argparse ``type`` for ``--seed``: a whole number in ``[minimum, 2^32 - 1]``.

    Refuses (one line, exit 2) what would otherwise be a traceback (``1e30``, ``-1`` for
    numpy) or a silent substitute (OMPL maps seeds below 1 to its default)."""

    def parse(text: str) -> int:
        s = str(text).strip()
        try:
            n = int(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if not minimum <= n <= SEED_MAX:
            raise argparse.ArgumentTypeError(f"{n} is outside [{minimum}, {SEED_MAX}]")
        return n

    parse.__name__ = "seed"  # argparse names the type in its message
    return parse


def say(command: str) -> Callable[[str], None]:
    """A ``progress`` callable for the library that prints ``skidsteer COMMAND: MESSAGE`` lines on stderr."""

    def note(msg: str) -> None:
        sys.stderr.write(f"skidsteer {command}: {msg}\n")
        sys.stderr.flush()

    return note


def add_mapping_argument(p: argparse.ArgumentParser) -> None:
    """``--mapping NAME|FILE``: how a ROS bag / MCAP file given as a log maps to the log's columns."""
    p.add_argument("--mapping", default=None, metavar="NAME|FILE",
                   help=f"topic mapping for logs given as ROS bags (.bag, .mcap, ROS 2 bag folder): embedded {', '.join(P.available('mappings'))} or a TOML file; "
                        "NAME@/NAMESPACE for a namespaced robot (husky-a200-ros2@/a200_0421)")
