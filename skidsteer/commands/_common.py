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

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.reporting import fmt, jsonable
from skidsteer.plots import OUTSIDE, savefig, use_agg

__all__ = ["OUTSIDE", "Progress", "add_mapping_argument", "add_model_arguments", "add_output_arguments", "emit", "finite_arg", "fmt",
           "jsonable", "load_model", "out_dir", "parse_float_list", "refuse_out", "savefig", "seed_type", "use_agg"]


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

    On a terminal: a tqdm bar, redrawn at most twice a second. Otherwise (a log file, CI):
    a plain line (tqdm's text) at most every ``every_s`` seconds (30 by default), because
    tqdm itself joins its updates with carriage returns into one ever-growing line of a
    file. ``SKIDSTEER_PROGRESS=0`` silences it; ``total`` None counts without an end.
    """

    def __init__(self, label: str, total: int | None, force: bool = False, every_s: float | None = None, unit: str = "") -> None:
        self.label, self.total, self.unit = label, (None if total is None else max(total, 1)), unit
        self.tty = bool(getattr(sys.stderr, "isatty", lambda: False)())
        self.enabled = force or os.environ.get("SKIDSTEER_PROGRESS", "1") != "0"
        self.every = every_s if every_s is not None else (0.5 if self.tty else 30.0)
        self.t0 = self.last = time.monotonic()
        self.bar: Any = None

    def _line(self, done: int, note: str, now: float) -> str:
        from tqdm import tqdm

        total = "/{total_fmt}" if self.total else ""
        eta = ", ETA {remaining})" if self.total and done < self.total else ")"
        note = note.replace("{", "{{").replace("}", "}}")
        fmt_ = "{desc}: {n_fmt}" + total + (f" {self.unit}" if self.unit else "") + note + " ({elapsed}" + eta
        return tqdm.format_meter(done, self.total, now - self.t0, prefix=self.label, bar_format=fmt_)

    def update(self, done: int, note: str = "") -> None:
        """Report ``done`` steps of ``total`` (an absolute count) with a short ``note``."""
        if not self.enabled:
            return
        done = done if self.total is None else min(done, self.total)
        if self.tty:
            if self.bar is None:
                from tqdm import tqdm

                self.bar = tqdm(total=self.total, desc=self.label, unit=f" {self.unit}" if self.unit else "it", file=sys.stderr,
                                mininterval=self.every, leave=True, dynamic_ncols=True)
            self.bar.set_postfix_str(note, refresh=False)
            self.bar.update(done - self.bar.n)
            return
        now = time.monotonic()
        if now - self.last < self.every:
            return
        self.last = now
        sys.stderr.write(self._line(done, f" {note}" if note else "", now) + "\n")
        sys.stderr.flush()

    def done(self) -> None:
        """End the bar (on a terminal its last state stays on its own line)."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def add_mapping_argument(p: argparse.ArgumentParser) -> None:
    """``--mapping NAME|FILE``: how a ROS bag / MCAP file given as a log maps to the log's columns."""
    p.add_argument("--mapping", default=None, metavar="NAME|FILE",
                   help=f"topic mapping for logs given as ROS bags (.bag, .mcap, ROS 2 bag folder): embedded {', '.join(P.available('mappings'))} or a TOML file")
