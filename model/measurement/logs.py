"""Reading measurement logs (``docs/measurement-log.md``) with explicit bad-data rules.

The reader never guesses silently. For every problem it either **refuses** (raises
``InputError`` naming the file, the column and the first bad line) or **repairs** and records
a ``Repair`` saying exactly what it did (rule, column, how many rows, which time ranges),
which every command prints and puts in its ``--json`` report.

Rules (each is tested with a fixture in ``tests/data/badlogs``):

============================  =========================================================
problem                       what the reader does
============================  =========================================================
empty file / no header        refuse
no data rows                  refuse
missing required column       refuse, naming the missing column(s)
duplicate column name         refuse
row with a wrong field count  refuse, naming the line
text in a number column       refuse, naming line, column and value
time decreases (unsorted)     refuse, naming the line (sort the file; we do not reorder)
repeated time stamp           repair: keep the first row of each time, drop the others
                              (count and times reported)
NaN / empty in a required     repair: drop those rows (count and time ranges reported);
column (t, omega, i)          the derivative filter never bridges the hole
NaN / empty in an optional    keep the row; that channel is excluded at those samples
column                        (count reported); empty ``cmd_radius`` means straight
gap in time (> 2.5 dt)        note: the log is split into segments there
``heading`` in degrees        repair: convert to rad when the values exceed 2 pi and the
                              log's own turning (heading rate vs wheel-speed yaw rate, or
                              wrap jumps of 360) confirms degrees; refuse when neither fits
``pitch``/``roll`` in degrees repair: |value| > pi/2 rad is not a slope a wheeled vehicle
                              drives; values <= 90 are converted from degrees, others refused
``omega`` in rpm              repair: convert to rad/s when the pose (x, y) speed is 60/2pi
                              times slower than ``r*omega``, or when ``|omega|`` exceeds 3x
                              the vehicle's top wheel speed but ``|omega| 2pi/60`` does not;
                              refuse when implausible either way
wrong current sign            repair: a signed current that opposes its wheel's motion in
                              more than 80 % of the samples where that side must be
                              motoring (outer wheel of a turn with its speed not falling,
                              or speeding up on a straight; ``motoring_samples``) is the
                              opposite convention; its sign is flipped (reported). 20-80 %:
                              noted as ambiguous. Fewer than 20 such samples: not judged
implausible current           refuse: |i| above 10 x the stall current U_max/R_e of the
                              vehicle (1e4 A without one)
negative current in a         refuse (a magnitude cannot be negative)
``current: magnitude`` log
============================  =========================================================
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import InputError
from ..fileio import atomic_write
from .log_csv import current_is_magnitude, parse_columns, read_rows, read_text, split_header
from .log_currents import check_current_range, check_currents
from .log_format import Repair
from .log_rows import check_dead_channels, nan_required_rows, note_nan_cells, note_rate, rows_in_time_order, split_segments
from .log_units import check_angles, check_wheel_units, time_in_seconds


@dataclass(frozen=True)
class MeasurementLog:
    """One run, after the bad-data rules.

    Attributes
    ----------
    path : str
    meta : mapping of str
        ``# key: value`` lines (unknown keys kept).
    data : mapping of ndarray (N,)
        Numeric columns, SI units, rows in time order.
    text : mapping of tuple of str
        Label columns (``terrain``) and columns that are not numbers.
    current_magnitude : bool
        True when the log declares ``current: magnitude``: compare magnitudes.
    repairs : tuple of Repair
        Everything the reader changed or noticed.
    segments : tuple of (int, int)
        Index ranges ``[start, stop)`` of contiguous data (split at dropped rows and gaps).
    lines : ndarray (N,) of int
        The file line number of each kept row (for messages).
    n_rows_file : int
        Data rows in the file before any repair.
    columns : tuple of str
        The header's column names, in file order.
    """

    path: str
    meta: Mapping[str, str]
    data: Mapping[str, np.ndarray]
    text: Mapping[str, tuple[str, ...]]
    current_magnitude: bool
    repairs: tuple[Repair, ...]
    segments: tuple[tuple[int, int], ...]
    lines: np.ndarray
    n_rows_file: int
    columns: tuple[str, ...] = field(default=())

    def __len__(self) -> int:
        """Rows kept."""
        return int(self.data["t"].size)

    def has(self, column: str) -> bool:
        """True when a column is logged and has at least one finite value.

        Parameters
        ----------
        column : str
            The column's name (for ``cmd_radius``, a value that is not NaN counts: ``inf``
            is straight).

        Returns
        -------
        bool
        """
        a = self.data.get(column)
        return a is not None and bool(np.any(np.isfinite(a) if column != "cmd_radius" else ~np.isnan(a)))

    def __getitem__(self, column: str) -> np.ndarray:
        """A numeric column, (N,), SI units."""
        return self.data[column]

    @property
    def t(self) -> np.ndarray:
        """Time [s], (N,)."""
        return self.data["t"]

    @property
    def dt_median(self) -> float:
        """Median time step [s] (NaN for a single row)."""
        d = np.diff(self.t)
        return float(np.median(d)) if d.size else math.nan

    @property
    def rate_hz(self) -> float:
        """Sample rate [Hz] from the median step."""
        return 1.0 / self.dt_median if self.dt_median > 0 else math.nan

    @property
    def duration(self) -> float:
        """Time from the first to the last row kept [s]."""
        return float(self.t[-1] - self.t[0]) if len(self) else 0.0

    @property
    def vehicle_name(self) -> str | None:
        """The ``# vehicle:`` line, or None."""
        return self.meta.get("vehicle") or None

    @property
    def terrain_name(self) -> str | None:
        """The ``# terrain:`` line, else the one label of a ``terrain`` column, else None."""
        if self.meta.get("terrain"):
            return self.meta["terrain"]
        labels = self.text.get("terrain")
        if labels:
            names = sorted({s for s in labels if s})
            if len(names) == 1:
                return names[0]
        return None

    @property
    def name(self) -> str:
        """Short name for reports: the file with its folder (``ice/run_00.csv``)."""
        p = Path(self.path)
        return f"{p.parent.name}/{p.name}" if p.parent.name else p.name

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (the ``log`` part of every command's report)."""
        return {
            "file": self.path,
            "rows_in_file": self.n_rows_file,
            "rows_used": len(self),
            "duration_s": self.duration,
            "rate_hz": self.rate_hz,
            "columns": list(self.columns),
            "meta": dict(self.meta),
            "current": "magnitude" if self.current_magnitude else "signed",
            "segments": len(self.segments),
            "repairs": [r.to_dict() for r in self.repairs],
        }

    def repairs_text(self) -> list[str]:
        """One line per repair, for the text reports."""
        return [f"{r.rule}{'/' + r.column if r.column else ''}: {r.detail}" for r in self.repairs]


def read_log(path: str | Path, *, vehicle: Any = None, progress: Any = None) -> MeasurementLog:
    """Read one measurement log, applying the bad-data rules of the module docstring.

    Parameters
    ----------
    path : str or Path
        The log file (``docs/measurement-log.md``).
    vehicle : Vehicle, optional
        Used only to judge units: the wheel speeds (rpm vs rad/s) from the vehicle's wheel
        radius and top speed (without it an absolute bound of 60 rad/s is used), the
        heading from its yaw rate, and the plausible current from its stall current.
    progress : object, optional
        Anything with ``update(percent, what)``, told how much of the reading is done
        (0-100: the rows, the columns' numbers, the checks): a 1e6-row log takes a minute.

    Returns
    -------
    MeasurementLog
        The rows kept, in SI units, with every repair made.

    Raises
    ------
    InputError
        For a refusal: one line naming the file, the column and the first bad line.
    """
    path = Path(path)
    where = str(path)
    tell = (lambda pct, what: progress.update(int(pct), what)) if progress is not None else (lambda pct, what: None)
    text = read_text(path)
    n_lines = max(text.count("\n"), 1)
    meta, header, header_line, reader = split_header(where, text)
    cols, line_arr = read_rows(where, reader, header, header_line, lambda j: tell(60.0 * j / n_lines, "rows"))
    del text
    n_file = line_arr.size
    data, labels = parse_columns(where, header, cols, line_arr, lambda k, h: tell(60.0 + 30.0 * k / max(len(header), 1), f"column {h}"))
    tell(90, "checks")
    magnitude = current_is_magnitude(where, meta)

    repairs: list[Repair] = []
    data["t"] = time_in_seconds(where, cols["t"], data["t"], meta, repairs)
    nan_req = nan_required_rows(where, data, repairs)
    idx = rows_in_time_order(where, data, labels, ~nan_req, line_arr, repairs)
    data = {c: v[idx] for c, v in data.items()}
    labels = {c: tuple(v[i] for i in idx) for c, v in labels.items()}
    kept_lines = line_arr[idx]
    t = data["t"]
    segments, med = split_segments(t, idx, nan_req, repairs)
    note_rate(meta, med, repairs)
    note_nan_cells(data, t, repairs)

    where_line = lambda j: int(kept_lines[j])  # noqa: E731
    check_dead_channels(where, data)
    check_wheel_units(where, data, t, vehicle, repairs, where_line)
    check_angles(where, data, t, vehicle, repairs, where_line)
    check_current_range(where, data, vehicle, where_line)
    check_currents(where, data, t, magnitude, repairs, where_line)
    tell(100, "read")

    return MeasurementLog(
        path=str(path), meta=meta, data=data, text=labels, current_magnitude=magnitude,
        repairs=tuple(repairs), segments=segments, lines=kept_lines, n_rows_file=n_file, columns=tuple(header),
    )


def read_logs(paths: Sequence[str | Path], *, vehicle: Any = None) -> list[MeasurementLog]:
    """Read several logs (``read_log`` on each).

    Parameters
    ----------
    paths : sequence of str or Path
        The CSV logs to read.
    vehicle : Vehicle, optional
        See ``read_log``.

    Returns
    -------
    list of MeasurementLog

    Raises
    ------
    InputError
        When ``paths`` is empty, or for the first log refused.
    """
    if not paths:
        raise InputError("no log files given")
    return [read_log(p, vehicle=vehicle) for p in paths]


def read_log_meta(path: str | Path) -> dict[str, str]:
    """The ``# key: value`` lines at the head of a log, without reading its rows.

    Cheap: the vehicle and terrain a log names are known before the log itself is read
    (``read_log`` checks wheel speeds against the vehicle's top speed).

    Parameters
    ----------
    path : str or Path
        A measurement log (CSV, ``docs/measurement-log.md``).

    Returns
    -------
    dict of str to str
        Lower-case keys to their values; empty when the file cannot be read (``read_log``
        then reports the error with its own message).
    """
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
        pass
    return meta


def write_log(path: str | Path, columns: Mapping[str, Any], meta: Mapping[str, str] | None = None) -> str:
    """Write columns as a measurement log (``docs/measurement-log.md``), atomically.

    ``# key: value`` lines, a header, rows at ``repr`` precision (``inf`` for an infinite
    ``cmd_radius``, an empty cell for NaN). For a simulated run with noise, see
    ``simulate.write_simulated_log``.

    Parameters
    ----------
    path : str or Path
        The file to write.
    columns : mapping of array_like (N,)
        The columns by name, in order, all of one length (numbers or text).
    meta : mapping of str, optional
        The metadata lines.

    Returns
    -------
    str
        ``path``.

    Raises
    ------
    InputError
        For columns of different lengths.
    """
    path = Path(path)
    names = list(columns)
    arrs = [np.asarray(columns[k]) for k in names]
    n = {a.shape[0] for a in arrs}
    if len(n) != 1:
        raise InputError(f"{path}: columns of different lengths {sorted(n)}")
    with atomic_write(path, newline="") as fh:
        for k, v in (meta or {}).items():
            fh.write(f"# {k}: {v}\n")
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(names)
        for row in zip(*arrs):
            w.writerow([("" if isinstance(x, float) and math.isnan(x) else repr(float(x))) if isinstance(x, (float, np.floating, int, np.integer)) else str(x) for x in row])
    return str(path)


def terrain_labels(log: MeasurementLog) -> list[tuple[str, int, int]]:
    """Runs of equal labels of the ``terrain`` column.

    Parameters
    ----------
    log : MeasurementLog
        The log, with or without a ``terrain`` column.

    Returns
    -------
    list of (str, int, int)
        ``(label, first row, stop row)`` of each run; empty when the column is not logged.
    """
    labels = log.text.get("terrain")
    if not labels:
        return []
    runs: list[tuple[str, int, int]] = []
    for k, lab in enumerate(labels):
        if runs and runs[-1][0] == lab:
            runs[-1] = (lab, runs[-1][1], k + 1)
        else:
            runs.append((lab, k, k + 1))
    return runs


def require_terrain_column(log: MeasurementLog, terrain_name: str) -> None:
    """Refuse a log whose ``terrain`` column contradicts the terrain of the model.

    The one-step prediction uses one terrain per log, so a column that names another
    terrain (``ice`` while the model is on ``vinyl``), changes along the log (vinyl then
    asphalt) or has empty cells must not be ignored without a word: it is an
    ``InputError`` naming the labels, their rows and what to do.

    Parameters
    ----------
    log : MeasurementLog
        The log, with or without a ``terrain`` column.
    terrain_name : str
        The model's terrain (its name).

    Raises
    ------
    InputError
        When the column is empty somewhere, changes, or names another terrain.
    """
    runs = terrain_labels(log)
    if not runs:
        return
    names = sorted({lab for lab, _, _ in runs})
    where = f"{log.path}: column 'terrain'"
    if "" in names:
        a = next(r for r in runs if r[0] == "")
        raise InputError(f"{where} is empty at line {int(log.lines[a[1]])}: label every row, or remove the column")
    if len(names) > 1:
        parts = ", ".join(f"{lab!r} at {log.t[a]:g}-{log.t[b - 1]:g} s" for lab, a, b in runs[:6]) + (" ..." if len(runs) > 6 else "")
        raise InputError(
            f"{where} changes along the log ({parts}): a log is predicted on one terrain; split it by terrain "
            "(one log per label) and compare or fit each with its `terrain_name`"
        )
    if names[0] != terrain_name:
        raise InputError(
            f"{where} says {names[0]!r} but the model's terrain is {terrain_name!r} (from `terrain_name` or the "
            f"'# terrain:' line): pass `terrain_name` {names[0]} (a name or a TOML file whose name is {names[0]!r}), or correct the column",
            param="terrain_name",
        )


__all__ = ["MeasurementLog", "read_log", "read_logs", "read_log_meta", "write_log", "terrain_labels", "require_terrain_column"]
