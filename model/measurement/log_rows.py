"""The bad-data rules on a log's rows (``logs``' table): rows with an empty required cell
dropped, time order enforced and repeated stamps dropped, gaps splitting the log into
segments, empty optional cells and a disagreeing ``rate_hz`` noted, and a required channel
that logged nothing refused. Each repair is a ``Repair`` with the time ranges it touched."""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ..errors import InputError
from .log_format import GAP_FACTOR, NUMERIC, REQUIRED, Repair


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


def _fill_nan_time(t: np.ndarray) -> np.ndarray:
    ok = np.isfinite(t)
    if ok.all() or not ok.any():
        return t
    i = np.arange(t.size)
    return np.interp(i, i[ok], t[ok])


def nan_required_rows(where: str, data: Mapping[str, np.ndarray], repairs: list[Repair]) -> np.ndarray:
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


def check_dead_channels(where: str, data: Mapping[str, np.ndarray]) -> None:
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


def rows_in_time_order(where: str, data: Mapping[str, np.ndarray], labels: Mapping[str, tuple[str, ...]], keep: np.ndarray,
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


def split_segments(t: np.ndarray, idx: np.ndarray, nan_req: np.ndarray, repairs: list[Repair]) -> tuple[tuple[tuple[int, int], ...], float]:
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


def note_rate(meta: Mapping[str, str], med: float, repairs: list[Repair]) -> None:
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


def note_nan_cells(data: Mapping[str, np.ndarray], t: np.ndarray, repairs: list[Repair]) -> None:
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
