"""Can this vehicle do this? Feasibility of constant arcs and of timed trajectories for each
motor (power, current, voltage, wheel speed, and the vehicle's total power).

Constant arcs. At a fixed commanded radius the steady wheel torques do not depend on the
speed (friction is rate-independent, chapter eqs 20-25), so the current is fixed and the
power ``tau omega/eta + R_e i^2``, the voltage ``K_T gear omega + R_e i`` and the wheel speed
are affine in the speed. The feasible speeds at a radius are therefore an interval, found in
closed form from the model evaluated at two speeds; a radius whose current (or copper power
``R_e i^2``, or ``R_e i`` voltage) already exceeds a limit as the speed goes to zero is
infeasible at any speed. The smallest feasible radius at a speed is found by a scan in
``log |r_c|`` refined by bisection (the power is not monotone in the radius in general).

Timed trajectories. Wheel speeds are taken piecewise linear in time between samples, and
every interval is evaluated at both of its ends and at points in between (no wheel rim
travels more than 5 mm between two evaluated points) with its acceleration, through the
mass matrix (eq 26): ``tau = M domega + tau_Res + G``. Poses (``t,x,y[,heading]``) go
through cubic splines with not-a-knot ends (a natural spline's zero curvature at the ends
would invent a turn there) and are evaluated densely the same way.

Profiles on a path (``evaluate_path_motion``): node speeds with ``v^2`` linear in arc length
between nodes, on the path's own curvature and grade, every 5 mm, with the exact model. At a sample where both wheels are at rest the
resistance is taken in the direction of motion of the interval (starting or stopping), its rate-independent
limit; at rest over a whole interval it is zero (static friction holds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Mapping, Sequence

import numpy as np

from skidsteer.model import dynamics as D
from skidsteer.model import power as PW
from skidsteer.model.errors import InputError
from skidsteer.model.kinematics import commanded_wheel_speeds, wheel_speeds_from_curvature
from skidsteer.model.limits import Violation, check_limits, roles_from_speeds, side_margins
from skidsteer.model.params import Terrain, Vehicle
from skidsteer.model.steady import steady_state

from .paths import MAX_PITCH_RAD

_QUANTITY_ORDER = ("current", "power", "voltage", "speed", "total-power")
DENSE_SPACING_M = 0.005  # default spacing of the dense evaluations [m]


def _curvature_of_radius(radius: float) -> float:
    return 0.0 if math.isinf(radius) else 1.0 / radius


@dataclass(frozen=True)
class SpeedInterval:
    """Speeds [m/s] (lo, hi) at which steady motion on one arc is feasible, and the limit
    that closes each end (``None`` when open)."""

    lo: float
    hi: float
    lo_limit: str | None = None
    hi_limit: str | None = None

    @property
    def empty(self) -> bool:
        return not self.hi >= self.lo


def _affine_set(q0: float, q1: float, lo: float, hi: float) -> tuple[float, float]:
    """{v >= 0 : lo <= q0 + (q1 - q0) v <= hi} as (a, b); empty when a > b."""
    slope = q1 - q0
    a, b = 0.0, math.inf
    for bound, upper in ((hi, True), (lo, False)):
        if not math.isfinite(bound):
            continue
        # upper: q0 + slope v <= bound; lower: q0 + slope v >= bound
        s, c = (slope, bound - q0) if upper else (-slope, q0 - bound)
        if s > 0:
            b = min(b, c / s)
        elif s < 0:
            a = max(a, c / s)
        elif c < 0:
            return math.inf, -math.inf
    return a, b


def arc_speed_interval(
    vehicle: Vehicle, terrain: Terrain, radius: float, *, pitch: float = 0.0, law: str = "exponential"
) -> SpeedInterval:
    """Feasible steady speeds at commanded radius ``radius`` [m] (signed, ``inf`` straight).

    Exact for the model: evaluates the steady state at 1 and 2 m/s (same torques, by rate
    independence) and intersects the affine constraints. The lower end is 0 unless a limit
    forbids slow motion (e.g. a recovered-power limit on a generating inner motor).
    """
    if radius == 0:
        raise InputError("radius 0 is a point turn: the linear speed is 0; give a non-zero radius")
    st = steady_state(vehicle, terrain, [1.0, 2.0], radius, pitch=pitch, law=law)  # type: ignore[arg-type]
    a, b = 0.0, math.inf
    lo_lim = hi_lim = None
    cons: list[tuple[str, np.ndarray, float, float]] = []
    for motor, ms in (("left", st.left), ("right", st.right)):
        P = np.asarray(ms.P)
        if vehicle.recover_regen:
            cons.append((f"{motor} power", P, -vehicle.P_max, vehicle.P_max))
        else:
            cons.append((f"{motor} power", P, -math.inf, vehicle.P_max))
        cons.append((f"{motor} current", np.asarray(ms.i), -vehicle.i_max, vehicle.i_max))
        cons.append((f"{motor} voltage", np.asarray(ms.U), -vehicle.U_max, vehicle.U_max))
        cons.append((f"{motor} speed", np.asarray(ms.omega), -vehicle.omega_max, vehicle.omega_max))
    if vehicle.recover_regen and math.isfinite(vehicle.total_power_limit):  # P_l + P_r, affine in v
        cons.append(("both total-power", np.asarray(st.left.P) + np.asarray(st.right.P), -math.inf, vehicle.total_power_limit))
    # q(v) = q(1) + (q(2) - q(1)) (v - 1): recover q at v = 0 and v = 1 exactly
    for name, q, lo, hi in cons:
        q1, q2 = float(q[0]), float(q[1])
        q0 = 2 * q1 - q2
        if name.endswith("current"):
            q0 = q1  # current does not change with speed (the torque does not)
        lo_v, hi_v = _affine_set(q0, q1, lo, hi)
        if lo_v > a:
            a, lo_lim = lo_v, name
        if hi_v < b:
            b, hi_lim = hi_v, name
        if hi_v < lo_v:  # infeasible at any speed: name the limit
            return SpeedInterval(0.0, -math.inf, name, name)
    # whole vehicle: sigma(P_l) + sigma(P_r) is convex piecewise linear in v
    lim = vehicle.total_power_limit
    if math.isfinite(lim) and not vehicle.recover_regen:
        pl1, pl2 = float(st.left.P[0]), float(st.left.P[1])
        pr1, pr2 = float(st.right.P[0]), float(st.right.P[1])

        def tot(v: float) -> float:
            return max(0.0, pl1 + (pl2 - pl1) * (v - 1)) + max(0.0, pr1 + (pr2 - pr1) * (v - 1))

        hi_t = _convex_sublevel_hi(tot, lim, [2 * pl1 - pl2, pl2 - pl1, 2 * pr1 - pr2, pr2 - pr1])
        if hi_t is not None and hi_t < b:
            b, hi_lim = hi_t, "both total-power"
        if tot(0.0) > lim:
            return SpeedInterval(0.0, -math.inf, "both total-power", "both total-power")
    return SpeedInterval(a, b, lo_lim, hi_lim)


def _convex_sublevel_hi(f, lim: float, coefs: Sequence[float]) -> float | None:
    """Largest v >= 0 with f(v) <= lim for convex piecewise-linear f (None if unbounded)."""
    c0l, c1l, c0r, c1r = coefs
    breaks = sorted({0.0} | {-c0 / c1 for c0, c1 in ((c0l, c1l), (c0r, c1r)) if c1 != 0 and -c0 / c1 > 0})
    if f(0.0) > lim:
        return None
    pts = breaks + [breaks[-1] + 1.0]
    for v0, v1 in zip(pts[:-1], pts[1:]):
        if f(v1) > lim:
            f0, f1 = f(v0), f(v1)
            return v0 + (lim - f0) * (v1 - v0) / (f1 - f0)
    # beyond the last break f is affine: slope from the last two points
    v0, v1 = pts[-2], pts[-1]
    slope = f(v1) - f(v0)
    if slope <= 0:
        return None
    return v1 + (lim - f(v1)) / slope


@dataclass(frozen=True)
class ArcCheck:
    """The answer for one constant arc.

    ``max_feasible_speed_mps``: the highest feasible speed at this radius (None when no
    speed is feasible); ``min_feasible_radius_m``: the smallest |radius| (with the given
    sign) feasible at this speed (None when no radius is, ``inf`` if only straight).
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

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": "arc",
            "speed_mps": self.speed,
            "radius_m": self.radius,
            "pitch_rad": self.pitch,
            "feasible": self.feasible,
            "violations": [_viol_dict(v) for v in self.violations],
            "max_feasible_speed_mps": self.max_feasible_speed_mps,
            "max_speed_limited_by": self.speed_interval.hi_limit,
            "min_feasible_speed_mps": self.speed_interval.lo if not self.speed_interval.empty else None,
            "min_feasible_radius_m": self.min_feasible_radius_m,
            "min_radius_note": self.radius_note,
            "state": self.state,
        }


