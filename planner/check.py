"""Feasibility of what the planner writes: speed profiles on their continuous paths
(``evaluate_path_motion``) and the JSON of ``skidsteer profile`` and ``skidsteer plan``.

The model-level checks (constant arcs, timed wheel trajectories, poses) live in
``skidsteer.model.feasibility`` (the package ``skidsteer.planner`` exports them too).

Profiles on a path (``evaluate_path_motion``): node speeds with ``v^2`` linear in arc length
between nodes, on the path's own curvature and grade, every 5 mm, with the exact model. At a
sample where both wheels are at rest the resistance is taken in the direction of motion of
the interval (starting or stopping), its rate-independent limit; at rest over a whole
interval it is zero (static friction holds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Mapping, Sequence

import numpy as np

from skidsteer.model import dynamics as D
from skidsteer.model import power as PW
from skidsteer.model.errors import InputError
from skidsteer.model.feasibility import violation_dict
from skidsteer.model.feasibility_trajectory import DENSE_SPACING_M, path_wheel_accelerations, peak_values
from skidsteer.model.kinematics import wheel_speeds_from_curvature
from skidsteer.model.limits import Violation, check_limits, roles_from_speeds, side_margins, traction_violations
from skidsteer.model.params import Terrain, Vehicle
from skidsteer.model.status import CheckStatus
from skidsteer.model.steady import steady_state


@dataclass(frozen=True)
class PathMotionCheck:
    """A speed profile evaluated densely on its continuous path with the exact model.

    The profile is node speeds, ``v^2`` linear in arc length between nodes (constant
    acceleration per interval), evaluated every ``spacing_m`` metres or closer with the
    exact model (the shear-displacement friction at the actual wheel speeds, the path's
    own curvature and its slope, the grade at each point). Both ends of every interval
    are evaluated with that interval's acceleration (a node is evaluated from both sides).

    Attributes
    ----------
    s, t, v : ndarray (P,)
        Arc length [m], time [s] and speed [m/s] of each evaluated point.
    interval : ndarray of int (P,)
        The node interval of each point.
    left, right : MotorState
        Motor states, arrays (P,).
    spacing_m : float
        Largest distance between evaluated points [m].
    max_excess_pct : mapping str -> float or None
        Per limit, ``100 (max(q / limit) - 1)`` over the points (negative: the margin left;
        ``None`` for an infinite limit).
    energy_j, time_s : float
        Trapezoid in time over the points (time exact for constant acceleration).
    violations : tuple of Violation
        ``at`` is the arc length [m].
    source : str
        What was checked, named in errors and the result (``profile`` by default).
    notes : tuple of str
        Remarks on the check, for the report.
    interval_energy_j : ndarray (N-1,)
        Energy drawn in each node interval [J].
    """

    s: np.ndarray
    t: np.ndarray
    v: np.ndarray
    interval: np.ndarray
    left: PW.MotorState
    right: PW.MotorState
    spacing_m: float
    max_excess_pct: Mapping[str, float | None]
    energy_j: float
    time_s: float
    violations: tuple[Violation, ...]
    source: str = ""
    notes: tuple[str, ...] = ()
    interval_energy_j: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    @property
    def points(self) -> int:
        """Number of evaluated points."""
        return int(self.s.size)

    @property
    def feasible(self) -> bool:
        """No limit violated."""
        return not self.violations

    @property
    def status(self) -> CheckStatus:
        """``FEASIBLE`` or ``INFEASIBLE``."""
        return CheckStatus.of(self.feasible)

    def relative_load(self, vehicle: Vehicle) -> np.ndarray:
        """Largest ``q / limit`` over the limited quantities of both motors, per point.

        Parameters
        ----------
        vehicle : Vehicle

        Returns
        -------
        ndarray (P,)
        """
        out = np.zeros(self.s.size)
        for st in (self.left, self.right):
            for _q, (req, lim) in side_margins(st, vehicle).items():
                if math.isfinite(lim):
                    out = np.maximum(out, np.asarray(req, float) / lim)
        return out

    def verified(self) -> dict[str, Any]:
        """The ``verified`` object of a profile's JSON.

        Returns
        -------
        dict
            ``points``, ``spacing_m``, ``max_excess_pct``, ``energy_j``, ``time_s``.
        """
        return {"points": self.points, "spacing_m": self.spacing_m, "max_excess_pct": dict(self.max_excess_pct),
                "energy_j": self.energy_j, "time_s": self.time_s}

    def to_dict(self) -> dict[str, Any]:
        """The ``check --json`` object of a profile on its path.

        Returns
        -------
        dict
        """
        return {
            "kind": "path-profile",
            "source": self.source,
            "feasible": self.feasible,
            "violations": [dict(violation_dict(v), at_s_m=v.at) for v in self.violations],
            "samples": self.points,
            "checked": {"points": self.points, "spacing_m": self.spacing_m, "along": "arc length"},
            "verified": self.verified(),
            "duration_s": self.time_s,
            "energy_j": self.energy_j,
            "peak": peak_values(self.left, self.right),
            "notes": list(self.notes),
        }


def dense_arc_lengths(s_nodes: np.ndarray, spacing_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Arc lengths every ``spacing_m`` or closer within each node interval, and the interval of each.

    Both ends of each interval are included, so a node shared by two intervals appears
    once per interval.

    Parameters
    ----------
    s_nodes : ndarray (N,)
        Node arc lengths [m], increasing.
    spacing_m : float
        Largest spacing [m].

    Returns
    -------
    s : ndarray (P,)
        Arc lengths [m].
    interval : ndarray of int (P,)
        The node interval of each.
    """
    ds = np.diff(s_nodes)
    n = np.maximum(1, np.ceil(ds / (spacing_m * (1 - 1e-9)))).astype(np.intp)  # never above spacing_m
    k = np.repeat(np.arange(ds.size), n + 1)
    offsets = np.concatenate([[0], np.cumsum(n + 1)[:-1]])
    j = np.arange(int(np.sum(n + 1))) - offsets[k]
    u = j / n[k]
    s = s_nodes[k] + u * ds[k]
    s[j == n[k]] = s_nodes[k + 1][j == n[k]]
    return s, k


