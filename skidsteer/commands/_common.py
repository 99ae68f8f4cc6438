"""Helpers shared by the sub-commands: model loading, --json / text output, plots, progress."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from skidsteer.model import params as P
from skidsteer.model.errors import InputError


def add_model_arguments(p: argparse.ArgumentParser, vehicle: str | None = "pioneer3at", terrain: str | None = "vinyl") -> None:
    p.add_argument("--vehicle", default=vehicle, help=f"embedded vehicle name or TOML file (default {vehicle}); known: {', '.join(P.available('vehicles'))}")
    p.add_argument("--terrain", default=terrain, help=f"embedded terrain name or TOML file (default {terrain}); known: {', '.join(P.available('terrains'))}")
    p.add_argument("--params", default=None, help="parameter file written by `skidsteer fit` (overrides vehicle/terrain values)")


def add_output_arguments(p: argparse.ArgumentParser, out_default: str | None = None) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object for machines instead of text")
    p.add_argument("--out", default=out_default, help="directory for PNG plots" + (f" (default {out_default})" if out_default else " (none by default)"))


def load_model(args: argparse.Namespace) -> tuple[P.Vehicle, P.Terrain]:
    v = P.vehicle(args.vehicle)
    t = P.terrain(args.terrain)
    return P.apply_params_file(v, t, getattr(args, "params", None))


def jsonable(x: Any) -> Any:
    """Plain JSON values: numpy scalars and arrays to Python, non-finite floats to strings."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        f = float(x)
        if math.isnan(f):
            return None
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return f
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if hasattr(x, "to_dict"):
        return jsonable(x.to_dict())
    return x


def emit(args: argparse.Namespace, report: dict[str, Any], text: str | Callable[[], str]) -> None:
    """Print the report: JSON with --json, else the readable text."""
    if getattr(args, "json", False):
        json.dump(jsonable(report), sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
    else:
        sys.stdout.write((text() if callable(text) else text).rstrip() + "\n")


def out_dir(args: argparse.Namespace) -> Path | None:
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


class Progress:
    """Progress on stderr for anything longer than a few seconds, with an ETA.

    On a terminal: one line rewritten at most twice a second. Otherwise (a log file, CI):
    a plain line at most every ``every_s`` seconds (30 by default), so long runs show that
    they progress without flooding the file. ``SKIDSTEER_PROGRESS=0`` silences it.
    """

    def __init__(self, label: str, total: int, force: bool = False, every_s: float | None = None) -> None:
        import os

        self.label, self.total = label, max(total, 1)
        self.tty = bool(getattr(sys.stderr, "isatty", lambda: False)())
        self.enabled = force or os.environ.get("SKIDSTEER_PROGRESS", "1") != "0"
        self.every = every_s if every_s is not None else (0.5 if self.tty else 30.0)
        self.t0 = time.monotonic()
        self.last = self.t0
        self.shown = False

    def eta(self, done: int, now: float) -> str:
        if done <= 0 or done >= self.total:
            return ""
        rest = (now - self.t0) * (self.total - done) / done
        return f", ETA {rest:.0f} s" if rest < 120 else f", ETA {rest / 60:.1f} min"

    def update(self, done: int, note: str = "") -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if now - self.last < self.every:
            return
        self.last = now
        msg = f"{self.label}: {min(done, self.total)}/{self.total} {note} ({now - self.t0:.0f} s{self.eta(done, now)})"
        sys.stderr.write(f"\r{msg}   " if self.tty else msg + "\n")
        sys.stderr.flush()
        self.shown = True

    def done(self) -> None:
        if self.enabled and self.shown and self.tty:
            sys.stderr.write("\n")
            sys.stderr.flush()


def savefig(fig: Any, path: Path) -> str:
    """Save a figure whole or not at all (temporary file beside ``path``, then rename)."""
    from skidsteer.model.fileio import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format=path.suffix.lstrip(".") or "png")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return str(path)


def use_agg() -> None:
    """Headless plots with one layout for every command: constrained layout (titles, labels
    and legends placed outside the data never collide) and legends where they hide least."""
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams["figure.constrained_layout.use"] = True
    matplotlib.rcParams["legend.loc"] = "best"
    matplotlib.rcParams["legend.framealpha"] = 0.85


OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0}  # a legend right of its axes


def add_mapping_argument(p: argparse.ArgumentParser) -> None:
    """``--mapping NAME|FILE``: how a ROS bag / MCAP file given as a log maps to the log's columns."""
    p.add_argument("--mapping", default=None, metavar="NAME|FILE",
                   help=f"topic mapping for logs given as ROS bags (.bag, .mcap, ROS 2 bag folder): embedded {', '.join(P.available('mappings'))} or a TOML file")


def mapping_for(args: argparse.Namespace, path: str | Path) -> str:
    m = getattr(args, "mapping", None)
    if not m:
        raise InputError(f"{path}: a ROS bag needs --mapping NAME|FILE (embedded: {', '.join(P.available('mappings'))})")
    return m


def bag_meta(args: argparse.Namespace, path: str | Path) -> dict[str, str] | None:
    """The log metadata a bag gets from its mapping (vehicle, terrain, current), or None
    when ``path`` is not a bag (a CSV log)."""
    from skidsteer.model.bags import is_bag, mapping_meta

    return mapping_meta(mapping_for(args, path)) if is_bag(path) else None


def read_log_for(args: argparse.Namespace, path: str | Path, vehicle: Any = None) -> Any:
    """A measurement log from a CSV file, or from a ROS bag through ``--mapping``."""
    from skidsteer.model.bags import is_bag, read_bag
    from skidsteer.model.logs import read_log

    if is_bag(path):
        return read_bag(path, mapping_for(args, path), vehicle=vehicle)
    return read_log(path, vehicle=vehicle)
