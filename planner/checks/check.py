"""Feasibility of a speed profile on its continuous path (``evaluate_path_motion``), the
dense check the profile's verification, ``check`` of a profile's JSON (``check_profile``) and
the assessment share; ``check_plan`` checks a plan's JSON as planned.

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
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from skidsteer.model import dynamics as D
from skidsteer.model import params as P
from skidsteer.model import power as PW
from skidsteer.model.errors import InputError
from skidsteer.model.feasibility import violation_dict
from skidsteer.model.feasibility_trajectory import DENSE_SPACING_M, path_wheel_accelerations, peak_values
from skidsteer.model.kinematics import wheel_speeds_from_curvature
from skidsteer.model.limits import Violation, check_limits, excess_pct, roles_from_speeds, side_margins
from skidsteer.model.params import Terrain, Vehicle
from skidsteer.model.robot import wheel_states, with_effects
from skidsteer.model.status import CheckStatus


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


def _limit_excess(left: Any, right: Any, vehicle: Vehicle) -> dict[str, float | None]:
    """Largest excess [%] over each limit on either side (``None``: the limit is not set)."""
    rel = excess_pct(left, right, vehicle)
    excess: dict[str, float | None] = {q: float(np.max(rel[q])) if q in rel else None for q in ("power", "voltage", "current", "speed")}
    if "total-power" in rel:
        excess["total-power"] = float(np.max(rel["total-power"]))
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
            wl_res, wr_res = np.where(moving, wl[sel], ul), np.where(moving, wr[sel], ur)

            def resistance(_wl: Any, _wr: Any, th: Any, loads: Any, wl_res: Any = wl_res, wr_res: Any = wr_res, tr: Terrain = tr) -> Any:
                return D.resistance_torques(wl_res, wr_res, vehicle, tr, contact=D.Contact(pitch=th, law=law, loads=loads))  # type: ignore[arg-type]

            L, R = wheel_states(vehicle, tr, wl[sel], wr[sel], dwl, dwr, pitch=pitch[sel], effects=rfx, values=robot.values, law=law,  # type: ignore[arg-type]
                                resistance=resistance)
            for side, ms in (("left", L), ("right", R)):
                for f in fields:
                    got[side][f][sel] = np.asarray(getattr(ms, f), float)
            continue
        tau_l[sel], tau_r[sel] = D.inverse_dynamics(np.where(moving, wl[sel], ul), np.where(moving, wr[sel], ur), dwl, dwr, vehicle, tr, contact=D.Contact(pitch=pitch[sel], law=law))  # type: ignore[arg-type]
    if rfx:
        left = PW.motor_state(got["left"]["tau"], wl, vehicle, i=got["left"]["i"], U=got["left"]["U"], P=got["left"]["P"])
        right = PW.motor_state(got["right"]["tau"], wr, vehicle, i=got["right"]["i"], U=got["right"]["U"], P=got["right"]["P"])
    elif any(not getattr(e, "reporting_only", False) for e in effects):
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
    path : skidsteer.planner.routes.ground_path.GroundPath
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
    excess = _limit_excess(left, right, vehicle)
    viol = check_limits(left, right, vehicle, at=s, roles=roles_from_speeds(left.omega, right.omega), rtol=rtol)
    spacing = float(np.max(np.diff(s)[same])) if np.any(same) else 0.0
    return PathMotionCheck(s, t, v, k, left, right, spacing, excess, energy, float(t[-1]), tuple(viol), source, interval_energy_j=per)


# ---------------------------------------------------------------------------------------
# what the checks of a plan and of a profile share (``check_plan``, ``check_profile``)


def terrain_lookup(known: Mapping[str, Terrain], default: Terrain, vehicle: Vehicle | None = None) -> Any:
    """The terrain of each name a checked file uses, each loaded once.

    ``known`` (the map's), ``default``, else the embedded terrain of that name (with the
    vehicle's values).

    Parameters
    ----------
    known : mapping of str to Terrain
    default : Terrain
    vehicle : Vehicle, optional

    Returns
    -------
    callable(str) -> Terrain
    """
    cache: dict[str, Terrain] = {**known, default.name: default}

    def get(name: str) -> Terrain:
        if name not in cache:
            cache[name] = P.terrain(name, vehicle=vehicle)
        return cache[name]

    return get


def robot_notes(robot: Any) -> list[str]:
    """What of a calibrated robot a check evaluates, for the check's notes.

    Parameters
    ----------
    robot : RobotModel or None

    Returns
    -------
    list of str
        Empty without a robot.
    """
    if robot is None:
        return []
    fx = [e.name for e in robot.drawing_effects]
    out = [f"the calibrated robot of {robot.source or 'the parameter file'}" + (f", with effects {', '.join(fx)} (every hook: loads, torques, currents)" if fx else "")
           + (f"; its fitted terrain values on {', '.join(robot.calibrated)}" if robot.calibrated else "")]
    rep = [e.name for e in robot.reporting_effects]
    if rep:
        out.append(f"effects {', '.join(rep)} are a report of the drive, left out of what the motors draw")
    return out


__all__ = ["PathMotionCheck", "dense_arc_lengths", "evaluate_path_motion", "terrain_lookup", "robot_notes"]