def _profile_nodes(s_nodes: Any, v_nodes: Any, length_m: float, spacing_m: float, source: str) -> tuple[np.ndarray, np.ndarray]:
    """A profile's node arc lengths [m] and speeds [m/s], refused with the node named when unusable."""
    s_n = np.asarray(s_nodes, float)
    v_n = np.asarray(v_nodes, float)
    if s_n.shape != v_n.shape or s_n.size < 2:
        raise InputError(f"{source}: {s_n.size} node positions but {v_n.size} speeds (need two or more of each)")
    if not (np.all(np.isfinite(s_n)) and np.all(np.isfinite(v_n))):
        raise InputError(f"{source}: node positions and speeds must be finite numbers")
    if np.any(np.diff(s_n) <= 0):
        k = int(np.flatnonzero(np.diff(s_n) <= 0)[0])
        raise InputError(f"{source}: node {k + 1}: arc length {s_n[k + 1]:g} m does not increase")
    if np.any(v_n < 0):
        raise InputError(f"{source}: node {int(np.argmax(v_n < 0))}: speed {float(np.min(v_n)):g} m/s is negative")
    if abs(s_n[0]) > 1e-9 or abs(s_n[-1] - length_m) > 1e-6 * max(1.0, length_m):
        raise InputError(f"{source}: the nodes span {s_n[0]:g}..{s_n[-1]:g} m but the path is {length_m:g} m long")
    if not (math.isfinite(spacing_m) and spacing_m > 0):
        raise InputError(f"spacing {spacing_m}: must be > 0 m")
    return s_n, v_n


def _limit_excess(left: Any, right: Any, drawn: np.ndarray, vehicle: Vehicle) -> dict[str, float | None]:
    """Largest excess [%] over each limit on either side (``None``: the limit is not set)."""
    excess: dict[str, float | None] = {}
    for q in ("power", "voltage", "current", "speed"):
        worst = None
        for st in (left, right):
            req, lim = side_margins(st, vehicle)[q]
            if math.isfinite(lim):
                e = 100.0 * (float(np.max(req)) / lim - 1.0)
                worst = e if worst is None else max(worst, e)
        excess[q] = worst
    if math.isfinite(vehicle.total_power_limit):
        excess["total-power"] = 100.0 * (float(np.max(drawn)) / vehicle.total_power_limit - 1.0)
    return excess