def _viol_dict(v: Violation) -> dict[str, Any]:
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
    """Smallest commanded radius magnitude [m] feasible at ``speed`` [m/s] (with the sign of
    ``sign``), and a note. Scans 400 radii log-spaced in [r_min, r_max] plus straight, then
    bisects between the last infeasible and the first feasible radius."""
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


def check_arc(
    vehicle: Vehicle, terrain: Terrain, speed: float, radius: float, *, pitch: float = 0.0, law: str = "exponential"
) -> ArcCheck:
    """Feasibility of steady motion at commanded ``speed`` [m/s] on commanded radius
    ``radius`` [m] (chapter convention: the differential-drive radius of the wheel speeds;
    signed, positive left, ``inf`` straight)."""
    for name, val in (("--speed", speed), ("--pitch", pitch)):
        if not math.isfinite(val):
            raise InputError(f"{name} {val}: must be a finite number")
    if abs(pitch) >= MAX_PITCH_RAD:
        raise InputError(f"pitch {pitch:g}: a grade in radians must be within +-{MAX_PITCH_RAD:g} rad (0.1 rad = 5.7 deg)", param="pitch")
    if math.isnan(radius):
        raise InputError("radius is NaN", param="radius")
    if speed < 0:
        raise InputError(f"speed {speed}: give a forward speed (>= 0); reversing is the same arc mirrored", param="speed")
    if radius == 0:
        raise InputError("radius 0 is a point turn (zero linear speed); give a non-zero radius", param="radius")
    st = steady_state(vehicle, terrain, speed, radius, pitch=pitch, law=law)  # type: ignore[arg-type]
    viol = tuple(st.violations(0))
    interval = arc_speed_interval(vehicle, terrain, radius, pitch=pitch, law=law)
    vmax = None if interval.empty else interval.hi
    rmin, note = min_feasible_radius(vehicle, terrain, speed, sign=1.0 if radius > 0 else -1.0, pitch=pitch, law=law)
    pt = st.points()[0]
    pt.pop("violations", None)
    return ArcCheck(float(speed), float(radius), float(pitch), not viol, viol, interval, vmax, rmin, note, pt)


