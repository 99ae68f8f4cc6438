"""A ``skidsteer profile --json`` output checked on its continuous path
(:func:`check_profile_data`), and a profiled route (``skidsteer profile PLAN.json --json``)
leg by leg (:func:`check_route_profile_data`): each run's profile as
``check.evaluate_path_motion`` evaluates it, each turn in place at its planned yaw rate
(``route_turns.evaluate_turn``).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, Mapping

import numpy as np

from skidsteer.model.errors import InputError
from skidsteer.model.feasibility_trajectory import DENSE_SPACING_M
from skidsteer.model.feasibility import violation_dict
from skidsteer.model.traction import traction_violations
from skidsteer.model.params import Terrain, Vehicle

from .check import PathMotionCheck, evaluate_path_motion, robot_notes, terrain_lookup
from ..routes.ground_path import with_map
from ..routes.ground_path_files import number_list, path_from_dict
from ..routes.route import Route, driven_legs
from ..routes.route_turns import evaluate_turn, merge_excess


def check_profile_data(data: Mapping[str, Any], src: str, vehicle: Vehicle, terrain: Terrain, *, known: Mapping[str, Terrain] | None = None,
                       tmap: Any = None, law: str = "exponential", spacing_m: float = DENSE_SPACING_M, rtol: float = 0.005,
                       robot: Any = None) -> PathMotionCheck:
    """A ``skidsteer profile --json`` output checked on its continuous path.

    The node speeds (``v^2`` linear in arc length between nodes) on the path's curvature
    knots, with the map's grade when ``tmap`` is given (else the grade stored with the path),
    evaluated every ``spacing_m`` with the exact model; a grade beyond the traction of the
    terrain under it (``traction.traction_violations``, the planner's rule) is a violation.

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
        terrains must carry its values (``calibrated_map.robot_on_map``).

    Returns
    -------
    PathMotionCheck
    """
    if data.get("success") is False:
        raise InputError(f"{src}: the profile was not solved ({data.get('status')}): nothing to check")
    prof = data.get("profile")
    if not isinstance(prof, Mapping):
        raise InputError(f"{src}: no 'profile' object")
    if not isinstance(data.get("path"), Mapping):
        raise InputError(f"{src}: no 'path' object (curvature knots): the profile cannot be checked between its nodes")
    s = number_list(prof, "s_m", f"{src}: profile")
    v = number_list(prof, "v_mps", f"{src}: profile")
    for key in ("t_s", "curvature_per_m", "pitch_rad"):
        if key in prof:
            a = number_list(prof, key, f"{src}: profile")
            if a.size != s.size:
                raise InputError(f"{src}: profile: {key} has {a.size} values but s_m has {s.size}")
    if v.size != s.size:
        raise InputError(f"{src}: profile: v_mps has {v.size} values but s_m has {s.size}")
    path = path_from_dict(data["path"], src, terrain.name)
    if tmap is not None:
        path = with_map(replace(path, pitch_s=None, pitch_values=None), tmap)
    get = terrain_lookup(known or {}, terrain, vehicle)
    terrains = {n: get(n) for n in dict.fromkeys(path.zone_terrain)}
    res = evaluate_path_motion(vehicle, terrains, path, s, v, spacing_m=spacing_m, law=law, rtol=rtol, source=src, robot=robot)
    # the tyres' traction on the grade under each point (the planner's rule)
    under = [terrains[n] if n in terrains else get(n) for n in path.terrain_at(res.s)]
    slip = traction_violations(np.asarray(path.pitch(res.s), float), under, at=res.s)
    notes = [f"checked every {1e3 * res.spacing_m:.1f} mm along the path's curvature knots, v^2 linear in s between the profile's nodes",
             "grade from the map along the path" if tmap is not None else "grade as stored with the path"] + robot_notes(robot)
    vname = (data.get("vehicle") or {}).get("vehicle") if isinstance(data.get("vehicle"), Mapping) else None
    if vname and vname != vehicle.name:
        notes.append(f"profile computed for vehicle {vname!r}, checked for {vehicle.name!r}")
    return replace(res, notes=tuple(notes), violations=tuple(res.violations) + tuple(slip))


def check_route_profile_data(data: Mapping[str, Any], src: str, vehicle: Vehicle, terrain: Terrain, *, known: Mapping[str, Terrain] | None = None,
                             tmap: Any = None, law: str = "exponential", spacing_m: float = DENSE_SPACING_M, robot: Any = None) -> dict[str, Any]:
    """A profiled route (``skidsteer profile PLAN.json --json``) checked leg by leg.

    Each run's profile on its continuous path (:func:`check_profile_data`), each turn in
    place at its planned yaw rate every 0.01 rad of heading (``route_turns.evaluate_turn``), with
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
        ``vehicle`` and ``known``: ``calibrated_map.robot_on_map``).

    Returns
    -------
    dict
        ``kind`` ``"route-profile"``, ``source``, ``feasible``, ``violations`` (each with its
        ``leg``), ``checked`` (``points``, ``spacing_m``, ``turn_spacing_rad``), ``verified``,
        ``duration_s``, ``energy_j``, ``peak_power_w``, ``notes``.
    """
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
    get = terrain_lookup(known or {}, terrain, vehicle)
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
                      "grade from the map" if tmap is not None else "grade as stored with each path"] + robot_notes(robot)}


__all__ = ["check_profile_data", "check_route_profile_data"]
