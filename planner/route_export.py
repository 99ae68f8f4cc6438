"""The route back out for ROS tools: ``route.mcap`` (``nav_msgs/msg/Path`` plus the speed of
every pose in a sidecar topic) readable by rosbags and Foxglove, and ``route.geojson``.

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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from skidsteer.model.errors import InputError, SolverError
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
    power_left_w, power_right_w : ndarray
        Power each motor supplies at the pose [W] (empty: not known).
    energy_j : ndarray
        Energy drawn from the battery since the start [J] (empty: not known).
    plan : mapping or None
        The route as planned (``scenario``, ``objective``, ``segments``: the plan's JSON),
        written as the ``/route/LABEL/plan`` topic; None for a profile.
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
    power_left_w: np.ndarray = field(default_factory=lambda: np.zeros(0))
    power_right_w: np.ndarray = field(default_factory=lambda: np.zeros(0))
    energy_j: np.ndarray = field(default_factory=lambda: np.zeros(0))
    plan: Mapping[str, Any] | None = None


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
    # the start and goal poses' own grade (at their headings: the first sample may be in a turn)
    ends = np.asarray(tmap.pitch(np.array([x0, x1]), np.array([y0, y1]), np.array([h0, h1])), float)
    pitch = np.concatenate([ends[:1], np.asarray(ex.pitch, float), ends[1:]])
    yaw = np.asarray(getattr(ex, "yaw_rate", np.zeros(0)), float)
    yaw = np.concatenate([[0.0], yaw, [0.0]]) if yaw.size == ex.s.size else np.zeros_like(v)
    z = np.asarray(tmap.elevation(x, y), float) if tmap.has_elevation else np.zeros_like(x)
    props = {"objective": result.objective, "scenario": tmap.name, "energy_j": float(ex.energy_j),
             "time_s": float(ex.time_s), "length_m": float(ex.length_m), "feasible": bool(ex.feasible)}
    timed = _exact_pose_times(ex, getattr(result, "speeds", ()))
    if timed is not None:  # the exact evaluation's own times: the last pose at the route's time
        ts, es = timed
        t = np.concatenate([[0.0], ts, [float(ex.time_s)]])
        energy = np.concatenate([[0.0], es, [float(ex.energy_j)]])
    else:  # pragma: no cover - samples that do not match their chunks
        t = np.concatenate([[0.0], np.cumsum(_pose_dt(s, heading, v, yaw))])
        energy = np.zeros(0)
    pl, pr = np.asarray(ex.P_l, float), np.asarray(ex.P_r, float)
    from skidsteer.model.reporting import jsonable

    plan = jsonable({"kind": "plan", "scenario": result.map_name, **({"map_file": result.map_file} if result.map_file else {}), "objective": result.objective, "energy_j": float(ex.energy_j),
                     "time_s": float(ex.time_s), "length_m": float(ex.length_m), "segments": [sg.to_dict() for sg in result.segments]})
    return TimedRoute(result.objective, t, x, y, z, heading, pitch, v, props,
                      np.concatenate([pl[:1], pl, pl[-1:]]), np.concatenate([pr[:1], pr, pr[-1:]]), energy, plan)


def _exact_pose_times(ex: Any, speeds: Sequence[float]) -> tuple[np.ndarray, np.ndarray] | None:
    """Time [s] and energy drawn [J] at each sample of an exact evaluation, from its chunks.

    A chunk is driven at one speed: a driving chunk of time ``T`` at speed ``v`` is ``|v| T``
    long, so a sample at arc length ``s`` inside it is reached ``(s - S_c) / |v|`` after the
    chunk starts; a turn in place (yaw rate ``w``, angle ``w T``) splits its time equally
    among its samples (equal angle steps), back-to-back turns their samples by angle.
    Energy is linear in time within a chunk (the chunk's total exact). None when the samples
    do not match the chunks (then the caller integrates the speeds).
    """
    T, E = np.asarray(ex.chunk_time_s, float), np.asarray(ex.chunk_energy_j, float)
    rate = np.abs(np.asarray(speeds, float))
    s = np.asarray(ex.s, float)
    n = s.size
    yaw = np.asarray(ex.yaw_rate, float)
    if rate.size != T.size or n == 0 or yaw.size != n:
        return None
    tip, speed = yaw != 0, np.asarray(ex.speed, float)
    t_out, e_out = np.empty(n), np.empty(n)
    k, c, t0, e0, s0 = 0, 0, 0.0, 0.0, 0.0
    while c < T.size and k <= n:
        if k < n and tip[k]:  # one turn in place or several back to back: their samples by angle
            j = k
            while j < n and tip[j]:
                j += 1
            c1 = c
            while c1 < T.size and (c1 == c or _turn_chunk(c1, rate, speed, j)):
                c1 += 1
            share = np.cumsum(T[c:c1] * rate[c:c1]) / np.sum(T[c:c1] * rate[c:c1])
            bounds = np.concatenate([[k], k + np.round(share * (j - k)).astype(int)])
            for q, cc in enumerate(range(c, c1)):
                a, b = bounds[q], bounds[q + 1]
                frac = (np.arange(b - a) + 0.5) / max(b - a, 1)
                t_out[a:b], e_out[a:b] = t0 + frac * T[cc], e0 + frac * E[cc]
                t0, e0 = t0 + T[cc], e0 + E[cc]
            k, c = j, c1
            continue
        length = T[c] * rate[c]
        j = k
        while j < n and not tip[j] and s[j] < s0 + length + 1e-9:
            j += 1
        frac = (s[k:j] - s0) / length if length > 0 else np.full(j - k, 0.5)
        t_out[k:j], e_out[k:j] = t0 + frac * T[c], e0 + frac * E[c]
        t0, e0, s0, k, c = t0 + T[c], e0 + E[c], s0 + length, j, c + 1
    if k != n or c != T.size or not np.all(np.diff(t_out) > 0) or not math.isclose(t0, float(ex.time_s), rel_tol=1e-9, abs_tol=1e-12):
        return None
    return t_out, e_out


def _turn_chunk(c: int, rate: np.ndarray, speed: np.ndarray, j: int) -> bool:
    """Whether chunk ``c`` (after a turn in place) is another turn in place: a driving chunk
    is driven at the speed of the next driving sample, ``speed[j]``."""
    return j >= speed.size or not math.isclose(abs(float(speed[j])), float(rate[c]), rel_tol=1e-12, abs_tol=1e-15)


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
    pl = pr = energy = np.zeros(0)
    arr = getattr(res, "arrays", {}) or {}
    if "P_l" in arr and np.asarray(arr["P_l"]).size == 3 * (x.size - 1):  # start, middle, end of each interval
        P3l, P3r = np.asarray(arr["P_l"], float).reshape(-1, 3), np.asarray(arr["P_r"], float).reshape(-1, 3)
        pl, pr = np.append(P3l[:, 0], P3l[-1, 2]), np.append(P3r[:, 0], P3r[-1, 2])
        energy = np.concatenate([[0.0], np.cumsum(res.interval_energy())])
    return TimedRoute(f"profile_{res.objective}", np.asarray(res.t, float), x, y, np.zeros_like(x),
                      np.asarray(nd.heading, float), np.asarray(nd.pitch, float), np.asarray(res.v, float), props, pl, pr, energy)


def route_from_route_profile(rp: Any, tmap: Any = None) -> TimedRoute:
    """A profiled route (``profile.RouteProfile``) as timed poses.

    Each run at its profile's nodes (reversed runs at negative speed, the vehicle's
    heading), each turn in place at rest through its evaluated headings; a leg's first pose
    is dropped where it repeats the previous leg's last one (same time, same place), so the
    times increase strictly.

    Parameters
    ----------
    rp : RouteProfile
        A route profile that solved.
    tmap : TerrainMap, optional
        Its map (for the elevation).

    Returns
    -------
    TimedRoute
    """
    from .route import driven_legs

    t0 = e0 = 0.0
    keys = ("t", "x", "y", "heading", "pitch", "speed", "pl", "pr", "energy")
    cols: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    for dl in driven_legs(rp.route, rp.legs):
        leg, rev = dl.result, dl.reverse
        if not dl.is_turn:
            nd = leg.problem.grid()
            n = np.asarray(nd.x).size
            arr = getattr(leg, "arrays", {}) or {}
            if "P_l" in arr and np.asarray(arr["P_l"]).size == 3 * (n - 1):  # start, middle, end of each interval
                P3l, P3r = np.asarray(arr["P_l"], float).reshape(-1, 3), np.asarray(arr["P_r"], float).reshape(-1, 3)
                pl, pr = np.append(P3l[:, 0], P3l[-1, 2]), np.append(P3r[:, 0], P3r[-1, 2])
            else:
                pl = pr = np.full(n, math.nan)
            if rev:  # driven backwards: the vehicle's left motor is the ground track's right one
                pl, pr = pr, pl
            energy = e0 + np.concatenate([[0.0], np.cumsum(leg.interval_energy())])
            parts = (np.asarray(leg.t, float) + t0, nd.x, nd.y, np.asarray(nd.heading, float) - (math.pi if rev else 0.0),
                     np.asarray(nd.pitch, float) * (-1.0 if rev else 1.0), np.asarray(leg.v, float) * (-1.0 if rev else 1.0),
                     pl, pr, energy)
            t0 += float(leg.total_time_s)
            e0 = float(energy[-1])
        else:
            seg = dl.leg
            n = leg.points
            pl, pr = np.asarray(leg.left.P, float), np.asarray(leg.right.P, float)
            # the turn's energy so far, shaped by its power and ending at its evaluated energy
            w = np.concatenate([[0.0], np.cumsum(0.5 * (pl[1:] + pl[:-1] + pr[1:] + pr[:-1]))]) if n > 1 else np.zeros(n)
            frac = w / w[-1] if n > 1 and w[-1] != 0 else np.linspace(0.0, 1.0, n)
            parts = (t0 + np.linspace(0.0, leg.time_s, n), np.full(n, seg.start[0]), np.full(n, seg.start[1]), leg.heading, leg.pitch,
                     np.zeros(n), pl, pr, e0 + frac * float(leg.energy_j))
            t0 += float(leg.time_s)
            e0 += float(leg.energy_j)
        first = 1 if cols["t"] and np.asarray(parts[0]).size and abs(float(parts[0][0]) - float(cols["t"][-1][-1])) <= 1e-9 else 0
        for k, a in zip(keys, parts):
            cols[k].append(np.asarray(a, float)[first:])
    arr = {k: np.concatenate(v) if v else np.zeros(0) for k, v in cols.items()}
    z = np.asarray(tmap.elevation(arr["x"], arr["y"]), float) if tmap is not None and tmap.has_elevation else np.zeros_like(arr["x"])
    props = {"objective": rp.objective, "energy_j": rp.energy_j, "time_s": rp.time_s, "length_m": rp.route.length_m,
             "runs": len(rp.runs), "turns_in_place": len(rp.turns)}
    return TimedRoute(f"profile_{rp.objective}", arr["t"], arr["x"], arr["y"], z, arr["heading"], arr["pitch"], arr["speed"], props,
                      arr["pl"], arr["pr"], arr["energy"])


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
    import time

    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    ts.register(get_types_from_msg(ROUTE_STATE_MSG, ROUTE_STATE_TYPE))
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    PoseStamped, Pose = T["geometry_msgs/msg/PoseStamped"], T["geometry_msgs/msg/Pose"]
    Point, Quat = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"]
    PathMsg, State = T["nav_msgs/msg/Path"], T[ROUTE_STATE_TYPE]
    F64, Layout, Dim = T["std_msgs/msg/Float64MultiArray"], T["std_msgs/msg/MultiArrayLayout"], T["std_msgs/msg/MultiArrayDimension"]
    t0 = time.time_ns() if start_time_ns is None else int(start_time_ns)

    def at(sec: float) -> int:
        return t0 + int(round(sec * 1e9))

    def stamp(ns: int) -> Any:
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def opt(a: np.ndarray, k: int) -> float:
        return float(a[k]) if a.size > k and math.isfinite(a[k]) else math.nan

    path = Path(path)
    with atomic_path(path) as tmp:
        work = Path(tempfile.mkdtemp(prefix=f".{path.stem}.", dir=str(path.parent)))
        try:
            bag = work / "bag"
            with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
                for r in routes:
                    ns = [at(float(tk)) for tk in r.t]
                    if any(b <= a for a, b in zip(ns, ns[1:])):
                        raise SolverError(f"route {r.label}: pose times are not strictly increasing")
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
            os.replace(next(bag.glob("*.mcap")), tmp)
        finally:
            shutil.rmtree(work, ignore_errors=True)
    return str(path)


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
    from datetime import datetime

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
    from decimal import Decimal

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


__all__ = ["TimedRoute", "route_from_plan", "route_from_profile", "route_from_route_profile", "write_route_mcap", "route_geojson", "write_route_files",
           "route_file_names", "to_lonlat", "from_lonlat", "LOCAL_FRAME",
           "quaternion_yaw_pitch", "ROUTE_STATE_MSG", "ROUTE_STATE_TYPE", "parse_start_time"]