# ---------------------------------------------------------------------------------------
# timed trajectories


@dataclass(frozen=True)
class TrajectoryCheck:
    """The answer for a timed trajectory: per-(motor, quantity) worst violations with the
    time [s] (and arc length [m]) where they happen, plus the evaluated samples."""

    feasible: bool
    violations: tuple[Violation, ...]
    n_samples: int
    duration_s: float
    t_eval: np.ndarray  # (2(n-1),) time of each evaluation [s]
    s_eval: np.ndarray | None  # arc length of each evaluation [m]
    left: PW.MotorState
    right: PW.MotorState
    counts: Mapping[str, int]
    notes: tuple[str, ...] = ()
    source: str = ""
    points: int = 0  # evaluated points (the samples plus the points inserted between them)
    spacing_m: float | None = None  # largest travel of a wheel rim between evaluated points [m]

    def to_dict(self) -> dict[str, Any]:
        out = []
        for v in self.violations:
            d = _viol_dict(v)
            if self.s_eval is not None and v.at is not None:
                k = int(np.argmin(np.abs(self.t_eval - v.at)))
                d["at_s_m"] = float(self.s_eval[k])
            d["samples_violating"] = self.counts.get(f"{v.motor} {v.quantity}", 0)
            out.append(d)
        return {
            "kind": "trajectory",
            "source": self.source,
            "feasible": self.feasible,
            "violations": out,
            "samples": self.n_samples,
            "checked": {"points": self.points, "spacing_m": self.spacing_m, "along": "time (wheel rim travel between points)"},
            "duration_s": self.duration_s,
            "peak": _peaks(self.left, self.right),
            "notes": list(self.notes),
        }


def _terrain_list(terrain: Terrain | Sequence[Terrain], n: int) -> list[Terrain]:
    if isinstance(terrain, Terrain):
        return [terrain] * n
    out = list(terrain)
    if len(out) != n:
        raise InputError(f"{len(out)} terrains for {n} samples")
    return out


def evaluate_wheel_trajectory(
    vehicle: Vehicle,
    terrain: Terrain | Sequence[Terrain],
    t: np.ndarray,
    omega_l: np.ndarray,
    omega_r: np.ndarray,
    pitch: Any = 0.0,
    *,
    law: str = "exponential",
    unit_wheel_speeds: tuple[Any, Any] | None = None,
) -> tuple[np.ndarray, np.ndarray, PW.MotorState, PW.MotorState]:
    """Motor states at both ends of every interval of piecewise-linear wheel speeds.

    Returns ``(node, t_eval, left, right)``: for interval k the evaluations 2k (at sample k)
    and 2k+1 (at sample k+1), both with the interval's wheel accelerations.
    """
    t = np.asarray(t, float)
    wl = np.asarray(omega_l, float)
    wr = np.asarray(omega_r, float)
    n = t.size
    th = np.broadcast_to(np.asarray(pitch, float), (n,))
    terr = _terrain_list(terrain, n)
    dt = np.diff(t)
    dwl, dwr = np.diff(wl) / dt, np.diff(wr) / dt
    node = np.stack([np.arange(n - 1), np.arange(1, n)], axis=1).ravel()
    acc_l, acc_r = np.repeat(dwl, 2), np.repeat(dwr, 2)
    el, er, ep = wl[node], wr[node], th[node]
    # at rest at one end of an interval: the vehicle is arriving or leaving, so the
    # resistance is the rate-independent limit in the direction of motion in the interval,
    # given by the wheel speeds at the interval's other end
    other = np.stack([np.arange(1, n), np.arange(n - 1)], axis=1).ravel()
    rest = (el == 0) & (er == 0)
    if unit_wheel_speeds is not None:
        # the commanded curvature at the resting sample is known: move along it, in the
        # direction of the interval's motion
        ul, ur = (np.asarray(u, float)[node] for u in unit_wheel_speeds)
        direction = np.sign(wl[other] + wr[other])
        rl, rr = np.where(rest, direction * ul, el), np.where(rest, direction * ur, er)
    else:
        rl, rr = np.where(rest, wl[other], el), np.where(rest, wr[other], er)
    tau_l = np.empty(node.size)
    tau_r = np.empty(node.size)
    names = np.array([tr.name for tr in terr])[node]
    for name in dict.fromkeys(names):
        sel = names == name
        tr = terr[int(node[np.flatnonzero(sel)[0]])]
        res_l, res_r = D.resistance_torques(rl[sel], rr[sel], vehicle, tr, pitch=ep[sel], law=law)  # type: ignore[arg-type]
        g_l, g_r = D.gravity_torques(vehicle, ep[sel])
        M = D.mass_matrix(vehicle, tr.alpha)
        tau_l[sel] = M[0, 0] * acc_l[sel] + M[0, 1] * acc_r[sel] + res_l + g_l
        tau_r[sel] = M[1, 0] * acc_l[sel] + M[1, 1] * acc_r[sel] + res_r + g_r
    left = PW.motor_state(tau_l, el, vehicle)
    right = PW.motor_state(tau_r, er, vehicle)
    return node, t[node], left, right


