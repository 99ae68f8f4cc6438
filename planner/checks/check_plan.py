"""A ``skidsteer plan --json`` output checked as planned (:func:`check_plan_data`): each
segment steady at its planned speed every few millimetres, with the map's grade and terrain
under each point, each turn in place at its planned yaw rate (``route_turns.evaluate_turn``);
speed changes between segments instantaneous, as the plan states.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from skidsteer.model import power as PW
from skidsteer.model.errors import InputError
from skidsteer.model.feasibility_trajectory import DENSE_SPACING_M
from skidsteer.model.feasibility import violation_dict
from skidsteer.model.limits import check_limits, roles_from_speeds
from skidsteer.model.traction import traction_violations
from skidsteer.model.params import Terrain, Vehicle
from skidsteer.model.steady import steady_state

from .check import robot_notes, terrain_lookup
from ..search.dubins import propagate
from ..routes.ground_path import MIN_LENGTH_M
from ..routes.ground_path_plan import first_field, is_reverse, is_turn_in_place, json_number, radius_to_curvature
from ..routes.route import segment_from_dict
from ..routes.route_turns import evaluate_turn


def _check_turn_segment(seg: Mapping[str, Any], where: str, k: int, vehicle: Vehicle, get: Any, tmap: Any, law: str,
                        peak: dict[str, float], robot: Any = None) -> tuple[Any, list[dict[str, Any]]]:
    """A plan's turn in place checked (``route_turns.evaluate_turn``): its evaluation and
    violations; ``peak`` updated in place."""
    tseg = segment_from_dict(seg, where)
    terrains = {t.name: get(t.name) for t in tmap.terrains} if tmap is not None else {}
    ev = evaluate_turn(tseg, vehicle, {**terrains, tseg.terrain: get(tseg.terrain)}, tmap, law=law, robot=robot)
    peak["left"], peak["right"] = max(peak["left"], ev.peak_power_w["left"]), max(peak["right"], ev.peak_power_w["right"])
    return ev, [dict(violation_dict(v), segment=k, at_heading_change_rad=v.at) for v in ev.violations]


def _segment_motion(seg: Mapping[str, Any], where: str, length: float) -> tuple[float | None, float | None, float]:
    """A plan segment's ground-track curvature [1/m] (or its commanded curvature) and signed speed [m/s]."""
    if "commanded_radius_m" in seg:
        kc_cmd, kap = radius_to_curvature(seg["commanded_radius_m"], where), None
    else:
        kap, kc_cmd = radius_to_curvature(first_field(seg, ("radius_m", "radius")), where), None
    if not math.isfinite(kap if kap is not None else kc_cmd):
        raise InputError(f"{where}: radius 0 (a point turn) with length {length:g} m: a point turn has no arc length")
    sp = first_field(seg, ("speed_mps", "speed", "v_mps"))
    if sp is None:
        raise InputError(f"{where}: no speed_mps: a plan segment is checked at its planned speed")
    signed = json_number(sp, f"{where}: speed_mps")
    if signed == 0:
        raise InputError(f"{where}: speed 0 m/s on a {length:g} m segment: it never gets there")
    return kap, kc_cmd, -abs(signed) if is_reverse(seg) else signed


def _segment_ground(seg: Mapping[str, Any], where: str, tmap: Any, u: np.ndarray, curv: float, rev: bool, tname: str) -> tuple[np.ndarray, list[str]]:
    """Grade [rad] along the heading and terrain names at arc lengths ``u`` [m] of a segment: the map's where
    the segment has a start pose, else the segment's own."""
    st0 = seg.get("start")
    if tmap is not None and isinstance(st0, Mapping):
        x0 = (json_number(st0.get("x", 0.0), f"{where}: start x"), json_number(st0.get("y", 0.0), f"{where}: start y"), json_number(st0.get("heading", 0.0), f"{where}: start heading"))
        # driven backwards: the ground track runs along heading + pi, its curvature the travel's
        poses = np.array([propagate((x0[0], x0[1], x0[2] + (math.pi if rev else 0.0)), curv, float(d)) for d in u])
        if rev:
            poses[:, 2] -= math.pi
        pitch = np.asarray(tmap.pitch(poses[:, 0], poses[:, 1], poses[:, 2]), float)
        return pitch, [tmap.terrains[int(i)].name for i in np.asarray(tmap.terrain_index(poses[:, 0], poses[:, 1])).ravel()]
    pit = json_number(first_field(seg, ("pitch_rad", "pitch"), 0.0) or 0.0, f"{where}: pitch_rad")
    return np.full(u.size, pit), [tname] * u.size


