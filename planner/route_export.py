"""The route back out for ROS tools: ``route.mcap`` (``nav_msgs/msg/Path`` plus the speed of
every pose in a sidecar topic) readable by rosbags and Foxglove, and ``route.geojson``.

Topics of ``route.mcap`` (one message each, ROS 2 CDR, MCAP storage), per route ``LABEL``
(the objective: ``energy``, ``time``, ...):

- ``/route/LABEL``: ``nav_msgs/msg/Path`` in frame ``map``; pose ``k`` at the planned
  position (z: the map's elevation, 0 without one), its orientation the heading (yaw;
  the grade is in ``pitch`` of the GeoJSON), its header stamp the planned time since the
  start of the route (the plan has no wall-clock time);
- ``/route/LABEL/speed``: ``std_msgs/msg/Float64MultiArray``, the planned speed [m/s] of
  every pose of the Path, in order (dimension label ``pose_speed_mps``).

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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from skidsteer.model.errors import SolverError
from skidsteer.model.fileio import atomic_path, write_text_atomic


@dataclass(frozen=True)
class TimedRoute:
    """A route with its timing: arrays (N,) per pose, SI units.

    Attributes
    ----------
    label : str
        Topic suffix and GeoJSON name (``energy``, ``time``, ...).
    t : ndarray
        Planned time since the start [s].
    x, y, z : ndarray
        Position [m] (z: terrain elevation).
    heading, pitch : ndarray
        Yaw (CCW from x) and grade along the heading (nose-up) [rad].
    speed : ndarray
        Planned speed [m/s].
    properties : mapping
        Totals (energy_j, time_s, length_m, ...) for the GeoJSON.
    """

    label: str
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    heading: np.ndarray
    pitch: np.ndarray
    speed: np.ndarray
    properties: Mapping[str, Any] = field(default_factory=dict)


def route_from_plan(result: Any, tmap: Any) -> TimedRoute:
    """A planned route as timed poses.

    From its start pose to its goal pose through the samples of its exact re-evaluation
    (taken at sub-interval midpoints), with times from its speeds:
    ``dt = ds (1/v_k + 1/v_{k+1}) / 2`` between poses.

    Parameters
    ----------
    result : PlanResult
        A ``plan.solve`` result with a route.
    tmap : TerrainMap
        Its map (for the elevation).

    Returns
    -------
    TimedRoute
    """
    ex = result.exact
    (x0, y0, h0), (x1, y1, h1) = result.start[:3], result.goal[:3]
    s = np.concatenate([[0.0], np.asarray(ex.s, float), [float(ex.length_m)]])
    x = np.concatenate([[x0], np.asarray(ex.x, float), [x1]])
    y = np.concatenate([[y0], np.asarray(ex.y, float), [y1]])
    heading = np.concatenate([[h0], np.asarray(ex.heading, float), [h1]])
    v = np.asarray(ex.speed, float)
    v = np.concatenate([v[:1], v, v[-1:]])  # the speed of the first and last segment
    pitch = np.asarray(ex.pitch, float)
    pitch = np.concatenate([pitch[:1], pitch, pitch[-1:]])
    yaw = np.asarray(getattr(ex, "yaw_rate", np.zeros(0)), float)
    yaw = np.concatenate([[0.0], yaw, [0.0]]) if yaw.size == ex.s.size else np.zeros_like(v)
    t = np.concatenate([[0.0], np.cumsum(_pose_dt(s, heading, v, yaw))])
    z = np.asarray(tmap.elevation(x, y), float) if tmap.has_elevation else np.zeros_like(x)
    props = {"objective": result.objective, "scenario": tmap.name, "energy_j": float(ex.energy_j),
             "time_s": float(ex.time_s), "length_m": float(ex.length_m), "feasible": bool(ex.feasible)}
    return TimedRoute(result.objective, t, x, y, z, heading, pitch, v, props)


def _pose_dt(s: np.ndarray, heading: np.ndarray, v: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Time [s] between consecutive poses (N-1,): ``ds (1/v_k + 1/v_{k+1}) / 2`` while
    driving (one end at rest: the other end's speed), ``|dheading| / |yaw rate|`` while
    turning in place (zero length, speed 0)."""
    ds = np.diff(s)
    a, b = np.abs(v[:-1]), np.abs(v[1:])
    a, b = np.where(a > 0, a, b), np.where(b > 0, b, a)
    drive = np.where((ds > 0) & (a > 0), ds * (1 / np.where(a > 0, a, 1.0) + 1 / np.where(b > 0, b, 1.0)) / 2, 0.0)
    dh = np.abs(np.angle(np.exp(1j * np.diff(heading))))
    w = np.maximum(np.abs(yaw[:-1]), np.abs(yaw[1:]))
    turn = np.where((ds <= 0) & (w > 0), dh / np.where(w > 0, w, 1.0), 0.0)
    return drive + turn


