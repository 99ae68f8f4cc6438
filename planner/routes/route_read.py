"""Routes read back from the files other tools and the project exchange: ``route.mcap`` or
any ROS bag's ``nav_msgs/msg/Path`` topic, RFC 7946 ``route.geojson`` and the map-frame
``route.local.json`` (``planner/routes/route_write.py`` writes both), for ``profile``, ``pareto``
(through :func:`skidsteer.planner.routes.ground_path_files.load_path`) and ``check`` (a timed route).

A file with several routes names one after an ``@``: ``route.mcap@/route/time`` (a topic),
``route.geojson@time`` (a feature's ``name``). The last message of a Path topic is the route
(a planner republishes its plan).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from skidsteer.model.errors import InputError

from .ground_path_waypoints import from_waypoints
from .route_write import from_lonlat

PATH_TYPE = "nav_msgs/msg/Path"


@dataclass(frozen=True)
class RouteTrack:
    """One route's poses in the map frame.

    Attributes
    ----------
    source : str
        File (and topic or feature) it came from.
    t : ndarray (N,)
        Time from the first pose [s] (NaN where the file has none).
    x, y, heading, pitch : ndarray (N,)
        Position [m], heading CCW from x [rad], grade nose-up [rad].
    """

    source: str
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    pitch: np.ndarray

    @property
    def timed(self) -> bool:
        """Every pose has a time, strictly increasing."""
        return bool(self.t.size and np.all(np.isfinite(self.t)) and np.all(np.diff(self.t) > 0))


def _split(path: str | Path) -> tuple[Path, str | None]:
    text = str(path)
    if Path(text).exists() or "@" not in text:
        return Path(text), None
    head, sel = text.rsplit("@", 1)
    return Path(head), sel


def is_route_file(path: str | Path) -> bool:
    """Whether ``path`` (optionally ``@SELECTOR``) is a route file this module reads as a path.

    ``.geojson`` and ``.local.json`` files, and ``.mcap`` / ``.bag`` files or ROS 2 bag folders
    with a ``nav_msgs/msg/Path`` topic.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    bool
    """
    p, _ = _split(path)
    name = p.name.lower()
    if name.endswith((".geojson", ".local.json")):
        return p.exists()
    from skidsteer.model.measurement.bags import is_bag

    return p.exists() and is_bag(p) and bool(_path_topics(p))


def _path_topics(p: Path) -> list[str]:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    try:
        with AnyReader([p], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as r:
            return sorted({c.topic for c in r.connections if c.msgtype == PATH_TYPE})
    except Exception:  # not a bag rosbags reads: not a route file
        return []


def read_route(path: str | Path) -> RouteTrack:
    """The route in a route file (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The file, optionally ``@TOPIC`` / ``@NAME``.

    Returns
    -------
    RouteTrack

    Raises
    ------
    InputError
        Not readable, no route in it, or several and none named.
    """
    p, sel = _split(path)
    if not p.exists():
        raise InputError(f"{p}: no such file")
    if p.name.lower().endswith((".geojson", ".local.json")):
        return _from_geojson(p, sel)
    return _from_bag(p, sel)


def _choose(p: Path, names: list[str], sel: str | None, what: str) -> str:
    if sel is not None:
        if sel not in names:
            raise InputError(f"{p}: no {what} {sel!r}; it has {', '.join(names) or 'none'}")
        return sel
    if not names:
        raise InputError(f"{p}: no {what} with a route in it")
    if len(names) > 1:
        raise InputError(f"{p}: several routes ({', '.join(names)}): name one as {p}@{names[0]}")
    return names[0]


def _from_bag(p: Path, sel: str | None) -> RouteTrack:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    topic = _choose(p, _path_topics(p), sel, f"{PATH_TYPE} topic")
    with AnyReader([p], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as r:
        conns = [c for c in r.connections if c.topic == topic]
        last = None
        for c, _, raw in r.messages(connections=conns):
            last = r.deserialize(raw, c.msgtype)
    poses = list(last.poses) if last is not None else []
    if len(poses) < 2:
        raise InputError(f"{p}@{topic}: the Path has {len(poses)} pose(s); a route needs at least 2")
    ns = np.array([pp.header.stamp.sec * 10**9 + pp.header.stamp.nanosec for pp in poses], dtype=np.int64)
    t = (ns - ns[0]) * 1e-9 if np.all(np.diff(ns) > 0) else np.full(ns.size, math.nan)  # unstamped poses: untimed
    q = [pp.pose.orientation for pp in poses]
    heading = np.array([math.atan2(2 * (o.w * o.z + o.x * o.y), 1 - 2 * (o.y * o.y + o.z * o.z)) for o in q])
    # REP 103: a nose-up grade is a negative rotation about y; sin(grade) = 2 (x z - w y)
    pitch = np.array([math.asin(max(-1.0, min(1.0, 2 * (o.x * o.z - o.w * o.y)))) for o in q])
    x = np.array([pp.pose.position.x for pp in poses], float)
    y = np.array([pp.pose.position.y for pp in poses], float)
    return RouteTrack(f"{p}@{topic}", t, x, y, heading, pitch)


PLAN_TYPE = "std_msgs/msg/String"


def read_route_plan(path: str | Path) -> dict[str, Any] | None:
    """The route as planned that a ``route.mcap`` carries beside its Path (``/route/LABEL/plan``).

    ``skidsteer plan --out`` writes the plan's JSON (``scenario``, ``objective``,
    ``segments``) in that topic (``timed_route``, ``route_write``), so the route can be checked as planned.

    Parameters
    ----------
    path : str or Path
        The file, optionally ``@TOPIC`` (the Path topic).

    Returns
    -------
    dict or None
        The plan's JSON; None for a GeoJSON file, or a bag whose chosen Path topic has no
        plan topic beside it (a profile's route, another tool's path).

    Raises
    ------
    InputError
        A plan topic that is not the JSON of a plan.
    """
    p, sel = _split(path)
    if p.name.lower().endswith((".geojson", ".local.json")) or not p.exists():
        return None
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    topic = _choose(p, _path_topics(p), sel, f"{PATH_TYPE} topic")
    with AnyReader([p], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as r:
        conns = [c for c in r.connections if c.topic == f"{topic}/plan" and c.msgtype == PLAN_TYPE]
        if not conns:
            return None
        last = None
        for c, _, raw in r.messages(connections=conns):
            last = r.deserialize(raw, c.msgtype)
    try:
        data = json.loads(last.data) if last is not None else None
    except ValueError as e:
        raise InputError(f"{p}@{topic}/plan: not the JSON of a plan ({e})") from None
    if not isinstance(data, dict) or not isinstance(data.get("segments"), list):
        raise InputError(f"{p}@{topic}/plan: not the JSON of a plan (no 'segments' list)")
    return data


def _from_geojson(p: Path, sel: str | None) -> RouteTrack:
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise InputError(f"{p}: not a readable GeoJSON file ({e})") from None
    feats = [f for f in (d.get("features") or []) if isinstance(f, dict) and (f.get("geometry") or {}).get("type") == "LineString"] \
        if isinstance(d, dict) else []
    names = [str((f.get("properties") or {}).get("name", k)) for k, f in enumerate(feats)]
    f = feats[names.index(_choose(p, names, sel, "LineString feature"))]
    props = f.get("properties") or {}
    c = np.asarray(f["geometry"].get("coordinates"), float)
    if c.ndim != 2 or c.shape[0] < 2 or c.shape[1] < 2 or not np.all(np.isfinite(c[:, :2])):
        raise InputError(f"{p}: the LineString needs at least 2 finite positions")
    local = isinstance(d.get("frame"), dict) and d["frame"].get("rfc7946") is False
    if local:
        x, y = c[:, 0], c[:, 1]
    else:
        crs = props.get("map_crs")
        if not isinstance(crs, str):
            raise InputError(f"{p}: WGS84 positions without a 'map_crs' property: the map frame to plan in is unknown")
        x, y = from_lonlat(crs, c[:, 0], c[:, 1])

    def per_vertex(key: str) -> np.ndarray:
        v = props.get(key)
        a = np.array([math.nan if e is None else float(e) for e in v], float) if isinstance(v, list) and len(v) == len(c) else np.full(len(c), math.nan)
        return a

    t, heading, pitch = per_vertex("t_s"), per_vertex("heading_rad"), per_vertex("pitch_rad")
    return RouteTrack(f"{p}@{names[feats.index(f)]}", t - (t[0] if np.isfinite(t[0]) else 0.0), np.asarray(x, float), np.asarray(y, float),
                      heading, np.where(np.isfinite(pitch), pitch, 0.0))


def route_ground_path(track: RouteTrack, terrain: str = "vinyl") -> Any:
    """The route as a :class:`~skidsteer.planner.routes.ground_path.GroundPath` with its grade along the way.

    A spline through its poses. A turn in place before the first or after the last move is
    left out (said in the path's notes); one in between, or driving backwards, is refused (a
    profile over arc length cannot drive it: profile the plan's JSON).

    Parameters
    ----------
    track : RouteTrack
    terrain : str
        The terrain of the whole path.

    Returns
    -------
    GroundPath
    """
    x, y, h = track.x, track.y, track.heading
    step = np.hypot(np.diff(x), np.diff(y))
    same = np.concatenate([[False], step < 1e-6])
    moving = np.flatnonzero(~same[1:])  # pose k -> k+1 moves
    if moving.size == 0:
        raise InputError(f"{track.source}: fewer than 2 distinct positions")
    first, last = int(moving[0]), int(moving[-1]) + 1
    notes = []
    dh = np.abs(np.angle(np.exp(1j * np.diff(h)))) if np.all(np.isfinite(h)) else np.zeros(max(x.size - 1, 0))
    for a, b, where in ((0, first, "start"), (last, x.size - 1, "end")):
        turned = float(np.sum(dh[a:b]))
        if turned > math.radians(1):  # a turn in place before the first or after the last move
            notes.append(f"the turn in place at the {where} ({math.degrees(turned):.0f} deg) is not part of the profile")
    inner = np.flatnonzero(same[first + 1:last + 1] & (dh[first:last] > math.radians(1))) if last > first else np.zeros(0, int)
    if inner.size:
        k = first + int(inner[0]) + 1
        raise InputError(f"{track.source}: the route turns in place at x = {x[k]:.3f}, y = {y[k]:.3f} m; a speed profile over arc "
                         "length cannot drive a turn in place: give `skidsteer profile` the plan's JSON (plan --json), which keeps it")
    sl = slice(first, last + 1)
    x, y, h, pitch, same = x[sl], y[sl], h[sl], track.pitch[sl], same[sl].copy()
    same[0] = False
    keep = ~same
    x, y, h, pitch = x[keep], y[keep], h[keep], pitch[keep]
    travel = np.arctan2(np.diff(y), np.diff(x))
    if np.all(np.isfinite(h)):
        back = np.cos(travel - h[:-1]) < 0
        if np.any(back):
            k = int(np.flatnonzero(back)[0])
            raise InputError(f"{track.source}: the route drives backwards at x = {x[k]:.3f}, y = {y[k]:.3f} m; give `skidsteer profile` "
                             "the plan's JSON, which splits it at the change of direction")
    ds = np.hypot(np.diff(x), np.diff(y))
    per_span = int(np.clip(math.ceil(float(np.median(ds)) / 0.01), 2, 40))  # curvature knots every ~1 cm
    gp = from_waypoints(x, y, h if np.all(np.isfinite(h)) else None, terrain=terrain, smoothing=0.0, source=track.source,
                        samples_per_span=per_span)
    s = np.concatenate([[0.0], np.cumsum(ds)])
    return replace(gp, pitch_s=s * (gp.length / s[-1]), pitch_values=np.asarray(pitch, float), notes=tuple(gp.notes) + tuple(notes))


__all__ = ["RouteTrack", "is_route_file", "read_route", "read_route_plan", "PLAN_TYPE", "route_ground_path", "PATH_TYPE"]
