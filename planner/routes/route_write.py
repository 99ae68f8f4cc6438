"""A timed route (``timed_route.TimedRoute``) written out for ROS tools: ``route.mcap``
(``nav_msgs/msg/Path`` plus the speed of every pose in a sidecar topic) readable by rosbags
and Foxglove, and ``route.geojson``.

Topics of ``route.mcap`` (one message each, ROS 2 CDR, MCAP storage), per route ``LABEL``
(the objective: ``energy``, ``time``, ...):

- ``/route/LABEL``: ``nav_msgs/msg/Path`` in frame ``map``; pose ``k`` at the planned
  position (z: the map's elevation, 0 without one), its orientation the heading and the
  map's grade (:func:`quaternion_yaw_pitch`), its header stamp the start time plus the
  planned time of the pose (the last pose at the route's time; strictly increasing);
- ``/route/LABEL/speed``: ``std_msgs/msg/Float64MultiArray``, the planned speed [m/s] of
  every pose of the Path, in order (dimension label ``pose_speed_mps``);
- ``/route/LABEL/pose``: ``geometry_msgs/msg/PoseStamped``, one message per pose at its time;
- ``/route/LABEL/state``: ``skidsteer_msgs/msg/RouteState`` (:data:`ROUTE_STATE_MSG`, its
  definition stored in the file), one per pose: speed, power per motor, energy drawn so far,
  grade, for a plot over time;
- ``/route/LABEL/plan`` (a planned route only): ``std_msgs/msg/String``, the route as
  planned in JSON (``scenario``, ``objective``, ``segments`` as ``skidsteer plan --json``
  writes them), so ``check route.mcap`` checks the plan itself: its piecewise-constant
  speeds change instantaneously between segments, as the plan states, where the poses'
  speeds read as a trajectory would be steps of infinite acceleration.

Every message is logged at its header stamp; the start time is the writer's
``start_time_ns`` (``--start-time``; default: when the file is written).

``route.geojson`` (the map has a CRS): RFC 7946 GeoJSON, a FeatureCollection with one
LineString per route in WGS84 ``[longitude, latitude, elevation]``; ``route.local.json``
(no CRS): the same in the map frame [m], saying so in its ``frame`` member (not RFC 7946).
Per-vertex ``t_s``, ``speed_mps``, ``heading_rad``, ``pitch_rad`` and the route's totals as
properties (:func:`route_geojson`).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from datetime import datetime
from decimal import Decimal
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from skidsteer.model.errors import InputError, SolverError
from skidsteer.model.fileio import atomic_path, write_text_atomic

from .timed_route import TimedRoute


def quaternion_yaw_pitch(heading: float, grade: float) -> tuple[float, float, float, float]:
    """The body's orientation ``(x, y, z, w)`` for a heading and a grade (REP 103: x forward, z up).

    Yaw ``heading`` about z, then the body's pitch about its y axis: a nose-up grade is a
    negative rotation about y (y points left), so the body's x axis points along
    ``(cos h cos g, sin h cos g, sin g)``.

    Parameters
    ----------
    heading : float
        Yaw, CCW from the map's x axis [rad].
    grade : float
        Grade along the heading, nose up positive [rad].

    Returns
    -------
    tuple of float
        Quaternion ``(x, y, z, w)``.
    """
    ch, sh = math.cos(heading / 2), math.sin(heading / 2)
    cp, sp = math.cos(-grade / 2), math.sin(-grade / 2)
    return -sh * sp, ch * sp, sh * cp, ch * cp


#: the per-pose state message of ``route.mcap`` (ROS 2 .msg text, stored in the file's schema)
ROUTE_STATE_MSG = """# One pose of a planned route (skidsteer): what the robot is planned to do there.
std_msgs/Header header
# planned linear speed [m/s] (negative reversing, 0 turning in place)
float64 speed_mps
# power each drive supplies [W] (negative: generating)
float64 power_left_w
float64 power_right_w
# energy drawn from the battery since the start of the route [J]
float64 energy_j
# grade along the heading [rad], nose up positive
float64 pitch_rad
"""
ROUTE_STATE_TYPE = "skidsteer_msgs/msg/RouteState"


def write_route_mcap(path: str | Path, routes: Sequence[TimedRoute], frame_id: str = "map", start_time_ns: int | None = None) -> str:
    """Write routes as one MCAP file (whole or not at all); see the module docstring.

    Every message's log time is its header stamp: ``start_time_ns`` plus the planned time
    of the pose, so a player's timeline spans the route's time (strictly increasing stamps).

    Parameters
    ----------
    path : str or Path
    routes : sequence of TimedRoute
    frame_id : str
        The poses' frame.
    start_time_ns : int, optional
        When the route starts [ns since the Unix epoch, UTC]; default: now.

    Returns
    -------
    str
        The path written.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    ts.register(get_types_from_msg(ROUTE_STATE_MSG, ROUTE_STATE_TYPE))
    t0 = time.time_ns() if start_time_ns is None else int(start_time_ns)
    path = Path(path)
    with atomic_path(path) as tmp:
        work = Path(tempfile.mkdtemp(prefix=f".{path.stem}.", dir=str(path.parent)))
        try:
            bag = work / "bag"
            with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
                for r in routes:
                    ns = [t0 + int(round(float(tk) * 1e9)) for tk in r.t]
                    if any(b <= a for a, b in zip(ns, ns[1:])):
                        raise SolverError(f"route {r.label}: pose times are not strictly increasing")
                    _write_route_topics(w, ts, r, ns, frame_id)
            os.replace(next(bag.glob("*.mcap")), tmp)
        finally:
            shutil.rmtree(work, ignore_errors=True)
    return str(path)


