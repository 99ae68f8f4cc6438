"""A route's turns in place evaluated densely with the exact model: the torques, powers and
limits every ``dpsi`` of heading at the turn's yaw rate (:func:`evaluate_turn`), the fastest
feasible yaw rate (:func:`fastest_turn_rate`), and the largest excess over each limit of a
leg (:func:`max_excess_pct`, :func:`merge_excess`), as ``plan``'s verification, ``profile``
and ``check`` evaluate turns alike.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, Mapping

import numpy as np

from skidsteer.model import params as P
from skidsteer.model import power as PW
from skidsteer.model.errors import InputError
from skidsteer.model.limits import check_limits, excess_pct, roles_from_speeds, speed_interval
from skidsteer.model.traction import traction_violations
from skidsteer.model.steady import turn_in_place

from ..search.arcs_exact import VERIFY_DPSI_RAD
from .route import Segment, TurnEvaluation


def max_excess_pct(left: PW.MotorState, right: PW.MotorState, vehicle: P.Vehicle) -> dict[str, float]:
    """Largest excess over each finite limit of both motors [%] (negative: headroom).

    Parameters
    ----------
    left, right : MotorState
    vehicle : Vehicle

    Returns
    -------
    dict of str to float
        ``power``, ``voltage``, ``current``, ``speed`` and ``total-power`` (finite limits only).
    """
    return {q: float(np.max(e)) for q, e in excess_pct(left, right, vehicle).items()}


def _robot_effects(robot: Any) -> tuple[tuple[Any, ...], Mapping[str, float] | None]:
    """A calibrated robot's effects that draw power and their values (none without a robot)."""
    if robot is None:
        return (), None
    return tuple(robot.drawing_effects), dict(robot.values)


def evaluate_turn(seg: Segment, vehicle: P.Vehicle, terrains: Mapping[str, P.Terrain], tmap: Any = None, *,
                  dpsi: float = VERIFY_DPSI_RAD, law: str = "exponential", robot: Any = None) -> TurnEvaluation:
    """A turn in place at its yaw rate, every ``dpsi`` of heading (both ends included).

    With the map's grade along the heading and terrain at the turn's point when ``tmap`` is
    given, else the segment's. With ``robot`` (a calibrated ``RobotModel``) the motors' states
    are the robot's: every effect that draws power (``robot.steady_wheels``), as the planner
    and ``check`` evaluate a run. A grade beyond the terrain's traction limit
    (``traction.traction_violations``) is a violation too.

    Parameters
    ----------
    seg : Segment
        A ``turn-in-place`` segment.
    vehicle : Vehicle
    terrains : mapping str -> Terrain
        The terrains by name (the map's).
    tmap : TerrainMap, optional
    dpsi : float
        Largest heading step [rad].
    law : str
        Friction law.
    robot : RobotModel, optional
        The calibrated robot (its drawing effects and their values).

    Returns
    -------
    TurnEvaluation

    Raises
    ------
    InputError
        An unknown terrain.
    """
    n = max(1, int(math.ceil(abs(seg.angle_rad) / dpsi - 1e-9)))
    x, y, h0 = seg.start
    h = h0 + seg.angle_rad * np.arange(n + 1) / n
    if tmap is not None:
        pitch = np.asarray(tmap.pitch(np.full(n + 1, x), np.full(n + 1, y), h), float)
        name = tmap.terrains[int(np.asarray(tmap.terrain_index(np.array([x]), np.array([y]))).ravel()[0])].name
    else:
        pitch, name = np.full(n + 1, seg.pitch_rad), seg.terrain
    if name not in terrains:
        raise InputError(f"turn in place at ({x:g}, {y:g}): terrain {name!r} is unknown (known: {', '.join(terrains)})")
    fx, vals = _robot_effects(robot)
    st = turn_in_place(vehicle, terrains[name], np.full(n + 1, seg.yaw_rate_rps), pitch=pitch, law=law, effects=fx, values=vals)  # type: ignore[arg-type]
    drawn = np.asarray(PW.total_power(st.left.P, st.right.P, vehicle), float)
    dt = abs(seg.angle_rad) / n / abs(seg.yaw_rate_rps)
    viol = check_limits(st.left, st.right, vehicle, at=np.abs(h - h0), roles=roles_from_speeds(st.left.omega, st.right.omega), rtol=1e-9)
    viol = list(viol) + traction_violations(pitch, [terrains[name]] * (n + 1), at=np.abs(h - h0))
    return TurnEvaluation(n + 1, abs(seg.angle_rad) / n, h, pitch, st.left, st.right, float(np.sum(0.5 * (drawn[1:] + drawn[:-1])) * dt),
                          n * dt, max_excess_pct(st.left, st.right, vehicle), tuple(viol), seg.yaw_rate_rps)


