"""ROS bags and MCAP files as measurement logs, through a topic mapping.

Reading (``bag_columns``) puts every channel on one clock, the samples of ``omega_l``
(header stamps where the message has one, else the receive time), shifted to start at 0
(the epoch offset is kept in the metadata as ``time_offset_s``):

- measured channels are interpolated linearly between their own messages; a sample that
  falls in a hole of its channel (a step longer than ``GAP_FACTOR`` times the channel's
  median step: dropped messages) or outside the channel's time span is left empty (NaN),
  and the log format's rules apply to it (rows with an empty required column are dropped,
  an empty optional cell excludes that channel there), all reported;
- commands (``cmd_*``) are held from one message to the next (a controller holds its last
  command), empty after a hole as above;
- messages out of time order in a topic are sorted (reported), a repeated stamp keeps the
  first message (reported); a topic missing from the bag refuses for a required column and
  is reported for an optional one; a joint name in no message refuses, naming the joints
  the topic has.

The columns then pass through the CSV reader's own validation (``read_log``) on the very
log ``skidsteer convert`` writes, so a bag and its converted CSV give the same
``MeasurementLog``.

The topic mapping itself is ``bag_mapping``'s; decoding the messages, ``bag_messages``'.
"""

from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from .bag_mapping import COLUMN_ORDER, Channel, TopicMapping, load_mapping, mapping_meta
from .bag_messages import Series, read_series
from ..errors import InputError
from .log_format import GAP_FACTOR, REQUIRED, Repair
from .logs import MeasurementLog, read_log, read_log_meta, write_log
from ..params import available


def is_bag(path: str | Path) -> bool:
    """True for a ROS 1 ``.bag``, an ``.mcap`` file or a ROS 2 bag folder (``metadata.yaml``).

    Parameters
    ----------
    path : str or Path
        The file or folder to test.

    Returns
    -------
    bool
    """
    p = Path(path)
    return p.suffix in (".bag", ".mcap") or (p.is_dir() and (p / "metadata.yaml").exists())


def _clean(col: str, ch: Channel, s: Series, repairs: list[Repair]) -> tuple[np.ndarray, np.ndarray]:
    """Stamps [ns] sorted (reported) and unique (the first message of a stamp kept, reported)."""
    st = np.asarray(s.stamps, np.int64)
    v = np.asarray(s.values, float)
    back = np.diff(st) < 0
    if back.any():
        order = np.argsort(st, kind="stable")
        repairs.append(Repair("out-of-order", col, int(back.sum()), "sorted",
                              f"{int(back.sum())} message(s) of {ch.topic} are stamped earlier than the message before them: "
                              f"the {st.size} messages were sorted by stamp for {col}"))
        st, v = st[order], v[order]
    rep = np.concatenate([[False], np.diff(st) == 0])
    if rep.any():
        repairs.append(Repair("repeated-time", col, int(rep.sum()), "dropped",
                              f"{int(rep.sum())} message(s) of {ch.topic} repeat the previous message's stamp: "
                              f"the first of each stamp kept for {col}"))
        st, v = st[~rep], v[~rep]
    return st, v


def _onto(t: np.ndarray, ts: np.ndarray, v: np.ndarray, ch: Channel) -> tuple[np.ndarray, int]:
    """Channel samples (ts [s], v) on the clock t [s]; NaN outside its span and in its holes.
    Returns the values and how many samples fell into holes."""
    ok = ~np.isnan(v)
    ts, v = ts[ok], v[ok]
    n = ts.size
    if n == 0:
        return np.full(t.size, np.nan), 0
    j = np.searchsorted(ts, t, side="right") - 1  # the last message at or before t
    valid = j >= 0
    if not ch.hold:
        valid &= t <= ts[-1]  # never extrapolated
    jc = np.clip(j, 0, n - 1)
    exact = valid & (ts[jc] == t)
    hole = np.zeros(t.size, bool)
    if n >= 2:
        med = float(np.median(np.diff(ts)))
        # a command held too long, or a measurement bridged across missing messages
        span = t - ts[jc] if ch.hold else ts[np.minimum(jc + 1, n - 1)] - ts[jc]
        hole = valid & ~exact & (span > GAP_FACTOR * med)
    if ch.hold:
        out = np.where(valid, v[jc], np.nan)
    else:
        vi = np.unwrap(v) if ch.angle == "yaw" else v
        out = np.where(valid, np.interp(t, ts, vi), np.nan)
    out[hole] = np.nan
    return out, int(hole.sum())