def _write_route_topics(w: Any, ts: Any, r: TimedRoute, ns: list[int], frame_id: str) -> None:
    """One route's topics (Path, speed, poses, states, plan) through the open MCAP writer ``w``,
    each message at its pose's stamp ``ns``."""
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    PoseStamped, Pose = T["geometry_msgs/msg/PoseStamped"], T["geometry_msgs/msg/Pose"]
    Point, Quat = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"]
    PathMsg, State = T["nav_msgs/msg/Path"], T[ROUTE_STATE_TYPE]
    F64, Layout, Dim = T["std_msgs/msg/Float64MultiArray"], T["std_msgs/msg/MultiArrayLayout"], T["std_msgs/msg/MultiArrayDimension"]

    def stamp(ns: int) -> Any:
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def opt(a: np.ndarray, k: int) -> float:
        return float(a[k]) if a.size > k and math.isfinite(a[k]) else math.nan

    poses = []
    for k in range(r.t.size):
        qx, qy, qz, qw = quaternion_yaw_pitch(float(r.heading[k]), float(r.pitch[k]))
        poses.append(PoseStamped(header=Header(stamp=stamp(ns[k]), frame_id=frame_id),
                                 pose=Pose(position=Point(x=float(r.x[k]), y=float(r.y[k]), z=float(r.z[k])),
                                           orientation=Quat(x=qx, y=qy, z=qz, w=qw))))
    msg = PathMsg(header=Header(stamp=stamp(ns[0]), frame_id=frame_id), poses=poses)
    c = w.add_connection(f"/route/{r.label}", "nav_msgs/msg/Path", typestore=ts)
    w.write(c, ns[0], ts.serialize_cdr(msg, c.msgtype))
    sp = F64(layout=Layout(dim=[Dim(label="pose_speed_mps", size=r.speed.size, stride=r.speed.size)], data_offset=0),
             data=np.asarray(r.speed, np.float64))
    c2 = w.add_connection(f"/route/{r.label}/speed", "std_msgs/msg/Float64MultiArray", typestore=ts)
    w.write(c2, ns[0], ts.serialize_cdr(sp, c2.msgtype))
    c3 = w.add_connection(f"/route/{r.label}/pose", "geometry_msgs/msg/PoseStamped", typestore=ts)
    c4 = w.add_connection(f"/route/{r.label}/state", ROUTE_STATE_TYPE, typestore=ts)
    if r.plan is not None:  # the route as planned, for `check route.mcap`
        c5 = w.add_connection(f"/route/{r.label}/plan", "std_msgs/msg/String", typestore=ts)
        w.write(c5, ns[0], ts.serialize_cdr(T["std_msgs/msg/String"](data=json.dumps(r.plan, allow_nan=False)), c5.msgtype))
    for k in range(r.t.size):
        w.write(c3, ns[k], ts.serialize_cdr(poses[k], c3.msgtype))
        st = State(header=Header(stamp=stamp(ns[k]), frame_id=frame_id), speed_mps=float(r.speed[k]),
                   power_left_w=opt(r.power_left_w, k), power_right_w=opt(r.power_right_w, k),
                   energy_j=opt(r.energy_j, k), pitch_rad=float(r.pitch[k]))
        w.write(c4, ns[k], ts.serialize_cdr(st, c4.msgtype))