def check_wheel_trajectory(
    vehicle: Vehicle,
    terrain: Terrain | Sequence[Terrain],
    t: Any,
    omega_l: Any,
    omega_r: Any,
    pitch: Any = 0.0,
    *,
    s: Any = None,
    law: str = "exponential",
    source: str = "trajectory",
    notes: Sequence[str] = (),
    rtol: float = 1e-6,
    unit_wheel_speeds: tuple[Any, Any] | None = None,
    spacing_m: float | None = DENSE_SPACING_M,
) -> TrajectoryCheck:
    """Feasibility of wheel speeds ``omega_l(t)``, ``omega_r(t)`` [rad/s] at times ``t`` [s]
    (arrays (n,), n >= 2, t strictly increasing), piecewise linear between samples.

    The trajectory is evaluated between its samples too: points are inserted so that no
    wheel rim travels more than ``spacing_m`` [m] between two evaluated points (``None``:
    the samples only); ``points`` and ``spacing_m`` of the result say how densely.

    ``rtol``: relative tolerance on each limit (an optimiser's solution sits on its limits
    to its own tolerance). ``unit_wheel_speeds``: wheel speeds per 1 m/s forward at each
    sample (from the commanded curvature), used where both wheels are at rest.
    """
    t = np.asarray(t, float)
    if t.size < 2:
        raise InputError(f"{source}: a trajectory needs at least 2 samples, got {t.size}")
    for name, arr in (("t", t), ("omega_l", np.asarray(omega_l, float)), ("omega_r", np.asarray(omega_r, float)), ("pitch", np.broadcast_to(np.asarray(pitch, float), t.shape))):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise InputError(f"{source}: sample {bad[0]}: {name} is not a finite number")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        raise InputError(f"{source}: sample {bad[0] + 1}: time {t[bad[0] + 1]} does not increase")
    big = np.flatnonzero(np.abs(np.broadcast_to(np.asarray(pitch, float), t.shape)) >= MAX_PITCH_RAD)
    if big.size:
        raise InputError(f"{source}: sample {big[0]}: pitch beyond +-{MAX_PITCH_RAD:g} rad is not a grade (radians, not degrees?)")
    n_in = int(t.size)
    terr = _terrain_list(terrain, n_in)
    if spacing_m is not None:
        t, omega_l, omega_r, pitch, terr, unit_wheel_speeds, s = _densify(vehicle, t, omega_l, omega_r, pitch, terr, unit_wheel_speeds, s, spacing_m)
    node, t_eval, left, right = evaluate_wheel_trajectory(vehicle, terr, t, omega_l, omega_r, pitch, law=law, unit_wheel_speeds=unit_wheel_speeds)
    roles = roles_from_speeds(left.omega, right.omega)
    viol = check_limits(left, right, vehicle, at=t_eval, roles=roles, rtol=rtol)
    all_viol = check_limits(left, right, vehicle, at=t_eval, roles=roles, rtol=rtol, first_only=False)
    counts: dict[str, int] = {}
    for v in all_viol:
        key = f"{v.motor} {v.quantity}"
        counts[key] = counts.get(key, 0) + 1
    s_eval = None if s is None else np.asarray(s, float)[node]
    viol.sort(key=lambda v: (_QUANTITY_ORDER.index(v.quantity) if v.quantity in _QUANTITY_ORDER else 9, v.motor))
    rim = vehicle.r * np.maximum(np.abs(np.asarray(omega_l, float)), np.abs(np.asarray(omega_r, float)))
    spacing = float(np.max(np.diff(t) * np.maximum(rim[1:], rim[:-1])))
    return TrajectoryCheck(not viol, tuple(viol), n_in, float(t[-1] - t[0]), t_eval, s_eval, left, right, counts, tuple(notes), source, int(node.size), spacing)


def _densify(vehicle: Vehicle, t: np.ndarray, wl: Any, wr: Any, pitch: Any, terr: list[Terrain], unit: Any, s: Any, spacing_m: float) -> tuple[Any, ...]:
    """Points inserted between samples so that no wheel rim travels more than
    ``spacing_m`` between two of them; the wheel speeds stay linear in time between the
    original samples (same trajectory), grade and arc length are interpolated linearly."""
    wl, wr = np.asarray(wl, float), np.asarray(wr, float)
    rim = vehicle.r * np.maximum(np.abs(wl), np.abs(wr))
    travel = np.diff(t) * np.maximum(rim[1:], rim[:-1])
    n = np.maximum(1, np.ceil(travel / spacing_m - 1e-9)).astype(np.intp)
    k = np.repeat(np.arange(t.size - 1), n)
    offs = np.concatenate([[0], np.cumsum(n)[:-1]])
    u = (np.arange(int(n.sum())) - offs[k]) / n[k]
    idx = np.concatenate([k, [t.size - 2]])
    u = np.concatenate([u, [1.0]])

    def lin(x: Any) -> np.ndarray:
        x = np.broadcast_to(np.asarray(x, float), t.shape)
        return (1 - u) * x[idx] + u * x[idx + 1]

    unit2 = None if unit is None else (lin(unit[0]), lin(unit[1]))
    terr2 = [terr[int(i)] for i in idx]
    return lin(t), lin(wl), lin(wr), lin(pitch), terr2, unit2, (None if s is None else lin(s))


