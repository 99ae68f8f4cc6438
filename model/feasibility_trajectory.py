"""Can this vehicle drive this timed trajectory? Each motor's limits (power, current,
voltage, wheel speed, and the vehicle's total power) evaluated densely with the exact model
along wheel speeds, speed and radius, or poses given in time; and the wheel accelerations of
motion along a path, which the dense check of a profile and the profile's NLP share.

Wheel speeds are taken piecewise linear in time between samples, and
every interval is evaluated at both of its ends and at points in between (no wheel rim
travels more than 5 mm between two evaluated points) with its acceleration, through the
inverse dynamics (eq 26, ``dynamics.inverse_dynamics``): ``tau = M domega + tau_Res + G``.
Poses (``t,x,y[,heading]``) go through cubic splines with not-a-knot ends (a natural
spline's zero curvature at the ends would invent a turn there) and are evaluated densely
the same way.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Mapping, Sequence

import numpy as np

from . import dynamics as D
from . import power as PW
from .errors import InputError
from .feasibility import MAX_PITCH_RAD, violation_dict
from .kinematics import commanded_wheel_speeds, wheel_speeds_from_curvature
from .limits import Violation, check_limits, roles_from_speeds
from .params import Terrain, Vehicle
from .status import CheckStatus

_QUANTITY_ORDER = ("current", "power", "voltage", "speed", "total-power")
DENSE_SPACING_M = 0.005  # default spacing of the dense evaluations [m]


@dataclass(frozen=True)
class TrajectoryCheck:
    """The answer for a timed trajectory.

    Attributes
    ----------
    feasible : bool
        No limit violated (``status`` as a ``CheckStatus``).
    violations : tuple of Violation
        The worst violation per (motor, quantity), with the time [s] where it happens.
    n_samples : int
        Samples given.
    duration_s : float
    t_eval : ndarray (P,)
        Time of each evaluation [s] (both ends of every interval).
    s_eval : ndarray (P,) or None
        Arc length of each evaluation [m], when known.
    left, right : MotorState
        The motor states at the evaluations, arrays (P,).
    counts : mapping str -> int
        Evaluations violating each ``"<motor> <quantity>"``.
    notes : tuple of str
    source : str
    points : int
        Evaluated points (the samples plus the points inserted between them).
    spacing_m : float or None
        Largest travel of a wheel rim between evaluated points [m].
    """

    feasible: bool
    violations: tuple[Violation, ...]
    n_samples: int
    duration_s: float
    t_eval: np.ndarray
    s_eval: np.ndarray | None
    left: PW.MotorState
    right: PW.MotorState
    counts: Mapping[str, int]
    notes: tuple[str, ...] = ()
    source: str = ""
    points: int = 0
    spacing_m: float | None = None

    @property
    def status(self) -> CheckStatus:
        """``FEASIBLE`` or ``INFEASIBLE``."""
        return CheckStatus.of(self.feasible)

    def to_dict(self) -> dict[str, Any]:
        """The ``check --json`` object of a trajectory.

        Returns
        -------
        dict
        """
        out = []
        for v in self.violations:
            d = violation_dict(v)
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
            "peak": peak_values(self.left, self.right),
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

    For interval k the evaluations 2k (at sample k) and 2k+1 (at sample k+1), both with the
    interval's wheel accelerations, through ``dynamics.inverse_dynamics``.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle and its motor parameters.
    terrain : Terrain or sequence of Terrain (n,)
        The terrain, or one per sample.
    t : ndarray (n,)
        Times [s], increasing.
    omega_l, omega_r : ndarray (n,)
        Wheel speeds [rad/s].
    pitch : float or array_like (n,)
        Grade [rad].
    law : str
        Friction law ("exponential" or "coulomb").
    unit_wheel_speeds : (ndarray (n,), ndarray (n,)), optional
        Wheel speeds per 1 m/s forward at each sample, used where both wheels are at rest.

    Returns
    -------
    node : ndarray of int (2(n-1),)
        The sample of each evaluation.
    t_eval : ndarray (2(n-1),)
        Its time [s].
    left, right : MotorState
        Arrays (2(n-1),).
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
        # the resistance at the (rest-adjusted) speeds rl, rr; the motor state at el, er
        tau_l[sel], tau_r[sel] = D.inverse_dynamics(rl[sel], rr[sel], acc_l[sel], acc_r[sel], vehicle, tr, contact=D.Contact(pitch=ep[sel], law=law))  # type: ignore[arg-type]
    left = PW.motor_state(tau_l, el, vehicle)
    right = PW.motor_state(tau_r, er, vehicle)
    return node, t[node], left, right


def _checked_samples(source: str, t: Any, omega_l: Any, omega_r: Any, pitch: Any) -> np.ndarray:
    """The times [s] of a trajectory, its samples refused with the sample named when unusable
    (fewer than 2, not finite, time not increasing, a pitch that is no grade)."""
    t = np.asarray(t, float)
    if t.size < 2:
        raise InputError(f"{source}: a trajectory needs at least 2 samples, got {t.size}")
    th = np.broadcast_to(np.asarray(pitch, float), t.shape)
    for name, arr in (("t", t), ("omega_l", np.asarray(omega_l, float)), ("omega_r", np.asarray(omega_r, float)), ("pitch", th)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise InputError(f"{source}: sample {bad[0]}: {name} is not a finite number")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        raise InputError(f"{source}: sample {bad[0] + 1}: time {t[bad[0] + 1]} does not increase")
    big = np.flatnonzero(np.abs(th) >= MAX_PITCH_RAD)
    if big.size:
        raise InputError(f"{source}: sample {big[0]}: pitch beyond +-{MAX_PITCH_RAD:g} rad is not a grade (radians, not degrees?)")
    return t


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
    """Feasibility of wheel speeds ``omega_l(t)``, ``omega_r(t)``, piecewise linear between samples.

    The trajectory is evaluated between its samples too: points are inserted so that no wheel
    rim travels more than ``spacing_m`` between two evaluated points; ``points`` and
    ``spacing_m`` of the result say how densely.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle and its motor limits.
    terrain : Terrain or sequence of Terrain (n,)
        The terrain, or one per sample.
    t : array_like (n,)
        Times [s], n >= 2, strictly increasing.
    omega_l, omega_r : array_like (n,)
        Wheel speeds [rad/s].
    pitch : float or array_like (n,)
        Grade [rad].
    s : array_like (n,), optional
        Arc length at the samples [m] (reported with the violations).
    law : {"exponential", "coulomb"}
        Friction law.
    source : str
        Named in errors and the result.
    notes : sequence of str
        Notes carried into the result.
    rtol : float
        Relative tolerance on each limit (an optimiser's solution sits on its limits to its own
        tolerance).
    unit_wheel_speeds : (array_like (n,), array_like (n,)), optional
        Wheel speeds per 1 m/s forward at each sample (from the commanded curvature), used
        where both wheels are at rest.
    spacing_m : float or None
        Largest rim travel between evaluated points [m] (``None``: the samples only).

    Returns
    -------
    TrajectoryCheck
        Whether no limit is violated, the worst violation per motor and quantity, and the
        motor states at the evaluated points.
    """
    t = _checked_samples(source, t, omega_l, omega_r, pitch)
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
    """Feasibility of commanded speed ``v(t)`` and commanded radius ``radius(t)``.

    The keyword arguments ``**kw`` (``s``, ``law``, ``source``, ``notes``, ``rtol``,
    ``spacing_m``) are passed on to :func:`check_wheel_trajectory`.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle and its motor limits.
    terrain : Terrain or sequence of Terrain (n,)
        The terrain, or one per sample.
    t : array_like (n,)
        Times [s].
    v : array_like (n,)
        Commanded speed [m/s].
    radius : array_like (n,)
        Commanded radius [m] (chapter convention, ``inf`` straight, not 0).
    pitch : float or array_like (n,)
        Grade [rad].

    Returns
    -------
    TrajectoryCheck
        As :func:`check_wheel_trajectory`.
    """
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
    """As :func:`check_speed_radius` with the commanded curvature 1/r_c.

    A straight is curvature 0. The keyword arguments ``**kw`` (``s``, ``law``, ``source``,
    ``notes``, ``rtol``, ``spacing_m``) are passed on to :func:`check_wheel_trajectory`.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle and its motor limits.
    terrain : Terrain or sequence of Terrain (n,)
        The terrain, or one per sample.
    t : array_like (n,)
        Times [s].
    v : array_like (n,)
        Commanded speed [m/s].
    curvature_cmd : array_like (n,)
        Commanded curvature [1/m].
    pitch : float or array_like (n,)
        Grade [rad].

    Returns
    -------
    TrajectoryCheck
        As :func:`check_wheel_trajectory`.
    """
    v = np.asarray(v, float)
    kc = np.asarray(curvature_cmd, float)
    wl, wr = wheel_speeds_from_curvature(v, kc, vehicle.r, vehicle.B)
    unit = wheel_speeds_from_curvature(np.ones_like(v), kc, vehicle.r, vehicle.B)
    return check_wheel_trajectory(vehicle, terrain, t, wl, wr, pitch, unit_wheel_speeds=unit, **kw)


def _dense_wheels(vehicle: Vehicle, alpha: float, splines: tuple[Any, Any, Any], t_in: np.ndarray, spacing: float) -> tuple[np.ndarray, ...]:
    """Times [s] between the poses' ``t_in`` such that no wheel rim travels more than
    ``spacing`` [m] between two, and the wheel speeds there [rad/s], from the splines
    ``x(t)``, ``y(t)`` and ``heading(t)`` (``None``: forward along the velocity) by eq (3)."""
    sx, sy, sh = splines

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
        return tt, (v - alpha * vehicle.B * yaw / 2.0) / vehicle.r, (v + alpha * vehicle.B * yaw / 2.0) / vehicle.r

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
    return t, wl, wr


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
    """Feasibility of timed poses.

    Cubic splines through ``x(t)``, ``y(t)`` (and the unwrapped ``heading(t)`` when given)
    give the forward speed and the yaw rate, and the wheel speeds follow from eq (3) with the
    terrain's ``alpha``: ``omega_{l,r} = (v -+ alpha B yaw_rate / 2) / r``. Without headings
    the vehicle is taken to drive forward along its velocity. The keyword arguments ``**kw``
    are passed on to :func:`check_wheel_trajectory` (``spacing_m``: largest rim travel
    between points).

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The vehicle (and its motor limits) and the terrain.
    t : array_like (n,)
        Times [s], increasing.
    x, y : array_like (n,)
        Positions [m].
    heading : array_like (n,), optional
        Headings [rad].
    pitch : float or array_like (n,)
        Grade [rad].

    Returns
    -------
    TrajectoryCheck
        ``n_samples`` is the number of poses given.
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
    t, wl, wr = _dense_wheels(vehicle, terrain.alpha, (sx, sy, sh), t_in, spacing)
    x, y = sx(t), sy(t)
    notes = list(kw.pop("notes", ()))
    notes.append("speed and yaw rate from cubic splines (not-a-knot ends) through x, y" + (" and heading" if sh is not None else " (forward motion assumed)"))
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    pitch = np.interp(t, t_in, np.broadcast_to(np.asarray(pitch, float), t_in.shape))
    res = check_wheel_trajectory(vehicle, terrain, t, wl, wr, pitch, s=s, notes=notes, spacing_m=None, **kw)
    return replace(res, n_samples=int(t_in.size))


