"""Motor and drive limits: per-side power (51 W each on the chapter's robot), voltage,
current and speed, and what is violated by how much."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any, ClassVar, Iterable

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


# ---------------------------------------------------------------------------------------
# the limits, each with its rules: the quantity it bounds (dense checks, reports), its
# rows of the profile's NLP and their bounds, and its affine rows in the steady speed


@dataclass(frozen=True)
class SpeedRow:
    """One limit on a steady speed ``v >= 0`` at fixed wheel torques: ``a v + c <= limit``.

    Attributes
    ----------
    motor, quantity : str
        Whose limit and which (``"left"``, ``"power"``; ``"both"``, ``"total-power"``).
    a : ndarray
        Slope [unit of the limit per m/s].
    c : ndarray
        The value at rest [unit of the limit].
    limit : float
    """

    motor: str
    quantity: str
    a: Any
    c: Any
    limit: float

    @property
    def name(self) -> str:
        """``"<motor> <quantity>"``, as ``speed_interval`` explains an end."""
        return f"{self.motor} {self.quantity}"


@dataclass(frozen=True)
class MotorPowerLimit:
    """Each motor's power ``P <= P_max`` [W] (``|P| <= P_max`` when it recovers power).

    A drive that recovers generated power is limited in what it takes back as in what it
    supplies.

    Attributes
    ----------
    limit : float
        ``P_max`` [W].
    recover : bool
        The drive recovers generated power (``Vehicle.recover_regen``).
    """

    limit: float
    recover: bool = False
    quantity: ClassVar[str] = "power"
    unit: ClassVar[str] = "W"

    def required(self, state: MotorState) -> np.ndarray:
        """What the limit bounds: ``P``, or ``|P|`` with recovery [W]."""
        P = np.asarray(state.P, float)
        return np.abs(P) if self.recover else P

    def bounds(self) -> tuple[float, float]:
        """Bounds of the NLP row :meth:`nlp_row` [W]."""
        return (-self.limit if self.recover else -math.inf, self.limit)

    def nlp_row(self, state: Any) -> Any:
        """The NLP's row of one motor (CasADi): its power ``P``."""
        return state.P

    def speed_rows(self, motor: str, w1: Any, tau: Any, vehicle: Vehicle) -> list[SpeedRow]:
        """``P = (tau w1/eta) v + R_e i^2`` (and ``-P`` with recovery), affine in the speed."""
        if not math.isfinite(self.limit):
            return []
        a, c = PW.mechanical_power(tau, w1, vehicle), PW.electrical_power(tau, vehicle)  # P per m/s, and at rest
        rows = [SpeedRow(motor, "power", a, c, self.limit)]
        return rows + [SpeedRow(motor, "power", -a, -c, self.limit)] if self.recover else rows


@dataclass(frozen=True)
class MotorVoltageLimit:
    """Each motor's voltage ``|U| <= U_max`` [V], back-EMF included. ``limit``: ``U_max`` (``inf``: none)."""

    limit: float
    quantity: ClassVar[str] = "voltage"
    unit: ClassVar[str] = "V"

    def required(self, state: MotorState) -> np.ndarray:
        """``|U|`` [V]."""
        return np.abs(np.asarray(state.U, float))

    def bounds(self) -> tuple[float, float]:
        """Bounds of the NLP row [V]."""
        return (-self.limit, self.limit)

    def nlp_row(self, state: Any) -> Any:
        """The NLP's row of one motor (CasADi): ``U``; ``None`` without a limit."""
        return state.U if math.isfinite(self.limit) else None

    def speed_rows(self, motor: str, w1: Any, tau: Any, vehicle: Vehicle) -> list[SpeedRow]:
        """``U = K_T gear w1 v + R_e i``, both signs."""
        if not math.isfinite(self.limit):
            return []
        emf, drop = PW.back_emf(w1, vehicle), PW.voltage(tau, 0.0, vehicle)  # U = emf v + R_e i
        return [SpeedRow(motor, "voltage", emf, drop, self.limit), SpeedRow(motor, "voltage", -emf, -drop, self.limit)]


@dataclass(frozen=True)
class MotorCurrentLimit:
    """Each motor's current ``|i| <= i_max`` [A]. ``limit``: ``i_max`` (``inf``: none)."""

    limit: float
    quantity: ClassVar[str] = "current"
    unit: ClassVar[str] = "A"

    def required(self, state: MotorState) -> np.ndarray:
        """``|i|`` [A]."""
        return np.abs(np.asarray(state.i, float))

    def bounds(self) -> tuple[float, float]:
        """Bounds of the NLP row [A]."""
        return (-self.limit, self.limit)

    def nlp_row(self, state: Any) -> Any:
        """The NLP's row of one motor (CasADi): ``i``; ``None`` without a limit."""
        return state.i if math.isfinite(self.limit) else None

    def speed_rows(self, motor: str, w1: Any, tau: Any, vehicle: Vehicle) -> list[SpeedRow]:
        """Speed independent (slope 0): infeasible at any speed or never binding."""
        if not math.isfinite(self.limit):
            return []
        c = np.abs(PW.current(tau, vehicle))
        return [SpeedRow(motor, "current", np.zeros(np.shape(c)), c, self.limit)]


