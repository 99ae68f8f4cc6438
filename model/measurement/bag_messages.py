"""The messages of a ROS bag decoded into each mapped channel's samples: the typestore with
the mapping's vendor types, a field path into a message (``twist.linear.x``,
``measured_currents[1]``, a ratio ``a / b``, a quaternion's roll, pitch or yaw, joints of a
``JointState`` averaged), and the stamp of each sample (header or receive time). A topic,
joint or field the bag does not have is refused in one line naming it."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .bag_mapping import Channel, TopicMapping
from ..errors import InputError
from .log_format import REQUIRED, Repair


def typestore_for(mapping: TopicMapping) -> Any:
    """ROS 2 Humble's types plus the mapping's vendor types (from their ``.msg`` text).

    Parameters
    ----------
    mapping : TopicMapping
        The topic mapping (its vendor message definitions).

    Returns
    -------
    rosbags typestore

    Raises
    ------
    InputError
        For a vendor type whose ``.msg`` text does not parse.
    """
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    for name, text in mapping.types.items():
        try:
            ts.register(get_types_from_msg(text, name))
        except Exception as e:  # rosbags raises its own parse errors
            first = next((ln.strip() for ln in str(e).splitlines() if ln.strip()), type(e).__name__)
            raise InputError(f"{mapping.source}: types.{name!r}: not a valid .msg definition: {first[:160]}") from None
    return ts


@dataclass
class Series:
    """One channel's samples in bag order: stamp [ns] and value."""

    stamps: list[int] = field(default_factory=list)
    values: list[float] = field(default_factory=list)
    receive: int = 0  # messages stamped by their receive time
    lacking: int = 0  # messages without this channel's joints


def _path_get(msg: Any, dotted: str, ch: Channel) -> Any:
    obj = msg
    for part in dotted.split("."):
        part, _, index = part.partition("[")  # "measured_currents[1]": one element of an array
        try:
            obj = getattr(obj, part)
            if index:
                k = int(index.rstrip("]"))
                if k >= len(obj):
                    raise InputError(f"topic {ch.topic} ({ch.msgtype}): {part} has {len(obj)} values, no [{k}] for channel {ch.column}")
                obj = obj[k]
        except AttributeError:
            names = [f.name for f in dataclasses.fields(obj) if not f.name.startswith("__")] if dataclasses.is_dataclass(obj) else []
            raise InputError(
                f"topic {ch.topic} ({ch.msgtype}): no field {dotted!r} for channel {ch.column} "
                f"({part!r} missing; fields there: {', '.join(names) or 'none'})"
            ) from None
    return obj


def _quat_angle(q: Any, which: str) -> float:
    x, y, z, w = float(q.x), float(q.y), float(q.z), float(q.w)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not n > 0:
        return math.nan  # an all-zero quaternion: orientation not given
    x, y, z, w = x / n, y / n, z / n, w / n
    if which == "roll":
        return math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    if which == "pitch":
        return math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def channel_value(msg: Any, ch: Channel) -> float:
    """The channel's value in one message, in SI units with its sign: the mean of its joints, a
    ratio (infinite for a zero denominator: straight), a quaternion's angle [rad] (NaN for an
    IMU without orientation, REP 145) or a field; NaN for a joint state without velocities."""
    if ch.joints:
        names = list(msg.name)
        arr = np.asarray(_path_get(msg, ch.field, ch), float)
        if arr.size < len(names):
            return math.nan  # no velocities in this message
        idx = [names.index(j) for j in ch.joints]
        return float(np.mean(arr[idx])) * ch.scale
    if "/" in ch.field:
        num, den = (s.strip() for s in ch.field.split("/", 1))
        a, b = float(_path_get(msg, num, ch)), float(_path_get(msg, den, ch))
        if b == 0.0:
            return math.inf  # no yaw rate commanded: straight
        return a / b * ch.scale
    v = _path_get(msg, ch.field, ch)
    if ch.angle:
        cov = getattr(msg, "orientation_covariance", None)
        if cov is not None and len(cov) and float(cov[0]) == -1.0:
            return math.nan  # REP 145: this IMU gives no orientation
        return _quat_angle(v, ch.angle) * ch.scale
    return float(v) * ch.scale


def channel_stamp(msg: Any, receive_ns: int, ch: Channel) -> tuple[int, bool]:
    """The sample's stamp [ns] and whether it is the receive time: the header stamp unless the
    channel asks for the receive time, or the message has none (a zero stamp is none)."""
    if ch.stamp != "receive":
        h = getattr(msg, "header", None)
        st = getattr(h, "stamp", None)
        if st is not None:
            ns = int(st.sec) * 1_000_000_000 + int(st.nanosec)
            if ns > 0:
                return ns, False
        if ch.stamp == "header":
            raise InputError(f"topic {ch.topic}: channel {ch.column} asks for header stamps but the message has none (or zero); use stamp = \"auto\"")
    return int(receive_ns), True


