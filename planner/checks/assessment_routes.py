"""The trajectories of what ``plan`` and ``profile`` produce, assessed against a fit's
calibration (``assessment.assess_trajectory``): a planned route's exact samples, a speed
profile's nodes, a profiled route's runs and turns in place (with a calibrated robot's
effects in its energy), and a constant arc held steady.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from skidsteer.model import params as P
from skidsteer.model.kinematics import commanded_wheel_speeds
from skidsteer.model.status import CoverageStatus, IntervalStatus

from .assessment import RouteAssessment, Trajectory, assess_trajectory, distinct_samples
from .check import evaluate_path_motion
from ..routes.route import driven_legs
from ..routes.route_turns import evaluate_turn


def route_trajectory(result: Any, tmap: Any) -> Trajectory:
    """A planned route (``plan.PlanResult`` with its exact evaluation) as timed samples.

    Each exact sample is reached at its chunk's planned speed: a moving sample after
    ``ds / |v|``, a turn-in-place sample after ``|d heading| / |yaw rate|``.

    Parameters
    ----------
    result : PlanResult
        A route that was found (``result.exact`` set).
    tmap : TerrainMap
        Its map (the terrain under each sample).

    Returns
    -------
    Trajectory
    """
    ex = result.exact
    ds = np.abs(np.diff(ex.s))
    dpsi = np.abs(np.angle(np.exp(1j * np.diff(ex.heading))))
    tip = np.asarray(ex.yaw_rate, float)[1:] != 0 if len(ex.yaw_rate) else np.zeros(ds.size, bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        dt = np.where(tip, dpsi / np.abs(np.asarray(ex.yaw_rate, float)[1:] if tip.any() else 1.0), ds / np.abs(ex.speed[1:]))
    dt = np.where(np.isfinite(dt), dt, 0.0)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    t, wl, wr, th, tid = distinct_samples(t, ex.left.omega, ex.right.omega, ex.pitch, ex.terrain)
    return Trajectory(t, wl, wr, np.asarray(th, float), [tmap.terrains[int(k)] for k in tid], float(ex.energy_j))


def profile_trajectory(res: Any) -> Trajectory:
    """A solved speed profile (``profile.ProfileResult``) as timed samples.

    The samples are the points of its dense verification (else its nodes), with the path's
    grade and terrain there.

    Parameters
    ----------
    res : ProfileResult
        A profile that solved.

    Returns
    -------
    Trajectory
        Wheel speeds [rad/s], grade [rad] and terrain at strictly increasing times [s],
        with the profile's total energy [J].
    """
    nd, pb = res.nodes, res.problem
    chk = res.verification
    if chk is not None:
        t, s, wl, wr = distinct_samples(chk.t, chk.s, chk.left.omega, chk.right.omega)
    else:
        wl, wr = res.wheel_speeds()
        t, s, wl, wr = distinct_samples(res.t, res.s, wl, wr)
    k = np.clip(np.searchsorted(nd.s, s, side="right") - 1, 0, len(nd.s) - 1)  # the node interval of each point
    pitch = np.interp(s, nd.s, nd.pitch)
    return Trajectory(t, np.asarray(wl, float), np.asarray(wr, float), pitch, [pb.terrain(nd.terrain[int(j)]) for j in k], float(res.total_energy_J))


def route_profile_trajectory(rp: Any) -> Trajectory:
    """A profiled route (``profile.RouteProfile``) as timed samples.

    Each run's dense points (a reversed run's wheels turning backwards, sides swapped), each
    turn in place's points.

    Parameters
    ----------
    rp : RouteProfile
        A route profile that solved.

    Returns
    -------
    Trajectory
        With the route's total energy [J].
    """
    t0, parts = 0.0, []
    for dl in driven_legs(rp.route, rp.legs):
        leg, rev = dl.result, dl.reverse
        if not dl.is_turn:
            tr = profile_trajectory(leg)
            wl, wr = (-tr.omega_r, -tr.omega_l) if rev else (tr.omega_l, tr.omega_r)
            parts.append((tr.t + t0, wl, wr, -tr.pitch if rev else tr.pitch, tr.terrains))
            t0 += float(leg.total_time_s)
        else:
            seg = dl.leg
            # the turn's terrain as the runs have it (the vehicle's values; a route starting with a turn too)
            terr = rp.runs[0].problem.terrain(seg.terrain) if rp.runs else P.terrain(seg.terrain)
            parts.append((t0 + np.linspace(0.0, leg.time_s, leg.points), np.asarray(leg.left.omega, float), np.asarray(leg.right.omega, float), leg.pitch, [terr] * leg.points))
            t0 += float(leg.time_s)
    t = np.concatenate([p[0] for p in parts])
    cols = [np.concatenate([p[i] for p in parts]) for i in (1, 2, 3)]
    terrs = [x for p in parts for x in p[4]]
    idx = np.arange(t.size)
    t, wl, wr, th, k = distinct_samples(t, cols[0], cols[1], cols[2], idx)
    return Trajectory(t, np.asarray(wl, float), np.asarray(wr, float), np.asarray(th, float), [terrs[int(j)] for j in k], float(rp.energy_j))


def route_profile_energy(rp: Any, robot: Any, tmap: Any = None) -> float:
    """A profiled route's energy [J] with every effect of a calibrated robot that draws power.

    Each run's profile re-evaluated densely on its path (``check.evaluate_path_motion`` with
    the robot: the hard switches the profile's optimiser leaves out included), each turn in
    place at its evaluated yaw rate (``route_turns.evaluate_turn`` with the robot): what
    ``check`` reports for the route profile's JSON.

    Parameters
    ----------
    rp : RouteProfile
        A route profile that solved.
    robot : RobotModel
    tmap : TerrainMap, optional
        Its map (the grade along each turn's heading).

    Returns
    -------
    float
    """
    total = 0.0
    for dl in driven_legs(rp.route, rp.legs):
        if dl.is_turn:
            pb = rp.runs[0].problem if rp.runs else None
            terr = {dl.leg.terrain: pb.terrain(dl.leg.terrain)} if pb is not None else dict(robot.terrains)
            if tmap is not None:
                terr.update({t.name: t for t in tmap.terrains})
            ev = evaluate_turn(replace(dl.leg, yaw_rate_rps=dl.result.yaw_rate_rps), robot.vehicle, terr, tmap, law=robot.law, robot=robot)
            total += ev.energy_j
        else:
            res, pb = dl.result, dl.result.problem
            terrains = {n: pb.terrain(n) for n in dict.fromkeys(pb.path.zone_terrain)}
            total += evaluate_path_motion(pb.vehicle, terrains, pb.path, res.s, res.v, law=pb.law, robot=robot).energy_j
    return float(total)


def assess_route_profile(params_path: str, rp: Any, *, robot: Any = None, tmap: Any = None) -> RouteAssessment:
    """Coverage and energy interval of a profiled route under a fit's parameter file.

    Parameters
    ----------
    params_path : str
        The parameter file (``skidsteer fit --out``).
    rp : RouteProfile
        A route profile that solved.
    robot : RobotModel, optional
        The calibrated robot: the route's ``energy_with_effects_j`` is then its exact dense
        re-evaluation with every effect that draws power (:func:`route_profile_energy`,
        as ``check`` of the profile reports it), and the interval is about it.
    tmap : TerrainMap, optional
        The route's map.

    Returns
    -------
    RouteAssessment
    """
    if not rp.success or not rp.runs:
        why = f"the route was not profiled ({rp.status})"
        return RouteAssessment(CoverageStatus.NOT_COVERED, None, IntervalStatus.NOT_COVERED, math.nan, None, coverage_note=why, interval_notes=(why,))
    veh = rp.runs[0].problem.vehicle
    tr = route_profile_trajectory(rp)
    exact = robot is not None and bool(robot.drawing_effects)
    if exact:
        tr = replace(tr, energy_j=route_profile_energy(rp, robot, tmap))
    return assess_trajectory(params_path, tr, veh, law=rp.runs[0].problem.law if rp.runs else "exponential", energy_has_effects=exact)


def assess_profile(params_path: str, res: Any) -> RouteAssessment:
    """Coverage and energy interval of a speed profile under a fit's parameter file.

    Parameters
    ----------
    params_path : str
        The parameter file (``skidsteer fit --out``).
    res : ProfileResult
        The profile; one that did not solve is reported ``not covered`` with no interval.

    Returns
    -------
    RouteAssessment
    """
    if not res.success:
        why = f"the profile did not solve ({res.status})"
        return RouteAssessment(CoverageStatus.NOT_COVERED, None, IntervalStatus.NOT_COVERED, math.nan, None, coverage_note=why, interval_notes=(why,))
    return assess_trajectory(params_path, profile_trajectory(res), res.problem.vehicle, law=res.problem.law)


ARC_ASSESS_S = 10.0  # [s] a constant arc is assessed as this long a steady run


def assess_arc(params_path: str, vehicle: P.Vehicle, terrain: Any, speed: float, radius: float, *, pitch: float = 0.0,
               law: str = "exponential") -> RouteAssessment:
    """Coverage of a constant arc (``check --speed --radius``) under a fit's parameter file.

    The arc is assessed as a steady run of ``ARC_ASSESS_S``; it has no duration of its own,
    so no energy interval is given (the report says so).

    Parameters
    ----------
    params_path : str
        The parameter file (``skidsteer fit --out``).
    vehicle, terrain : Vehicle, Terrain
        The model.
    speed : float
        Commanded speed [m/s].
    radius : float
        Commanded radius [m] (signed, ``inf`` straight).
    pitch : float
        Grade [rad].
    law : str
        Friction law.

    Returns
    -------
    RouteAssessment
        With ``interval_j`` None.
    """
    t = np.linspace(0.0, ARC_ASSESS_S, 21)
    wl, wr = commanded_wheel_speeds(np.full(t.size, float(speed)), np.full(t.size, float(radius)), vehicle.r, vehicle.B)
    a = assess_trajectory(params_path, Trajectory(t, np.asarray(wl, float), np.asarray(wr, float), np.full(t.size, float(pitch)), [terrain] * t.size),
                          vehicle, law=law)
    return replace(a, interval_status=IntervalStatus.NOT_COVERED, interval_j=None, energy_j=math.nan,
                   interval_notes=("a constant arc has no duration: check a timed trajectory (t,v,radius) for an energy interval",))


__all__ = ["route_trajectory", "profile_trajectory", "route_profile_trajectory", "route_profile_energy", "assess_route_profile", "assess_profile", "ARC_ASSESS_S", "assess_arc"]
