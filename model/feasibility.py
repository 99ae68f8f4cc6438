"""Can this vehicle do this? Feasibility of constant arcs for each motor (power, current,
voltage, wheel speed, and the vehicle's total power), with the exact model. Model-level: no
paths, maps or plans (those are ``skidsteer.planner.checks.check``); timed trajectories are
``feasibility_trajectory``.

Constant arcs. At a fixed commanded radius the steady wheel torques do not depend on the
speed (friction is rate-independent, chapter eqs 20-25), so the current is fixed and the
power ``tau omega/eta + R_e i^2``, the voltage ``K_T gear omega + R_e i`` and the wheel speed
are affine in the speed. The feasible speeds at a radius are therefore an interval
(``limits.speed_interval``, from the model evaluated at one speed); a radius whose current
(or copper power ``R_e i^2``, or ``R_e i`` voltage) already exceeds a limit as the speed
goes to zero is infeasible at any speed. The smallest feasible radius at a speed is found by
a scan in ``log |r_c|`` refined by bisection (the power is not monotone in the radius in
general).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import InputError
from .limits import Violation, speed_interval
from .params import Terrain, Vehicle
from .status import CheckStatus
from .steady import steady_state

MAX_PITCH_RAD = 1.0  # grades beyond ~57 deg are not a ground vehicle's (and mostly unit mistakes)


@dataclass(frozen=True)
class SpeedInterval:
    """Speeds at which steady motion on one arc is feasible.

    Attributes
    ----------
    lo, hi : float
        The feasible speeds [m/s], ``lo <= v <= hi`` (``hi = inf``: no upper bound).
    lo_limit, hi_limit : str or None
        The limit that closes each end (``"left power"``, ...), ``None`` when open.
    """

    lo: float
    hi: float
    lo_limit: str | None = None
    hi_limit: str | None = None

    @property
    def empty(self) -> bool:
        """No speed is feasible."""
        return not self.hi >= self.lo


def arc_speed_interval(
    vehicle: Vehicle, terrain: Terrain, radius: float, *, pitch: float = 0.0, law: str = "exponential"
) -> SpeedInterval:
    """Feasible steady speeds at commanded radius ``radius`` [m] (signed, ``inf`` straight).

    Exact for the model: the steady torques at 1 m/s are those of every speed (rate
    independence), and ``limits.speed_interval`` intersects the affine limits. The lower end
    is 0 unless a limit forbids slow motion (a recovered-power limit on a generating inner
    motor, or the whole vehicle's copper power on a steep downhill).

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The chapter's vehicle and terrain parameters.
    radius : float
        Commanded radius [m], signed (positive left), ``inf`` straight, not 0.
    pitch : float
        Grade along the heading [rad].
    law : str
        Friction law.

    Returns
    -------
    SpeedInterval
        ``empty`` when no speed is feasible, with the limit that closes each end.
    """
    if radius == 0:
        raise InputError("radius 0 is a point turn: the linear speed is 0; give a non-zero radius", param="radius")
    st = steady_state(vehicle, terrain, 1.0, radius, pitch=pitch, law=law)  # type: ignore[arg-type]
    lo, hi, lo_by, hi_by = speed_interval(vehicle, st.left.omega, st.right.omega, st.left.tau, st.right.tau, explain=True)
    return SpeedInterval(float(lo[0]), float(hi[0]), str(lo_by[0]) or None, str(hi_by[0]) or None)


@dataclass(frozen=True)
class ArcCheck:
    """The answer for one constant arc.

    Attributes
    ----------
    speed, radius, pitch : float
        The arc checked: commanded speed [m/s], commanded radius [m], grade [rad].
    feasible : bool
        No limit violated (``status`` as a ``CheckStatus``).
    violations : tuple of Violation
    speed_interval : SpeedInterval
        The feasible speeds at this radius.
    max_feasible_speed_mps : float or None
        The highest feasible speed at this radius (None when no speed is feasible).
    min_feasible_radius_m : float or None
        The smallest |radius| (with the given sign) feasible at this speed (None when no
        radius is, ``inf`` if only straight); ``radius_note`` says how it was found.
    state : dict
        The steady state (``steady --json``'s point keys).
    """

    speed: float
    radius: float
    pitch: float
    feasible: bool
    violations: tuple[Violation, ...]
    speed_interval: SpeedInterval
    max_feasible_speed_mps: float | None
    min_feasible_radius_m: float | None
    radius_note: str
    state: dict[str, Any] = field(repr=False)

    @property
    def status(self) -> CheckStatus:
        """``FEASIBLE`` or ``INFEASIBLE``."""
        return CheckStatus.of(self.feasible)

    def to_dict(self) -> dict[str, Any]:
        """The ``check --json`` object of an arc.

        Returns
        -------
        dict
        """
        return {
            "kind": "arc",
            "speed_mps": self.speed,
            "radius_m": self.radius,
            "pitch_rad": self.pitch,
            "feasible": self.feasible,
            "violations": [violation_dict(v) for v in self.violations],
            "max_feasible_speed_mps": self.max_feasible_speed_mps,
            "max_speed_limited_by": self.speed_interval.hi_limit,
            "min_feasible_speed_mps": self.speed_interval.lo if not self.speed_interval.empty else None,
            "min_feasible_radius_m": self.min_feasible_radius_m,
            "min_radius_note": self.radius_note,
            "state": self.state,
        }


def violation_dict(v: Violation) -> dict[str, Any]:
    """A violation as the checks' JSON writes it: its fields plus ``excess``.

    Parameters
    ----------
    v : Violation
        The violation.

    Returns
    -------
    dict
        ``Violation.to_dict()`` and ``excess`` (required - limit, in the limit's unit).
    """
    d = v.to_dict()
    d["excess"] = v.required - v.limit
    return d


def _arc_feasible(vehicle: Vehicle, terrain: Terrain, speed: float, radii: np.ndarray, pitch: float, law: str) -> np.ndarray:
    st = steady_state(vehicle, terrain, speed, radii, pitch=pitch, law=law)  # type: ignore[arg-type]
    return np.array([not st.violations(k) for k in range(radii.size)])


def min_feasible_radius(
    vehicle: Vehicle,
    terrain: Terrain,
    speed: float,
    *,
    sign: float = 1.0,
    pitch: float = 0.0,
    law: str = "exponential",
    r_min: float = 1e-2,
    r_max: float = 1e4,
    rtol: float = 1e-6,
) -> tuple[float | None, str]:
    """Smallest commanded radius magnitude feasible at a speed.

    Scans 400 radii log-spaced in [r_min, r_max] plus straight, then bisects between the last
    infeasible and the first feasible radius.

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The chapter's vehicle and terrain parameters.
    speed : float
        Commanded speed [m/s].
    sign : float
        The sign of the radius (positive left).
    pitch : float
        Grade [rad].
    law : str
        Friction law ("exponential" or "coulomb").
    r_min, r_max : float
        The radii searched [m].
    rtol : float
        Relative tolerance of the bisection.

    Returns
    -------
    radius : float or None
        [m]; ``inf`` when only straight motion is feasible, ``None`` when nothing is.
    note : str
        How it was found (e.g. feasibility not monotone in the radius).
    """
    sgn = 1.0 if sign >= 0 else -1.0
    grid = np.geomspace(r_min, r_max, 400)
    ok = _arc_feasible(vehicle, terrain, speed, sgn * grid, pitch, law)
    straight_ok = bool(_arc_feasible(vehicle, terrain, speed, np.array([math.inf]), pitch, law)[0])
    if not ok.any():
        if straight_ok:
            return math.inf, f"only straight motion (radius > {r_max:g} m) is feasible at this speed"
        return None, "no radius is feasible at this speed"
    k = int(np.argmax(ok))
    note = ""
    if k == 0:
        return float(grid[0]), f"feasible down to the smallest radius searched ({r_min:g} m)"
    lo, hi = float(grid[k - 1]), float(grid[k])
    while hi - lo > rtol * hi:
        mid = math.sqrt(lo * hi)
        if _arc_feasible(vehicle, terrain, speed, np.array([sgn * mid]), pitch, law)[0]:
            hi = mid
        else:
            lo = mid
    if not ok[k:].all() or not straight_ok:
        note = "feasibility is not monotone in the radius: some larger radii are infeasible at this speed"
    return hi, note


def _effect_speed_interval(vehicle: Vehicle, terrain: Terrain, radius: float, pitch: float, law: str, effects: Any, values: Any) -> SpeedInterval:
    """Feasible steady speeds with a robot's effects: a geometric scan of speeds, each end
    refined by bisection (with effects the torques depend on the speed, so the chapter's
    affine interval does not hold)."""
    import numpy as np

    from .limits import within_limits

    top = vehicle.omega_max * vehicle.r * 1.05 if math.isfinite(vehicle.omega_max) else 5.0
    v = np.geomspace(1e-3, top, 400)

    def ok(x: Any) -> Any:
        st = steady_state(vehicle, terrain, x, radius, pitch=pitch, law=law, effects=effects, values=values)  # type: ignore[arg-type]
        return within_limits(st.left, st.right, vehicle)

    f = ok(v)
    if not f.any():
        return SpeedInterval(1.0, -math.inf, None, None)
    i0, i1 = int(np.argmax(f)), len(f) - 1 - int(np.argmax(f[::-1]))

    def bisect(good: float, bad: float) -> float:
        for _ in range(40):
            mid = math.sqrt(good * bad)
            good, bad = (mid, bad) if bool(ok(np.array([mid]))[0]) else (good, mid)
        return good

    lo = 0.0 if i0 == 0 else bisect(float(v[i0]), float(v[i0 - 1]))
    hi = math.inf if i1 == len(v) - 1 else bisect(float(v[i1]), float(v[i1 + 1]))
    return SpeedInterval(lo, hi, None, None)


def check_arc(
    vehicle: Vehicle, terrain: Terrain, speed: float, radius: float, *, pitch: float = 0.0, law: str = "exponential",
    effects: Any = (), values: Any = None,
) -> ArcCheck:
    """Feasibility of steady motion at a commanded speed on a commanded radius.

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The chapter's vehicle and terrain parameters.
    speed : float
        Commanded speed [m/s], >= 0.
    radius : float
        Commanded radius [m] (chapter convention: the differential-drive radius of the wheel
        speeds; signed, positive left, ``inf`` straight; not 0).
    pitch : float
        Grade along the heading [rad].
    law : str
        Friction law.
    effects, values : sequence of effects, mapping, optional
        A calibrated robot's effects and values: the state and its limits are those of
        what the motors draw with them (``robot.steady_wheels``), and the speed interval
        is scanned (with effects the torques depend on the speed); the smallest radius
        stays the chapter's model's (``radius_note`` says so).

    Returns
    -------
    ArcCheck
    """
    for name, val in (("speed", speed), ("pitch", pitch)):
        if not math.isfinite(val):
            raise InputError(f"{name} {val}: must be a finite number", param=name)
    if abs(pitch) >= MAX_PITCH_RAD:
        raise InputError(f"pitch {pitch:g}: a grade in radians must be within +-{MAX_PITCH_RAD:g} rad (0.1 rad = 5.7 deg)", param="pitch")
    if math.isnan(radius):
        raise InputError("radius is NaN", param="radius")
    if speed < 0:
        raise InputError(f"speed {speed}: give a forward speed (>= 0); reversing is the same arc mirrored", param="speed")
    if radius == 0:
        raise InputError("radius 0 is a point turn (zero linear speed); give a non-zero radius", param="radius")
    drawing = [e for e in effects or () if not getattr(e, "reporting_only", False)]
    st = steady_state(vehicle, terrain, speed, radius, pitch=pitch, law=law, effects=drawing, values=values)  # type: ignore[arg-type]
    viol = tuple(st.violations(0))
    if drawing:
        interval = _effect_speed_interval(vehicle, terrain, radius, pitch, law, drawing, values)
    else:
        interval = arc_speed_interval(vehicle, terrain, radius, pitch=pitch, law=law)
    vmax = None if interval.empty else interval.hi
    rmin, note = min_feasible_radius(vehicle, terrain, speed, sign=1.0 if radius > 0 else -1.0, pitch=pitch, law=law)
    if drawing:
        note = (note + "; " if note else "") + "the chapter's model without the effects"
    pt = st.points()[0]
    pt.pop("violations", None)
    return ArcCheck(float(speed), float(radius), float(pitch), not viol, viol, interval, vmax, rmin, note, pt)


__all__ = [
    "MAX_PITCH_RAD",
    "SpeedInterval",
    "ArcCheck",
    "arc_speed_interval",
    "min_feasible_radius",
    "check_arc",
    "violation_dict",
]