def parse_start_time(text: str) -> int | None:
    """A route's start time as ns since the Unix epoch (None: now, when the file is written).

    Parameters
    ----------
    text : str
        ``now``, Unix seconds (``1767268800.5``) or ISO 8601 with a time zone.

    Returns
    -------
    int or None
    """
    s = str(text).strip()
    if s.lower() == "now":
        return None
    try:
        sec = float(s)
    except ValueError:
        try:
            dt = datetime.fromisoformat(s.replace("Z", "+00:00") if s.endswith("Z") else s)
        except ValueError:
            raise InputError(f"`start_time` {text!r}: give ISO 8601 (2026-05-01T09:30:00Z), Unix seconds or now", param="start_time") from None
        if dt.tzinfo is None:
            raise InputError(f"`start_time` {text!r}: say the time zone (Z for UTC, or +02:00): a bare local time is ambiguous", param="start_time")
        sec = dt.timestamp()
        return int(dt.timestamp()) * 1_000_000_000 + dt.microsecond * 1000 if sec >= 0 else _before_epoch(text)
    if not math.isfinite(sec) or sec < 0 or sec > 2**63 / 1e9 - 1e6:
        return _before_epoch(text)
    return int(Decimal(s) * 1_000_000_000)  # exact: a float of 1.7e9 s keeps only ~0.2 us


def _before_epoch(text: str) -> int:
    raise InputError(f"`start_time` {text!r}: ROS stamps are unsigned seconds since 1970-01-01 UTC (a time from 1970 to 2262)", param="start_time")


