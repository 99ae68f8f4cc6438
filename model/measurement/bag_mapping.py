"""Topic mappings: which topic, message type and field of a ROS bag give each column of a
measurement log, in which unit and with which sign (``bags`` reads a bag through one).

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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from .. import params as P
from ..errors import InputError
from .log_format import REQUIRED
from ..validate import known_keys, number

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
    text, ns = str(name_or_path), None
    if "@" in text and not Path(text).exists():
        text, ns = text.rsplit("@", 1)
    path = P.resolve("mappings", text)
    return mapping_from_dict(with_namespace(P.read_toml(path), ns, path), path)


def with_namespace(data: Mapping[str, Any], namespace: str | None, where: str | Path) -> dict[str, Any]:
    """A mapping table with ``{namespace}`` in its topics replaced.

    The namespace is ``namespace``, else the table's ``namespace`` key.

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
        try:
            return float(P.vehicle(data["vehicle"]).r)
        except InputError as e:
            raise InputError(f"{where}: vehicle {data['vehicle']!r} (for the wheel radius): {e}") from None
    return None


def _norm_type(t: str) -> str:
    """``pkg/Type`` (ROS 1 spelling) as ``pkg/msg/Type``."""
    parts = t.strip().split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else t.strip()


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


__all__ = ["Channel", "TopicMapping", "load_mapping", "with_namespace", "mapping_from_dict", "mapping_meta", "COLUMN_ORDER", "UNIT_SCALE",
           "UNITS_BY_COLUMN"]
