"""Motor and drive limits: per-side power (51 W each on the chapter's robot), voltage,
current and speed, and what is violated by how much."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Iterable

import numpy as np

from .params import Vehicle
from . import power as PW
from .power import MotorState


@dataclass(frozen=True)
class Violation:
    """One limit exceeded by one motor.

    Attributes
    ----------
    motor : str
        ``"left"``, ``"right"`` or ``"both"`` (the whole vehicle's total power).
    quantity : str
        ``power``, ``voltage``, ``current``, ``speed`` or ``total-power``.
    required, limit : float
        The value needed and the limit, SI units (``unit``).
    at : float or None
        Where: time [s], arc length [m] or an index; ``None`` for a steady state.
    role : str or None
        ``inner``/``outer`` in a turn, ``None`` straight.
    unit : str
    """

    motor: str
    quantity: str
    required: float
    limit: float
    at: float | None = None
    role: str | None = None  # inner / outer / None (straight)
    unit: str = ""

    @property
    def excess(self) -> float:
        """``required - limit``, in ``unit``."""
        return self.required - self.limit

    def to_dict(self) -> dict[str, Any]:
        """The violation's fields as a dict.

        Returns
        -------
        dict
            The JSON's violation object.
        """
        return asdict(self)


_UNITS = {"power": "W", "voltage": "V", "current": "A", "speed": "rad/s", "total-power": "W", "grade": "1"}


def side_margins(state: MotorState, vehicle: Vehicle) -> dict[str, Any]:
    """Required value and limit of each limited quantity of one side.

    Power limits what the drive supplies (P); a drive that recovers power is also limited in
    what it takes back (-P).

    Parameters
    ----------
    state : MotorState
    vehicle : Vehicle

    Returns
    -------
    dict str -> (ndarray, float)
        ``power``, ``voltage``, ``current``, ``speed``: (required, limit), SI units.
    """
    P = np.asarray(state.P, float)
    req_P = np.abs(P) if vehicle.recover_regen else P
    return {
        "power": (req_P, vehicle.P_max),
        "voltage": (np.abs(np.asarray(state.U, float)), vehicle.U_max),
        "current": (np.abs(np.asarray(state.i, float)), vehicle.i_max),
        "speed": (np.abs(np.asarray(state.omega, float)), vehicle.omega_max),
    }


def check_limits(
    left: MotorState,
    right: MotorState,
    vehicle: Vehicle,
    at: Iterable[float] | None = None,
    roles: tuple[Any, Any] | None = None,
    rtol: float = 1e-9,
    first_only: bool = True,
) -> list[Violation]:
    """Every limit violated by either motor.

    Parameters
    ----------
    left, right : MotorState
        Arrays of one shape.
    vehicle : Vehicle
    at : array_like, optional
        Labels of the samples (time [s] or arc length [m]).
    roles : (left, right) arrays of str, optional
        ``inner``/``outer`` labels (``roles_from_speeds``).
    rtol : float
        Relative tolerance on each limit.
    first_only : bool
        Each (motor, quantity) once, at its worst sample; else every violating sample.

    Returns
    -------
    list of Violation
    """
    out: list[Violation] = []
    at_arr = None if at is None else np.asarray(list(at) if not isinstance(at, np.ndarray) else at, float)
    for motor, st in (("left", left), ("right", right)):
        for q, (req, lim) in side_margins(st, vehicle).items():
            if not math.isfinite(lim):
                continue
            req = np.atleast_1d(req)
            bad = req > lim * (1 + rtol)
            if not bad.any():
                continue
            idx = np.flatnonzero(bad)
            picks = [int(idx[np.argmax(req[idx])])] if first_only else list(map(int, idx))
            for k in picks:
                role = None
                if roles is not None:
                    rr = np.atleast_1d(roles[0 if motor == "left" else 1])
                    role = str(rr[k if rr.size > 1 else 0]) if rr.size else None
                where = None if at_arr is None else float(at_arr[k])
                out.append(Violation(motor, q, float(req[k]), float(lim), where, role, _UNITS[q]))
    # the whole vehicle's limit (102 W on the chapter's robot)
    from .power import total_power

    tot = np.atleast_1d(total_power(np.asarray(left.P, float), np.asarray(right.P, float), vehicle))
    lim = vehicle.total_power_limit
    bad = tot > lim * (1 + rtol) if math.isfinite(lim) else np.zeros(tot.shape, bool)
    for k in ([int(np.argmax(tot))] if first_only else list(map(int, np.flatnonzero(bad)))) if bad.any() else []:
        out.append(Violation("both", "total-power", float(tot[k]), float(lim), None if at_arr is None else float(at_arr[k]), None, "W"))
    return out


def traction_grade(terrain: Any) -> float:
    """The steepest grade the tyres can hold on a terrain, ``tan p = mu + c_rr`` [-].

    Beyond it the ground's friction cannot hold the vehicle on the slope whatever the
    motors do (downhill, the least strict direction: friction ``mu N`` and rolling
    resistance ``c_rr N`` both oppose the slope's pull ``N tan p``); the steady model's
    gravity is a torque load and has no such limit of its own. The one rule of traction on
    grades: the planner's tables (``local.EdgeTables.drivable_grade``) and ``check``
    (:func:`traction_violations`) both use it.

    Parameters
    ----------
    terrain : Terrain
        Its ``mu`` and ``c_rr``.

    Returns
    -------
    float
        ``tan`` of the steepest holdable grade.
    """
    return float(terrain.mu) + float(terrain.c_rr)


def traction_violations(pitch: Any, terrains: Any, at: Iterable[float] | None = None, rtol: float = 1e-9) -> list[Violation]:
    """The grades beyond the traction of the terrain under them (:func:`traction_grade`).

    Parameters
    ----------
    pitch : array_like (N,)
        Grade along the heading [rad].
    terrains : Terrain or sequence of Terrain (N,)
        The terrain under each sample.
    at : array_like (N,), optional
        Labels of the samples (time [s], arc length [m], heading change [rad]).
    rtol : float
        Relative tolerance on the limit.

    Returns
    -------
    list of Violation
        At most one per terrain, at its steepest sample: ``motor`` ``"both"``, ``quantity``
        ``"grade"``, ``required`` ``|tan p|`` and ``limit`` ``mu + c_rr`` (unit ``"1"``).
    """
    th = np.atleast_1d(np.asarray(pitch, float))
    terr = list(terrains) if isinstance(terrains, (list, tuple)) else [terrains] * th.size
    if len(terr) == 1 and th.size > 1:
        terr = terr * th.size
    need = np.abs(np.tan(th))
    lim = np.array([traction_grade(t) for t in terr], float)
    bad = need > lim * (1 + rtol)
    if not bad.any():
        return []
    at_arr = None if at is None else np.atleast_1d(np.asarray(list(at) if not isinstance(at, np.ndarray) else at, float))
    out = []
    names = np.array([t.name for t in terr], dtype=object)
    for name in dict.fromkeys(names[bad]):
        idx = np.flatnonzero(bad & (names == name))
        k = int(idx[np.argmax(need[idx])])
        out.append(Violation("both", "grade", float(need[k]), float(lim[k]), None if at_arr is None else float(at_arr[k]), None, "1"))
    return out


def roles_from_speeds(omega_l: Any, omega_r: Any) -> tuple[np.ndarray, np.ndarray]:
    """Inner/outer labels of the left and right motors (``""`` for straight motion).

    Parameters
    ----------
    omega_l, omega_r : array_like
        Wheel speeds [rad/s].

    Returns
    -------
    left, right : ndarray of str
    """
    wl = np.abs(np.asarray(omega_l, float))
    wr = np.abs(np.asarray(omega_r, float))
    left = np.where(wr > wl, "inner", np.where(wr < wl, "outer", ""))
    right = np.where(wr > wl, "outer", np.where(wr < wl, "inner", ""))
    return left, right


def speed_interval(
    vehicle: Vehicle,
    w1_l: Any,
    w1_r: Any,
    tau_l: Any,
    tau_r: Any,
    scale: float = 1.0,
    *,
    explain: bool = False,
) -> tuple[np.ndarray, ...]:
    """Feasible steady speeds ``[lo, hi]`` [m/s] at fixed wheel torques, per point.

    At a fixed commanded curvature the steady wheel torques do not depend on the speed
    (rate-independent friction), so each motor's current is fixed and, with the wheel speeds
    ``omega = w1 v``, every limit is affine in the speed ``v >= 0``: power
    ``P = (tau w1/eta) v + R_e i^2 <= P_max`` (and ``-P <= P_max`` for a drive that recovers
    power), voltage ``|K_T gear w1 v + R_e i| <= U_max``, current ``|i| <= i_max`` (speed
    independent: infeasible at any speed or never binding), wheel speed
    ``|w1| v <= omega_max``, and the vehicle's ``sigma(P_l) + sigma(P_r) <= P_total_max``,
    which equals the three affine rows ``P_l, P_r, P_l + P_r <= P_total_max`` because
    ``max(x, 0) + max(y, 0) = max(0, x, y, x + y)`` (``P_l + P_r`` alone with recovery). Each
    row ``a v + c <= lim`` bounds ``v`` above where ``a > 0`` and below where ``a < 0``.

    Parameters
    ----------
    vehicle : Vehicle
        Its limits (``P_max``, ``U_max``, ``i_max``, ``omega_max``, ``total_power_limit``,
        ``recover_regen``) and motor constants.
    w1_l, w1_r : array_like (N,)
        Wheel speeds per unit forward speed [rad/m] (the commanded curvature's).
    tau_l, tau_r : array_like (N,)
        The speed-independent wheel torques [N m] (resistance plus gravity).
    scale : float
        Every limit multiplied by it (< 1 keeps a reserve).
    explain : bool
        Also return which limit sets each end.

    Returns
    -------
    lo, hi : ndarray (N,)
        The feasible speeds [m/s]; ``lo > hi`` (``hi = -inf`` for a speed-independent
        limit): infeasible at any speed; ``hi = inf``: no upper bound.
    lo_limit, hi_limit : ndarray (N,) of str, only with ``explain``
        The limit closing each end (``"left power"``, ``"right voltage"``, ``"both
        total-power"``, ...), ``""`` where the end is open (0 or inf).
    """
    w1l, w1r = np.asarray(w1_l, float), np.asarray(w1_r, float)
    tl, tr = np.asarray(tau_l, float), np.asarray(tau_r, float)
    lo = np.zeros(np.broadcast(w1l, w1r, tl, tr).shape)
    hi = np.full(lo.shape, np.inf)
    names: list[str] = []
    lo_k = hi_k = None
    if explain:
        lo_k, hi_k = np.full(lo.shape, -1), np.full(lo.shape, -1)

    def row(name: str, a: Any, c: Any, lim: float) -> None:
        # a v + c <= lim, v >= 0
        nonlocal lo, hi, lo_k, hi_k
        if not math.isfinite(lim):
            return
        room = lim - c
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = room / a
        up = (a > 0) & (bound < hi)
        down = (a < 0) & (bound > lo)
        never = (a == 0) & (room < 0)
        if explain:  # the tightest row closes each end (the first of equal ones)
            k = len(names)
            hi_k = np.where(up | (never & (hi > -math.inf)), k, hi_k)
            lo_k = np.where(down, k, lo_k)
        hi = np.where(up, bound, np.where(never, -math.inf, hi))
        lo = np.where(down, bound, lo)
        names.append(name)

    P_lim, U_lim, I_lim = vehicle.P_max * scale, vehicle.U_max * scale, vehicle.i_max * scale
    W_lim, T_lim = vehicle.omega_max * scale, vehicle.total_power_limit * scale
    mech, copper = {}, {}
    for motor, w1, tau in (("left", w1l, tl), ("right", w1r, tr)):
        a, c = PW.mechanical_power(tau, w1, vehicle), PW.electrical_power(tau, vehicle)  # P per m/s, and at rest
        mech[motor], copper[motor] = a, c
        row(f"{motor} power", a, c, P_lim)
        if vehicle.recover_regen:
            row(f"{motor} power", -a, -c, P_lim)
        if math.isfinite(I_lim):  # speed independent: a = 0
            row(f"{motor} current", np.zeros(lo.shape), np.abs(PW.current(tau, vehicle)), I_lim)
        if math.isfinite(U_lim):
            emf, drop = PW.back_emf(w1, vehicle), PW.voltage(tau, 0.0, vehicle)  # U = emf v + R_e i
            row(f"{motor} voltage", emf, drop, U_lim)
            row(f"{motor} voltage", -emf, -drop, U_lim)
        if math.isfinite(W_lim):
            row(f"{motor} speed", np.abs(w1), 0.0, W_lim)
    # the total is implied by the per-motor power limits when it is at least their sum
    if math.isfinite(T_lim) and T_lim < 2 * P_lim:
        if not vehicle.recover_regen:
            row("both total-power", mech["left"], copper["left"], T_lim)
            row("both total-power", mech["right"], copper["right"], T_lim)
        row("both total-power", mech["left"] + mech["right"], copper["left"] + copper["right"], T_lim)
    if not explain:
        return lo, hi
    label = np.array(names + [""], dtype=object)
    return lo, hi, label[lo_k], label[hi_k]


def within_limits(left: MotorState, right: MotorState, vehicle: Vehicle, scale: float = 1.0) -> np.ndarray:
    """Whether every limit holds at each point, with every limit multiplied by ``scale``.

    The limits of :func:`check_limits` (each motor's power, voltage, current and wheel
    speed, and the vehicle's total ``sigma(P_l) + sigma(P_r)``), on whatever the states say
    the motors draw (e.g. with effects' currents), vectorised for the planner's tables.

    Parameters
    ----------
    left, right : MotorState
        Arrays of one shape.
    vehicle : Vehicle
    scale : float
        Every limit multiplied by it (< 1 keeps a reserve).

    Returns
    -------
    ndarray of bool
        The shape of the states' arrays.
    """
    ok = np.ones(np.shape(np.asarray(left.P, float)), bool)
    for st in (left, right):
        for req, lim in side_margins(st, vehicle).values():
            if math.isfinite(lim):
                ok &= np.asarray(req, float) <= lim * scale
    lim = vehicle.total_power_limit
    if math.isfinite(lim):
        ok &= np.asarray(PW.total_power(np.asarray(left.P, float), np.asarray(right.P, float), vehicle)) <= lim * scale
    return ok


__all__ = ["Violation", "check_limits", "side_margins", "roles_from_speeds", "speed_interval", "within_limits", "traction_grade", "traction_violations"]
