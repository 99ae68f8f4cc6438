"""A route with its timing: the planned, profiled or route-profiled route as timed poses
(position, heading, grade, speed, power per motor, energy drawn), what ``route_write``
writes to ``route.mcap`` and ``route.geojson``.

Times come from the route's own evaluation: a plan's exact samples at their chunks' planned
speeds (or yaw rates in a turn in place), a profile's node times, a route profile's legs in
order (each turn in place at rest through its evaluated headings).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from skidsteer.model.errors import SolverError
from skidsteer.model.reporting import jsonable

from .route import driven_legs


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
    pl, pr = np.asarray(ex.left.P, float), np.asarray(ex.right.P, float)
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


__all__ = ["TimedRoute", "route_from_plan", "route_from_profile", "route_from_route_profile"]