def _motor_states_on_path(vehicle: Vehicle, terrains: Mapping[str, Terrain], names: np.ndarray, v: np.ndarray, b: np.ndarray,
                          acc: np.ndarray, kap: np.ndarray, dkap: np.ndarray, pitch: np.ndarray, *, law: str, source: str,
                          effects: Sequence[Any], effect_values: Mapping[str, float] | None, effect_terrain: Terrain | None,
                          robot: Any) -> tuple[np.ndarray, np.ndarray, Any, Any]:
    """Wheel speeds [rad/s] and both motors' states at dense samples, each on the terrain under it."""
    n = v.size
    tau_l, tau_r = np.empty(n), np.empty(n)
    wl, wr = np.empty(n), np.empty(n)
    al, ar = np.empty(n), np.empty(n)
    rfx = tuple(robot.drawing_effects) if robot is not None else ()
    fields = ("tau", "i", "U", "P")
    got = {side: {f: np.empty(n) for f in fields} for side in ("left", "right")} if rfx else {}
    for name in dict.fromkeys(names):
        if name not in terrains:
            raise InputError(f"{source}: terrain {name!r} on the path is unknown (known: {', '.join(terrains)})")
        tr = terrains[name]
        sel = names == name
        kc, dkc = tr.alpha * kap[sel], tr.alpha * dkap[sel]
        wl[sel], wr[sel] = wheel_speeds_from_curvature(v[sel], kc, vehicle.r, vehicle.B)
        dwl, dwr = path_wheel_accelerations(acc[sel], b[sel], kc, dkc, vehicle.r, vehicle.B)
        al[sel], ar[sel] = dwl, dwr
        # at rest the resistance is its rate-independent limit in the direction of travel
        ul, ur = wheel_speeds_from_curvature(np.ones(kc.size), kc, vehicle.r, vehicle.B)
        moving = v[sel] > 0
        if rfx:  # the calibrated robot: every hook, the resistance at rest as without effects
            from skidsteer.model.robot import wheel_states

            wl_res, wr_res = np.where(moving, wl[sel], ul), np.where(moving, wr[sel], ur)

            def resistance(_wl: Any, _wr: Any, th: Any, loads: Any, wl_res: Any = wl_res, wr_res: Any = wr_res, tr: Terrain = tr) -> Any:
                return D.resistance_torques(wl_res, wr_res, vehicle, tr, pitch=th, law=law, loads=loads)  # type: ignore[arg-type]

            L, R = wheel_states(vehicle, tr, wl[sel], wr[sel], dwl, dwr, pitch=pitch[sel], effects=rfx, values=robot.values, law=law,  # type: ignore[arg-type]
                                resistance=resistance)
            for side, ms in (("left", L), ("right", R)):
                for f in fields:
                    got[side][f][sel] = np.asarray(getattr(ms, f), float)
            continue
        tau_l[sel], tau_r[sel] = D.inverse_dynamics(np.where(moving, wl[sel], ul), np.where(moving, wr[sel], ur), dwl, dwr,
                                                    vehicle, tr, pitch=pitch[sel], law=law)  # type: ignore[arg-type]
    if rfx:
        left = PW.motor_state(got["left"]["tau"], wl, vehicle, i=got["left"]["i"], U=got["left"]["U"], P=got["left"]["P"])
        right = PW.motor_state(got["right"]["tau"], wr, vehicle, i=got["right"]["i"], U=got["right"]["U"], P=got["right"]["P"])
    elif any(not getattr(e, "reporting_only", False) for e in effects):
        from skidsteer.model.robot import with_effects

        left, right = with_effects(vehicle, effect_terrain or next(iter(terrains.values())), wl, wr, al, ar, pitch, tau_l, tau_r, effects, effect_values)
    else:
        left, right = PW.motor_state(tau_l, wl, vehicle), PW.motor_state(tau_r, wr, vehicle)
    return wl, wr, left, right


