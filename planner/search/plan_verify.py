"""A planned route rebuilt from its poses with the local planner and re-evaluated with the
exact model (``route_result``): the final speeds at the route's verification points, the
dense verification of every limit and of the clearance, and the route's segments.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

import numpy as np

from skidsteer.model.kinematics import arc_pose
from skidsteer.model.status import PlanStatus

from .arcs import ArcModel
from .arcs_exact import ExactEvaluation, RouteVerification
from .arcs_pieces import Piece, sample_pieces
from .dubins import propagate
from .local import LocalPlanner
from .local_words import Connection
from ..world.maps_model import TerrainMap
from .plan_result import PlanResult
from ..routes.route import Segment

Pose3 = tuple[float, float, float]

#: a route whose dense verification exceeds a limit by more than this is repaired or refused [%]
VERIFY_TOL_PCT = 0.5


#: spacing of the polish's clearance check along a moved vertex's edges [m]
CLEAR_DS_M = 0.01


def route_result(local: LocalPlanner, poses: Sequence[Pose3], common: dict[str, Any], progress: Callable[[str], None] | None = None,
                 verify: bool = True) -> PlanResult:
    """Rebuild a route from its poses with the local planner and evaluate it exactly.

    With ``verify`` (the default) the route is verified at every verification point
    (``ArcModel.dense_samples``: every 5 mm of wheel travel, every 0.01 rad of a turn in
    place, with the map's grade along the heading and terrain at each): the speeds are the
    fastest that keep every limit there, a fixed speed over a limit is slowed in that chunk,
    and a route still over a limit by more than ``VERIFY_TOL_PCT`` is refused.

    Parameters
    ----------
    local : LocalPlanner
        The local planner of the objective and map (its connections cost the edges).
    poses : sequence of (float, float, float)
        The route's poses (x [m], y [m], heading [rad]), start to goal.
    common : dict
        The result fields every outcome shares (objective, planner, map, start, goal, ...).
    progress : callable, optional
    verify : bool
        Verify densely (False: the speeds from 5 cm samples, no ``verified``; for the
        benchmark of the verification's cost).

    Returns
    -------
    PlanResult
        ``NO_FEASIBLE_ROUTE`` when an edge or (at any speed) a segment is infeasible.
    """
    conns: list[Connection] = [local.connect(a, b) for a, b in zip(poses[:-1], poses[1:])]
    if not all(c.feasible for c in conns):
        return PlanResult(PlanStatus.NO_FEASIBLE_ROUTE, message="the planner's path has an infeasible edge", **common)
    pieces: list[Piece] = []
    speeds: list[float] = []
    for a, c in zip(poses[:-1], conns):
        ps = c.pieces(a)
        pieces += ps
        speeds += list(c.speeds)
    model = local.model
    if progress:
        progress("re-evaluating the route with the exact model")
    if local.speed_mps is None:
        # the final speeds come from the exact model at the route's verification points (the
        # planner's are from the fast path at coarser samples): the fastest feasible speed of
        # each chunk (with the robot's effects, its least-cost one), 2 % in reserve
        how = dict(chunk_m=local.chunk_m, objective=local.objective, weight_w=local.weight_w)
        ex_v = model.dense_speeds(pieces, local.max_speed_mps, **how) if verify else model.exact_speeds(pieces, local.max_speed_mps, **how)
        if np.isnan(ex_v).any():
            return PlanResult(PlanStatus.NO_FEASIBLE_ROUTE, message="the exact model finds a segment infeasible at any speed", **common)
        speeds = [float(v) for v in ex_v]
    ver, verified = None, None
    if verify:
        speeds, ver, verified, why = _verify_densely(model, pieces, speeds, local.chunk_m)
        if why:
            return PlanResult(PlanStatus.NO_FEASIBLE_ROUTE, message=why, **common)
    ex = model.exact(pieces, speeds, chunk_m=local.chunk_m)
    segs = _segments(model, pieces, speeds, ex, local.chunk_m, ver)
    fast = {"energy_j": sum(c.energy_j for c in conns), "time_s": sum(c.time_s for c in conns), "length_m": sum(c.length_m for c in conns)}
    cost = sum(c.cost for c in conns)
    status = PlanStatus.OK
    msg = "" if ex.feasible else "the exact model finds a limit exceeded (see violations)"
    return PlanResult(status, message=msg, poses=tuple(poses), pieces=tuple(pieces), speeds=tuple(speeds), planner_cost=cost, fast=fast, exact=ex, segments=segs,
                      verified=verified, **common)


def _verify_densely(model: ArcModel, pieces: Sequence[Piece], speeds: list[float], chunk_m: float) -> tuple[list[float], RouteVerification | None, dict[str, Any] | None, str]:
    """The dense verification of a route at its speeds: continuous clearance, every limit at
    every verification point, a chunk over a limit slowed to its fastest feasible speed.
    Returns the (repaired) speeds, the verification, its ``verified`` record and why the
    route is refused ("": it is not)."""
    # continuously clear, not only at the search's samples: refused like a limit exceeded
    clear = min_clearance_m(model.map, pieces)
    if not clear > 0.0:
        return speeds, None, None, (f"the dense verification finds the robot disc (radius {model.map.robot_radius_m:g} m) {-clear * 100:.1f} cm into an obstacle, "
                                    f"no-go area or the map's bounds (checked every {CLEAR_DS_M * 100:g} cm)")
    ver = model.verify(pieces, speeds, chunk_m=chunk_m)
    bad = np.flatnonzero(ver.chunk_excess_pct > VERIFY_TOL_PCT)
    repaired = 0
    if bad.size:  # a fixed speed (or yaw rate) over a limit somewhere: slow that chunk down
        ok_v = model.dense_speeds(pieces, np.asarray(speeds, float), chunk_m=chunk_m)
        if np.isnan(ok_v[bad]).any():
            k = int(bad[np.isnan(ok_v[bad])][0])
            return speeds, ver, None, f"the exact model finds chunk {k} of the route infeasible at any speed (verified densely)"
        speeds = [float(ok_v[k]) if k in set(bad.tolist()) else v for k, v in enumerate(speeds)]
        repaired = int(bad.size)
        ver = model.verify(pieces, speeds, chunk_m=chunk_m)
    if ver.worst_excess_pct > VERIFY_TOL_PCT:  # never expected after the repair: refuse rather than report it within limits
        return speeds, ver, None, f"the dense verification finds a limit exceeded by {ver.worst_excess_pct:.2f} %"
    verified = ver.to_dict() | {"repaired_chunks": repaired, "peak_power_w": ver.peak_power_w, "min_clearance_m": clear, "clearance_spacing_m": CLEAR_DS_M}
    return speeds, ver, verified, ""


def _segments(model: ArcModel, pieces: Sequence[Piece], speeds: Sequence[float], ex: ExactEvaluation, chunk_m: float,
              ver: RouteVerification | None = None) -> tuple[Segment, ...]:
    """One segment per chunk (a piece, or a part of it no longer than ``chunk_m``)."""
    smp = sample_pieces(pieces, ds=0.05, chunk_m=chunk_m)
    bounds = list(smp.chunk_starts) + [len(smp.x)]
    out = []

    def peak(k: int, a: int, b: int) -> dict[str, float]:  # the dense verification's where there is one
        if ver is not None:
            return {"left": float(ver.chunk_peak_power_w[0][k]), "right": float(ver.chunk_peak_power_w[1][k])}
        return {"left": float(np.max(ex.left.P[a:b])), "right": float(np.max(ex.right.P[a:b]))}

    for k in range(len(smp.chunk_starts)):
        a, b = bounds[k], bounds[k + 1]
        p = pieces[int(smp.chunk_piece[k])]
        s_start = float(smp.s[a] - smp.ds[a] / 2)
        s_piece0 = float(sum(q.length_m for q in pieces[: int(smp.chunk_piece[k])]))
        start = propagate(p.travel_start, p.curvature, s_start - s_piece0)
        if p.reverse:
            start = (start[0], start[1], start[2] - math.pi)
        length = float(np.sum(smp.ds[a:b]))
        t_idx = int(ex.terrain[a])
        terr = model.map.terrains[t_idx]
        tip = p.turn_in_place
        rc = 0.0 if tip else math.inf if p.curvature == 0 else p.radius_m / terr.alpha
        if p.reverse:  # the command in the vehicle's frame: speed -v, radius -R/alpha
            rc = -rc
        out.append(
            Segment(
                start=start, length_m=length, radius_m=p.radius_m, commanded_radius_m=rc, speed_mps=0.0 if tip else -float(speeds[k]) if p.reverse else float(speeds[k]),
                terrain=terr.name, pitch_rad=float(np.mean(ex.pitch[a:b])), energy_j=float(ex.chunk_energy_j[k]),
                time_s=float(ex.chunk_time_s[k]), peak_power_w=peak(k, a, b),
                kind=p.kind, angle_rad=p.angle_rad if tip else 0.0, yaw_rate_rps=math.copysign(float(speeds[k]), p.angle_rad) if tip else 0.0,
            )
        )
    return tuple(out)


def path_points(pieces: Sequence[Piece], ds_m: float = CLEAR_DS_M) -> tuple[np.ndarray, np.ndarray]:
    """Points of the robot's centre along pieces, at most ``ds_m`` apart.

    Both ends of every piece are included (a turn in place: its point).

    Parameters
    ----------
    pieces : sequence of Piece
    ds_m : float
        Largest spacing along a piece [m].

    Returns
    -------
    x, y : ndarray
        [m].
    """
    xs, ys = [np.zeros(0)], [np.zeros(0)]
    for p in pieces:
        x0, y0, h0 = p.travel_start
        if p.turn_in_place:
            xs.append(np.array([x0])), ys.append(np.array([y0]))
            continue
        s = np.linspace(0.0, p.length_m, max(2, math.ceil(p.length_m / ds_m) + 1))
        x, y, _ = arc_pose(np.full(s.shape, x0), np.full(s.shape, y0), np.full(s.shape, h0), s, p.curvature * s)
        xs.append(x), ys.append(y)
    return np.concatenate(xs), np.concatenate(ys)


def min_clearance_m(tmap: TerrainMap, pieces: Sequence[Piece], ds_m: float = CLEAR_DS_M) -> float:
    """The least gap between the robot's disc and anything it must not touch along pieces.

    Bounds, obstacles and no-go areas, checked every ``ds_m`` on the exact map
    (``TerrainMap.clearance_m`` less ``robot_radius_m``; > 0: clear).

    Parameters
    ----------
    tmap : TerrainMap
    pieces : sequence of Piece
    ds_m : float
        Spacing of the check along a piece [m].

    Returns
    -------
    float
        [m] (``inf`` without pieces).
    """
    x, y = path_points(pieces, ds_m)
    return float(np.min(tmap.clearance_m(x, y)) - tmap.robot_radius_m) if x.size else math.inf


__all__ = ["route_result", "path_points", "min_clearance_m", "VERIFY_TOL_PCT", "CLEAR_DS_M"]
