"""One route from the planner to the robot: the :class:`Route` a plan returns (its
segments, :class:`Segment`: straights, arcs, turns in place, reversing pieces), read back from a
plan's JSON as the same route, split into the runs a speed profile drives from rest to rest,
and each leg paired with what was computed for it (:func:`driven_legs`).

``plan``, ``profile``, ``pareto``, ``check``, ``timed_route``, the sweep and the plots take a
``Route`` as it is: ``Route.from_result`` (a ``PlanResult``) and ``Route.from_dict`` (its
JSON, ``skidsteer plan --json``) give the identical route. Its turns in place are evaluated
in ``route_turns``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from skidsteer.model import power as PW
from skidsteer.model.errors import InputError
from skidsteer.model.limits import Violation

from ..search.dubins import propagate
from .ground_path import DEFAULT_TRANSITION_M, MAX_PITCH_RAD, from_pieces, with_map
from .ground_path_plan import is_reverse, is_turn_in_place
from .route_map import map_reference

Pose3 = tuple[float, float, float]


@dataclass(frozen=True)
class Segment:
    """One stretch of the route planned at one speed (SI units).

    Attributes
    ----------
    start : (float, float, float)
        x [m], y [m], heading [rad].
    length_m : float
    radius_m : float
        Signed geometric radius [m] (``inf`` straight, positive left).
    commanded_radius_m : float
        The differential-drive radius sent to the wheels [m] (radius/alpha of the terrain at
        the segment's start).
    speed_mps : float
    terrain : str
    pitch_rad : float
    energy_j, time_s : float
        From the exact model [J, s].
    peak_power_w : dict of str to float
        From the exact model [W].
    kind : str
        ``"straight"``, ``"arc"`` or ``"turn-in-place"``.
    angle_rad, yaw_rate_rps : float
        A turn in place's signed heading change [rad] and actual yaw rate [rad/s].
    """

    start: Pose3
    length_m: float
    radius_m: float
    commanded_radius_m: float
    speed_mps: float
    terrain: str
    pitch_rad: float
    energy_j: float
    time_s: float
    peak_power_w: dict[str, float]
    kind: str = "straight"  # "straight", "arc" or "turn-in-place"
    angle_rad: float = 0.0  # turn in place: signed heading change (CCW +) [rad]
    yaw_rate_rps: float = 0.0  # turn in place: signed actual yaw rate [rad/s]

    def to_dict(self) -> dict[str, Any]:
        """The segment as its JSON object (``kind`` first; a turn in place adds its angle and yaw rate)."""
        d: dict[str, Any] = {"kind": self.kind}
        if self.kind == "turn-in-place":
            d |= {"angle_rad": self.angle_rad, "yaw_rate_rps": self.yaw_rate_rps}
        return d | {
            "start": {"x": self.start[0], "y": self.start[1], "heading": self.start[2]},
            "length_m": self.length_m,
            "radius_m": self.radius_m,
            "commanded_radius_m": self.commanded_radius_m,
            "speed_mps": self.speed_mps,
            "terrain": self.terrain,
            "pitch_rad": self.pitch_rad,
            "energy_j": self.energy_j,
            "time_s": self.time_s,
            "peak_power_w": self.peak_power_w,
        }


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
    if not isinstance(d, Mapping):
        raise InputError(f"{where}: not an object")
    kind = _segment_kind(d, where)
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
    if not tip and is_reverse(d):
        speed = -abs(speed)  # a NaN keeps the sign: ``is_reversed``
    pk = d.get("peak_power_w") or {}
    if not isinstance(pk, Mapping):
        raise InputError(f"{where}: peak_power_w {pk!r} is not an object")
    peak = {k: _num(v, f"{where}: peak_power_w {k}") for k, v in pk.items() if v is not None}
    pitch = _finite(d.get("pitch_rad", 0.0), f"{where}: pitch_rad")
    if abs(pitch) >= MAX_PITCH_RAD:
        raise InputError(f"{where}: pitch {pitch:g} rad is not a grade (|pitch| < {MAX_PITCH_RAD:g} rad)")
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


def _segment_kind(d: Mapping[str, Any], where: str) -> str:
    """A segment's ``kind``: as written, else (a hand-written segment) from its length and radius."""
    if "kind" in d:
        kind = str(d.get("kind", "")).lower().replace("_", "-")
        if kind not in ("straight", "arc", "turn-in-place"):
            raise InputError(f"{where}: kind {d.get('kind')!r}: use straight, arc or turn-in-place")
        return kind
    r = d.get("radius_m")
    return "turn-in-place" if is_turn_in_place(d) else "straight" if r is None or (isinstance(r, (str, int, float)) and not math.isfinite(_num(r, f"{where}: radius_m"))) else "arc"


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
            Curvature ramp between pieces [m] (default ``ground_path.DEFAULT_TRANSITION_M``).
        source : str

        Returns
        -------
        GroundPath
        """
        s0 = self.segments[0].start
        start = (s0[0], s0[1], s0[2] + (math.pi if self.reverse else 0.0))
        kaps = [0.0 if not math.isfinite(s.radius_m) else 1.0 / s.radius_m for s in self.segments]
        # the mean grade along the direction of travel (reversed: the other way round)
        pits = [(-s.pitch_rad if self.reverse else s.pitch_rad) for s in self.segments]
        path = from_pieces([s.length_m for s in self.segments], kaps, [s.terrain for s in self.segments], pits, start=start,
                           transition_m=DEFAULT_TRANSITION_M if transition_m is None else transition_m, source=source)
        return with_map(path, tmap) if tmap is not None else path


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
    (``timed_route``, ``route_write``), the assessment's samples and ``check`` of a profiled route all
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


__all__ = ["Segment", "DrivenLeg", "driven_legs", "Route", "is_reversed", "RouteRun", "TurnEvaluation", "segment_from_dict", "segment_end"]
