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

Timed trajectories. Wheel speeds are taken piecewise linear in time between samples (the
profile optimiser's own discretisation: constant acceleration per interval), and every
interval is evaluated at both of its ends with its acceleration, through the mass matrix
(eq 26): ``tau = M domega + tau_Res + G``. At a sample where both wheels are at rest the
resistance is taken in the direction of motion of the interval (starting or stopping), its rate-independent
limit; at rest over a whole interval it is zero (static friction holds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from skidsteer.model import dynamics as D
from skidsteer.model import power as PW
from skidsteer.model.errors import InputError
from skidsteer.model.kinematics import commanded_wheel_speeds, wheel_speeds_from_curvature
from skidsteer.model.limits import Violation, check_limits, roles_from_speeds
from skidsteer.model.params import Terrain, Vehicle
from skidsteer.model.steady import steady_state

_QUANTITY_ORDER = ("current", "power", "voltage", "speed", "total-power")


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
    if math.isnan(radius):
        raise InputError("--radius is NaN")
    if speed < 0:
        raise InputError(f"--speed {speed}: give a forward speed (>= 0); reversing is the same arc mirrored")
    if radius == 0:
        raise InputError("--radius 0 is a point turn (zero linear speed); give a non-zero radius")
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
            "duration_s": self.duration_s,
            "peak": {
                "P_l_W": float(np.max(self.left.P)),
                "P_r_W": float(np.max(self.right.P)),
                "i_l_A": float(np.max(np.abs(self.left.i))),
                "i_r_A": float(np.max(np.abs(self.right.i))),
                "u_l_V": float(np.max(np.abs(self.left.U))),
                "u_r_V": float(np.max(np.abs(self.right.U))),
            },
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
) -> TrajectoryCheck:
    """Feasibility of wheel speeds ``omega_l(t)``, ``omega_r(t)`` [rad/s] at times ``t`` [s]
    (arrays (n,), n >= 2, t strictly increasing), piecewise linear between samples.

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
    node, t_eval, left, right = evaluate_wheel_trajectory(vehicle, terrain, t, omega_l, omega_r, pitch, law=law, unit_wheel_speeds=unit_wheel_speeds)
    roles = roles_from_speeds(left.omega, right.omega)
    viol = check_limits(left, right, vehicle, at=t_eval, roles=roles, rtol=rtol)
    all_viol = check_limits(left, right, vehicle, at=t_eval, roles=roles, rtol=rtol, first_only=False)
    counts: dict[str, int] = {}
    for v in all_viol:
        key = f"{v.motor} {v.quantity}"
        counts[key] = counts.get(key, 0) + 1
    s_eval = None if s is None else np.asarray(s, float)[node]
    viol.sort(key=lambda v: (_QUANTITY_ORDER.index(v.quantity) if v.quantity in _QUANTITY_ORDER else 9, v.motor))
    return TrajectoryCheck(not viol, tuple(viol), int(t.size), float(t[-1] - t[0]), t_eval, s_eval, left, right, counts, tuple(notes), source)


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
    bc = "natural" if t.size >= 3 else "not-a-knot"
    sx, sy = CubicSpline(t, np.asarray(x, float), bc_type=bc), CubicSpline(t, np.asarray(y, float), bc_type=bc)
    xd, yd, xdd, ydd = sx(t, 1), sy(t, 1), sx(t, 2), sy(t, 2)
    notes = list(kw.pop("notes", ()))
    if heading is not None:
        h = np.unwrap(np.asarray(heading, float))
        sh = CubicSpline(t, h, bc_type=bc)
        v = xd * np.cos(h) + yd * np.sin(h)
        yaw = sh(t, 1)
        notes.append("speed and yaw rate from cubic splines through x, y and heading")
    else:
        v = np.hypot(xd, yd)
        with np.errstate(divide="ignore", invalid="ignore"):
            yaw = np.where(v > 1e-9, (xd * ydd - yd * xdd) / np.maximum(v, 1e-9) ** 2, 0.0)
        notes.append("speed and yaw rate from cubic splines through x, y (forward motion assumed)")
    a = terrain.alpha
    wl = (v - a * vehicle.B * yaw / 2.0) / vehicle.r
    wr = (v + a * vehicle.B * yaw / 2.0) / vehicle.r
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    return check_wheel_trajectory(vehicle, terrain, t, wl, wr, pitch, s=s, notes=notes, **kw)


__all__ = [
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