@dataclass(frozen=True)
class WheelSpeedLimit:
    """Each wheel's speed ``|omega| <= omega_max = v_max / r`` [rad/s]. ``limit``: ``omega_max`` (``inf``: none)."""

    limit: float
    quantity: ClassVar[str] = "speed"
    unit: ClassVar[str] = "rad/s"

    def required(self, state: MotorState) -> np.ndarray:
        """``|omega|`` [rad/s]."""
        return np.abs(np.asarray(state.omega, float))

    def bounds(self) -> tuple[float, float]:
        """Bounds on a wheel speed [rad/s]."""
        return (-self.limit, self.limit)

    def nlp_row(self, state: Any) -> Any:
        """None: the NLP bounds the speeds at its nodes (variable bounds, ``speed_cap``)."""

    def speed_cap(self, w1_l: Any, w1_r: Any) -> np.ndarray:
        """The speed [m/s] where a wheel reaches the limit, at wheel speeds ``w1`` per m/s [rad/m]."""
        with np.errstate(divide="ignore"):
            return self.limit / np.maximum(np.abs(w1_l), np.abs(w1_r))

    def speed_rows(self, motor: str, w1: Any, tau: Any, vehicle: Vehicle) -> list[SpeedRow]:
        """``|w1| v <= omega_max``."""
        return [SpeedRow(motor, "speed", np.abs(w1), 0.0, self.limit)] if math.isfinite(self.limit) else []


@dataclass(frozen=True)
class TotalPowerLimit:
    """The whole vehicle's drive limit on the power drawn [W] (102 W on the chapter's robot).

    ``sigma(P_l) + sigma(P_r) <= P_total_max`` (``P_l + P_r`` with recovery).

    Attributes
    ----------
    limit : float
        ``P_total_max`` [W] (``inf``: none).
    per_motor : float
        Each motor's ``P_max`` [W].
    recover : bool
        Generated power is recovered.
    """

    limit: float
    per_motor: float
    recover: bool = False
    quantity: ClassVar[str] = "total-power"
    unit: ClassVar[str] = "W"

    @property
    def binding(self) -> bool:
        """Whether the total can bind: it is redundant when at least the sum of the
        per-motor limits (each ``P`` at most ``P_max``), the one place this rule lives."""
        return math.isfinite(self.limit) and self.limit < 2 * self.per_motor

    def required(self, P_l: Any, P_r: Any) -> Any:
        """The power drawn, ``sigma(P_l) + sigma(P_r)`` (``P_l + P_r`` with recovery) [W];
        numpy or CasADi."""
        return PW.battery_draw(P_l, self.recover) + PW.battery_draw(P_r, self.recover)

    def bounds(self) -> tuple[float, float]:
        """Bounds of the NLP row [W]."""
        return (-math.inf, self.limit)

    def nlp_row(self, st_l: Any, st_r: Any, e_l: Any = None, e_r: Any = None) -> Any:
        """The NLP's row (CasADi), ``None`` when the limit cannot bind.

        Without recovery, ``sigma`` is nonsmooth: the row is the sum of the epigraph slacks
        ``e >= P, e >= 0`` (``e_l``, ``e_r``; the NLP has them whenever this limit binds).
        """
        if not self.binding:
            return None
        return st_l.P + st_r.P if self.recover else e_l + e_r

    def speed_rows(self, w1: tuple[Any, Any], tau: tuple[Any, Any], vehicle: Vehicle) -> list[SpeedRow]:
        """Three affine rows ``P_l, P_r, P_l + P_r <= P_total_max`` (``max(x, 0) + max(y, 0) =
        max(0, x, y, x + y)``), the sum alone with recovery; none when redundant."""
        if not self.binding:
            return []
        (a_l, a_r), (c_l, c_r) = ((PW.mechanical_power(t, w, vehicle) for w, t in zip(w1, tau)),
                                  (PW.electrical_power(t, vehicle) for t in tau))
        rows = [] if self.recover else [SpeedRow("both", "total-power", a_l, c_l, self.limit), SpeedRow("both", "total-power", a_r, c_r, self.limit)]
        return rows + [SpeedRow("both", "total-power", a_l + a_r, c_l + c_r, self.limit)]