def route_from_profile(res: Any) -> TimedRoute:
    """A timed speed profile at its nodes (the poses of its problem's path grid).

    Parameters
    ----------
    res : ProfileResult
        A ``profile.solve_profile`` result.

    Returns
    -------
    TimedRoute
    """
    nd = res.problem.grid()
    if nd.s.size != np.asarray(res.s).size:  # pragma: no cover - the solver keeps the grid
        raise SolverError("the profile's nodes are not its problem's grid")
    x, y = np.asarray(nd.x, float), np.asarray(nd.y, float)
    props = {"objective": res.objective, "energy_j": float(res.total_energy_J), "time_s": float(res.total_time_s),
             "length_m": float(res.s[-1])}
    return TimedRoute(f"profile_{res.objective}", np.asarray(res.t, float), x, y, np.zeros_like(x),
                      np.asarray(nd.heading, float), np.asarray(nd.pitch, float), np.asarray(res.v, float), props)


def _quat_yaw(h: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(h / 2), math.cos(h / 2)


def write_route_mcap(path: str | Path, routes: Sequence[TimedRoute], frame_id: str = "map") -> str:
    """Write routes as one MCAP file (whole or not at all); see the module docstring.

    Parameters
    ----------
    path : str or Path
    routes : sequence of TimedRoute
    frame_id : str
        The poses' frame.

    Returns
    -------
    str
        The path written.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    PoseStamped, Pose = T["geometry_msgs/msg/PoseStamped"], T["geometry_msgs/msg/Pose"]
    Point, Quat = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"]
    PathMsg = T["nav_msgs/msg/Path"]
    F64, Layout, Dim = T["std_msgs/msg/Float64MultiArray"], T["std_msgs/msg/MultiArrayLayout"], T["std_msgs/msg/MultiArrayDimension"]

    def stamp(sec: float) -> Any:
        ns = int(round(sec * 1e9))
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    path = Path(path)
    with atomic_path(path) as tmp:
        work = Path(tempfile.mkdtemp(prefix=f".{path.stem}.", dir=str(path.parent)))
        try:
            bag = work / "bag"
            with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
                for r in routes:
                    poses = []
                    for k in range(r.t.size):
                        qx, qy, qz, qw = _quat_yaw(float(r.heading[k]))
                        poses.append(PoseStamped(header=Header(stamp=stamp(float(r.t[k])), frame_id=frame_id),
                                                 pose=Pose(position=Point(x=float(r.x[k]), y=float(r.y[k]), z=float(r.z[k])),
                                                           orientation=Quat(x=qx, y=qy, z=qz, w=qw))))
                    msg = PathMsg(header=Header(stamp=stamp(0.0), frame_id=frame_id), poses=poses)
                    c = w.add_connection(f"/route/{r.label}", "nav_msgs/msg/Path", typestore=ts)
                    w.write(c, 1, ts.serialize_cdr(msg, c.msgtype))
                    sp = F64(layout=Layout(dim=[Dim(label="pose_speed_mps", size=r.speed.size, stride=r.speed.size)], data_offset=0),
                             data=np.asarray(r.speed, np.float64))
                    c2 = w.add_connection(f"/route/{r.label}/speed", "std_msgs/msg/Float64MultiArray", typestore=ts)
                    w.write(c2, 1, ts.serialize_cdr(sp, c2.msgtype))
            os.replace(next(bag.glob("*.mcap")), tmp)
        finally:
            shutil.rmtree(work, ignore_errors=True)
    return str(path)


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


def write_route_files(out_dir: str | Path, routes: Sequence[TimedRoute], stem: str = "route", *, crs: str | None = None) -> list[str]:
    """Write ``DIR/<stem>.mcap`` and the route's GeoJSON (each whole or not at all).

    Parameters
    ----------
    out_dir : str or Path
    routes : sequence of TimedRoute
    stem : str
    crs : str, optional
        The map's CRS: ``<stem>.geojson`` in WGS84 (RFC 7946); without one
        ``<stem>.local.json`` in map-frame metres (see :func:`route_geojson`).

    Returns
    -------
    list of str
        The paths written.
    """
    d = Path(out_dir)
    mcap_name, gj_name = route_file_names(stem, crs)
    mcap = write_route_mcap(d / mcap_name, routes)
    gj = write_text_atomic(d / gj_name, json.dumps(route_geojson(routes, crs), allow_nan=False) + "\n")
    return [mcap, str(gj)]


__all__ = ["TimedRoute", "route_from_plan", "route_from_profile", "write_route_mcap", "route_geojson", "write_route_files",
           "route_file_names", "to_lonlat", "from_lonlat", "LOCAL_FRAME"]