def bag_columns(bag: str | Path, mapping: TopicMapping | str | Path, progress: Any = None) -> tuple[dict[str, np.ndarray], dict[str, str], list[Repair]]:
    """The measurement-log columns of a bag, on the clock of ``omega_l``.

    Parameters
    ----------
    bag : str or Path
        ROS 1 ``.bag``, ``.mcap`` file or ROS 2 bag folder (sqlite3 or MCAP storage).
    mapping : TopicMapping, or its name or file
        Which topic and field each column comes from.
    progress : callable(int), optional
        Called with the number of messages read, every 5000.

    Returns
    -------
    columns : dict of ndarray (N,)
        ``t`` [s] from 0, and every mapped column in SI units (NaN where not known).
    meta : dict of str
        ``# key: value`` lines of the log (vehicle, terrain, current, source, time_offset_s).
    repairs : list of Repair
        What the conversion did (sorting, repeated stamps, holes, missing optional topics).
    """
    bag = Path(bag)
    m = mapping if isinstance(mapping, TopicMapping) else load_mapping(mapping)
    series, repairs, stamp_kind = read_series(bag, m, progress)
    base = m.channels["omega_l"]
    st0, _ = _clean("omega_l", base, series["omega_l"], [])
    if st0.size < 3:
        raise InputError(f"{bag}: topic {base.topic} has {st0.size} distinct stamp(s); at least 3 are needed")
    t0 = int(st0[0])
    t = (st0 - t0) / 1e9  # integers first: an epoch in float64 s would lose the microseconds
    cols: dict[str, np.ndarray] = {"t": t}
    for col in COLUMN_ORDER[1:]:
        if col not in series:
            continue
        ch = m.channels[col]
        if not series[col].stamps:
            repairs.append(Repair("missing-topic", col, 0, "noted", f"topic {ch.topic} has no messages: column {col} not logged"))
            continue
        st, v = _clean(col, ch, series[col], repairs)
        vals, holes = _onto(t, (st - t0) / 1e9, v, ch)
        if st.size >= 2 and col != "omega_l" and np.median(np.diff(st)) > 2.0 * np.median(np.diff(st0)):
            rate, base_rate = 1e9 / float(np.median(np.diff(st))), 1e9 / float(np.median(np.diff(st0)))
            repairs.append(Repair("note", col, int(st.size), "noted",
                                  f"{col} comes at {rate:.3g} Hz from {ch.topic}, the clock ({base.topic}) at {base_rate:.3g} Hz: "
                                  f"{'held' if ch.hold else 'interpolated linearly'} between its messages"))
        if holes:
            repairs.append(Repair("gap", col, holes, "excluded",
                                  f"{holes} sample(s) of {col} fall in holes of {ch.topic} (no message within "
                                  f"{GAP_FACTOR} x its median step): left empty, the log format's rules apply there"))
        if col in REQUIRED and np.isnan(vals).all():
            # every value NaN (or none on the clock's span): refused here, before `convert`
            # writes rows of empty cells (an optional one is "not logged" in the reader)
            raise InputError(f"{bag}: channel {col} ({ch.topic} {ch.field}) is NaN in every message on the clock's span: "
                             "nothing was logged there (check the mapping's field and joints)")
        if col in REQUIRED and not np.any(vals[np.isfinite(vals)]):
            raise InputError(f"{bag}: channel {col} ({ch.topic} {ch.field}) is 0 in every message: nothing was measured there "
                             "(check the mapping's field and joints); the log reader refuses a required column of zeros")
        cols[col] = vals
    meta = dict(m.meta)
    meta["source"] = f"{bag.name} via topic mapping {m.name} (clock: {base.topic}, {stamp_kind['omega_l']})"
    meta["time_offset_s"] = f"{t0 / 1e9:.9f}"
    return cols, meta, repairs