def check_speed_radius(
    vehicle: Vehicle,
    terrain: Terrain | Sequence[Terrain],
    t: Any,
    v: Any,
    radius: Any,
    pitch: Any = 0.0,
    **kw: Any,
) -> TrajectoryCheck:
    """Feasibility of commanded speed ``v(t)`` [m/s] and commanded radius ``radius(t)`` [m]
    (chapter convention, ``inf`` straight)."""
    v = np.asarray(v, float)
    rc = np.asarray(radius, float)
    src = kw.get("source", "trajectory")
    zero = np.flatnonzero(rc == 0)
    if zero.size:
        raise InputError(f"{src}: sample {zero[0]}: radius 0 is a point turn (undefined with a linear speed); use t,x,y,heading")
    bad = np.flatnonzero(np.isnan(rc) | ~np.isfinite(v))
    if bad.size:
        raise InputError(f"{src}: sample {bad[0]}: speed or radius is not a number")
    wl, wr = commanded_wheel_speeds(v, rc, vehicle.r, vehicle.B)
    unit = commanded_wheel_speeds(np.ones_like(v), rc, vehicle.r, vehicle.B)
    return check_wheel_trajectory(vehicle, terrain, t, wl, wr, pitch, unit_wheel_speeds=unit, **kw)


def check_speed_curvature(
    vehicle: Vehicle,
    terrain: Terrain | Sequence[Terrain],
    t: Any,
    v: Any,
    curvature_cmd: Any,
    pitch: Any = 0.0,
    **kw: Any,
) -> TrajectoryCheck:
    """As :func:`check_speed_radius` with commanded curvature 1/r_c [1/m]."""
    v = np.asarray(v, float)
    kc = np.asarray(curvature_cmd, float)
    wl, wr = wheel_speeds_from_curvature(v, kc, vehicle.r, vehicle.B)
    unit = wheel_speeds_from_curvature(np.ones_like(v), kc, vehicle.r, vehicle.B)
    return check_wheel_trajectory(vehicle, terrain, t, wl, wr, pitch, unit_wheel_speeds=unit, **kw)


def check_poses(
    vehicle: Vehicle,
    terrain: Terrain,
    t: Any,
    x: Any,
    y: Any,
    heading: Any = None,
    pitch: Any = 0.0,
    **kw: Any,
) -> TrajectoryCheck:
    """Feasibility of timed poses: cubic splines through ``x(t)``, ``y(t)`` [m] (and the
    unwrapped ``heading(t)`` [rad] when given) give the forward speed and the yaw rate,
    and the wheel speeds follow from eq (3) with the terrain's ``alpha``:
    ``omega_{l,r} = (v -+ alpha B yaw_rate / 2) / r``.

    Without headings the vehicle is taken to drive forward along its velocity.
    """
    from scipy.interpolate import CubicSpline

    t = np.asarray(t, float)
    src = kw.get("source", "trajectory")
    if t.size < 2:
        raise InputError(f"{src}: a trajectory needs at least 2 samples, got {t.size}")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        raise InputError(f"{src}: sample {bad[0] + 1}: time {t[bad[0] + 1]} does not increase")
    for name, arr in (("x", x), ("y", y)) + ((("heading", heading),) if heading is not None else ()):
        a = np.asarray(arr, float)
        if a.shape != t.shape:
            raise InputError(f"{src}: {a.size} values of {name} for {t.size} times")
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise InputError(f"{src}: sample {bad[0]}: {name} is not a finite number")
    # not-a-knot ends: a natural spline's zero second derivative at the ends would invent a
    # curvature (and a power spike) at both ends of any turning trajectory
    bc = "not-a-knot"
    sx, sy = CubicSpline(t, np.asarray(x, float), bc_type=bc), CubicSpline(t, np.asarray(y, float), bc_type=bc)
    sh = CubicSpline(t, np.unwrap(np.asarray(heading, float)), bc_type=bc) if heading is not None else None
    # evaluate between the samples: no wheel rim travels more than ``spacing`` between points
    spacing = kw.pop("spacing_m", DENSE_SPACING_M) or DENSE_SPACING_M
    t_in = t
    a = terrain.alpha

    def wheels(nsub: np.ndarray) -> tuple[np.ndarray, ...]:
        tt = np.concatenate([np.linspace(t_in[k], t_in[k + 1], nsub[k], endpoint=False) for k in range(t_in.size - 1)] + [t_in[-1:]])
        xd, yd, xdd, ydd = sx(tt, 1), sy(tt, 1), sx(tt, 2), sy(tt, 2)
        if sh is not None:
            h = sh(tt)
            v = xd * np.cos(h) + yd * np.sin(h)
            yaw = sh(tt, 1)
        else:
            v = np.hypot(xd, yd)
            with np.errstate(divide="ignore", invalid="ignore"):
                yaw = np.where(v > 1e-9, (xd * ydd - yd * xdd) / np.maximum(v, 1e-9) ** 2, 0.0)
        return tt, (v - a * vehicle.B * yaw / 2.0) / vehicle.r, (v + a * vehicle.B * yaw / 2.0) / vehicle.r

    nsub = np.ones(t_in.size - 1, dtype=np.intp)
    for _ in range(3):
        t, wl, wr = wheels(nsub)
        rim = vehicle.r * np.maximum(np.abs(wl), np.abs(wr))
        travel = np.diff(t) * np.maximum(rim[1:], rim[:-1])
        k = np.repeat(np.arange(t_in.size - 1), nsub)
        worst = np.zeros(t_in.size - 1)
        np.maximum.at(worst, k, travel)
        more = np.ceil(worst / spacing - 1e-9).astype(np.intp)
        if np.all(more <= 1):
            break
        nsub = nsub * np.maximum(more, 1)
    x, y = sx(t), sy(t)
    notes = list(kw.pop("notes", ()))
    notes.append("speed and yaw rate from cubic splines (not-a-knot ends) through x, y" + (" and heading" if sh is not None else " (forward motion assumed)"))
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    pitch = np.interp(t, t_in, np.broadcast_to(np.asarray(pitch, float), t_in.shape))
    res = check_wheel_trajectory(vehicle, terrain, t, wl, wr, pitch, s=s, notes=notes, spacing_m=None, **kw)
    return replace(res, n_samples=int(t_in.size))


