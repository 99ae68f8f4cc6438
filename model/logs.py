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
import io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np

from .errors import InputError

REQUIRED = ("t", "omega_l", "omega_r", "i_l", "i_r")
NUMERIC = REQUIRED + ("u_l", "u_r", "cmd_v", "cmd_radius", "x", "y", "heading", "pitch", "roll")
LABELS = ("terrain",)
UNITS = {
    "t": "s", "omega_l": "rad/s", "omega_r": "rad/s", "i_l": "A", "i_r": "A", "u_l": "V", "u_r": "V",
    "cmd_v": "m/s", "cmd_radius": "m", "x": "m", "y": "m", "heading": "rad", "pitch": "rad", "roll": "rad",
}
GAP_FACTOR = 2.5  # a step longer than this many median steps splits the log
RPM = 2.0 * math.pi / 60.0
DEG = math.pi / 180.0


@dataclass(frozen=True)
class Repair:
    """One thing the reader did to the data (or noticed), for the report.

    Attributes
    ----------
    rule : str
        ``"repeated-time"``, ``"nan-rows"``, ``"nan-cells"``, ``"gap"``, ``"degrees"``,
        ``"rpm"``, ``"current-sign"``, ``"note"``.
    column : str or None
    count : int
        Rows (samples) affected.
    action : str
        ``"dropped"``, ``"converted"``, ``"flipped"``, ``"excluded"``, ``"split"``, ``"noted"``.
    detail : str
        One line for people.
    ranges : tuple of (float, float)
        Time ranges [s] affected (first and last affected sample of each run).
    """

    rule: str
    column: str | None
    count: int
    action: str
    detail: str
    ranges: tuple[tuple[float, float], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (every command's ``repairs``)."""
        return {
            "rule": self.rule, "column": self.column, "count": self.count, "action": self.action,
            "detail": self.detail, "ranges": [list(r) for r in self.ranges],
        }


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


# ---------------------------------------------------------------------------------------


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [a, b) where ``mask`` is True."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    d = np.diff(m.astype(int))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def _time_ranges(t: np.ndarray, mask: np.ndarray, limit: int = 20) -> tuple[tuple[float, float], ...]:
    return tuple((float(t[a]), float(t[b - 1])) for a, b in _runs(mask)[:limit])


def _fmt_ranges(ranges: Sequence[tuple[float, float]], n_total_runs: int | None = None) -> str:
    parts = [f"{a:g} s" if a == b else f"{a:g}-{b:g} s" for a, b in ranges[:6]]
    more = (n_total_runs or len(ranges)) - len(parts)
    return ", ".join(parts) + (f" and {more} more" if more > 0 else "")


def _parse_number(cell: str) -> float:
    s = cell.strip()
    if s == "":
        return math.nan
    low = s.lower()
    if low in ("nan", "na", "null", "none"):
        return math.nan
    return float(s)  # ValueError for text; 'inf' parses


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
    text = _read_text(path)
    n_lines = max(text.count("\n"), 1)
    meta, header, header_line, reader = _split_header(where, text)
    cols, line_arr = _read_rows(where, reader, header, header_line, lambda j: tell(60.0 * j / n_lines, "rows"))
    del text
    n_file = line_arr.size
    data, labels = _parse_columns(where, header, cols, line_arr, lambda k, h: tell(60.0 + 30.0 * k / max(len(header), 1), f"column {h}"))
    tell(90, "checks")
    magnitude = _current_is_magnitude(where, meta)

    repairs: list[Repair] = []
    data["t"] = _time_in_seconds(where, cols["t"], data["t"], meta, repairs)
    nan_req = _nan_required_rows(where, data, repairs)
    idx = _rows_in_time_order(where, data, labels, ~nan_req, line_arr, repairs)
    data = {c: v[idx] for c, v in data.items()}
    labels = {c: tuple(v[i] for i in idx) for c, v in labels.items()}
    kept_lines = line_arr[idx]
    t = data["t"]
    segments, med = _segments(t, idx, nan_req, repairs)
    _note_rate(meta, med, repairs)
    _note_nan_cells(data, t, repairs)

    where_line = lambda j: int(kept_lines[j])  # noqa: E731
    _check_dead_channels(where, data)
    _check_wheel_units(where, data, t, vehicle, repairs, where_line)
    _check_angles(where, data, t, vehicle, repairs, where_line)
    _check_current_range(where, data, vehicle, where_line)
    _check_currents(where, data, t, magnitude, repairs, where_line)
    tell(100, "read")

    return MeasurementLog(
        path=str(path), meta=meta, data=data, text=labels, current_magnitude=magnitude,
        repairs=tuple(repairs), segments=segments, lines=kept_lines, n_rows_file=n_file, columns=tuple(header),
    )


# ---------------------------------------------------------------------------------------
# The steps of read_log: the text, its header, its rows and columns, then the rules


def _read_text(path: Path) -> str:
    """The file as text (UTF-8, with or without a byte-order mark); refuses an unreadable,
    non-UTF-8 or empty file."""
    where = str(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{where}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{where}: is a directory, not a log file") from None
    except OSError as e:
        raise InputError(f"{where}: cannot read: {e.strerror}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise InputError(f"{where}: not UTF-8 text (byte {e.start}); the log format is UTF-8 CSV") from None
    if not text.strip():
        raise InputError(f"{where}: empty file (expected '# key: value' lines, a header line and data rows)")
    return text


def _split_header(where: str, text: str) -> tuple[dict[str, str], list[str], int, Iterator[list[str]]]:
    """The ``# key: value`` metadata (keys lower-cased), the header's column names, the
    header's line number and a CSV reader positioned at the first data row. Refuses a file
    without a header, a duplicate column and a missing required column."""
    meta: dict[str, str] = {}
    lines = text.splitlines()
    k = 0
    while k < len(lines) and (not lines[k].strip() or lines[k].lstrip().startswith("#")):
        s = lines[k].lstrip()[1:].strip() if lines[k].strip() else ""
        if ":" in s:
            key, val = s.split(":", 1)
            meta[key.strip().lower()] = val.strip()
        k += 1
    if k >= len(lines):
        raise InputError(f"{where}: no header line (only metadata comments); expected columns {', '.join(REQUIRED)}")
    header_line = k + 1
    reader = csv.reader(io.StringIO("\n".join(lines[k:])))
    try:
        header = [h.strip() for h in next(reader)]
    except (StopIteration, csv.Error) as e:
        raise InputError(f"{where}: line {header_line}: cannot read the header: {e}") from None
    seen: set[str] = set()
    for h in header:
        if h in seen:
            raise InputError(f"{where}: line {header_line}: column {h!r} appears twice in the header")
        seen.add(h)
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        hint = ""
        if any(h.lower() in ("time", "timestamp", "stamp") for h in header) and "t" in missing:
            hint = " (the time column must be named 't', in seconds)"
        raise InputError(
            f"{where}: line {header_line}: missing required column(s) {', '.join(missing)}{hint}; "
            f"the header has {', '.join(header) or 'nothing'}"
        )
    return meta, header, header_line, reader


def _read_rows(where: str, reader: Iterator[list[str]], header: Sequence[str], header_line: int,
               tell: Callable[[int], None] | None = None) -> tuple[dict[str, list[str]], np.ndarray]:
    """The cells of every non-blank data row by column, and the file line of each row.
    Refuses a row with a wrong field count, unparseable CSV and a file without data rows.
    ``tell(rows)`` is told every 50000 rows."""
    cols: dict[str, list[str]] = {h: [] for h in header}
    rows_line: list[int] = []
    try:
        for j, row in enumerate(reader):
            if tell is not None and j % 50000 == 0 and j:
                tell(j)
            line_no = header_line + 1 + j
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != len(header):
                raise InputError(f"{where}: line {line_no}: {len(row)} fields, the header has {len(header)}")
            for h, c in zip(header, row):
                cols[h].append(c)
            rows_line.append(line_no)
    except csv.Error as e:
        raise InputError(f"{where}: cannot parse CSV: {e}") from None
    if not rows_line:
        raise InputError(f"{where}: no data rows after the header (line {header_line})")
    return cols, np.asarray(rows_line)


def _parse_columns(where: str, header: Sequence[str], cols: Mapping[str, list[str]], line_arr: np.ndarray,
                   tell: Callable[[int, str], None] | None = None) -> tuple[dict[str, np.ndarray], dict[str, tuple[str, ...]]]:
    """Numeric columns as float arrays (empty/NaN cells NaN; an empty ``cmd_radius`` is
    straight, ``inf``) and text columns as tuples (labels, and unknown columns that are not
    numbers). Refuses text or an infinity in a column of the format. ``tell(k, name)`` is
    told before the k-th column."""
    data: dict[str, np.ndarray] = {}
    labels: dict[str, tuple[str, ...]] = {}
    for k, h in enumerate(header):
        if tell is not None:
            tell(k, h)
        cells = cols[h]
        if h in LABELS:
            labels[h] = tuple(c.strip() for c in cells)
            continue
        bad = None
        try:
            # a column of plain numbers at C speed (float() is _parse_number's last step and
            # strips blanks alike); one empty or NA cell: the cell-by-cell rules below
            vals = np.fromiter(map(float, cells), float, len(cells))
        except ValueError:
            vals = np.empty(len(cells))
            for j, c in enumerate(cells):
                try:
                    vals[j] = _parse_number(c)
                except ValueError:
                    bad = (j, c)
                    break
        if bad is not None:
            if h in NUMERIC:
                j, c = bad
                raise InputError(
                    f"{where}: line {line_arr[j]}: column {h!r} has {c.strip()!r}, not a number [{UNITS[h]}]"
                )
            labels[h] = tuple(c.strip() for c in cells)  # an unknown text column: kept, ignored
            continue
        if h == "cmd_radius":
            vals = np.where(np.isnan(vals), math.inf, vals)  # empty means straight
        elif h in NUMERIC and np.any(np.isinf(vals)):
            j = int(np.flatnonzero(np.isinf(vals))[0])
            raise InputError(f"{where}: line {line_arr[j]}: column {h!r} is infinite ({cols[h][j].strip()!r})")
        data[h] = vals
    return data, labels


def _current_is_magnitude(where: str, meta: Mapping[str, str]) -> bool:
    """True when the metadata says ``current: magnitude`` (default ``signed``); refuses any
    other word."""
    mag_raw = meta.get("current", "signed").strip().lower()
    mag_word = mag_raw.split()[0].strip("(),;") if mag_raw else "signed"
    if mag_word not in ("signed", "magnitude"):
        raise InputError(f"{where}: metadata 'current: {meta['current']}' must be 'signed' or 'magnitude'")
    return mag_word == "magnitude"


def _nan_required_rows(where: str, data: Mapping[str, np.ndarray], repairs: list[Repair]) -> np.ndarray:
    """Rows with an empty/NaN required cell (to be dropped, reported with their time
    ranges); refuses a log where that is every row."""
    nan_req = np.zeros(data["t"].size, bool)
    for c in REQUIRED:
        nan_req |= np.isnan(data[c])
    empty = [c for c in REQUIRED if np.isnan(data[c]).all()]
    if empty:
        raise InputError(f"{where}: column(s) {', '.join(empty)} empty or NaN in every row: "
                         "nothing was logged there (a required column of the log format)")
    if nan_req.all():
        raise InputError(f"{where}: every row has an empty or NaN value in a required column ({', '.join(REQUIRED)})")
    if nan_req.any():
        per_col = {c: int(np.isnan(data[c]).sum()) for c in REQUIRED if np.isnan(data[c]).any()}
        runs = _runs(nan_req)
        # time ranges: use the neighbouring valid times when t itself is NaN
        t_fill = _fill_nan_time(data["t"])
        ranges = tuple((float(t_fill[a]), float(t_fill[b - 1])) for a, b in runs[:20])
        repairs.append(Repair(
            "nan-rows", ",".join(per_col), int(nan_req.sum()), "dropped",
            f"dropped {int(nan_req.sum())} of {nan_req.size} rows with empty/NaN "
            f"{', '.join(f'{c} ({n})' for c, n in per_col.items())} in {len(runs)} run(s) at "
            f"{_fmt_ranges(ranges, len(runs))}; the derivative filter does not bridge them",
            ranges,
        ))
    return nan_req


def _rows_in_time_order(where: str, data: Mapping[str, np.ndarray], labels: Mapping[str, tuple[str, ...]], keep: np.ndarray,
                        line_arr: np.ndarray, repairs: list[Repair]) -> np.ndarray:
    """Indices of the rows kept among ``keep``: refuses a decreasing time, drops a row whose
    time repeats the previous one's (reported, identical copies told from differing ones),
    and refuses fewer than 3 rows left."""
    t_all = data["t"]
    idx = np.flatnonzero(keep)
    t = t_all[idx]
    dt = np.diff(t)
    if np.any(dt < 0):
        j = int(np.flatnonzero(dt < 0)[0])
        raise InputError(
            f"{where}: line {line_arr[idx[j + 1]]}: column 't' decreases ({t[j + 1]:g} s after {t[j]:g} s): "
            "the rows are not in time order; sort the file by t (the reader does not reorder samples)"
        )
    rep = np.concatenate([[False], dt == 0])
    if rep.any():
        dup_rows = idx[rep]
        j_rep = np.flatnonzero(rep)
        same = np.ones(j_rep.size, bool)
        for c in data:
            same &= (data[c][idx[j_rep]] == data[c][idx[j_rep - 1]]) | (np.isnan(data[c][idx[j_rep]]) & np.isnan(data[c][idx[j_rep - 1]]))
        for c in labels:
            same &= np.array([labels[c][idx[j]] == labels[c][idx[j - 1]] for j in j_rep], bool)
        ranges = _time_ranges(t, rep)
        kinds = []
        if same.any():
            kinds.append(f"{int(same.sum())} identical cop{'y' if same.sum() == 1 else 'ies'}")
        if (~same).any():
            kinds.append(f"{int((~same).sum())} with different values (the first row of that time was kept)")
        repairs.append(Repair(
            "repeated-time", "t", int(rep.sum()), "dropped",
            f"dropped {int(rep.sum())} row(s) whose time repeats the previous row's ({'; '.join(kinds)}) "
            f"at {_fmt_ranges(ranges, len(_runs(rep)))}, first at line {line_arr[dup_rows[0]]}",
            ranges,
        ))
        keep = keep.copy()
        keep[dup_rows] = False
        idx = np.flatnonzero(keep)
    if idx.size < 3:
        raise InputError(f"{where}: only {idx.size} usable row(s) after the bad-data rules; at least 3 are needed")
    return idx


def _segments(t: np.ndarray, idx: np.ndarray, nan_req: np.ndarray, repairs: list[Repair]) -> tuple[tuple[tuple[int, int], ...], float]:
    """Contiguous index ranges of the kept rows (times ``t``, file rows ``idx``): split where
    rows were dropped for NaN (``nan_req``) or the time step exceeds ``GAP_FACTOR`` x the
    median step (reported as a gap). Returns the segments and the median step [s]."""
    n_file = nan_req.size
    dt = np.diff(t)
    med = float(np.median(dt))
    hole = np.diff(idx) > 1
    hole_nan = hole & nan_req[np.minimum(idx[:-1] + 1, n_file - 1)]
    long_gap = dt > GAP_FACTOR * med
    cut = np.flatnonzero(hole_nan | long_gap) + 1
    bounds = [0, *cut.tolist(), t.size]
    segments = tuple((a, b) for a, b in zip(bounds[:-1], bounds[1:]) if b > a)
    long_gap &= ~hole_nan  # holes left by dropped rows are reported by their own rule
    if long_gap.any():
        gaps = np.flatnonzero(long_gap)
        ranges = tuple((float(t[g]), float(t[g + 1])) for g in gaps[:20])
        repairs.append(Repair(
            "gap", "t", int(long_gap.sum()), "split",
            f"{int(long_gap.sum())} time step(s) longer than {GAP_FACTOR} x the median {med:.4g} s "
            f"(at {_fmt_ranges(ranges, gaps.size)}): the log is split there, nothing is interpolated",
            ranges,
        ))
    return segments, med


def _note_rate(meta: Mapping[str, str], med: float, repairs: list[Repair]) -> None:
    """Note a ``rate_hz`` metadata line that disagrees with the median step ``med`` [s] (the
    time column is used) or is not a number."""
    rate_meta = meta.get("rate_hz")
    if rate_meta:
        try:
            rm = float(rate_meta.split()[0])
            if rm > 0 and abs(rm * med - 1.0) > 0.1:
                repairs.append(Repair("note", "t", 0, "noted", f"metadata rate_hz {rm:g} but the median time step is {med:.4g} s ({1 / med:.3g} Hz); the time column is used"))
        except ValueError:
            repairs.append(Repair("note", None, 0, "noted", f"metadata rate_hz {rate_meta!r} is not a number; ignored"))


def _note_nan_cells(data: Mapping[str, np.ndarray], t: np.ndarray, repairs: list[Repair]) -> None:
    """Report the empty cells of the optional numeric columns (the rows are kept; that
    channel is excluded there), or a column empty throughout (not logged)."""
    for c in NUMERIC:
        if c in data and c not in REQUIRED and c != "cmd_radius":
            nn = np.isnan(data[c])
            if nn.any() and not nn.all():
                ranges = _time_ranges(t, nn)
                repairs.append(Repair(
                    "nan-cells", c, int(nn.sum()), "excluded",
                    f"{int(nn.sum())} empty/NaN value(s) of {c} at {_fmt_ranges(ranges, len(_runs(nn)))}: "
                    f"the rows are kept; {c} is excluded at those samples",
                    ranges,
                ))
            elif nn.all():
                repairs.append(Repair("nan-cells", c, int(nn.size), "excluded", f"column {c} is empty throughout: treated as not logged"))


_TIME_UNITS = (("s", 1), ("ms", 1_000), ("us", 1_000_000), ("ns", 1_000_000_000))


def _time_in_seconds(where: str, cells: Sequence[str], t: np.ndarray, meta: dict[str, str], repairs: list) -> np.ndarray:
    """Column ``t`` in seconds from 0: a time in ms, us or ns (ROS stamps such as
    1700000000020000000) is told by its magnitude and step and converted; an epoch time
    (1973-2286) is shifted to start at 0 with the offset kept as ``meta['time_offset_s']``.
    Exact decimal arithmetic on the cells: a nanosecond epoch does not fit a float64.
    Refuses, in one line, a time that is plausible in none of these units."""
    from decimal import Decimal, InvalidOperation

    ok = np.isfinite(t)
    if ok.sum() < 2:
        return t
    tv = t[ok]
    d = np.diff(tv)
    if np.sum(d < 0) > np.sum(d > 0):
        # judged before the unit: a reversed file has no positive step to measure
        raise InputError(
            f"{where}: column 't' decreases in {int(np.sum(d < 0))} of {d.size} steps (from {tv[0]:g} to {tv[-1]:g}): "
            "the rows are in reverse time order (not in time order); sort the file by t"
        )
    if not np.any(d > 0):
        raise InputError(f"{where}: column 't' is {tv[0]:g} in every row: not a time (no step between rows)")
    step = float(np.median(d[d > 0]))

    def plausible(div: int) -> tuple[bool, bool]:
        first, top, dt = tv[0] / div, float(np.max(np.abs(tv))) / div, step / div
        epoch = 1e8 <= first <= 1e10
        return (epoch or top < 1e7) and 1e-5 <= dt < 5.0, epoch  # a wheel log samples faster than 0.2 Hz

    for unit, div in _TIME_UNITS:
        good, epoch = plausible(div)
        if good:
            break
    else:
        j = int(np.flatnonzero(ok)[0])
        raise InputError(
            f"{where}: column 't' starts at {cells[j].strip()} with a median step of {step:g}: not a time in s, ms, us or ns "
            "(expected seconds from the start, or epoch stamps, with a step of 10 us to 5 s)"
        )
    if div == 1 and not epoch:
        return t
    j0 = int(np.flatnonzero(ok)[0])
    try:
        origin = Decimal(cells[j0].strip()) if epoch else Decimal(0)
        out = np.array([float((Decimal(c.strip()) - origin) / div) if k else math.nan for c, k in zip(cells, ok)])
    except InvalidOperation:  # pragma: no cover - the cells parsed as numbers already
        out = (t - (tv[0] if epoch else 0.0)) / div
    what = []
    if div != 1:
        do = np.diff(out[ok])
        dts = float(np.median(do[do > 0]))
        what.append(f"column 't' is in {unit} (median step {dts * div:.6g} {unit} = {dts:.6g} s): divided by {div}")
    if epoch:
        meta["time_offset_s"] = f"{origin / div:.9f}"
        what.append(f"epoch time shifted to start at 0 (offset {meta['time_offset_s']} s kept in the metadata as time_offset_s)")
    repairs.append(Repair("time-unit", "t", int(ok.sum()), "converted", "; ".join(what), ((float(out[ok][0]), float(out[ok][-1])),)))
    return out


def _fill_nan_time(t: np.ndarray) -> np.ndarray:
    ok = np.isfinite(t)
    if ok.all() or not ok.any():
        return t
    i = np.arange(t.size)
    return np.interp(i, i[ok], t[ok])


def _check_wheel_units(where, data, t, vehicle, repairs, line) -> None:
    wl, wr = data["omega_l"], data["omega_r"]
    peak = float(max(np.max(np.abs(wl)), np.max(np.abs(wr))))
    r = getattr(vehicle, "r", None)
    omega_max = getattr(vehicle, "omega_max", math.inf) if vehicle is not None else math.inf
    # independent evidence: the pose speed, if logged
    if r and "x" in data and "y" in data and np.isfinite(data["x"]).sum() > 10:
        ok = np.isfinite(data["x"]) & np.isfinite(data["y"])
        path_len = float(np.sum(np.hypot(np.diff(data["x"][ok]), np.diff(data["y"][ok]))))
        wheel_len = float(np.sum(np.abs((wl + wr)[ok][:-1] / 2.0 * r * np.diff(t[ok]))))
        if path_len > 0.5 and wheel_len > 0:
            ratio = wheel_len / path_len
            if 6.0 < ratio < 14.0:
                _convert_rpm(data, t, repairs, f"the wheels travel {ratio:.1f} x the pose's path length (60/2pi = 9.55 for rpm)")
                wl, wr = data["omega_l"], data["omega_r"]
                peak *= RPM
            pose_says = f"; the pose's path makes rpm implausible too (the wheels travel {ratio:.3g} x its length)"
        else:
            pose_says = ""
    else:
        pose_says = None
    limit = 3.0 * omega_max if math.isfinite(omega_max) else 60.0
    if peak > limit:
        if pose_says is None and peak * RPM <= limit:
            why = (f"|omega| reaches {peak:.4g}, more than {limit:.3g} rad/s "
                   f"({'3 x the vehicle top wheel speed' if math.isfinite(omega_max) else 'any wheel of this class'}), "
                   f"and {peak * RPM:.3g} rad/s as rpm")
            _convert_rpm(data, t, repairs, why)
        else:
            col = "omega_l" if np.max(np.abs(wl)) >= np.max(np.abs(wr)) else "omega_r"
            j = int(np.argmax(np.abs(data[col])))
            raise InputError(
                f"{where}: line {line(j)}: column {col!r} = {data[col][j]:g} is implausible in rad/s and in rpm "
                f"(limit {limit:.3g} rad/s){pose_says or ''}"
            )


def _convert_rpm(data, t, repairs, why: str) -> None:
    for c in ("omega_l", "omega_r"):
        data[c] = data[c] * RPM
    repairs.append(Repair(
        "rpm", "omega_l,omega_r", int(t.size), "converted",
        f"wheel speeds are in rpm ({why}): multiplied by 2pi/60 at all {t.size} rows", ((float(t[0]), float(t[-1])),),
    ))


def _wheel_yaw_rate(data, vehicle) -> np.ndarray | None:
    if vehicle is None:
        return None
    return vehicle.r * (data["omega_r"] - data["omega_l"]) / vehicle.B  # alpha = 1 bound on the yaw rate


def _check_angles(where, data, t, vehicle, repairs, line) -> None:
    """The unit of the heading (``_check_heading``), then of the pitch and roll
    (``_check_tilt``)."""
    _check_heading(where, data, t, vehicle, repairs, line)
    _check_tilt(where, data, t, repairs, line)


def _heading_in_degrees(h: np.ndarray, t: np.ndarray, data, vehicle) -> str | None | bool:
    """Evidence that a heading exceeding 2 pi is in degrees (a sentence), False when its
    rate says radians (unwrapped over several turns), None when the unit cannot be told."""
    ok = np.isfinite(h)
    hv = h[ok]
    wraps360 = np.sum(np.abs(np.abs(np.diff(hv)) - 360.0) < 30.0)
    if wraps360 > 0:
        return f"{wraps360} wrap jump(s) of 360"
    yaw = _wheel_yaw_rate(data, vehicle)
    if yaw is not None:
        rate = np.gradient(hv, t[ok])
        yw = yaw[ok]
        moving = np.abs(yw) > 0.05
        if moving.sum() > 10:
            # heading rate per wheel yaw rate: alpha^-1 in rad (0.2..1.2), 57.3/alpha in degrees
            s = float(np.sum(rate[moving] * yw[moving]) / np.sum(yw[moving] ** 2))
            if 8.0 < s < 80.0:
                return f"its rate is {s:.1f} x the wheel-speed yaw rate (degrees: 57.3/alpha)"
            if 0.1 < s < 1.5:
                return False
    if float(np.nanmax(np.abs(h))) <= 360.0 + 1e-9:
        return "it stays within +-360 while exceeding 2 pi"
    return None


def _check_heading(where, data, t, vehicle, repairs, line) -> None:
    """A heading beyond 2 pi is converted from degrees when the log's own turning confirms
    it (``_heading_in_degrees``), kept when its rate says radians, refused otherwise."""
    if "heading" not in data or not np.isfinite(data["heading"]).any():
        return
    h = data["heading"]
    peak = float(np.nanmax(np.abs(h)))
    if peak <= 2.0 * math.pi + 0.05:
        return
    evidence = _heading_in_degrees(h, t, data, vehicle)
    if evidence is False:
        return  # radians, unwrapped over several turns: fine
    if evidence is None:
        j = int(np.nanargmax(np.abs(h)))
        raise InputError(f"{where}: line {line(j)}: column 'heading' = {h[j]:g} exceeds 2 pi and its unit cannot be told; give it in rad")
    n = int(np.isfinite(h).sum())
    data["heading"] = h * DEG
    repairs.append(Repair(
        "degrees", "heading", n, "converted",
        f"heading reaches {peak:.4g} > 2 pi and {evidence}: read as degrees, multiplied by pi/180 at {n} rows",
        ((float(t[0]), float(t[-1])),),
    ))


def _check_tilt(where, data, t, repairs, line) -> None:
    """A pitch or roll beyond pi/2 is no slope a wheeled vehicle drives: converted from
    degrees up to 90, refused beyond."""
    for c in ("pitch", "roll"):
        if c in data and np.isfinite(data[c]).any():
            a = data[c]
            peak = float(np.nanmax(np.abs(a)))
            if peak > math.pi / 2:
                j = int(np.nanargmax(np.abs(a)))
                if peak <= 90.0:
                    n = int(np.isfinite(a).sum())
                    data[c] = a * DEG
                    repairs.append(Repair(
                        "degrees", c, n, "converted",
                        f"{c} reaches {peak:.4g}, more than pi/2 rad (no wheeled vehicle drives that slope): read as degrees, multiplied by pi/180 at {n} rows",
                        ((float(t[0]), float(t[-1])),),
                    ))
                else:
                    raise InputError(f"{where}: line {line(j)}: column {c!r} = {a[j]:g} is not an angle in rad or degrees")


def _check_dead_channels(where: str, data: Mapping[str, np.ndarray]) -> None:
    """Refuse a wheel speed or current that is exactly zero in every row: a sensor that
    logged nothing (unplugged, a wrong field) reads as a robot that draws no current, and a
    fit or diagnosis would explain that silence with an effect."""
    dead = [c for c in REQUIRED[1:] if data[c].size and not np.any(data[c])]
    if dead:
        what = {"omega_l": "wheel speed", "omega_r": "wheel speed", "i_l": "current", "i_r": "current"}
        raise InputError(
            f"{where}: column(s) {', '.join(dead)} are 0 in every row ({', '.join(what[c] for c in dead)}): "
            "nothing was measured there (a sensor not logged, a wrong field or mapping); the model cannot be compared with silence"
        )


def _check_current_range(where, data, vehicle, line) -> None:
    """Refuse currents no drive of this vehicle can carry: 10 x its stall current
    ``U_max / R_e`` (eq 45 at rest), or 1e4 A without a vehicle or a voltage limit."""
    U, R = getattr(vehicle, "U_max", math.inf), getattr(vehicle, "R_e", math.nan)
    limit = 10.0 * U / R if (vehicle is not None and math.isfinite(U) and R > 0) else 1e4
    for col in ("i_l", "i_r"):
        a = np.abs(data[col])
        if a.size and float(np.max(a)) > limit:
            j = int(np.argmax(a))
            raise InputError(
                f"{where}: line {line(j)}: column {col!r} = {data[col][j]:g} A is implausible "
                f"(more than {limit:.3g} A{', 10 x the stall current U_max/R_e' if limit != 1e4 else ''}); give currents in A"
            )


def _speed_trend(w: np.ndarray, t: np.ndarray, k: int = 2) -> np.ndarray:
    """d|omega|/dt [rad/s^2] by a centred difference over 2k steps (one-sided at the ends)."""
    a = np.abs(w)
    n = a.size
    i = np.arange(n)
    lo, hi = np.maximum(i - k, 0), np.minimum(i + k, n - 1)
    dt = t[hi] - t[lo]
    return np.where(dt > 0, (a[hi] - a[lo]) / np.where(dt > 0, dt, 1.0), 0.0)


def motoring_samples(data: Mapping[str, np.ndarray], t: np.ndarray, side: str) -> np.ndarray:
    """Samples where one side must push in its wheel's direction of motion.

    Physics, with no parameter of the model: the wheel torque is ``M domega + tau_Res``
    (eq 26) and the current has its sign (eq 36). A side's torque is certainly in its
    direction of motion when

    * it is the **outer** side of a turn (its wheel turns clearly faster than the other) and
      its speed is not falling: the sliding friction and the rolling resistance of the outer
      wheels both oppose their motion, so the outer motor always consumes (the chapter's
      Figs. 6-9: only the *inner* side brakes, in its three regimes); or
    * the vehicle goes straight and this wheel **speeds up** (> 0.5 rad/s^2): inertia and
      rolling resistance both take torque in the direction of motion.

    Plain straight travel at constant speed is not used: there the torque is the small
    rolling resistance and decelerations brake both sides.

    Parameters
    ----------
    data : mapping of ndarray (N,)
        Columns with ``omega_l`` and ``omega_r`` [rad/s].
    t : ndarray (N,)
        Time [s].
    side : {"l", "r"}
        The side judged.

    Returns
    -------
    ndarray (N,) of bool
    """
    w = data[f"omega_{side}"]
    o = data["omega_r" if side == "l" else "omega_l"]
    peak = max(float(np.max(np.abs(w))), 1e-9)
    moving = np.abs(w) > 0.05 * peak
    trend = _speed_trend(w, t)
    outer = moving & (np.abs(w) > 1.2 * np.abs(o) + 0.02 * peak) & (trend >= 0.0)
    straight = moving & (w * o > 0) & (np.abs(w - o) < 0.1 * np.abs(w + o) / 2)
    return outer | (straight & (trend > 0.5))


def _check_currents(where, data, t, magnitude: bool, repairs, line) -> None:
    for side in ("l", "r"):
        i, w = data[f"i_{side}"], data[f"omega_{side}"]
        col = f"i_{side}"
        if magnitude:
            if np.any(i < 0):
                j = int(np.flatnonzero(i < 0)[0])
                raise InputError(
                    f"{where}: line {line(j)}: column {col!r} = {i[j]:g} is negative but the log declares "
                    "'# current: magnitude' (remove that line if the current is signed)"
                )
            continue
        moving = (np.abs(w) > 0.05 * max(np.max(np.abs(w)), 1e-9)) & (np.abs(i) > 0.05 * max(np.max(np.abs(i)), 1e-9))
        # judged where this side must be motoring (outer wheel of a turn, or speeding up on a
        # straight): on arcs the inner side brakes and its current opposes its motion by design
        judged = motoring_samples(data, t, side) & moving
        n = int(judged.sum())
        if n < 20:
            continue
        agree = float(np.mean(np.sign(i[judged]) == np.sign(w[judged])))
        if agree < 0.2:
            data[col] = -i
            repairs.append(Repair(
                "current-sign", col, int(i.size), "flipped",
                f"{col} opposes its wheel's motion in {100 * (1 - agree):.0f} % of {n} samples where that side must be motoring "
                "(outer wheel of a turn, or speeding up on a straight): the log's sign convention is the opposite of "
                "'positive pushes forward'; sign flipped at all rows",
                ((float(t[0]), float(t[-1])),),
            ))
        elif agree < 0.8:
            repairs.append(Repair(
                "note", col, n, "noted",
                f"{col} agrees in sign with its wheel in only {100 * agree:.0f} % of {n} samples where that side must be motoring "
                "(outer wheel of a turn, or speeding up on a straight): its sign convention cannot be told; check the log",
            ))
        elif np.all(i >= 0) and np.mean(w[moving] < 0) > 0.1:
            repairs.append(Repair(
                "note", col, int(np.sum(moving & (w < 0))), "noted",
                f"{col} is never negative although its wheel turns backwards in {int(np.sum(moving & (w < 0)))} moving samples: "
                "if the drive reports magnitudes, add '# current: magnitude' to the log",
            ))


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
    from .fileio import atomic_write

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


__all__ = [
    "REQUIRED", "NUMERIC", "Repair", "MeasurementLog", "read_log", "read_logs", "write_log", "motoring_samples",
    "terrain_labels", "require_terrain_column",
]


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


__all__ += ["read_log_meta"]