def read_bag(bag: str | Path, mapping: TopicMapping | str | Path, *, vehicle: Any = None, progress: Any = None) -> MeasurementLog:
    """A bag as a :class:`~skidsteer.model.measurement.logs.MeasurementLog`.

    It is the same object the CSV reader returns for the log ``convert_bag`` writes (its
    validation, repairs first).

    Parameters
    ----------
    bag : str or Path
        ROS 1 ``.bag``, ``.mcap`` file or ROS 2 bag folder.
    mapping : TopicMapping, or its name or file
        The topic mapping: which topics and fields give the log's columns.
    vehicle : Vehicle, optional
        See ``read_log``.
    progress : callable(int), optional
        Called with the number of messages read, every 5000.

    Returns
    -------
    MeasurementLog
        With the conversion's repairs before the reader's.

    Raises
    ------
    InputError
        One line naming the bag (and the converted log's line for a refusal of the CSV rules).
    """
    m = mapping if isinstance(mapping, TopicMapping) else load_mapping(mapping)
    cols, meta, repairs = bag_columns(bag, m, progress)
    with tempfile.TemporaryDirectory(prefix="skidsteer-bag-") as tmp:
        csv = Path(tmp) / f"{Path(bag).stem or 'bag'}.csv"
        write_log(csv, cols, meta)
        try:
            log = read_log(csv, vehicle=vehicle)
        except InputError as e:
            raise InputError(str(e).replace(str(csv), f"{bag} (as converted with mapping {m.name}: `skidsteer convert` writes that log)")) from None
    return dataclasses.replace(log, path=str(bag), repairs=tuple(repairs) + log.repairs)


def convert_bag(bag: str | Path, mapping: TopicMapping | str | Path, out: str | Path, progress: Any = None) -> dict[str, Any]:
    """Write a bag as a measurement log (atomically, ``logs.write_log``).

    Parameters
    ----------
    bag : str or Path
        ROS 1 ``.bag``, ``.mcap`` file or ROS 2 bag folder.
    mapping : TopicMapping, or its name or file
        The topic mapping: which topics and fields give the log's columns.
    out : str or Path
        The log to write.
    progress : callable(int), optional
        Called with the number of messages read, every 5000.

    Returns
    -------
    dict
        The report: ``bag``, ``mapping``, ``out``, ``rows``, ``columns``, ``meta``, ``repairs``.
    """
    m = mapping if isinstance(mapping, TopicMapping) else load_mapping(mapping)
    cols, meta, repairs = bag_columns(bag, m, progress)
    written = write_log(out, cols, meta)
    return {"bag": str(bag), "mapping": m.name, "out": written, "rows": int(cols["t"].size),
            "columns": list(cols), "meta": meta, "repairs": [r.to_dict() for r in repairs]}


def read_any_log(path: str | Path, mapping: str | Path | None = None, *, vehicle: Any = None, progress: Any = None) -> MeasurementLog:
    """A measurement log from a CSV file, or from a ROS bag / MCAP file through a topic mapping.

    Parameters
    ----------
    path : str or Path
        A CSV log (``docs/measurement-log.md``), a ROS 1 ``.bag``, an ``.mcap`` file or a
        ROS 2 bag folder.
    mapping : str or Path, optional
        The topic mapping (an embedded name or a TOML file); required for a bag.
    vehicle : Vehicle, optional
        Checks the wheel speeds against its top speed.
    progress : object, optional
        A CSV log's reading progress (``read_log``'s ``progress``).

    Returns
    -------
    MeasurementLog
    """
    if is_bag(path):
        return read_bag(path, require_mapping(path, mapping), vehicle=vehicle)
    return read_log(path, vehicle=vehicle, progress=progress)


def require_mapping(path: str | Path, mapping: str | Path | None) -> str | Path:
    """``mapping``, or an ``InputError`` (``param="mapping"``) saying that the bag ``path`` needs one.

    Parameters
    ----------
    path : str or Path
        The bag, named in the error.
    mapping : str or Path or None
        The topic mapping (a name or a file), if any.

    Returns
    -------
    str or Path
        ``mapping`` itself.

    Raises
    ------
    InputError
        When ``mapping`` is empty or ``None``.
    """
    if not mapping:
        raise InputError(f"{path}: a ROS bag needs `mapping` NAME|FILE (embedded: {', '.join(available('mappings'))})", param="mapping")
    return mapping


def any_log_meta(path: str | Path, mapping: str | Path | None = None) -> dict[str, str]:
    """The metadata of a log without reading its rows.

    A CSV's ``# key: value`` lines, or what a bag's mapping says (vehicle, terrain, current).

    Parameters
    ----------
    path : str or Path
        A CSV log or a bag.
    mapping : str or Path, optional
        The topic mapping; required for a bag.

    Returns
    -------
    dict of str to str
        Metadata key to value.
    """
    return mapping_meta(require_mapping(path, mapping)) if is_bag(path) else read_log_meta(path)


__all__ = ["is_bag", "bag_columns", "read_bag", "convert_bag", "read_any_log", "require_mapping", "any_log_meta"]
