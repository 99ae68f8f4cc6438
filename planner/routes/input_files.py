"""The user's plain input files read with errors that name the file, line and column: tables
with a header (CSV or whitespace-separated: trajectories, waypoints) and JSON files (plans,
profiles), for ``check``, ``profile`` and the path readers.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from skidsteer.model.errors import InputError


def read_columns(path: str | Path, required: Sequence[str], optional: Sequence[str] = (), *, text_columns: Sequence[str] = ()) -> dict[str, Any]:
    """Read a CSV or whitespace-separated table with a header naming its columns.

    This reads the generic trajectory tables that ``check`` and the waypoint readers take
    (``t, v, radius``; ``t, x, y``; ``x, y`` ...: any columns in any order, comma- or
    whitespace-separated, ``inf`` allowed), not the measurement-log format
    (``docs/measurement-log.md``), which ``model.logs.read_log`` reads with its metadata
    schema, units and repairs.

    Parameters
    ----------
    path : str or Path
    required, optional : sequence of str
        Column names (lower case) that must / may be present.
    text_columns : sequence of str
        Columns returned (when present) as lists of strings rather than parsed as numbers.

    Returns
    -------
    dict
        One float array of shape (N,) per present numeric column (a list of strings per
        text column), plus ``"_meta"`` (the ``# key: value`` lines) and ``"_rows"`` (the
        1-based line number of each row).

    Raises
    ------
    InputError
        An unreadable or empty file, a missing header or column, a row of the wrong width,
        or an empty, NaN or non-numeric cell (naming the file, line and column).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")  # a byte-order mark before the header is not part of it
    except FileNotFoundError:
        raise InputError(f"{p}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{p}: cannot read: {e}") from None
    meta: dict[str, str] = {}
    body: list[tuple[int, str]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped.startswith("#"):
            k, colon, v = stripped.lstrip("#").partition(":")
            if colon:
                meta[k.strip()] = v.strip()
        elif stripped:
            body.append((lineno, stripped))
    if not body:
        raise InputError(f"{p}: empty file (no header, no rows)")
    # the header decides the separator: commas (the csv module, quoting and all) or blanks
    if "," in body[0][1]:
        cells = [[c.strip() for c in row] for row in csv.reader(line for _, line in body)]
    else:
        cells = [line.split() for _, line in body]
    header_line, header = body[0][0], cells[0]
    names = [h.lower() for h in header]
    try:
        [float(h) for h in header]
    except ValueError:
        pass  # a cell that is not a number: a header
    else:
        raise InputError(f"{p}: line {header_line}: the first line must be a header naming the columns ({', '.join(required)})")
    missing = [c for c in required if c not in names]
    if missing:
        raise InputError(f"{p}: missing column(s) {', '.join(missing)} (header has {', '.join(header)})")
    rows = [ln for ln, _ in body[1:]]
    for lineno, row in zip(rows, cells[1:]):
        if len(row) != len(names):
            raise InputError(f"{p}: line {lineno}: {len(row)} cells but the header has {len(names)} columns")
    data: dict[str, Any] = {"_meta": meta, "_rows": rows}
    for c in dict.fromkeys(c for c in (*required, *optional, *text_columns) if c in names):
        col = [row[names.index(c)] for row in cells[1:]]
        data[c] = col if c in text_columns else _numeric_column(p, c, col, rows)
    return data


def _numeric_column(p: Path, name: str, col: list[str], rows: list[int]) -> np.ndarray:
    """A column's cells as floats (numpy parses them; a failure is located for the message)."""
    try:
        vals = np.array(col, dtype=float)
    except ValueError:
        for lineno, cell in zip(rows, col):
            if cell == "":
                raise InputError(f"{p}: line {lineno}: column {name!r} is empty") from None
            try:
                float(cell)
            except ValueError:
                raise InputError(f"{p}: line {lineno}: column {name!r}: {cell!r} is not a number") from None
        raise
    bad = np.flatnonzero(np.isnan(vals))
    if bad.size:
        raise InputError(f"{p}: line {rows[bad[0]]}: column {name!r} is NaN")
    return vals


def load_json(path: str | Path) -> Any:
    """A JSON file's content.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Any

    Raises
    ------
    InputError
        A missing, unreadable or invalid file.
    """
    p = Path(path)
    try:
        with open(p, encoding="utf-8") as fh:
            return json.load(fh)
    except FileNotFoundError:
        raise InputError(f"{p}: no such file") from None
    except json.JSONDecodeError as e:
        raise InputError(f"{p}: not valid JSON: {e}") from None
    except OSError as e:
        raise InputError(f"{p}: cannot read: {e.strerror}") from None


def table_columns(path: Path) -> list[str]:
    """The lower-case column names of a table's header (the first line not a comment).

    Parameters
    ----------
    path : Path
        A CSV or whitespace-separated table.

    Returns
    -------
    list of str
        Empty when the file has no header line.
    """
    for line in path.read_text(encoding="utf-8-sig", errors="replace").splitlines():
        s = line.strip()
        if s and not s.startswith("#"):
            return [c.strip() for c in s.lower().replace("\t", ",").replace(" ", ",").split(",") if c.strip()]
    return []


__all__ = ["read_columns", "load_json", "table_columns"]