def evaluate_path_motion(
    vehicle: Vehicle,
    terrains: Mapping[str, Terrain],
    path: Any,
    s_nodes: Any,
    v_nodes: Any,
    *,
    spacing_m: float = DENSE_SPACING_M,
    law: str = "exponential",
    rtol: float = 1e-9,
    source: str = "profile",
    effects: Sequence[Any] = (),
    effect_values: Mapping[str, float] | None = None,
    effect_terrain: Terrain | None = None,
    robot: Any = None,
) -> PathMotionCheck:
    """Evaluate a speed profile densely on its path with the exact model.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle model (geometry, mass, motors and their limits).
    terrains : mapping name -> Terrain
        The terrain of every name on the path.
    path : skidsteer.planner.paths.GroundPath
        The geometric path (curvature knots, terrain zones, grade).
    s_nodes, v_nodes : array_like (N,)
        Node arc lengths [m] (increasing, from 0 to the path's length) and speeds [m/s];
        between nodes ``v^2`` is linear in ``s``.
    spacing_m : float
        Largest distance between evaluated points [m].
    law : str
        Friction law.
    rtol : float
        Relative tolerance on each limit.
    source : str
        Named in errors and the result.
    effects, effect_values, effect_terrain : optional
        A robot's effects, their values and the terrain they see, as the profile's NLP
        (torques and electrical hooks on the chapter's required torques).
    robot : RobotModel, optional
        A calibrated robot, evaluated as ``check`` and the planner do (``robot.wheel_states``:
        every hook of every effect that draws power, loads and grade included, each point's
        hooks seeing the terrain under it); instead of ``effects``.

    Returns
    -------
    PathMotionCheck
    """
    s_n, v_n = _profile_nodes(s_nodes, v_nodes, path.length, spacing_m, source)
    s, k = dense_arc_lengths(s_n, spacing_m)
    ds_k = np.diff(s_n)[k]
    mid = 0.5 * (s_n[k] + s_n[k + 1])
    probe = s + 1e-9 * ds_k * np.sign(mid - s)  # a node is evaluated on its interval's side
    b0, b1 = v_n[k] ** 2, v_n[k + 1] ** 2
    b = b0 + (b1 - b0) * (s - s_n[k]) / ds_k
    b[s == s_n[k + 1]] = b1[s == s_n[k + 1]]
    v = np.sqrt(np.maximum(b, 0.0))
    acc = (b1 - b0) / (2 * ds_k)
    kap = path.curvature(probe)
    dkap = path.curvature_slope(s, toward=mid)
    pitch = path.pitch(probe)
    names = np.array(path.terrain_at(mid), dtype=object)
    wl, wr, left, right = _motor_states_on_path(vehicle, terrains, names, v, b, acc, kap, dkap, pitch, law=law, source=source, effects=effects,
                                                effect_values=effect_values, effect_terrain=effect_terrain, robot=robot)
    # time: constant acceleration between consecutive samples of an interval
    same = k[1:] == k[:-1]
    vs = v[1:] + v[:-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        dt = np.where(same & (vs > 0), 2 * np.diff(s) / np.where(vs > 0, vs, 1.0), 0.0)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    drawn = np.asarray(PW.total_power(left.P, right.P, vehicle), float)
    e_pairs = dt * (drawn[1:] + drawn[:-1]) / 2
    energy = float(np.sum(e_pairs))
    per = np.zeros(s_n.size - 1)
    np.add.at(per, k[1:], e_pairs)
    excess = _limit_excess(left, right, drawn, vehicle)
    roles = roles_from_speeds(left.omega, right.omega)
    viol = check_limits(left, right, vehicle, at=s, roles=roles, rtol=rtol)
    spacing = float(np.max(np.diff(s)[same])) if np.any(same) else 0.0
    return PathMotionCheck(s, t, v, k, left, right, spacing, excess, energy, float(t[-1]), tuple(viol), source, interval_energy_j=per)


# ---------------------------------------------------------------------------------------
# files written by `skidsteer profile` and `skidsteer plan`


def _terrain_lookup(known: Mapping[str, Terrain], default: Terrain, vehicle: Vehicle | None = None) -> Any:
    from skidsteer.model import params as P

    cache: dict[str, Terrain] = {**known, default.name: default}

    def get(name: str) -> Terrain:
        if name not in cache:
            cache[name] = P.terrain(name, vehicle=vehicle)
        return cache[name]

    return get


def _robot_notes(robot: Any) -> list[str]:
    """What of a calibrated robot a check evaluates (empty without one)."""
    if robot is None:
        return []
    fx = [e.name for e in robot.drawing_effects]
    out = [f"the calibrated robot of {robot.source or 'the parameter file'}" + (f", with effects {', '.join(fx)} (every hook: loads, torques, currents)" if fx else "")
           + (f"; its fitted terrain values on {', '.join(robot.calibrated)}" if robot.calibrated else "")]
    rep = [e.name for e in robot.reporting_effects]
    if rep:
        out.append(f"effects {', '.join(rep)} are a report of the drive, left out of what the motors draw")
    return out


def check_profile_data(data: Mapping[str, Any], src: str, vehicle: Vehicle, terrain: Terrain, *, known: Mapping[str, Terrain] | None = None,
                       tmap: Any = None, law: str = "exponential", spacing_m: float = DENSE_SPACING_M, rtol: float = 0.005,
                       robot: Any = None) -> PathMotionCheck:
    """A ``skidsteer profile --json`` output checked on its continuous path.

    The node speeds (``v^2`` linear in arc length between nodes) on the path's curvature
    knots, with the map's grade when ``tmap`` is given (else the grade stored with the path),
    evaluated every ``spacing_m`` with the exact model; a grade beyond the traction of the
    terrain under it (``limits.traction_violations``, the planner's rule) is a violation.

    Parameters
    ----------
    data : mapping
        The profile's JSON.
    src : str
        Its name (in errors).
    vehicle, terrain : Vehicle, Terrain
        The vehicle checked, and the terrain of names not in ``known``.
    known : mapping str -> Terrain, optional
        Terrains by name (e.g. the map's).
    tmap : TerrainMap, optional
        The map whose grade applies along the path.
    law : str
    spacing_m : float
        Largest distance between evaluated points [m].
    rtol : float
        Tolerance on each limit (the profile's own verification accepts 0.5 %).
    robot : RobotModel, optional
        The calibrated robot (``evaluate_path_motion(robot=...)``); ``vehicle`` and the
        terrains must carry its values (``assessment.robot_on_map``).

    Returns
    -------
    PathMotionCheck
    """
    from . import paths as pp

    if data.get("success") is False:
        raise InputError(f"{src}: the profile was not solved ({data.get('status')}): nothing to check")
    prof = data.get("profile")
    if not isinstance(prof, Mapping):
        raise InputError(f"{src}: no 'profile' object")
    if not isinstance(data.get("path"), Mapping):
        raise InputError(f"{src}: no 'path' object (curvature knots): the profile cannot be checked between its nodes")
    s = pp._array(prof, "s_m", f"{src}: profile")
    v = pp._array(prof, "v_mps", f"{src}: profile")
    for key in ("t_s", "curvature_per_m", "pitch_rad"):
        if key in prof:
            a = pp._array(prof, key, f"{src}: profile")
            if a.size != s.size:
                raise InputError(f"{src}: profile: {key} has {a.size} values but s_m has {s.size}")
    if v.size != s.size:
        raise InputError(f"{src}: profile: v_mps has {v.size} values but s_m has {s.size}")
    path = pp.path_from_dict(data["path"], src, terrain.name)
    if tmap is not None:
        path = pp.with_map(replace(path, pitch_s=None, pitch_values=None), tmap)
    get = _terrain_lookup(known or {}, terrain, vehicle)
    terrains = {n: get(n) for n in dict.fromkeys(path.zone_terrain)}
    res = evaluate_path_motion(vehicle, terrains, path, s, v, spacing_m=spacing_m, law=law, rtol=rtol, source=src, robot=robot)
    # the tyres' traction on the grade under each point (the planner's rule)
    under = [terrains[n] if n in terrains else get(n) for n in path.terrain_at(res.s)]
    slip = traction_violations(np.asarray(path.pitch(res.s), float), under, at=res.s)
    notes = [f"checked every {1e3 * res.spacing_m:.1f} mm along the path's curvature knots, v^2 linear in s between the profile's nodes",
             "grade from the map along the path" if tmap is not None else "grade as stored with the path"] + _robot_notes(robot)
    vname = (data.get("vehicle") or {}).get("vehicle") if isinstance(data.get("vehicle"), Mapping) else None
    if vname and vname != vehicle.name:
        notes.append(f"profile computed for vehicle {vname!r}, checked for {vehicle.name!r}")
    return replace(res, notes=tuple(notes), violations=tuple(res.violations) + tuple(slip))


def check_route_profile_data(data: Mapping[str, Any], src: str, vehicle: Vehicle, terrain: Terrain, *, known: Mapping[str, Terrain] | None = None,
                             tmap: Any = None, law: str = "exponential", spacing_m: float = DENSE_SPACING_M, robot: Any = None) -> dict[str, Any]:
    """A profiled route (``skidsteer profile PLAN.json --json``) checked leg by leg.

    Each run's profile on its continuous path (:func:`check_profile_data`), each turn in
    place at its planned yaw rate every 0.01 rad of heading (``route.evaluate_turn``), with
    the map's grade when ``tmap`` is given; the legs paired with the route's by
    ``route.driven_legs``.

    Parameters
    ----------
    data : mapping
        The route profile's JSON (``kind`` ``"route-profile"``, with ``legs`` and ``route``).
    src : str
        Its name (in errors).
    vehicle, terrain : Vehicle, Terrain
    known : mapping str -> Terrain, optional
    tmap : TerrainMap, optional
    law : str
    spacing_m : float
    robot : RobotModel, optional
        The calibrated robot every run and turn is evaluated with (its values already in
        ``vehicle`` and ``known``: ``assessment.robot_on_map``).

    Returns
    -------
    dict
        ``kind`` ``"route-profile"``, ``source``, ``feasible``, ``violations`` (each with its
        ``leg``), ``checked`` (``points``, ``spacing_m``, ``turn_spacing_rad``), ``verified``,
        ``duration_s``, ``energy_j``, ``peak_power_w``, ``notes``.
    """
    from .route import Route, driven_legs, evaluate_turn, merge_excess

    if data.get("success") is False:
        raise InputError(f"{src}: the route was not profiled ({data.get('status')}): nothing to check")
    legs = data.get("legs")
    if not isinstance(legs, list) or not legs:
        raise InputError(f"{src}: no 'legs' list (expected the output of `skidsteer profile PLAN.json --json`)")
    if not isinstance(data.get("route"), Mapping):
        raise InputError(f"{src}: no 'route' object: its turns in place cannot be checked")
    for k, leg in enumerate(legs):
        if not isinstance(leg, Mapping) or leg.get("kind") not in ("run", "turn-in-place"):
            raise InputError(f"{src}: leg {k}: expected an object of kind run or turn-in-place")
    route = Route.from_dict(data["route"], source=f"{src}: route")
    get = _terrain_lookup(known or {}, terrain, vehicle)
    terrains = {n: get(n) for n in dict.fromkeys([*(known or {}), *(s.terrain for s in route.segments)])}
    viol: list[dict[str, Any]] = []
    excess: dict[str, float] = {}
    points, spacing, tspace, T, E = 0, 0.0, 0.0, 0.0, 0.0
    peak = {"left": -math.inf, "right": -math.inf}
    for dl in driven_legs(route, legs, source=src):
        k, leg = dl.index, dl.result
        if not dl.is_turn:
            if not isinstance(leg.get("profile"), Mapping):
                raise InputError(f"{src}: leg {k}: no 'profile' object")
            res = check_profile_data(leg["profile"], f"{src}: leg {k}", vehicle, terrain, known=terrains, tmap=tmap, law=law, spacing_m=spacing_m, robot=robot)
            pl, pr_ = float(np.max(res.left.P)), float(np.max(res.right.P))
            if dl.reverse:  # driven backwards: the profile's left motor is the vehicle's right one
                pl, pr_ = pr_, pl
            points, spacing, T, E = points + res.points, max(spacing, res.spacing_m), T + res.time_s, E + res.energy_j
            merge_excess(excess, res.max_excess_pct)
            found = [dict(violation_dict(v), at_s_m=v.at, leg=k) for v in res.violations]
        else:
            ev = evaluate_turn(dl.leg, vehicle, terrains, tmap, law=law, robot=robot)  # type: ignore[arg-type]
            pl, pr_ = ev.peak_power_w["left"], ev.peak_power_w["right"]
            points, tspace, T, E = points + ev.points, max(tspace, ev.turn_spacing_rad), T + ev.time_s, E + ev.energy_j
            merge_excess(excess, ev.max_excess_pct)
            found = [dict(violation_dict(v), at_heading_change_rad=v.at, leg=k) for v in ev.violations]
        peak["left"], peak["right"] = max(peak["left"], pl), max(peak["right"], pr_)
        viol += found
    return {"kind": "route-profile", "source": src, "feasible": not viol, "violations": viol,
            "checked": {"points": points, "spacing_m": spacing, "turn_spacing_rad": tspace, "along": "arc length of each run, heading of each turn in place"},
            "verified": {"points": points, "spacing_m": spacing, "turn_spacing_rad": tspace, "max_excess_pct": excess, "energy_j": E, "time_s": T},
            "duration_s": T, "energy_j": E, "peak_power_w": peak,
            "notes": ["each run checked on its continuous path, v^2 linear in s between the profile's nodes; each turn in place at its planned yaw rate",
                      "grade from the map" if tmap is not None else "grade as stored with each path"] + _robot_notes(robot)}


def _check_turn_segment(seg: Mapping[str, Any], where: str, k: int, vehicle: Vehicle, get: Any, tmap: Any, law: str,
                        peak: dict[str, float], robot: Any = None) -> tuple[Any, list[dict[str, Any]]]:
    """A plan's turn in place checked (``route.evaluate_turn``): its evaluation and
    violations; ``peak`` updated in place."""
    from .route import evaluate_turn, segment_from_dict

    tseg = segment_from_dict(seg, where)
    terrains = {t.name: get(t.name) for t in tmap.terrains} if tmap is not None else {}
    ev = evaluate_turn(tseg, vehicle, {**terrains, tseg.terrain: get(tseg.terrain)}, tmap, law=law, robot=robot)
    peak["left"], peak["right"] = max(peak["left"], ev.peak_power_w["left"]), max(peak["right"], ev.peak_power_w["right"])
    return ev, [dict(violation_dict(v), segment=k, at_heading_change_rad=v.at) for v in ev.violations]


def _segment_motion(seg: Mapping[str, Any], where: str, length: float) -> tuple[float | None, float | None, float]:
    """A plan segment's ground-track curvature [1/m] (or its commanded curvature) and signed speed [m/s]."""
    from . import paths as pp

    if "commanded_radius_m" in seg:
        kc_cmd, kap = pp._radius_to_curvature(seg["commanded_radius_m"], where), None
    else:
        kap, kc_cmd = pp._radius_to_curvature(pp._first(seg, ("radius_m", "radius")), where), None
    if not math.isfinite(kap if kap is not None else kc_cmd):
        raise InputError(f"{where}: radius 0 (a point turn) with length {length:g} m: a point turn has no arc length")
    sp = pp._first(seg, ("speed_mps", "speed", "v_mps"))
    if sp is None:
        raise InputError(f"{where}: no speed_mps: a plan segment is checked at its planned speed")
    signed = pp._number(sp, f"{where}: speed_mps")
    if signed == 0:
        raise InputError(f"{where}: speed 0 m/s on a {length:g} m segment: it never gets there")
    return kap, kc_cmd, -abs(signed) if pp.is_reverse(seg) else signed


def _segment_ground(seg: Mapping[str, Any], where: str, tmap: Any, u: np.ndarray, curv: float, rev: bool, tname: str) -> tuple[np.ndarray, list[str]]:
    """Grade [rad] along the heading and terrain names at arc lengths ``u`` [m] of a segment: the map's where
    the segment has a start pose, else the segment's own."""
    from . import paths as pp

    st0 = seg.get("start")
    if tmap is not None and isinstance(st0, Mapping):
        from .dubins import propagate

        x0 = (pp._number(st0.get("x", 0.0), f"{where}: start x"), pp._number(st0.get("y", 0.0), f"{where}: start y"), pp._number(st0.get("heading", 0.0), f"{where}: start heading"))
        # driven backwards: the ground track runs along heading + pi, its curvature the travel's
        poses = np.array([propagate((x0[0], x0[1], x0[2] + (math.pi if rev else 0.0)), curv, float(d)) for d in u])
        if rev:
            poses[:, 2] -= math.pi
        pitch = np.asarray(tmap.pitch(poses[:, 0], poses[:, 1], poses[:, 2]), float)
        return pitch, [tmap.terrains[int(i)].name for i in np.asarray(tmap.terrain_index(poses[:, 0], poses[:, 1])).ravel()]
    pit = pp._number(pp._first(seg, ("pitch_rad", "pitch"), 0.0) or 0.0, f"{where}: pitch_rad")
    return np.full(u.size, pit), [tname] * u.size


def check_plan_data(data: Mapping[str, Any], src: str, vehicle: Vehicle, terrain: Terrain, *, known: Mapping[str, Terrain] | None = None,
                    tmap: Any = None, law: str = "exponential", spacing_m: float = DENSE_SPACING_M, robot: Any = None) -> dict[str, Any]:
    """A ``skidsteer plan --json`` output checked as planned.

    Each segment steady at its planned speed (its sign the direction of travel), every
    ``spacing_m`` along it, with the map's grade and terrain at each point when ``tmap`` is
    given (else the segment's), both ends of each segment included; a grade beyond the
    traction of the terrain under it (``limits.traction_violations``, the planner's rule) is
    a violation. Each turn in place is checked at its planned yaw rate every 0.01 rad of
    heading, with the map's grade along the heading (``route.evaluate_turn``). Speed changes
    between segments are instantaneous, as the plan states: the energy is each segment's
    steady power (trapezoid over its points) times its time, plus the turns'.

    Parameters
    ----------
    data : mapping
        The plan's JSON.
    src : str
        Its name (in errors).
    vehicle, terrain : Vehicle, Terrain
    known : mapping str -> Terrain, optional
    tmap : TerrainMap, optional
    law : str
    spacing_m : float
        Spacing of the checked points along each segment [m].
    robot : RobotModel, optional
        The calibrated robot every segment and turn is evaluated with (its values already
        in ``vehicle`` and ``known``: ``assessment.robot_on_map``).

    Returns
    -------
    dict
        The ``check --json`` object of a plan: ``kind``, ``source``, ``feasible``,
        ``violations`` (with ``segment``), ``segments_checked``, ``checked``,
        ``peak_power_w``, ``energy_j`` [J], ``duration_s`` [s], ``notes``.
    """
    from . import paths as pp

    segs = data.get("segments")
    if not isinstance(segs, list):
        raise InputError(f"{src}: 'segments' must be a list (got {type(segs).__name__})")
    if not segs:
        raise InputError(f"{src}: the plan has no segments: nothing to check")
    get = _terrain_lookup(known or {}, terrain, vehicle)
    fx = tuple(robot.drawing_effects) if robot is not None else ()
    fx_values = dict(robot.values) if robot is not None else None
    viol: list[dict[str, Any]] = []
    notes: list[str] = []
    s0, checked, points, turns, peak = 0.0, 0, 0, 0, {"left": -math.inf, "right": -math.inf}
    energy, duration = 0.0, 0.0
    for k, seg in enumerate(segs):
        where = f"{src}: segment {k}"
        if not isinstance(seg, Mapping):
            raise InputError(f"{where}: not an object")
        length = pp._number(pp._first(seg, ("length_m", "length", "arc_length_m"), None), f"{where}: length_m")
        if length < 0:
            raise InputError(f"{where}: length {length:g} m is negative")
        if pp.is_turn_in_place(seg):  # at its yaw rate, every 0.01 rad of heading, with the map's grade along the heading
            ev, found = _check_turn_segment(seg, where, k, vehicle, get, tmap, law, peak, robot)
            checked, points, turns = checked + 1, points + ev.points, turns + 1
            energy, duration = energy + ev.energy_j, duration + ev.time_s
            viol += found
            continue
        if length == 0:
            notes.append(f"segment {k}: zero length: nothing to check")
            continue
        kap, kc_cmd, signed = _segment_motion(seg, where, length)
        speed = abs(signed)
        tname = str(seg.get("terrain", terrain.name))
        n = max(1, int(math.ceil(length / spacing_m)))
        u = np.arange(n + 1) / n * length  # equal parts, both ends included (a limit at an end must not fall between points)
        n += 1
        pitch, names = _segment_ground(seg, where, tmap, u, kap if kap is not None else (-1.0 if signed < 0 else 1.0) * kc_cmd / get(tname).alpha,
                                       signed < 0, tname)
        if np.any(np.abs(pitch) >= 1.0):
            raise InputError(f"{where}: pitch {float(np.max(np.abs(pitch))):g} rad is not a grade")
        checked += 1
        points += n
        arr = np.array(names, dtype=object)
        drawn = np.empty(n)
        for name in dict.fromkeys(names):
            tr = get(name)
            sel = arr == name
            kc = kc_cmd if kc_cmd is not None else tr.alpha * kap * (-1.0 if signed < 0 else 1.0)  # the command in the vehicle's frame
            rc = math.inf if kc == 0 else 1.0 / kc
            st = steady_state(vehicle, tr, signed, np.full(int(sel.sum()), rc), pitch=pitch[sel], law=law, effects=fx, values=fx_values)  # type: ignore[arg-type]
            drawn[sel] = np.asarray(PW.total_power(st.left.P, st.right.P, vehicle), float)
            peak["left"], peak["right"] = max(peak["left"], float(np.max(st.left.P))), max(peak["right"], float(np.max(st.right.P)))
            for v in check_limits(st.left, st.right, vehicle, at=s0 + u[sel], roles=roles_from_speeds(st.left.omega, st.right.omega)):
                d = violation_dict(v)
                d["segment"] = k
                viol.append(d)
        for v in traction_violations(pitch, [get(nm) for nm in names], at=s0 + u):
            viol.append(dict(violation_dict(v), segment=k))
        dt = length / speed
        energy += float(np.sum(0.5 * (drawn[1:] + drawn[:-1]))) / (n - 1) * dt
        duration += dt
        s0 += length
    if checked == 0:
        raise InputError(f"{src}: no segment with a length and a speed: nothing to check")
    if s0 < pp.MIN_LENGTH_M and turns == 0:
        raise InputError(f"{src}: the segments add up to {s0:g} m (< {pp.MIN_LENGTH_M:g} m): nothing to check")
    notes.append("each segment checked as a steady arc at its planned speed" + (", with the map's grade and terrain" if tmap is not None else ", with the segment's grade")
                 + (f"; {turns} turn(s) in place checked at their planned yaw rate every 0.01 rad of heading" if turns else "")
                 + "; speed changes between segments are instantaneous, as planned (energy_j is the steady segments' and turns'; "
                 "profile it with `skidsteer profile` to time them)")
    notes += _robot_notes(robot)
    return {"kind": "plan", "source": src, "feasible": not viol, "violations": viol, "segments_checked": checked,
            "checked": {"points": points, "spacing_m": spacing_m, "along": "arc length"}, "peak_power_w": peak,
            "energy_j": energy, "duration_s": duration, "notes": notes}


__all__ = [
    "check_profile_data",
    "check_route_profile_data",
    "check_plan_data",
    "PathMotionCheck",
    "dense_arc_lengths",
    "evaluate_path_motion",
]
