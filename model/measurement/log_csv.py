"""The CSV text of a measurement log (``docs/measurement-log.md``): its encoding, its
``# key: value`` metadata and header, its rows and its cells as numbers, each refused in one
line naming the file, the line and the column when it breaks the format."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Callable, Iterator, Mapping, Sequence

import numpy as np

from ..errors import InputError
from .log_format import LABELS, NUMERIC, REQUIRED, UNITS


def _parse_number(cell: str) -> float:
    s = cell.strip()
    if s == "":
        return math.nan
    low = s.lower()
    if low in ("nan", "na", "null", "none"):
        return math.nan
    return float(s)  # ValueError for text; 'inf' parses


def read_text(path: Path) -> str:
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


def split_header(where: str, text: str) -> tuple[dict[str, str], list[str], int, Iterator[list[str]]]:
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


def read_rows(where: str, reader: Iterator[list[str]], header: Sequence[str], header_line: int,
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


def parse_columns(where: str, header: Sequence[str], cols: Mapping[str, list[str]], line_arr: np.ndarray,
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


def current_is_magnitude(where: str, meta: Mapping[str, str]) -> bool:
    """True when the metadata says ``current: magnitude`` (default ``signed``); refuses any
    other word."""
    mag_raw = meta.get("current", "signed").strip().lower()
    mag_word = mag_raw.split()[0].strip("(),;") if mag_raw else "signed"
    if mag_word not in ("signed", "magnitude"):
        raise InputError(f"{where}: metadata 'current: {meta['current']}' must be 'signed' or 'magnitude'")
    return mag_word == "magnitude"