def fastest_turn_rate(seg: Segment, vehicle: P.Vehicle, terrains: Mapping[str, P.Terrain], tmap: Any = None, *, dpsi: float = VERIFY_DPSI_RAD,
                      margin: float = 0.0, law: str = "exponential", robot: Any = None) -> float:
    """The fastest yaw rate that keeps every limit through a turn in place (magnitude) [rad/s].

    The friction is rate-independent, so the turn's torques do not depend on its yaw rate and
    each limit is affine in it (``model.limits.speed_interval`` at unit yaw rate); the
    heading's grades every ``dpsi`` as :func:`evaluate_turn` has them. It is also the rate of
    least energy (copper is paid per second).

    Parameters
    ----------
    seg : Segment
    vehicle : Vehicle
    terrains : mapping str -> Terrain
    tmap : TerrainMap, optional
    dpsi : float
        [rad].
    margin : float
        Fraction of every limit kept in reserve.
    law : str
    robot : RobotModel, optional
        The calibrated robot: its effects make the torques and currents depend on the rate,
        so the fastest rate is found by bisection on :func:`evaluate_turn`'s limits (below
        the chapter's affine bound, which the effects only lower or keep).

    Returns
    -------
    float
        NaN when no yaw rate is feasible.
    """
    unit = evaluate_turn(replace(seg, yaw_rate_rps=math.copysign(1.0, seg.angle_rad)), vehicle, terrains, tmap, dpsi=dpsi, law=law)
    if any(v.quantity == "grade" for v in unit.violations):
        return math.nan  # beyond the tyres' traction at any rate
    lo, hi = speed_interval(vehicle, unit.left.omega, unit.right.omega, unit.left.tau, unit.right.tau, 1.0 - margin)
    w_lo, w_hi = float(np.max(lo)), float(np.min(hi))
    if not _robot_effects(robot)[0]:
        return w_hi if w_hi >= w_lo and w_hi > 0 else math.nan

    def ok(w: float) -> bool:
        ev = evaluate_turn(replace(seg, yaw_rate_rps=math.copysign(w, seg.angle_rad)), vehicle, terrains, tmap, dpsi=dpsi, law=law, robot=robot)
        return max(ev.max_excess_pct.values(), default=-100.0) <= -100.0 * margin + 1e-9

    # the effects' currents (a no-load current) add to the chapter's: scan down from its bound
    top = w_hi if w_hi > 0 and math.isfinite(w_hi) else 10.0
    hi_w, lo_w = top, None
    for _ in range(40):
        if ok(hi_w):
            lo_w = hi_w
            break
        hi_w *= 0.5
        if hi_w < 1e-4:
            return math.nan
    if lo_w is None:
        return math.nan
    hi_w = min(2.0 * lo_w, top) if lo_w < top else lo_w
    if hi_w > lo_w and not ok(hi_w):
        for _ in range(30):  # bisect between a feasible and an infeasible rate
            mid = 0.5 * (lo_w + hi_w)
            lo_w, hi_w = (mid, hi_w) if ok(mid) else (lo_w, mid)
            if hi_w - lo_w <= 1e-6 * hi_w:
                break
    return lo_w


def merge_excess(into: dict[str, float], more: Mapping[str, float | None]) -> dict[str, float]:
    """The larger excess of each limit of two ``max_excess_pct`` dicts (``into``, updated).

    Parameters
    ----------
    into : dict
    more : mapping

    Returns
    -------
    dict
        ``into``.
    """
    for q, e in more.items():
        if e is not None:
            into[q] = max(into.get(q, -math.inf), float(e))
    return into


__all__ = ["evaluate_turn", "fastest_turn_rate", "max_excess_pct", "merge_excess"]