# ---------------------------------------------------------------------------------------
# a speed profile on a continuous path, evaluated densely with the exact model

def path_wheel_accelerations(acc: Any, b: Any, kc: Any, dkc: Any, r: float, B: float) -> tuple[Any, Any]:
    """Wheel accelerations [rad/s^2] of motion along a path: ``d/dt omega`` with
    ``omega = v (1 -+ kc B/2) / r``, ``dv/dt = acc`` [m/s^2], ``v^2 = b`` [m^2/s^2] and the
    commanded curvature changing at ``dkc = d kc / ds`` [1/m^2]:
    ``acc * omega(1, kc) + v^2 dkc * d omega/d kc`` (eq 3's wheel speeds are bilinear in v and
    kc, so the derivative is the difference at kc = 1 and 0). numpy or CasADi inputs."""
    al, ar = wheel_speeds_from_curvature(acc, kc, r, B)
    q = b * dkc
    gl, gr = wheel_speeds_from_curvature(q, 1.0, r, B)
    hl, hr = wheel_speeds_from_curvature(q, 0.0, r, B)
    return al + gl - hl, ar + gr - hr


@dataclass(frozen=True)
class PathMotionCheck:
    """A profile (node speeds, ``v^2`` linear in arc length between nodes: constant
    acceleration per interval) on its continuous path, evaluated every ``spacing_m`` metres
    or closer with the exact model (the shear-displacement friction at the actual wheel
    speeds, the path's own curvature and its slope, the grade at each point).

    Arrays (P,): ``s`` [m], ``t`` [s], ``v`` [m/s], ``interval`` (node interval index),
    ``left``/``right`` motor states. Both ends of every interval are evaluated with that
    interval's acceleration (a node is evaluated from both sides).

    ``max_excess_pct``: per limit, ``100 (max(q / limit) - 1)`` over the samples (negative:
    the margin left; ``None`` for an infinite limit). ``energy_j``, ``time_s``: trapezoid
    in time over the samples (time exact for constant acceleration).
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
    interval_energy_j: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)  # (N-1,) [J]

    @property
    def points(self) -> int:
        return int(self.s.size)

    @property
    def feasible(self) -> bool:
        return not self.violations

    def relative_load(self, vehicle: Vehicle) -> np.ndarray:
        """Largest ``q / limit`` over the limited quantities of both motors, per sample."""
        out = np.zeros(self.s.size)
        for st in (self.left, self.right):
            for _q, (req, lim) in side_margins(st, vehicle).items():
                if math.isfinite(lim):
                    out = np.maximum(out, np.asarray(req, float) / lim)
        return out

    def verified(self) -> dict[str, Any]:
        """The ``verified`` object of a profile's JSON."""
        return {"points": self.points, "spacing_m": self.spacing_m, "max_excess_pct": dict(self.max_excess_pct),
                "energy_j": self.energy_j, "time_s": self.time_s}

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": "path-profile",
            "source": self.source,
            "feasible": self.feasible,
            "violations": [dict(_viol_dict(v), at_s_m=v.at) for v in self.violations],
            "samples": self.points,
            "checked": {"points": self.points, "spacing_m": self.spacing_m, "along": "arc length"},
            "verified": self.verified(),
            "duration_s": self.time_s,
            "energy_j": self.energy_j,
            "peak": _peaks(self.left, self.right),
            "notes": list(self.notes),
        }


def _peaks(left: PW.MotorState, right: PW.MotorState) -> dict[str, float]:
    return {
        "P_l_W": float(np.max(left.P)), "P_r_W": float(np.max(right.P)),
        "i_l_A": float(np.max(np.abs(left.i))), "i_r_A": float(np.max(np.abs(right.i))),
        "u_l_V": float(np.max(np.abs(left.U))), "u_r_V": float(np.max(np.abs(right.U))),
    }