def _check_steady_segment(seg: Mapping[str, Any], where: str, k: int, length: float, s0: float, vehicle: Vehicle, terrain: Terrain, get: Any,
                          tmap: Any, law: str, spacing_m: float, peak: dict[str, float], fx: tuple[Any, ...],
                          fx_values: Mapping[str, float] | None) -> tuple[int, float, float, list[dict[str, Any]]]:
    """A plan's segment of positive length checked steady at its planned speed every
    ``spacing_m`` (both ends included): its points, energy [J], time [s] and violations
    (``at`` the plan's arc length ``s0 + u`` [m]); ``peak`` updated in place."""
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
    viol: list[dict[str, Any]] = []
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
    return n, float(np.sum(0.5 * (drawn[1:] + drawn[:-1]))) / (n - 1) * dt, dt, viol


def check_plan_data(data: Mapping[str, Any], src: str, vehicle: Vehicle, terrain: Terrain, *, known: Mapping[str, Terrain] | None = None,
                    tmap: Any = None, law: str = "exponential", spacing_m: float = DENSE_SPACING_M, robot: Any = None) -> dict[str, Any]:
    """A ``skidsteer plan --json`` output checked as planned.

    Each segment steady at its planned speed (its sign the direction of travel), every
    ``spacing_m`` along it, with the map's grade and terrain at each point when ``tmap`` is
    given (else the segment's), both ends of each segment included; a grade beyond the
    traction of the terrain under it (``traction.traction_violations``, the planner's rule) is
    a violation. Each turn in place is checked at its planned yaw rate every 0.01 rad of
    heading, with the map's grade along the heading (``route_turns.evaluate_turn``). Speed changes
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
        in ``vehicle`` and ``known``: ``calibrated_map.robot_on_map``).

    Returns
    -------
    dict
        The ``check --json`` object of a plan: ``kind``, ``source``, ``feasible``,
        ``violations`` (with ``segment``), ``segments_checked``, ``checked``,
        ``peak_power_w``, ``energy_j`` [J], ``duration_s`` [s], ``notes``.
    """
    segs = data.get("segments")
    if not isinstance(segs, list):
        raise InputError(f"{src}: 'segments' must be a list (got {type(segs).__name__})")
    if not segs:
        raise InputError(f"{src}: the plan has no segments: nothing to check")
    get = terrain_lookup(known or {}, terrain, vehicle)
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
        length = json_number(first_field(seg, ("length_m", "length", "arc_length_m"), None), f"{where}: length_m")
        if length < 0:
            raise InputError(f"{where}: length {length:g} m is negative")
        if is_turn_in_place(seg):  # at its yaw rate, every 0.01 rad of heading, with the map's grade along the heading
            ev, found = _check_turn_segment(seg, where, k, vehicle, get, tmap, law, peak, robot)
            checked, points, turns = checked + 1, points + ev.points, turns + 1
            energy, duration = energy + ev.energy_j, duration + ev.time_s
            viol += found
            continue
        if length == 0:
            notes.append(f"segment {k}: zero length: nothing to check")
            continue
        n, e_seg, dt, found = _check_steady_segment(seg, where, k, length, s0, vehicle, terrain, get, tmap, law, spacing_m, peak, fx, fx_values)
        checked, points, energy, duration = checked + 1, points + n, energy + e_seg, duration + dt
        viol += found
        s0 += length
    if checked == 0:
        raise InputError(f"{src}: no segment with a length and a speed: nothing to check")
    if s0 < MIN_LENGTH_M and turns == 0:
        raise InputError(f"{src}: the segments add up to {s0:g} m (< {MIN_LENGTH_M:g} m): nothing to check")
    notes.append("each segment checked as a steady arc at its planned speed" + (", with the map's grade and terrain" if tmap is not None else ", with the segment's grade")
                 + (f"; {turns} turn(s) in place checked at their planned yaw rate every 0.01 rad of heading" if turns else "")
                 + "; speed changes between segments are instantaneous, as planned (energy_j is the steady segments' and turns'; "
                 "profile it with `skidsteer profile` to time them)")
    notes += robot_notes(robot)
    return {"kind": "plan", "source": src, "feasible": not viol, "violations": viol, "segments_checked": checked,
            "checked": {"points": points, "spacing_m": spacing_m, "along": "arc length"}, "peak_power_w": peak,
            "energy_j": energy, "duration_s": duration, "notes": notes}


__all__ = ["check_plan_data"]