@dataclass(frozen=True)
class Limits:
    """A vehicle's limits, each with its rules (:func:`limits_of`).

    Attributes
    ----------
    power, voltage, current, wheel_speed : MotorPowerLimit, MotorVoltageLimit,
        MotorCurrentLimit, WheelSpeedLimit
        The limits of each motor.
    total : TotalPowerLimit
        The whole vehicle's.
    """

    power: MotorPowerLimit
    voltage: MotorVoltageLimit
    current: MotorCurrentLimit
    wheel_speed: WheelSpeedLimit
    total: TotalPowerLimit

    @property
    def per_motor(self) -> tuple[Any, ...]:
        """The limits of each motor, in the order the reports give them."""
        return (self.power, self.voltage, self.current, self.wheel_speed)

    @property
    def nlp_order(self) -> tuple[Any, ...]:
        """The same, in the order of the profile NLP's rows (Ipopt's iterates follow it)."""
        return (self.current, self.voltage, self.power, self.wheel_speed)

    def scaled(self, k: float) -> "Limits":
        """Every limit multiplied by ``k`` (< 1 keeps a reserve)."""
        return Limits(*(replace(x, limit=x.limit * k) for x in self.per_motor), replace(self.total, limit=self.total.limit * k, per_motor=self.total.per_motor * k))

    def speed_rows(self, w1: tuple[Any, Any], tau: tuple[Any, Any], vehicle: Vehicle) -> list[SpeedRow]:
        """Every limit's affine rows in the steady speed at wheel speeds per unit speed
        ``w1`` [rad/m] and speed-independent torques ``tau`` [N m] (left, right)."""
        rows = [r for motor, w, t in zip(("left", "right"), w1, tau) for x in self.per_motor for r in x.speed_rows(motor, w, t, vehicle)]
        return rows + self.total.speed_rows(w1, tau, vehicle)


    def at_rest(self, tau: tuple[Any, Any], vehicle: Vehicle, at: Any) -> list["Violation"]:
        """The limits broken even as the speed goes to zero (a row's ``c > limit``: current,
        copper power, ``R_e i`` voltage), at the worst of the points ``at`` [m]: there no
        speed is feasible. ``tau``: the speed-independent torques (left, right) [N m]."""
        worst: dict[tuple[str, str], tuple[np.ndarray, float]] = {}
        for r in self.speed_rows((np.zeros(np.shape(tau[0])), np.zeros(np.shape(tau[1]))), tau, vehicle):
            c = np.broadcast_to(np.asarray(r.c, float), np.shape(tau[0]))
            prev = worst.get((r.motor, r.quantity))
            worst[(r.motor, r.quantity)] = (c if prev is None else np.maximum(prev[0], c), r.limit)
        out = []
        for (motor, q), (x, lim) in worst.items():
            if np.any(x > lim):
                k = int(np.argmax(x))
                out.append(Violation(motor, q, float(x[k]), float(lim), float(np.asarray(at)[k]), None, _UNITS[q]))
        return out

def limits_of(vehicle: Vehicle) -> Limits:
    """The limits of a vehicle, from its parameters (five small objects, cheap per call).

    Parameters
    ----------
    vehicle : Vehicle
        Its ``P_max``, ``U_max``, ``i_max``, ``omega_max``, ``total_power_limit`` and
        ``recover_regen``.

    Returns
    -------
    Limits
    """
    regen = bool(vehicle.recover_regen)
    return Limits(MotorPowerLimit(vehicle.P_max, regen), MotorVoltageLimit(vehicle.U_max), MotorCurrentLimit(vehicle.i_max),
                  WheelSpeedLimit(vehicle.omega_max), TotalPowerLimit(vehicle.total_power_limit, vehicle.P_max, regen))


def excess_pct(left: MotorState, right: MotorState, vehicle: Vehicle) -> dict[str, np.ndarray]:
    """Excess over each set limit at every point [%], the worse side (negative: headroom).

    The one reading of "how far over a limit" that the dense route verification, the turn
    evaluation and ``check`` report: each per-motor limit (``side_margins``) and the
    vehicle's total drawn power (``TotalPowerLimit``), every finite positive one.

    Parameters
    ----------
    left, right : MotorState
        Arrays of one shape.
    vehicle : Vehicle

    Returns
    -------
    dict of str to ndarray
        ``power``, ``voltage``, ``current``, ``speed``, ``total-power``: the limits set.
    """
    out: dict[str, np.ndarray] = {}
    for st in (left, right):
        for q, (req, lim) in side_margins(st, vehicle).items():
            if math.isfinite(lim) and lim > 0:
                r = 100.0 * (np.asarray(req, float) / lim - 1.0)
                out[q] = np.maximum(out[q], r) if q in out else r
    total = limits_of(vehicle).total
    if math.isfinite(total.limit) and total.limit > 0:
        out[total.quantity] = 100.0 * (np.asarray(total.required(left.P, right.P), float) / total.limit - 1.0)
    return out


