"""ROS bags and MCAP files as measurement logs, through a topic mapping.

A *topic mapping* (TOML, ``scenarios/mappings/*.toml`` or a user's file) says, for each
column of the measurement log (``docs/measurement-log.md``), which topic, message type and
field it comes from, in which unit and with which sign::

    name = "husky-a200"
    vehicle = "husky-a200"          # written as '# vehicle' (optional)
    terrain = "asphalt"             # '# terrain' (optional)
    current = "magnitude"           # '# current' (signed, the default, or magnitude)
    [channels.omega_l]              # one table per log column
    topic = "/joint_states"
    type = "sensor_msgs/msg/JointState"
    joints = ["front_left_wheel", "rear_left_wheel"]   # JointState: averaged
    field = "velocity"              # dotted path into the message ("twist.linear.x")
    unit = "rad/s"                  # a unit of the column's quantity (UNITS_BY_COLUMN)
    sign = 1                        # +1 or -1 (the log's conventions: positive forward, ...)
    stamp = "auto"                  # header stamp where present, else receive time
    [channels.cmd_radius]
    field = "linear.x / angular.z"  # a ratio: v / omega, infinite (straight) when omega = 0
    [channels.pitch]
    field = "orientation"; angle = "pitch"    # a quaternion: roll, pitch or yaw of it
    [types]                         # vendor message definitions, .msg text
    "husky_msgs/msg/HuskyStatus" = "std_msgs/Header header ..."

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
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .errors import InputError
from .logs import GAP_FACTOR, REQUIRED, MeasurementLog, Repair, read_log, read_log_meta, write_log
from .validate import known_keys, number

COLUMN_ORDER = ("t", "omega_l", "omega_r", "i_l", "i_r", "u_l", "u_r", "cmd_v", "cmd_radius", "x", "y", "heading", "pitch", "roll")
UNIT_SCALE = {
    "rad/s": 1.0, "rpm": 2.0 * math.pi / 60.0, "deg/s": math.pi / 180.0,
    "A": 1.0, "mA": 1e-3, "V": 1.0, "mV": 1e-3,
    "m/s": 1.0, "km/h": 1.0 / 3.6, "mm/s": 1e-3,
    "m": 1.0, "mm": 1e-3, "cm": 1e-2, "rad": 1.0, "deg": math.pi / 180.0,
}
ANGLES = ("roll", "pitch", "yaw")
#: the units each log column may be given in (its physical quantity); the factor to SI is
#: UNIT_SCALE's. A wheel speed given as a surface speed (m/s, km/h, mm/s) needs the wheel
#: radius (``wheel_radius_m`` in the mapping, else the mapping's vehicle's ``r``).
_ANGULAR_SPEED = ("rad/s", "rpm", "deg/s")
_SPEED = ("m/s", "km/h", "mm/s")
_LENGTH = ("m", "cm", "mm")
_ANGLE = ("rad", "deg")
UNITS_BY_COLUMN: dict[str, tuple[str, ...]] = {
    "omega_l": _ANGULAR_SPEED + _SPEED, "omega_r": _ANGULAR_SPEED + _SPEED,
    "i_l": ("A", "mA"), "i_r": ("A", "mA"), "u_l": ("V", "mV"), "u_r": ("V", "mV"),
    "cmd_v": _SPEED, "cmd_radius": _LENGTH, "x": _LENGTH, "y": _LENGTH,
    "heading": _ANGLE, "pitch": _ANGLE, "roll": _ANGLE,
}
_QUANTITY = {"omega_l": "a wheel speed", "omega_r": "a wheel speed", "i_l": "a current", "i_r": "a current",
             "u_l": "a voltage", "u_r": "a voltage", "cmd_v": "a speed", "cmd_radius": "a radius",
             "x": "a position", "y": "a position", "heading": "an angle", "pitch": "an angle", "roll": "an angle"}
_KEYS = {"name", "description", "source", "vehicle", "terrain", "current", "channels", "types", "wheel_radius_m", "namespace"}
_CHANNEL_KEYS = {"topic", "type", "field", "joints", "unit", "sign", "angle", "stamp"}


@dataclass(frozen=True)
class Channel:
    """Where one log column comes from.

    Attributes
    ----------
    column : str
        Log column (``omega_l``, ``i_r``, ``cmd_radius``, ...).
    topic : str
        The topic it is read from.
    msgtype : str
        Its message type, ``pkg/msg/Type``.
    field : str
        Dotted path into the message; ``"a / b"`` is the ratio of two paths.
    joints : tuple of str
        For ``sensor_msgs/msg/JointState``: the joints averaged into this column.
    scale : float
        Unit factor to SI times the sign.
    angle : str or None
        ``roll``, ``pitch`` or ``yaw`` of the quaternion at ``field``.
    stamp : str
        ``auto`` (header stamp where present), ``header`` or ``receive``.
    """

    column: str
    topic: str
    msgtype: str
    field: str
    joints: tuple[str, ...] = ()
    scale: float = 1.0
    angle: str | None = None
    stamp: str = "auto"

    @property
    def hold(self) -> bool:
        """Commands are held between messages; measurements are interpolated."""
        return self.column.startswith("cmd_")


@dataclass(frozen=True)
class TopicMapping:
    """A parsed topic mapping (see the module docstring).

    Attributes
    ----------
    name : str
        The mapping's name.
    source : str
        Where it was read from (a file, or ``<mapping>``).
    channels : mapping of str to Channel
        Each log column's source.
    types : mapping of str to str
        Vendor message definitions (``.msg`` text) by type name.
    meta : mapping of str to str
        The log metadata it gives: ``vehicle``, ``terrain``, ``current``.
    """

    name: str
    source: str
    channels: Mapping[str, Channel]
    types: Mapping[str, str] = field(default_factory=dict)
    meta: Mapping[str, str] = field(default_factory=dict)

    def topics(self) -> dict[str, list[Channel]]:
        """The channels read from each topic."""
        out: dict[str, list[Channel]] = {}
        for c in self.channels.values():
            out.setdefault(c.topic, []).append(c)
        return out


def load_mapping(name_or_path: str | Path) -> TopicMapping:
    """An embedded mapping by name (``husky-a200``, ``generic-diff-drive``) or a TOML file.

    A mapping whose topics start with ``{namespace}`` (a namespaced robot, such as
    Clearpath's ROS 2 ``/a200_0000/platform/...``) takes the robot's namespace after an
    ``@``: ``clearpath-a200@/a200_0421`` (default: the mapping's ``namespace`` key).

    Parameters
    ----------
    name_or_path : str or Path
        The mapping's name or file, optionally ``@NAMESPACE``.

    Returns
    -------
    TopicMapping

    Raises
    ------
    InputError
        One line naming the file and the field for anything malformed.
    """
    from . import params as P

    text, ns = str(name_or_path), None
    if "@" in text and not Path(text).exists():
        text, ns = text.rsplit("@", 1)
    path = P.resolve("mappings", text)
    return mapping_from_dict(with_namespace(P.read_toml(path), ns, path), path)


def with_namespace(data: Mapping[str, Any], namespace: str | None, where: str | Path) -> dict[str, Any]:
    """A mapping table with ``{namespace}`` in its topics replaced (``namespace``, else the
    table's ``namespace`` key).

    Parameters
    ----------
    data : mapping
        The parsed mapping TOML.
    namespace : str, optional
        The robot's namespace (``/a200_0421``); ``""`` or ``/`` for none.
    where : str or Path
        The mapping, named in errors.

    Returns
    -------
    dict
    """
    ns = data.get("namespace") if namespace is None else namespace
    chans = data.get("channels")
    uses = isinstance(chans, Mapping) and any(isinstance(c, Mapping) and "{namespace}" in str(c.get("topic", "")) for c in chans.values())
    if not uses:
        if namespace:
            raise InputError(f"{where}: its topics take no namespace; drop '@{namespace}'")
        return dict(data)
    if not isinstance(ns, str):
        raise InputError(f"{where}: its topics start with {{namespace}}: give the robot's namespace as MAPPING@/NAMESPACE")
    ns = "/" + ns.strip().strip("/") if ns.strip().strip("/") else ""
    if any(c.isspace() for c in ns) or "//" in ns:
        raise InputError(f"{where}: namespace {ns!r} is not a ROS namespace (/a200_0000)")
    out = dict(data)
    out["channels"] = {k: ({**c, "topic": str(c["topic"]).replace("{namespace}", ns)} if isinstance(c, Mapping) and "topic" in c else c)
                       for k, c in chans.items()}
    return out


def mapping_from_dict(data: Mapping[str, Any], path: str | Path = "<mapping>") -> TopicMapping:
    """Validate a mapping table (see the module docstring).

    Parameters
    ----------
    data : mapping
        The parsed TOML table.
    path : str or Path
        Where it comes from, for messages.

    Returns
    -------
    TopicMapping

    Raises
    ------
    InputError
        One line naming the file and the field for anything malformed.
    """
    where = str(path)
    known_keys(data, _KEYS, where)
    chans = data.get("channels")
    if not isinstance(chans, Mapping) or not chans:
        raise InputError(f"{where}: no [channels.NAME] tables; the log needs at least {', '.join(REQUIRED[1:])}")
    out: dict[str, Channel] = {}
    for col, c in chans.items():
        w = f"{where}: channels.{col}"
        if col not in COLUMN_ORDER or col == "t":
            raise InputError(f"{w}: not a log column; known: {', '.join(COLUMN_ORDER[1:])}")
        if not isinstance(c, Mapping):
            raise InputError(f"{w}: must be a table")
        known_keys(c, _CHANNEL_KEYS, w)
        for k in ("topic", "type", "field"):
            if not isinstance(c.get(k), str) or not c[k].strip():
                raise InputError(f"{w}: {k} must be a non-empty string")
        joints = c.get("joints", [])
        if not isinstance(joints, list) or not all(isinstance(j, str) for j in joints):
            raise InputError(f"{w}: joints must be a list of joint names")
        if c["type"].endswith("JointState") and not joints:
            raise InputError(f"{w}: a sensor_msgs/msg/JointState channel needs joints = [names]")
        angle = c.get("angle")
        if angle is not None and angle not in ANGLES:
            raise InputError(f"{w}: angle {angle!r} must be one of {', '.join(ANGLES)}")
        unit = c.get("unit", "rad" if angle else None)
        if unit not in UNIT_SCALE:
            raise InputError(f"{w}: unit {unit!r} unknown; known: {', '.join(UNIT_SCALE)}")
        scale = _unit_scale(data, where, w, col, unit, angle)
        sign = c.get("sign", 1)
        if sign not in (1, -1) or isinstance(sign, bool):
            raise InputError(f"{w}: sign must be 1 or -1, got {sign!r}")
        stamp = c.get("stamp", "auto")
        if stamp not in ("auto", "header", "receive"):
            raise InputError(f"{w}: stamp {stamp!r} must be auto, header or receive")
        out[col] = Channel(col, c["topic"], _norm_type(c["type"]), c["field"].strip(), tuple(joints),
                           scale * sign, angle, stamp)
    missing = [c for c in REQUIRED[1:] if c not in out]
    if missing:
        raise InputError(f"{where}: no channel for the required log column(s) {', '.join(missing)}")
    types = data.get("types", {})
    if not isinstance(types, Mapping) or not all(isinstance(v, str) for v in types.values()):
        raise InputError(f"{where}: [types] must map message type names to their .msg text")
    meta = {}
    for k in ("vehicle", "terrain", "current"):
        if k in data:
            if not isinstance(data[k], str):
                raise InputError(f"{where}: {k} must be a string")
            meta[k] = data[k]
    if meta.get("current", "signed") not in ("signed", "magnitude"):
        raise InputError(f"{where}: current {meta['current']!r} must be 'signed' or 'magnitude'")
    return TopicMapping(str(data.get("name", Path(where).stem)), where, out, {_norm_type(k): v for k, v in types.items()}, meta)


def _unit_scale(data: Mapping[str, Any], where: str, w: str, col: str, unit: str, angle: str | None) -> float:
    """The factor from a channel's unit to its log column's SI unit, refusing a unit of
    another quantity (``rpm`` on a current, ``deg`` on a radius)."""
    allowed = UNITS_BY_COLUMN[col]
    if unit not in allowed:
        raise InputError(f"{w}: unit {unit!r} is not a unit of {_QUANTITY[col]} ({col}); use one of {', '.join(allowed)}")
    if angle and unit != "rad":
        # the roll/pitch/yaw of a quaternion is computed here, in rad, whatever the message
        raise InputError(f"{w}: unit {unit!r} on a quaternion's {angle}: the angle is computed in rad; leave unit out")
    if col in ("omega_l", "omega_r") and unit in _SPEED:
        r = _wheel_radius(data, where)
        if r is None:
            raise InputError(f"{w}: unit {unit!r} is a surface speed; a wheel speed in {unit} needs the wheel radius: "
                             f"set wheel_radius_m (or vehicle) in the mapping, or give the channel in rad/s, rpm or deg/s")
        return UNIT_SCALE[unit] / r  # v = omega r
    return UNIT_SCALE[unit]


def _wheel_radius(data: Mapping[str, Any], where: str) -> float | None:
    """The mapping's wheel radius [m]: ``wheel_radius_m``, else its vehicle's ``r``."""
    if "wheel_radius_m" in data:
        return number(data["wheel_radius_m"], f"{where}: wheel_radius_m", positive=True)
    if isinstance(data.get("vehicle"), str):
        from . import params as P

        try:
            return float(P.vehicle(data["vehicle"]).r)
        except InputError as e:
            raise InputError(f"{where}: vehicle {data['vehicle']!r} (for the wheel radius): {e}") from None
    return None


def _norm_type(t: str) -> str:
    """``pkg/Type`` (ROS 1 spelling) as ``pkg/msg/Type``."""
    parts = t.strip().split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else t.strip()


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


# ---------------------------------------------------------------------------------------
# reading


@dataclass
class _Series:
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


def _value(msg: Any, ch: Channel) -> float:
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


def _stamp(msg: Any, receive_ns: int, ch: Channel) -> tuple[int, bool]:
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


def _read_series(bag: Path, mapping: TopicMapping, progress: Any = None) -> tuple[dict[str, _Series], list[Repair], dict[str, str]]:
    from rosbags.highlevel import AnyReader

    where = str(bag)
    if not bag.exists():
        raise InputError(f"{where}: no such file or bag folder")
    ts = typestore_for(mapping)
    series = {c: _Series() for c in mapping.channels}
    repairs: list[Repair] = []
    by_topic = mapping.topics()
    try:
        reader = AnyReader([bag], default_typestore=ts)
        reader.open()
    except Exception as e:  # rosbags' reader errors: not a bag, unknown storage, ...
        raise InputError(f"{where}: cannot open as a ROS bag / MCAP file: {e}") from None
    try:
        present = {c.topic: c.msgtype for c in reader.connections}
        for topic, chans in by_topic.items():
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
                    val = _value(msg, ch)
                    ns, recv = _stamp(msg, t_recv, ch)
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
    stamp_kind = {col: ("receive time" if s.receive == len(s.stamps) else "header stamps" if s.receive == 0 else "header stamps and receive time") for col, s in series.items()}
    return series, repairs, stamp_kind


def _joint_hint(bag: Path, ch: Channel, ts: Any) -> str:
    from rosbags.highlevel import AnyReader

    with AnyReader([bag], default_typestore=ts) as r:
        for conn, _, raw in r.messages(connections=[c for c in r.connections if c.topic == ch.topic]):
            return f"joint names there: {', '.join(r.deserialize(raw, conn.msgtype).name) or 'none'} (fix joints in the mapping)"
    return "the topic has no messages"


def _clean(col: str, ch: Channel, s: _Series, repairs: list[Repair]) -> tuple[np.ndarray, np.ndarray]:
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
    series, repairs, stamp_kind = _read_series(bag, m, progress)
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
    """A bag as a :class:`~skidsteer.model.logs.MeasurementLog`.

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


def mapping_meta(mapping: str | Path) -> dict[str, str]:
    """The ``# key: value`` metadata a mapping gives a log (vehicle, terrain, current).

    Parameters
    ----------
    mapping : str or Path
        The mapping's name or file.

    Returns
    -------
    dict of str
    """
    return dict(load_mapping(mapping).meta)


__all__ = ["Channel", "TopicMapping", "load_mapping", "mapping_from_dict", "is_bag", "typestore_for",
           "bag_columns", "read_bag", "convert_bag", "mapping_meta", "UNIT_SCALE", "UNITS_BY_COLUMN"]


# Either format, by what the file is: the CSV reader (logs) or a bag through its mapping.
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
        from .params import available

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


__all__ += ["read_any_log", "require_mapping", "any_log_meta"]