def to_lonlat(crs: str, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Map coordinates in a projected CRS as WGS84 longitude and latitude [deg].

    Through rasterio's ``warp.transform`` (GDAL/PROJ, already a dependency for the rasters),
    in the traditional GIS order: longitude first.

    Parameters
    ----------
    crs : str
        The map's CRS (``"EPSG:32617"``, WKT, PROJ).
    x, y : array
        Eastings and northings [m].

    Returns
    -------
    tuple of ndarray
        Longitude, latitude [deg].
    """
    from rasterio.warp import transform

    lon, lat = transform(crs, "EPSG:4326", np.asarray(x, float).tolist(), np.asarray(y, float).tolist())
    return np.asarray(lon, float), np.asarray(lat, float)


def from_lonlat(crs: str, lon: np.ndarray, lat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """WGS84 longitude and latitude [deg] as map coordinates [m] of a projected CRS (see :func:`to_lonlat`).

    Parameters
    ----------
    crs : str
    lon, lat : array
        [deg].

    Returns
    -------
    tuple of ndarray
        Eastings, northings [m].
    """
    from rasterio.warp import transform

    x, y = transform("EPSG:4326", crs, np.asarray(lon, float).tolist(), np.asarray(lat, float).tolist())
    return np.asarray(x, float), np.asarray(y, float)


#: the member of a local-frame route file that says what its coordinates are
LOCAL_FRAME = {"id": "map", "units": "m", "rfc7946": False,
               "note": "map-frame metres (the map's bounds_m), not WGS84 longitude/latitude: the map has no CRS; "
                       "give the map a CRS (an elevation GeoTIFF, or crs = \"EPSG:...\" in its file) for an RFC 7946 route.geojson"}


def route_geojson(routes: Sequence[TimedRoute], crs: str | None = None) -> dict[str, Any]:
    """The routes as a FeatureCollection: RFC 7946 GeoJSON with a CRS, else in the map frame.

    With ``crs`` (the map's projected CRS) each LineString's positions are ``[longitude,
    latitude, elevation]`` in WGS84 (degrees, metres), as RFC 7946 requires, and each
    feature's ``map_crs`` property names the map's CRS. Without one the positions are
    map-frame ``[x, y, z]`` metres and the collection's ``frame`` member (:data:`LOCAL_FRAME`)
    says so: that is not RFC 7946 GeoJSON, and :func:`write_route_files` does not give it
    a ``.geojson`` name. Per-vertex properties either way: ``t_s``, ``speed_mps``,
    ``heading_rad`` (CCW from the map's x axis), ``pitch_rad``, and the route's totals.

    Parameters
    ----------
    routes : sequence of TimedRoute
    crs : str, optional
        The map's CRS.

    Returns
    -------
    dict
    """

    def fin(a: np.ndarray) -> list[float | None]:
        return [float(v) if math.isfinite(v) else None for v in np.asarray(a, float)]

    feats = []
    for r in routes:
        props = dict(r.properties) | {"name": r.label, "t_s": fin(r.t), "speed_mps": fin(r.speed), "heading_rad": fin(r.heading),
                                      "pitch_rad": fin(r.pitch)}
        if crs:
            lon, lat = to_lonlat(crs, r.x, r.y)
            coords = [[float(a), float(b), float(c)] for a, b, c in zip(lon, lat, r.z)]
            props |= {"coordinates": "WGS84 longitude, latitude [deg], elevation [m] (RFC 7946)", "map_crs": crs}
        else:
            coords = [[float(a), float(b), float(c)] for a, b, c in zip(r.x, r.y, r.z)]
            props |= {"coordinates": "map frame [m]"}
        feats.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": coords}, "properties": props})
    out: dict[str, Any] = {"type": "FeatureCollection", "features": feats}
    if not crs:
        out["frame"] = dict(LOCAL_FRAME)
    return out


def route_file_names(stem: str = "route", crs: str | None = None) -> tuple[str, str]:
    """The names :func:`write_route_files` writes.

    ``STEM.mcap`` and ``STEM.geojson`` (RFC 7946, with a CRS) or ``STEM.local.json``
    (map-frame metres, without one).

    Parameters
    ----------
    stem : str
    crs : str, optional

    Returns
    -------
    tuple of str
    """
    return f"{stem}.mcap", f"{stem}.geojson" if crs else f"{stem}.local.json"


def write_route_files(out_dir: str | Path, routes: Sequence[TimedRoute], stem: str = "route", *, crs: str | None = None,
                      start_time_ns: int | None = None) -> list[str]:
    """Write ``DIR/<stem>.mcap`` and the route's GeoJSON (each whole or not at all).

    Parameters
    ----------
    out_dir : str or Path
    routes : sequence of TimedRoute
    stem : str
    crs : str, optional
        The map's CRS: ``<stem>.geojson`` in WGS84 (RFC 7946); without one
        ``<stem>.local.json`` in map-frame metres (see :func:`route_geojson`).
    start_time_ns : int, optional
        When the route starts, for ``route.mcap``'s stamps [ns since the Unix epoch]; default now.

    Returns
    -------
    list of str
        The paths written.
    """
    d = Path(out_dir)
    mcap_name, gj_name = route_file_names(stem, crs)
    mcap = write_route_mcap(d / mcap_name, routes, start_time_ns=start_time_ns)
    gj = write_text_atomic(d / gj_name, json.dumps(route_geojson(routes, crs), allow_nan=False) + "\n")
    return [mcap, str(gj)]


__all__ = ["write_route_mcap", "route_geojson", "write_route_files",
           "route_file_names", "to_lonlat", "from_lonlat", "LOCAL_FRAME",
           "quaternion_yaw_pitch", "ROUTE_STATE_MSG", "ROUTE_STATE_TYPE", "parse_start_time"]