def side_margins(state: MotorState, vehicle: Vehicle) -> dict[str, Any]:
    """Required value and limit of each limited quantity of one side.

    Parameters
    ----------
    state : MotorState
    vehicle : Vehicle

    Returns
    -------
    dict str -> (ndarray, float)
        ``power``, ``voltage``, ``current``, ``speed``: (required, limit), SI units
        (each limit's ``required``).
    """
    return {x.quantity: (x.required(state), x.limit) for x in limits_of(vehicle).per_motor}


def _worst(req: np.ndarray, lim: float, rtol: float, first_only: bool) -> list[int]:
    """The samples beyond ``lim (1 + rtol)``: the worst one, or all."""
    bad = req > lim * (1 + rtol)
    if not bad.any():
        return []
    idx = np.flatnonzero(bad)
    return [int(idx[np.argmax(req[idx])])] if first_only else list(map(int, idx))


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
    lims = limits_of(vehicle)
    out: list[Violation] = []
    at_arr = None if at is None else np.asarray(list(at) if not isinstance(at, np.ndarray) else at, float)
    for side, (motor, st) in enumerate((("left", left), ("right", right))):
        for x in lims.per_motor:
            if not math.isfinite(x.limit):
                continue
            req = np.atleast_1d(x.required(st))
            for k in _worst(req, x.limit, rtol, first_only):
                role = None
                if roles is not None:
                    rr = np.atleast_1d(roles[side])
                    role = str(rr[k if rr.size > 1 else 0]) if rr.size else None
                where = None if at_arr is None else float(at_arr[k])
                out.append(Violation(motor, x.quantity, float(req[k]), float(x.limit), where, role, x.unit))
    tot, lim = np.atleast_1d(lims.total.required(np.asarray(left.P, float), np.asarray(right.P, float))), lims.total.limit
    for k in _worst(tot, lim, rtol, first_only) if math.isfinite(lim) else []:
        out.append(Violation("both", "total-power", float(tot[k]), float(lim), None if at_arr is None else float(at_arr[k]), None, "W"))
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


def speed_interval(vehicle: Vehicle, w1_l: Any, w1_r: Any, tau_l: Any, tau_r: Any, scale: float = 1.0, *,
                   explain: bool = False) -> tuple[np.ndarray, ...]:
    """Feasible steady speeds ``[lo, hi]`` [m/s] at fixed wheel torques, per point.

    At a fixed commanded curvature the steady wheel torques do not depend on the speed
    (rate-independent friction), so each motor's current is fixed and, with the wheel speeds
    ``omega = w1 v``, every limit is affine in the speed ``v >= 0``: each limit's
    ``speed_rows`` (:meth:`Limits.speed_rows`) give rows ``a v + c <= lim``, and each row
    bounds ``v`` above where ``a > 0`` and below where ``a < 0``.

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
    lo_k = hi_k = np.full(lo.shape, -1)
    rows = limits_of(vehicle).scaled(scale).speed_rows((w1l, w1r), (tl, tr), vehicle)
    for k, r in enumerate(rows):  # a v + c <= lim, v >= 0
        room = r.limit - r.c
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = room / r.a
        up, down, never = (r.a > 0) & (bound < hi), (r.a < 0) & (bound > lo), (r.a == 0) & (room < 0)
        if explain:  # the tightest row closes each end (the first of equal ones)
            hi_k, lo_k = np.where(up | (never & (hi > -math.inf)), k, hi_k), np.where(down, k, lo_k)
        hi = np.where(up, bound, np.where(never, -math.inf, hi))
        lo = np.where(down, bound, lo)
    if not explain:
        return lo, hi
    label = np.array([r.name for r in rows] + [""], dtype=object)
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
    lims = limits_of(vehicle)
    ok = np.ones(np.shape(np.asarray(left.P, float)), bool)
    for st in (left, right):
        for x in lims.per_motor:
            if math.isfinite(x.limit):
                ok &= np.asarray(x.required(st), float) <= x.limit * scale
    if math.isfinite(lims.total.limit):
        ok &= np.asarray(lims.total.required(np.asarray(left.P, float), np.asarray(right.P, float))) <= lims.total.limit * scale
    return ok


__all__ = ["Violation", "SpeedRow", "MotorPowerLimit", "MotorVoltageLimit", "MotorCurrentLimit", "WheelSpeedLimit", "TotalPowerLimit", "Limits", "limits_of", "check_limits", "side_margins", "roles_from_speeds", "speed_interval", "within_limits"]
