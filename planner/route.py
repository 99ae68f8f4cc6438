"""One route from the planner to the robot: the :class:`Route` a plan returns (its
segments: straights, arcs, turns in place, reversing pieces), read back from a plan's JSON
as the same route, split into the runs a speed profile drives from rest to rest, and its
turns in place evaluated densely with the exact model.

``profile``, ``pareto``, ``check``, ``route_export``, the sweep and the plots take a
``Route`` as it is: ``Route.from_result`` (a ``PlanResult``) and ``Route.from_dict`` (its
JSON, ``skidsteer plan --json``) give the identical route.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model import power as PW
from skidsteer.model.errors import InputError
from skidsteer.model.limits import Violation, check_limits, roles_from_speeds, side_margins, traction_violations
from skidsteer.model.steady import turn_in_place

from .arcs import VERIFY_DPSI_RAD
from .plan import Segment

Pose3 = tuple[float, float, float]


def _num(v: Any, where: str) -> float:
    """A JSON number (``"inf"``/``"-inf"`` as written by ``jsonable``)."""
    if isinstance(v, str) and v.strip().lower() in ("inf", "+inf", "infinity", "-inf", "-infinity"):
        return -math.inf if v.strip().startswith("-") else math.inf
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(f"{where}: {v!r} is not a number")
    return float(v)


def _finite(v: Any, where: str) -> float:
    f = _num(v, where)
    if not math.isfinite(f):
        raise InputError(f"{where}: {v!r} is not a finite number")
    return f


def segment_from_dict(d: Mapping[str, Any], where: str, start: Pose3 | None = None) -> Segment:
    """A route segment from its JSON object (``Segment.to_dict``).

    Parameters
    ----------
    d : mapping
        The segment's object: ``kind``, ``start`` ``{x, y, heading}``, ``length_m``,
        ``radius_m`` (signed, ``"inf"`` straight), ``commanded_radius_m``, ``speed_mps``
        (negative: reversing; optional, NaN when absent), ``terrain``, ``pitch_rad``, ``energy_j``, ``time_s``,
        ``peak_power_w``; a turn in place also ``angle_rad`` and ``yaw_rate_rps``.
    where : str
        Named in errors (file and segment).
    start : (float, float, float), optional
        The pose where the previous segment ended, used when ``start`` is missing.

    Returns
    -------
    Segment

    Raises
    ------
    InputError
        A missing or malformed field, named.
    """
    from . import paths as pp

    if not isinstance(d, Mapping):
        raise InputError(f"{where}: not an object")
    if "kind" in d:
        kind = str(d.get("kind", "")).lower().replace("_", "-")
        if kind not in ("straight", "arc", "turn-in-place"):
            raise InputError(f"{where}: kind {d.get('kind')!r}: use straight, arc or turn-in-place")
    else:  # a hand-written segment: its kind from its length and radius
        r = d.get("radius_m")
        kind = "turn-in-place" if pp.is_turn_in_place(d) else "straight" if r is None or (isinstance(r, (str, int, float)) and not math.isfinite(_num(r, f"{where}: radius_m"))) else "arc"
    st = d.get("start")
    if isinstance(st, Mapping):
        pose = tuple(_finite(st.get(c), f"{where}: start {c}") for c in ("x", "y", "heading"))
    elif st is None:  # where the previous segment ended (the first: the origin, heading 0)
        pose = start if start is not None else (0.0, 0.0, 0.0)
    else:
        raise InputError(f"{where}: start {st!r}: need an object {{x, y, heading}} [m, m, rad]")

    def get(key: str, default: Any = None) -> Any:
        if key not in d:
            if default is None:
                raise InputError(f"{where}: no {key!r}")
            return default
        return d[key]

    tip = kind == "turn-in-place"
    length = _finite(get("length_m", 0.0 if tip else None), f"{where}: length_m")
    if length < 0 or (tip and length != 0.0) or (not tip and length == 0.0):
        raise InputError(f"{where}: length {length}: a {kind} needs {'0' if tip else 'a positive length'} [m]")
    radius = 0.0 if tip else _num(d.get("radius_m", math.inf) if kind == "straight" else get("radius_m"), f"{where}: radius_m")
    if kind == "arc" and radius == 0:
        raise InputError(f"{where}: radius 0 (a point turn) with length {length:g} m: a point turn has no arc length")
    if kind == "straight" and math.isfinite(radius) or kind == "arc" and not math.isfinite(radius):
        raise InputError(f"{where}: radius_m {radius:g} does not fit a {kind}")
    angle = _finite(get("angle_rad"), f"{where}: angle_rad") if tip else 0.0
    yaw = _finite(get("yaw_rate_rps"), f"{where}: yaw_rate_rps") if tip else 0.0
    if tip and (angle == 0.0 or yaw == 0.0 or math.copysign(1.0, yaw) != math.copysign(1.0, angle)):
        raise InputError(f"{where}: a turn in place needs a non-zero angle_rad and a yaw_rate_rps of its sign (got {angle:g} rad, {yaw:g} rad/s)")
    # a planned speed is optional for driving the route (the profile sets the speeds); its
    # sign is the direction of travel (``direction``/``reverse`` of a hand-written segment too)
    speed = 0.0 if tip else _finite(d["speed_mps"], f"{where}: speed_mps") if d.get("speed_mps") is not None else math.nan
    if not tip and speed == 0.0:
        raise InputError(f"{where}: speed_mps 0 on a {length:g} m {kind}: it never gets there")
    if not tip and pp.is_reverse(d):
        speed = -abs(speed)  # a NaN keeps the sign: ``is_reversed``
    pk = d.get("peak_power_w") or {}
    if not isinstance(pk, Mapping):
        raise InputError(f"{where}: peak_power_w {pk!r} is not an object")
    peak = {k: _num(v, f"{where}: peak_power_w {k}") for k, v in pk.items() if v is not None}
    pitch = _finite(d.get("pitch_rad", 0.0), f"{where}: pitch_rad")
    if abs(pitch) >= pp.MAX_PITCH_RAD:
        raise InputError(f"{where}: pitch {pitch:g} rad is not a grade (|pitch| < {pp.MAX_PITCH_RAD:g} rad)")
    terrain = d.get("terrain", "vinyl")
    if not isinstance(terrain, str):
        raise InputError(f"{where}: terrain {terrain!r} is not a name")
    return Segment(
        start=pose, length_m=length, radius_m=radius,  # type: ignore[arg-type]
        commanded_radius_m=_num(d.get("commanded_radius_m", radius), f"{where}: commanded_radius_m"),
        speed_mps=speed, terrain=terrain, pitch_rad=pitch,
        energy_j=_num(d.get("energy_j", math.nan), f"{where}: energy_j") if d.get("energy_j") is not None else math.nan,
        time_s=_num(d.get("time_s", math.nan), f"{where}: time_s") if d.get("time_s") is not None else math.nan,
        peak_power_w=peak, kind=kind, angle_rad=angle, yaw_rate_rps=yaw,
    )


def is_reversed(seg: Segment) -> bool:
    """Whether a segment is driven backwards (the sign of its ``speed_mps``, also of a NaN).

    Parameters
    ----------
    seg : Segment

    Returns
    -------
    bool
    """
    return seg.kind != "turn-in-place" and math.copysign(1.0, seg.speed_mps) < 0


def segment_end(seg: Segment) -> Pose3:
    """Where a segment ends: (x [m], y [m], vehicle heading [rad]).

    Parameters
    ----------
    seg : Segment

    Returns
    -------
    tuple of 3 float
    """
    from .dubins import propagate

    x, y, h = seg.start
    if seg.kind == "turn-in-place":
        return (x, y, h + seg.angle_rad)
    rev = is_reversed(seg)
    kap = 0.0 if not math.isfinite(seg.radius_m) else 1.0 / seg.radius_m
    ex, ey, eh = propagate((x, y, h + (math.pi if rev else 0.0)), kap, seg.length_m)
    return (ex, ey, eh - (math.pi if rev else 0.0))


@dataclass(frozen=True)
class RouteRun:
    """Consecutive segments driven in one direction without stopping.

    Attributes
    ----------
    reverse : bool
        Driven backwards.
    segments : tuple of Segment
    """

    reverse: bool
    segments: tuple[Segment, ...]

    @property
    def length_m(self) -> float:
        """Length of the run [m]."""
        return float(sum(s.length_m for s in self.segments))

    def path(self, tmap: Any = None, *, transition_m: float | None = None, source: str = "route run") -> Any:
        """The run's ground track as a path over arc length in the direction of travel.

        A reversed run is the same ground track travelled forward (heading + pi, curvature
        of the direction of travel): the model is front-back symmetric, the motors swap sides.

        Parameters
        ----------
        tmap : TerrainMap, optional
            The map: the grade along the direction of travel and the terrain under the path.
        transition_m : float, optional
            Curvature ramp between pieces [m] (default ``paths.DEFAULT_TRANSITION_M``).
        source : str

        Returns
        -------
        GroundPath
        """
        from . import paths as pp

        s0 = self.segments[0].start
        start = (s0[0], s0[1], s0[2] + (math.pi if self.reverse else 0.0))
        kaps = [0.0 if not math.isfinite(s.radius_m) else 1.0 / s.radius_m for s in self.segments]
        # the mean grade along the direction of travel (reversed: the other way round)
        pits = [(-s.pitch_rad if self.reverse else s.pitch_rad) for s in self.segments]
        path = pp.from_pieces([s.length_m for s in self.segments], kaps, [s.terrain for s in self.segments], pits, start=start,
                              transition_m=pp.DEFAULT_TRANSITION_M if transition_m is None else transition_m, source=source)
        return pp.with_map(path, tmap) if tmap is not None else path


@dataclass(frozen=True)
class Route:
    """A planned route: its segments in order, with how it was verified.

    Attributes
    ----------
    segments : tuple of Segment
        Straights, arcs, turns in place and reversing pieces (negative ``speed_mps``), each
        with its geometry, terrain and mean grade, speed or yaw rate, energy and time.
    scenario : str, optional
        The map it was planned on.
    objective : str, optional
    verified : dict, optional
        The planner's dense verification (``points``, ``spacing_m``, ``turn_spacing_rad``,
        ``max_excess_pct``, ...).
    """

    segments: tuple[Segment, ...]
    scenario: str | None = None
    objective: str | None = None
    verified: Mapping[str, Any] | None = field(default=None, compare=True)

    @classmethod
    def from_result(cls, result: Any) -> "Route":
        """The route of a ``plan.solve`` result.

        Parameters
        ----------
        result : PlanResult

        Returns
        -------
        Route
        """
        return cls(tuple(result.segments), result.map_file or result.map_name, result.objective, result.verified)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "plan") -> "Route":
        """The route of a plan's JSON (``skidsteer plan --json``, or one route of ``--compare``).

        Parameters
        ----------
        data : mapping
        source : str
            Named in errors (the file).

        Returns
        -------
        Route

        Raises
        ------
        InputError
            No segments, or a segment that cannot be read (naming it and the field).
        """
        segs = data.get("segments") if isinstance(data, Mapping) else None
        if not isinstance(segs, list) or not segs:
            raise InputError(f"{source}: no 'segments' list (expected the output of `skidsteer plan --json`)")
        out: list[Segment] = []
        for k, d in enumerate(segs):
            out.append(segment_from_dict(d, f"{source}: segment {k}", segment_end(out[-1]) if out else None))
        from .paths import map_reference

        ver = data.get("verified")
        obj = data.get("objective")
        return cls(tuple(out), map_reference(data), obj if isinstance(obj, str) else None, ver if isinstance(ver, Mapping) else None)

    @staticmethod
    def is_route(data: Any) -> bool:
        """Whether a JSON object is a route (a plan's: a non-empty ``segments`` list).

        Parameters
        ----------
        data : Any

        Returns
        -------
        bool
        """
        segs = data.get("segments") if isinstance(data, Mapping) else None
        return isinstance(segs, list) and bool(segs)

    def to_dict(self) -> dict[str, Any]:
        """The route's JSON: ``scenario``, ``objective``, totals, ``verified``, ``segments``.

        Returns
        -------
        dict
        """
        return {"scenario": self.scenario, "objective": self.objective, "energy_j": self.energy_j, "time_s": self.time_s, "length_m": self.length_m,
                "verified": dict(self.verified) if self.verified is not None else None, "segments": [s.to_dict() for s in self.segments]}

    @property
    def energy_j(self) -> float:
        """The planner's energy of the route [J] (sum of its segments)."""
        return float(sum(s.energy_j for s in self.segments))

    @property
    def time_s(self) -> float:
        """The planner's time of the route [s]."""
        return float(sum(s.time_s for s in self.segments))

    @property
    def length_m(self) -> float:
        """Length travelled [m]."""
        return float(sum(s.length_m for s in self.segments))

    @property
    def turns(self) -> tuple[Segment, ...]:
        """The turns in place, in order."""
        return tuple(s for s in self.segments if s.kind == "turn-in-place")

    def legs(self) -> tuple[RouteRun | Segment, ...]:
        """The route as driven: runs (one direction, no stop) and turns in place, in order.

        A turn in place and a change between forward and reverse are stops.

        Returns
        -------
        tuple of RouteRun or Segment
        """
        out: list[RouteRun | Segment] = []
        cur: list[Segment] = []
        rev = False
        for s in self.segments:
            if s.kind == "turn-in-place":
                if cur:
                    out.append(RouteRun(rev, tuple(cur)))
                cur = []
                out.append(s)
                continue
            r = is_reversed(s)
            if cur and r != rev:
                out.append(RouteRun(rev, tuple(cur)))
                cur = []
            rev = r
            cur.append(s)
        if cur:
            out.append(RouteRun(rev, tuple(cur)))
        return tuple(out)

    def runs(self) -> tuple[RouteRun, ...]:
        """The runs of :meth:`legs`, in order."""
        return tuple(leg for leg in self.legs() if isinstance(leg, RouteRun))


@dataclass(frozen=True)
class DrivenLeg:
    """One leg of a route as driven, paired with what was computed for it.

    Attributes
    ----------
    index : int
        The leg's position in ``Route.legs()``.
    leg : RouteRun or Segment
        The run, or the turn-in-place segment.
    result : Any
        What was computed for the leg: a run's profile (``ProfileResult`` or its JSON), a
        turn's ``TurnEvaluation`` (or its JSON).
    """

    index: int
    leg: "RouteRun | Segment"
    result: Any

    @property
    def is_turn(self) -> bool:
        """A turn in place (else a run)."""
        return not isinstance(self.leg, RouteRun)

    @property
    def reverse(self) -> bool:
        """A run driven backwards (its profile's left motor is the vehicle's right one)."""
        return isinstance(self.leg, RouteRun) and self.leg.reverse


def _is_turn_result(x: Any) -> bool:
    """Whether a leg's result is a turn in place's (a ``TurnEvaluation`` or its JSON)."""
    if isinstance(x, Mapping):
        return x.get("kind") == "turn-in-place"
    return isinstance(x, TurnEvaluation)


def driven_legs(route: "Route", results: Sequence[Any], *, source: str = "route") -> tuple[DrivenLeg, ...]:
    """The route's legs (``Route.legs()``: runs and turns in place, in order) paired with their results.

    The one walk over a driven route's legs: ``RouteProfile``, the route files
    (``route_export``), the assessment's samples and ``check`` of a profiled route all
    take each run with its profile and each turn in place with its evaluation from here.

    Parameters
    ----------
    route : Route
    results : sequence
        One per leg, in order (fewer: a route profile that stopped at a failed run): a
        run's profile (``ProfileResult``, or a JSON object of kind ``run``), a turn's
        ``TurnEvaluation`` (or a JSON object of kind ``turn-in-place``).
    source : str
        Named in errors.

    Returns
    -------
    tuple of DrivenLeg

    Raises
    ------
    InputError
        More results than legs, or a result whose kind is not its leg's.
    """
    legs = route.legs()
    if len(results) > len(legs):
        raise InputError(f"{source}: {len(results)} legs but the route has {len(legs)} (runs and turns in place)")
    out = []
    for k, (leg, res) in enumerate(zip(legs, results)):
        turn = not isinstance(leg, RouteRun)
        if _is_turn_result(res) != turn:
            raise InputError(f"{source}: leg {k}: " + ("a turn in place the route does not have" if not turn else "a run where the route turns in place"))
        out.append(DrivenLeg(k, leg, res))
    return tuple(out)


@dataclass(frozen=True)
class TurnEvaluation:
    """A turn in place evaluated with the exact model at its yaw rate.

    Attributes
    ----------
    points : int
    turn_spacing_rad : float
        Heading step between points [rad].
    heading : ndarray (points,)
        Vehicle heading at each point [rad].
    pitch : ndarray (points,)
        Grade along the heading [rad].
    left, right : MotorState
    energy_j, time_s : float
        [J], [s] (trapezoid over the points).
    max_excess_pct : dict of str to float
        Largest excess over each limit [%].
    violations : tuple of Violation
        ``at`` is the heading change from the turn's start [rad].
    yaw_rate_rps : float
        The signed yaw rate evaluated [rad/s].
    """

    points: int
    turn_spacing_rad: float
    heading: np.ndarray
    pitch: np.ndarray
    left: PW.MotorState
    right: PW.MotorState
    energy_j: float
    time_s: float
    max_excess_pct: dict[str, float]
    violations: tuple[Violation, ...]
    yaw_rate_rps: float = math.nan

    @property
    def peak_power_w(self) -> dict[str, float]:
        """Largest power of each motor [W]."""
        return {"left": float(np.max(self.left.P)), "right": float(np.max(self.right.P))}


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
    out: dict[str, float] = {}
    for st in (left, right):
        for q, (req, lim) in side_margins(st, vehicle).items():
            if math.isfinite(lim) and lim > 0:
                out[q] = max(out.get(q, -math.inf), 100.0 * (float(np.max(req)) / lim - 1.0))
    if math.isfinite(vehicle.total_power_limit) and vehicle.total_power_limit > 0:
        drawn = np.asarray(PW.total_power(left.P, right.P, vehicle), float)
        out["total-power"] = 100.0 * (float(np.max(drawn)) / vehicle.total_power_limit - 1.0)
    return out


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
    (``limits.traction_violations``) is a violation too.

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
    from dataclasses import replace as dc_replace

    from skidsteer.model.limits import speed_interval

    unit = evaluate_turn(dc_replace(seg, yaw_rate_rps=math.copysign(1.0, seg.angle_rad)), vehicle, terrains, tmap, dpsi=dpsi, law=law)
    if any(v.quantity == "grade" for v in unit.violations):
        return math.nan  # beyond the tyres' traction at any rate
    lo, hi = speed_interval(vehicle, unit.left.omega, unit.right.omega, unit.left.tau, unit.right.tau, 1.0 - margin)
    w_lo, w_hi = float(np.max(lo)), float(np.min(hi))
    if not _robot_effects(robot)[0]:
        return w_hi if w_hi >= w_lo and w_hi > 0 else math.nan

    def ok(w: float) -> bool:
        ev = evaluate_turn(dc_replace(seg, yaw_rate_rps=math.copysign(w, seg.angle_rad)), vehicle, terrains, tmap, dpsi=dpsi, law=law, robot=robot)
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


def route_terrains(tmap: Any, extra: Mapping[str, P.Terrain] | None = None, names: Sequence[str] = ()) -> dict[str, P.Terrain]:
    """The terrains a route may name: the map's, then ``extra``, then any other by its name.

    Parameters
    ----------
    tmap : TerrainMap, optional
    extra : mapping, optional
    names : sequence of str
        Further names, loaded as embedded terrains.

    Returns
    -------
    dict of str to Terrain
    """
    out: dict[str, P.Terrain] = dict(extra or {})
    if tmap is not None:
        out.update({t.name: t for t in tmap.terrains})
    for nm in names:
        if nm not in out:
            out[nm] = P.terrain(nm)
    return out


def robot_profile_settings(robot: Any) -> dict[str, Any]:
    """The ``ProfileProblem`` settings that put a calibrated robot's smooth effects in a profile.

    The optimiser differentiates its objective and limits: it takes the effects that draw
    power and are smooth (``EffectBase.smooth``), their values, and the calibrated terrain
    their hooks see, as ``skidsteer profile --params`` does; the turns in place take every
    effect (``profile_route(robot=...)``).

    Parameters
    ----------
    robot : RobotModel or None

    Returns
    -------
    dict
        ``effects``, ``effect_values``, ``effect_terrain``; empty without smooth effects.
    """
    smooth = tuple(e for e in robot.drawing_effects if getattr(e, "smooth", True)) if robot is not None else ()
    if not smooth:
        return {}
    cal = robot.calibrated[0] if robot.calibrated else None
    return {"effects": smooth, "effect_values": dict(robot.values), "effect_terrain": robot.terrains.get(cal) if cal else None}


@dataclass(frozen=True)
class RouteInput:
    """A route to drive with the model every stage uses.

    Attributes
    ----------
    route : Route
    tmap : TerrainMap or None
        The map (with a parameter file's terrain values), None for a plan that names none.
    vehicle : Vehicle
        With a parameter file's vehicle values.
    terrains : dict of str to Terrain
    notes : tuple of str
        What of a parameter file was applied.
    robot : RobotModel or None
        The calibrated robot of the parameter file on the map (None without one).
    """

    route: Route
    tmap: Any
    vehicle: P.Vehicle
    terrains: dict[str, P.Terrain]
    notes: tuple[str, ...] = ()
    robot: Any = None


def load_route_input(arg: str, vehicle: str | None, terrain: str | None, params: str | None = None, *, seed: int = 1, progress: Any = None) -> RouteInput | None:
    """The route of a plan's JSON or of a map scenario (planned first), with its model.

    Every option that changes the model reaches every stage alike: the vehicle (``vehicle``
    with ``params``' vehicle values) and the map (``params``' terrain values on the map
    terrain the file was fitted on) plan a scenario's route and drive it.

    Parameters
    ----------
    arg : str
        ``skidsteer plan --json`` output, a ``route.mcap`` that ``plan --out`` wrote (its plan
        topic, ``route_files.read_route_plan``; ``FILE@TOPIC`` names one of several routes), or
        a map scenario name or TOML file.
    vehicle, terrain : str or None
        Vehicle and terrain names or files (the terrain only for a plan that names no map);
        None: the map's vehicle (``pioneer3at`` and ``vinyl`` for a plan that names no map).
    params : str, optional
        A fit's parameter file.
    seed : int
        The planner's seed for a scenario.
    progress : callable(str), optional

    Returns
    -------
    RouteInput or None
        None: ``arg`` is a file that is not a plan (waypoints, a path JSON, a route file
        without a plan topic: read as a path).

    Raises
    ------
    InputError
        A bad plan, an unknown map, or no route found.
    """
    from pathlib import Path

    from .assessment import map_with_params_file
    from .maps import load_map
    from .paths import load_json, map_reference, scenario_map
    from .profile_scenario import plan_scenario_route
    from . import trajectory_files as TF

    from .route_files import is_route_file, read_route_plan

    fs = Path(arg)
    data = None
    if fs.is_file() and fs.suffix == ".json":
        data = load_json(fs)
        if not Route.is_route(data):
            return None
    elif is_route_file(arg):  # a route.mcap of `plan`: the route as planned (its turns in place kept), else a path
        data = read_route_plan(arg)
        if data is None:
            return None
    elif fs.exists() or not (arg in P.available("maps") or fs.suffix == ".toml"):
        return None
    tmap = load_map(arg, vehicle=vehicle) if data is None else scenario_map(map_reference(data), vehicle=vehicle)
    notes: list[str] = []
    robot = None
    if tmap is not None:
        veh = P.vehicle(vehicle or tmap.vehicle_name)  # no vehicle given: the map's own
        if params:
            from .assessment import robot_for_map

            tmap, veh, cal, notes = map_with_params_file(tmap, veh, params, None)
            robot = robot_for_map(params, tmap, veh, cal)
        terrains = TF.map_terrains(tmap)  # the map's terrains by one function (check finds them alike)
    else:
        veh = P.vehicle(vehicle or "pioneer3at")
        veh, terr = PF.apply_params_file(veh, P.terrain(terrain or "vinyl", vehicle=veh), params)
        terrains = {terr.name: terr}
        if params:
            from skidsteer.model.robot import robot_from_params_file

            robot = robot_from_params_file(params, veh, [terr])
    if data is None:
        route, tmap = plan_scenario_route(arg, veh, tmap=tmap, seed=seed, progress=progress)
    else:
        route = Route.from_dict(data, source=str(fs))
    return RouteInput(route, tmap, veh, terrains, tuple(notes), robot)


__all__ = ["robot_profile_settings", "DrivenLeg", "driven_legs", "Route", "RouteInput", "load_route_input", "is_reversed", "fastest_turn_rate", "RouteRun", "TurnEvaluation", "segment_from_dict", "segment_end", "evaluate_turn", "max_excess_pct", "merge_excess", "route_terrains"]