def dense_arc_lengths(s_nodes: np.ndarray, spacing_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Arc lengths (P,) every ``spacing_m`` or closer within each node interval, both ends
    included (shared nodes appear once per interval), and the interval of each."""
    ds = np.diff(s_nodes)
    n = np.maximum(1, np.ceil(ds / (spacing_m * (1 - 1e-9)))).astype(np.intp)  # never above spacing_m
    k = np.repeat(np.arange(ds.size), n + 1)
    offsets = np.concatenate([[0], np.cumsum(n + 1)[:-1]])
    j = np.arange(int(np.sum(n + 1))) - offsets[k]
    u = j / n[k]
    s = s_nodes[k] + u * ds[k]
    s[j == n[k]] = s_nodes[k + 1][j == n[k]]
    return s, k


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
) -> PathMotionCheck:
    """Evaluate a speed profile densely on its path with the exact model.

    Parameters
    ----------
    path : skidsteer.planner.paths.GroundPath
        The geometric path (curvature knots, terrain zones, grade).
    terrains : mapping name -> Terrain
        The terrain of every name on the path.
    s_nodes, v_nodes : array_like (N,)
        Node arc lengths [m] (increasing, from 0 to the path's length) and speeds [m/s];
        between nodes ``v^2`` is linear in ``s``.
    spacing_m : float
        Largest distance between evaluated points [m].
    """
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
    if abs(s_n[0]) > 1e-9 or abs(s_n[-1] - path.length) > 1e-6 * max(1.0, path.length):
        raise InputError(f"{source}: the nodes span {s_n[0]:g}..{s_n[-1]:g} m but the path is {path.length:g} m long")
    if not (math.isfinite(spacing_m) and spacing_m > 0):
        raise InputError(f"spacing {spacing_m}: must be > 0 m")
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
    tau_l, tau_r = np.empty(s.size), np.empty(s.size)
    wl, wr = np.empty(s.size), np.empty(s.size)
    for name in dict.fromkeys(names):
        if name not in terrains:
            raise InputError(f"{source}: terrain {name!r} on the path is unknown (known: {', '.join(terrains)})")
        tr = terrains[name]
        sel = names == name
        kc, dkc = tr.alpha * kap[sel], tr.alpha * dkap[sel]
        wl[sel], wr[sel] = wheel_speeds_from_curvature(v[sel], kc, vehicle.r, vehicle.B)
        dwl, dwr = path_wheel_accelerations(acc[sel], b[sel], kc, dkc, vehicle.r, vehicle.B)
        # at rest the resistance is its rate-independent limit in the direction of travel
        ul, ur = wheel_speeds_from_curvature(np.ones(kc.size), kc, vehicle.r, vehicle.B)
        moving = v[sel] > 0
        tau_l[sel], tau_r[sel] = D.inverse_dynamics(np.where(moving, wl[sel], ul), np.where(moving, wr[sel], ur), dwl, dwr,
                                                    vehicle, tr, pitch=pitch[sel], law=law)  # type: ignore[arg-type]
    left, right = PW.motor_state(tau_l, wl, vehicle), PW.motor_state(tau_r, wr, vehicle)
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
    roles = roles_from_speeds(left.omega, right.omega)
    viol = check_limits(left, right, vehicle, at=s, roles=roles, rtol=rtol)
    spacing = float(np.max(np.diff(s)[same])) if np.any(same) else 0.0
    return PathMotionCheck(s, t, v, k, left, right, spacing, excess, energy, float(t[-1]), tuple(viol), source, interval_energy_j=per)


# ---------------------------------------------------------------------------------------
# files written by `skidsteer profile` and `skidsteer plan`


def _terrain_lookup(known: Mapping[str, Terrain], default: Terrain) -> Any:
    from skidsteer.model import params as P

    cache: dict[str, Terrain] = {**known, default.name: default}

    def get(name: str) -> Terrain:
        if name not in cache:
            cache[name] = P.terrain(name)
        return cache[name]

    return get


def check_profile_data(data: Mapping[str, Any], src: str, vehicle: Vehicle, terrain: Terrain, *, known: Mapping[str, Terrain] | None = None,
                       tmap: Any = None, law: str = "exponential", spacing_m: float = DENSE_SPACING_M, rtol: float = 0.005) -> PathMotionCheck:
    """A ``skidsteer profile --json`` output checked on its continuous path: the node speeds
    (``v^2`` linear in arc length between nodes) on the path's curvature knots, with the
    map's grade when ``tmap`` is given (else the grade stored with the path), evaluated every
    ``spacing_m`` with the exact model. ``rtol``: the tolerance on each limit (the
    profile's own verification accepts 0.5 %)."""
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
    get = _terrain_lookup(known or {}, terrain)
    terrains = {n: get(n) for n in dict.fromkeys(path.zone_terrain)}
    res = evaluate_path_motion(vehicle, terrains, path, s, v, spacing_m=spacing_m, law=law, rtol=rtol, source=src)
    notes = [f"checked every {1e3 * res.spacing_m:.1f} mm along the path's curvature knots, v^2 linear in s between the profile's nodes",
             "grade from the map along the path" if tmap is not None else "grade as stored with the path"]
    vname = (data.get("vehicle") or {}).get("vehicle") if isinstance(data.get("vehicle"), Mapping) else None
    if vname and vname != vehicle.name:
        notes.append(f"profile computed for vehicle {vname!r}, checked for {vehicle.name!r}")
    return replace(res, notes=tuple(notes))


def check_plan_data(data: Mapping[str, Any], src: str, vehicle: Vehicle, terrain: Terrain, *, known: Mapping[str, Terrain] | None = None,
                    tmap: Any = None, law: str = "exponential", spacing_m: float = DENSE_SPACING_M) -> dict[str, Any]:
    """A ``skidsteer plan --json`` output checked as planned: each segment steady at its
    planned speed, every ``spacing_m`` along it, with the map's grade and terrain at each
    point when ``tmap`` is given (else the segment's). Turns in place are checked as
    point turns are not: they are listed in the notes."""
    from . import paths as pp

    segs = data.get("segments")
    if not isinstance(segs, list):
        raise InputError(f"{src}: 'segments' must be a list (got {type(segs).__name__})")
    if not segs:
        raise InputError(f"{src}: the plan has no segments: nothing to check")
    get = _terrain_lookup(known or {}, terrain)
    viol: list[dict[str, Any]] = []
    notes: list[str] = []
    s0, checked, points, peak = 0.0, 0, 0, {"left": -math.inf, "right": -math.inf}
    for k, seg in enumerate(segs):
        where = f"{src}: segment {k}"
        if not isinstance(seg, Mapping):
            raise InputError(f"{where}: not an object")
        length = pp._number(pp._first(seg, ("length_m", "length", "arc_length_m"), None), f"{where}: length_m")
        if length < 0:
            raise InputError(f"{where}: length {length:g} m is negative")
        if pp.is_turn_in_place(seg) or length == 0:
            notes.append(f"segment {k}: turn in place / zero length: not checked as an arc")
            continue
        if "commanded_radius_m" in seg:
            kc_cmd = pp._radius_to_curvature(seg["commanded_radius_m"], where)
            kap = None
        else:
            kap = pp._radius_to_curvature(pp._first(seg, ("radius_m", "radius")), where)
            kc_cmd = None
        if not math.isfinite(kap if kap is not None else kc_cmd):
            raise InputError(f"{where}: radius 0 (a point turn) with length {length:g} m: a point turn has no arc length")
        sp = pp._first(seg, ("speed_mps", "speed", "v_mps"))
        if sp is None:
            raise InputError(f"{where}: no speed_mps: a plan segment is checked at its planned speed")
        speed = abs(pp._number(sp, f"{where}: speed_mps"))
        if speed == 0:
            raise InputError(f"{where}: speed 0 m/s on a {length:g} m segment: it never gets there")
        tname = str(seg.get("terrain", terrain.name))
        n = max(1, int(math.ceil(length / spacing_m)))
        u = (np.arange(n) + 0.5) / n * length  # midpoints of equal parts
        st0 = seg.get("start")
        if tmap is not None and isinstance(st0, Mapping):
            from .dubins import propagate

            x0 = (pp._number(st0.get("x", 0.0), f"{where}: start x"), pp._number(st0.get("y", 0.0), f"{where}: start y"), pp._number(st0.get("heading", 0.0), f"{where}: start heading"))
            curv = kap if kap is not None else kc_cmd / get(tname).alpha
            poses = np.array([propagate(x0, curv, float(d)) for d in u])
            pitch = np.asarray(tmap.pitch(poses[:, 0], poses[:, 1], poses[:, 2]), float)
            names = [tmap.terrains[int(i)].name for i in np.asarray(tmap.terrain_index(poses[:, 0], poses[:, 1])).ravel()]
        else:
            pit = pp._number(pp._first(seg, ("pitch_rad", "pitch"), 0.0) or 0.0, f"{where}: pitch_rad")
            pitch, names = np.full(n, pit), [tname] * n
        if np.any(np.abs(pitch) >= 1.0):
            raise InputError(f"{where}: pitch {float(np.max(np.abs(pitch))):g} rad is not a grade")
        checked += 1
        points += n
        arr = np.array(names, dtype=object)
        for name in dict.fromkeys(names):
            tr = get(name)
            sel = arr == name
            kc = kc_cmd if kc_cmd is not None else tr.alpha * kap
            rc = math.inf if kc == 0 else 1.0 / kc
            st = steady_state(vehicle, tr, speed, np.full(int(sel.sum()), rc), pitch=pitch[sel], law=law)  # type: ignore[arg-type]
            peak["left"], peak["right"] = max(peak["left"], float(np.max(st.left.P))), max(peak["right"], float(np.max(st.right.P)))
            for v in check_limits(st.left, st.right, vehicle, at=s0 + u[sel], roles=roles_from_speeds(st.left.omega, st.right.omega)):
                d = _viol_dict(v)
                d["segment"] = k
                viol.append(d)
        s0 += length
    if checked == 0:
        raise InputError(f"{src}: no segment with a length and a speed: nothing to check")
    if s0 < pp.MIN_LENGTH_M:
        raise InputError(f"{src}: the segments add up to {s0:g} m (< {pp.MIN_LENGTH_M:g} m): nothing to check")
    notes.append("each segment checked as a steady arc at its planned speed" + (", with the map's grade and terrain" if tmap is not None else ", with the segment's grade")
                 + "; speed changes between segments are not timed in a plan (profile it with `skidsteer profile` to check them)")
    return {"kind": "plan", "source": src, "feasible": not viol, "violations": viol, "segments_checked": checked,
            "checked": {"points": points, "spacing_m": spacing_m, "along": "arc length"}, "peak_power_w": peak, "notes": notes}


__all__ = [
    "check_profile_data",
    "check_plan_data",
    "DENSE_SPACING_M",
    "PathMotionCheck",
    "path_wheel_accelerations",
    "dense_arc_lengths",
    "evaluate_path_motion",
    "SpeedInterval",
    "ArcCheck",
    "TrajectoryCheck",
    "arc_speed_interval",
    "min_feasible_radius",
    "check_arc",
    "check_wheel_trajectory",
    "check_speed_radius",
    "check_speed_curvature",
    "check_poses",
    "evaluate_wheel_trajectory",
]