# ---------------------------------------------------------------------------------------
# motion along a path (the dense check of a profile and the profile's NLP share it)


def path_wheel_accelerations(acc: Any, b: Any, kc: Any, dkc: Any, r: float, B: float) -> tuple[Any, Any]:
    """Wheel accelerations of motion along a path.

    ``d/dt omega`` with ``omega = v (1 -+ kc B/2) / r``, ``dv/dt = acc``, ``v^2 = b`` and the
    commanded curvature changing at ``dkc = d kc / ds``:
    ``acc * omega(1, kc) + v^2 dkc * d omega/d kc`` (eq 3's wheel speeds are bilinear in v and
    kc, so the derivative is the difference at kc = 1 and 0). numpy or CasADi inputs.

    Parameters
    ----------
    acc : array_like or CasADi expression
        Linear acceleration [m/s^2].
    b : array_like or CasADi expression
        Squared speed [m^2/s^2].
    kc : array_like or CasADi expression
        Commanded curvature [1/m].
    dkc : array_like or CasADi expression
        Its slope along the path [1/m^2].
    r, B : float
        Wheel radius and track [m].

    Returns
    -------
    domega_l, domega_r : like the inputs
        [rad/s^2].
    """
    al, ar = wheel_speeds_from_curvature(acc, kc, r, B)
    q = b * dkc
    gl, gr = wheel_speeds_from_curvature(q, 1.0, r, B)
    hl, hr = wheel_speeds_from_curvature(q, 0.0, r, B)
    return al + gl - hl, ar + gr - hr


def peak_values(left: PW.MotorState, right: PW.MotorState) -> dict[str, float]:
    """The ``peak`` object of a check's JSON.

    Parameters
    ----------
    left, right : MotorState
        The motor states of the left and right side over the evaluated points.

    Returns
    -------
    dict
        ``P_l_W``, ``P_r_W``: largest power [W]; ``i_l_A``, ``i_r_A``, ``u_l_V``, ``u_r_V``:
        largest |current| [A] and |voltage| [V].
    """
    return {
        "P_l_W": float(np.max(left.P)), "P_r_W": float(np.max(right.P)),
        "i_l_A": float(np.max(np.abs(left.i))), "i_r_A": float(np.max(np.abs(right.i))),
        "u_l_V": float(np.max(np.abs(left.U))), "u_r_V": float(np.max(np.abs(right.U))),
    }


__all__ = [
    "DENSE_SPACING_M",
    "TrajectoryCheck",
    "evaluate_wheel_trajectory",
    "check_wheel_trajectory",
    "check_speed_radius",
    "check_speed_curvature",
    "check_poses",
    "path_wheel_accelerations",
    "peak_values",
]