def read_series(bag: Path, mapping: TopicMapping, progress: Any = None) -> tuple[dict[str, Series], list[Repair], dict[str, str]]:
    """Every mapped channel's samples in the bag, in bag order.

    Parameters
    ----------
    bag : Path
        ROS 1 ``.bag``, ``.mcap`` file or ROS 2 bag folder.
    mapping : TopicMapping
        Which topic and field each column comes from.
    progress : callable(int), optional
        Called with the number of messages read, every 5000.

    Returns
    -------
    series : dict of str to Series
        Each column's stamps [ns] and values (SI units); a missing optional topic's columns
        are left out.
    repairs : list of Repair
        Missing optional topics and messages lacking a channel's joints.
    stamp_kind : dict of str to str
        How each column is stamped (header stamps, receive time or both).

    Raises
    ------
    InputError
        One line naming the bag for a bag that does not open, a missing required topic, a
        type other than the mapping's, an undecodable message or a joint in no message.
    """
    from rosbags.highlevel import AnyReader

    where = str(bag)
    if not bag.exists():
        raise InputError(f"{where}: no such file or bag folder")
    ts = typestore_for(mapping)
    series = {c: Series() for c in mapping.channels}
    repairs: list[Repair] = []
    by_topic = mapping.topics()
    try:
        reader = AnyReader([bag], default_typestore=ts)
        reader.open()
    except Exception as e:  # rosbags' reader errors: not a bag, unknown storage, ...
        raise InputError(f"{where}: cannot open as a ROS bag / MCAP file: {e}") from None
    try:
        present = _topics_present(where, reader, mapping, series, repairs)
        conns = [c for c in reader.connections if c.topic in by_topic and c.topic in present]
        n = 0
        for conn, t_recv, raw in reader.messages(connections=conns):
            try:
                msg = reader.deserialize(raw, conn.msgtype)
            except Exception as e:
                raise InputError(f"{where}: topic {conn.topic}: cannot decode a {conn.msgtype} message ({e}); give its .msg text in the mapping's [types]") from None
            for ch in by_topic[conn.topic]:
                s = series.get(ch.column)
                if s is None:
                    continue
                if ch.joints and not set(ch.joints) <= set(msg.name):
                    s.lacking += 1  # a partial joint state: this message says nothing of this side
                    continue
                try:
                    val = channel_value(msg, ch)
                    ns, recv = channel_stamp(msg, t_recv, ch)
                except InputError as e:
                    raise InputError(f"{where}: {e}") from None
                s.stamps.append(ns)
                s.values.append(val)
                s.receive += recv
            n += 1
            if progress is not None and n % 5000 == 0:
                progress(n)
    except InputError:
        raise
    except Exception as e:  # a corrupt chunk, an unreadable index, ...
        raise InputError(f"{where}: cannot read the bag: {type(e).__name__}: {e}") from None
    finally:
        reader.close()
    _check_joints(bag, mapping, series, ts, repairs)
    stamp_kind = {col: ("receive time" if s.receive == len(s.stamps) else "header stamps" if s.receive == 0 else "header stamps and receive time") for col, s in series.items()}
    return series, repairs, stamp_kind


def _topics_present(where: str, reader: Any, mapping: TopicMapping, series: dict[str, Series], repairs: list[Repair]) -> dict[str, str]:
    """The bag's topics and their types; a mapped topic the bag lacks refuses for a required
    column, and is noted (its columns dropped from ``series``) for an optional one; a type
    other than the mapping's refuses."""
    present = {c.topic: c.msgtype for c in reader.connections}
    for topic, chans in mapping.topics().items():
        if topic not in present:
            cols = ", ".join(c.column for c in chans)
            req = [c.column for c in chans if c.column in REQUIRED]
            if req:
                raise InputError(f"{where}: topic {topic} (log column(s) {cols}) is not in the bag; its topics: {', '.join(sorted(present)) or 'none'}")
            repairs.append(Repair("missing-topic", ",".join(c.column for c in chans), 0, "noted",
                                  f"topic {topic} is not in the bag: column(s) {cols} not logged"))
            for c in chans:
                series.pop(c.column)
            continue
        if present[topic] != chans[0].msgtype:
            raise InputError(f"{where}: topic {topic} has type {present[topic]} in the bag, the mapping {mapping.name} says {chans[0].msgtype}")
    return present


def _check_joints(bag: Path, mapping: TopicMapping, series: Mapping[str, Series], ts: Any, repairs: list[Repair]) -> None:
    """A channel whose joints are in none of its topic's messages refuses (naming the joints
    there), a required column without messages refuses; messages lacking a channel's joints
    are noted."""
    where = str(bag)
    for col, s in series.items():
        ch = mapping.channels[col]
        if not s.stamps:
            if ch.joints and s.lacking:
                raise InputError(
                    f"{where}: topic {ch.topic}: joint(s) {', '.join(ch.joints)} of column {col} are in none of its "
                    f"{s.lacking} messages; {_joint_hint(bag, ch, ts)}"
                )
            if col in REQUIRED:
                raise InputError(f"{where}: topic {ch.topic} has no messages for the required column {col}")
        elif s.lacking:
            repairs.append(Repair("nan-cells", col, s.lacking, "excluded",
                                  f"{s.lacking} message(s) of {ch.topic} lack joint(s) {', '.join(ch.joints)}: not used for {col}"))


def _joint_hint(bag: Path, ch: Channel, ts: Any) -> str:
    from rosbags.highlevel import AnyReader

    with AnyReader([bag], default_typestore=ts) as r:
        for conn, _, raw in r.messages(connections=[c for c in r.connections if c.topic == ch.topic]):
            return f"joint names there: {', '.join(r.deserialize(raw, conn.msgtype).name) or 'none'} (fix joints in the mapping)"
    return "the topic has no messages"


__all__ = ["typestore_for", "read_series"]
