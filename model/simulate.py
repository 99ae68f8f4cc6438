"""Closed-loop simulation of the skid-steered vehicle: commanded (v, radius) over time ->
per-side PI(D) wheel-speed loops on the drive voltage, saturated by the drive's voltage and
power limits -> the motors (quasi-static electrics, eqs 27, 36) -> the dynamics (eq 26) ->
wheel speeds, currents, voltages and pose (eq 3).

Model of one step (fixed step ``dt``, 1 kHz by default like the chapter's controller):

* controller: ``U = kp e + ki integral(e) + kd de/dt`` per side, ``e = omega_cmd - omega``,
  computed from the state at the start of the step and held over it (a sampled controller);
  anti-windup by conditional integration (the integral stops while the output is clipped
  and the error would push it further);
* drive: ``|U| <= U_max`` and ``U i <= P_max``; with ``i = (U - E)/R_e`` the admissible
  voltages are ``(E - sqrt(E^2 + 4 R_e P_max))/2 <= U <= (E + sqrt(E^2 + 4 R_e P_max))/2``;
  effects that change what the drive sees (``electrical`` hooks) are handled by solving for
  the motor torque whose reported voltage equals the drive's output (the hooks are affine
  in the torque between kinks; evaluated at two torques per step);
* motor torque ``tau = K_T gear eta i`` (eq 36) at the wheel;
* mechanics: ``M domega = tau - tau_Res - dtau_effects`` with the sliding friction from a
  per-patch table over the direction of the wheel-speed vector (exact in structure, see
  ``skidsteer.model.fastpath``), integrated by a linearly implicit Euler step in the
  friction (the friction torque is rate-independent, so its stiffness grows as 1/|omega|
  near rest);
* static friction: a wheel at rest stays at rest while the torque needed to hold it is below
  its breakaway (rolling-resistance) torque, and a wheel whose speed would change sign in a
  step stops at zero first (Karnopp's stick-slip treatment; no regularisation of sign);
* pose: exact integration of eq (3) over each step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .power import MotorState, back_emf, mechanical_power, torque_from_current
from .fastpath import FastModel
from .dynamics import EVEN_LOADS, mass_matrix, patch_area
from .effect_api import StepContext, has_hook, with_hook
from .effects import apply_electrical, combined_loads, extra_torques
from .errors import InputError
from .fileio import atomic_write
from .kinematics import arc_pose, body_velocity, commanded_wheel_speeds
from .params import G, Terrain, Vehicle
from .programs import Program
from .status import SimStatus


# ---------------------------------------------------------------------------------------
# Configuration


@dataclass(frozen=True)
class Controller:
    """Per-side wheel-speed loop on the drive voltage, ``U = kp e + ki integral(e) + kd de/dt``.

    Attributes
    ----------
    kp : float
        Proportional gain [V/(rad/s)].
    ki : float
        Integral gain [V/rad].
    kd : float
        Derivative gain [V s/rad].
    """

    kp: float = 4.0
    ki: float = 40.0
    kd: float = 0.0

    def __post_init__(self) -> None:
        for k in ("kp", "ki", "kd"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise InputError(f"controller gain {k} = {v} must be finite and >= 0", param=k)


@dataclass(frozen=True)
class Ground:
    """Ground height ``h(x, y)`` [m]: a Gaussian hill plus a planar ramp.

    Attributes
    ----------
    hill_height : float
        Height of the hill's top [m] (0: no hill).
    hill_x, hill_y : float
        Position of the hill's top [m].
    hill_sigma : float
        Width (standard deviation) of the hill [m].
    ramp_x, ramp_y : float
        Slope of the ramp, ``dh/dx`` and ``dh/dy`` [1].
    """

    hill_height: float = 0.0
    hill_x: float = 0.0
    hill_y: float = 3.0
    hill_sigma: float = 2.0
    ramp_x: float = 0.0
    ramp_y: float = 0.0

    @property
    def flat(self) -> bool:
        """True when the ground is level everywhere (no hill, no ramp)."""
        return self.hill_height == 0.0 and self.ramp_x == 0.0 and self.ramp_y == 0.0

    def pitch(self, x: float, y: float, heading: float) -> float:
        """The grade along the heading, ``atan(grad h . (cos heading, sin heading))``.

        Parameters
        ----------
        x, y : float
            Position [m].
        heading : float
            Heading [rad].

        Returns
        -------
        float
            Pitch [rad], nose-up positive.
        """
        if self.flat:
            return 0.0
        dx, dy = x - self.hill_x, y - self.hill_y
        s2 = self.hill_sigma**2
        g = self.hill_height * math.exp(-(dx * dx + dy * dy) / (2 * s2))
        gx = -g * dx / s2 + self.ramp_x
        gy = -g * dy / s2 + self.ramp_y
        return math.atan(gx * math.cos(heading) + gy * math.sin(heading))


#: the hilly ground used when the ``grade`` effect is switched on without a ground of its own
HILLY = Ground(hill_height=0.4, hill_x=1.5, hill_y=2.0, hill_sigma=2.0, ramp_x=0.04, ramp_y=0.02)


# ---------------------------------------------------------------------------------------
# Friction table: the fast path's per-patch tables (exact in the load split)


@lru_cache(maxsize=16)
def _fast_model(vehicle: Vehicle, terrain: Terrain) -> FastModel:
    return FastModel.build(vehicle, terrain, check_points=0)


# ---------------------------------------------------------------------------------------
# Result


@dataclass(frozen=True)
class SimResult:
    """A closed-loop run sampled at the log rate.

    Every array has shape (N,), one entry per log row, in SI units; per side ``_l`` is the
    left and ``_r`` the right one (``left`` / ``right`` give them as ``power.MotorState``).

    Attributes
    ----------
    status : SimStatus
        ``"ok"``, or ``"diverged"`` when the state stopped being finite (the arrays then end
        at the last finite row; ``messages`` says when).
    t : ndarray (N,)
        Time [s] from 0.
    cmd_v, cmd_radius : ndarray (N,)
        The program's commanded speed [m/s] and turning radius [m] (``inf``: straight).
    cmd_omega_l, cmd_omega_r : ndarray (N,)
        Commanded wheel speeds [rad/s].
    omega_l, omega_r : ndarray (N,)
        Wheel speeds [rad/s].
    domega_l, domega_r : ndarray (N,)
        Wheel accelerations [rad/s^2].
    tau_l, tau_r : ndarray (N,)
        Motor torque at the wheel [N m].
    i_l, i_r, u_l, u_r : ndarray (N,)
        Current [A] and voltage [V] as the drive reports them (after any effect's
        ``electrical`` hook).
    P_l, P_r : ndarray (N,)
        Power the drive supplies, ``u i`` [W].
    x, y : ndarray (N,)
        Position [m].
    heading : ndarray (N,)
        Heading [rad], unwrapped.
    pitch : ndarray (N,)
        Grade along the heading [rad], nose-up positive.
    sat_l, sat_r : ndarray (N,) of bool
        True where that side's drive was at its voltage or power limit.
    sat_power_l, sat_power_r, sat_voltage_l, sat_voltage_r : ndarray (N,) of bool
        Which of the two limits held.
    energy : dict of float
        Step-rate integrals over the run [J]: ``electrical``, ``mechanical``, ``copper``,
        ``motor_work``, ``resistance_work``, ``kinetic_final``.
    vehicle, terrain, program : the plant and the program run.
    effects : tuple
        Effects acting in the plant.
    values : dict of float
        Their parameters' values.
    dt : float
        Integration and control step [s].
    messages : tuple of str
        Warnings (divergence).
    """

    status: SimStatus
    t: np.ndarray
    cmd_v: np.ndarray
    cmd_radius: np.ndarray
    cmd_omega_l: np.ndarray
    cmd_omega_r: np.ndarray
    omega_l: np.ndarray
    omega_r: np.ndarray
    domega_l: np.ndarray
    domega_r: np.ndarray
    tau_l: np.ndarray
    tau_r: np.ndarray
    i_l: np.ndarray
    i_r: np.ndarray
    u_l: np.ndarray
    u_r: np.ndarray
    P_l: np.ndarray
    P_r: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    pitch: np.ndarray
    sat_l: np.ndarray
    sat_r: np.ndarray
    sat_power_l: np.ndarray
    sat_power_r: np.ndarray
    sat_voltage_l: np.ndarray
    sat_voltage_r: np.ndarray
    energy: dict = field(default_factory=dict)
    vehicle: Vehicle | None = field(default=None, repr=False)
    terrain: Terrain | None = field(default=None, repr=False)
    program: Program | None = field(default=None, repr=False)
    effects: tuple = field(default=(), repr=False)
    values: dict = field(default_factory=dict, repr=False)
    dt: float = 1e-3
    messages: tuple = ()

    def side(self, which: str) -> MotorState:
        """One side's electrical state as a ``power.MotorState``.

        Parameters
        ----------
        which : {"l", "r"}
            Left or right.

        Returns
        -------
        MotorState
            Arrays (N,): ``tau``, ``omega``, ``i``, ``U`` and ``P = U i`` as simulated (what
            the drive reports), the back-EMF ``E`` and the mechanical part ``P_m = tau omega /
            eta`` from ``power``; ``P_e = P - P_m`` is the rest (copper losses, and what
            effects add). ``E`` and ``P_m`` are NaN without a vehicle.
        """
        if which not in ("l", "r"):
            raise InputError(f"side {which!r} must be 'l' or 'r'", param="which")
        tau, omega = getattr(self, f"tau_{which}"), getattr(self, f"omega_{which}")
        P = getattr(self, f"P_{which}")
        if self.vehicle is None:
            E = P_m = np.full_like(omega, np.nan)
        else:
            E, P_m = back_emf(omega, self.vehicle), mechanical_power(tau, omega, self.vehicle)
        return MotorState(tau=tau, omega=omega, i=getattr(self, f"i_{which}"), U=getattr(self, f"u_{which}"), E=E, P=P, P_m=P_m, P_e=P - P_m)

    @property
    def left(self) -> MotorState:
        """The left side as a ``MotorState`` (see ``side``)."""
        return self.side("l")

    @property
    def right(self) -> MotorState:
        """The right side as a ``MotorState`` (see ``side``)."""
        return self.side("r")

    def summary(self) -> dict[str, Any]:
        """The run in numbers, for reports (the ``summary`` of ``simulate --json``).

        Returns
        -------
        dict
            ``status``, ``duration_s``, ``samples``, ``rate_hz``, ``step_s``, the fractions
            of time at a limit, per-side power statistics [W], ``distance_m``, ``energy_J``
            and ``messages``.
        """

        def stats(a):
            return {"mean": float(np.mean(a)), "max": float(np.max(a)), "min": float(np.min(a))}

        return {
            "status": self.status,
            "duration_s": float(self.t[-1] - self.t[0]) if self.t.size else 0.0,
            "samples": int(self.t.size),
            "rate_hz": float(1.0 / np.median(np.diff(self.t))) if self.t.size > 1 else math.nan,
            "step_s": self.dt,
            "saturated_fraction": {"left": float(np.mean(self.sat_l)), "right": float(np.mean(self.sat_r))},
            "power_saturated_fraction": {"left": float(np.mean(self.sat_power_l)), "right": float(np.mean(self.sat_power_r))},
            "P_l": stats(self.P_l),
            "P_r": stats(self.P_r),
            "distance_m": float(np.sum(np.hypot(np.diff(self.x), np.diff(self.y)))),
            "energy_J": dict(self.energy),
            "messages": list(self.messages),
        }


# ---------------------------------------------------------------------------------------
# Setup


MAX_STEPS = 1e7  # largest run (~1 GB of step arrays; 2.8 h of simulated time at 1 kHz)


@dataclass(frozen=True)
class _Plant:
    """The plant's constants as plain floats for the step loop (it runs 1000 times per
    simulated second): the mass matrix (eq 26), the motor model's linear coefficients
    (eqs 27, 36, 37, taken from ``power`` once), the drive's limits and the resistance scales."""

    m11: float
    m12: float
    m22: float
    r: float
    B: float
    alpha: float
    Kc: float  # wheel torque per ampere [N m / A]
    Ke: float  # back-EMF per rad/s of wheel speed [V s]
    Re: float
    Umax: float
    Pmax: float
    eta: float
    p_unit: float  # pressure [Pa] per unit load fraction of a patch
    roll_unit: float  # rolling torque [N m] per unit side load fraction
    patch_friction: Callable[[float, float], Any]


def _plant(vehicle: Vehicle, terrain: Terrain) -> _Plant:
    M = mass_matrix(vehicle, terrain.alpha)
    weight = vehicle.m * G
    return _Plant(
        m11=float(M[0, 0]), m12=float(M[0, 1]), m22=float(M[1, 1]), r=vehicle.r, B=vehicle.B, alpha=terrain.alpha,
        Kc=float(torque_from_current(1.0, vehicle)), Ke=float(back_emf(1.0, vehicle)), Re=vehicle.R_e,
        Umax=vehicle.U_max, Pmax=vehicle.P_max, eta=vehicle.eta,
        p_unit=weight / patch_area(vehicle), roll_unit=vehicle.r * terrain.c_rr * weight,
        patch_friction=_fast_model(vehicle, terrain).patch_scalar,
    )


@dataclass(frozen=True)
class _Run:
    """A validated run: the inputs of ``simulate`` resolved to what the step loop needs."""

    vehicle: Vehicle
    terrain: Terrain
    program: Program
    effects: tuple
    vals: dict[str, float]
    controller: Controller
    dt: float
    n_sub: int  # steps per log row
    n_steps: int
    wl_cmd: list[float]  # commanded wheel speeds at every step [rad/s]
    wr_cmd: list[float]
    pitch_steps: list[float] | None  # pitch at every step [rad] (None: from the ground)
    ground: Ground
    plant: _Plant


def _setup(vehicle, terrain, program, effects, values, controller, dt, rate_hz, ground, duration, pitch_series) -> _Run:
    """Validate ``simulate``'s arguments and resolve them (see ``simulate``)."""
    if not (dt > 0 and math.isfinite(dt)):
        raise InputError(f"step dt = {dt} must be positive", param="dt")
    n_sub = int(round(1.0 / (rate_hz * dt)))
    if n_sub < 1 or abs(n_sub * dt * rate_hz - 1.0) > 1e-9:
        raise InputError(f"log rate {rate_hz} Hz is not a whole number of {dt} s steps", param="rate_hz")
    effects = tuple(effects)
    vals: dict[str, float] = {}
    for e in effects:
        for k, p in e.params.items():
            vals[k] = float(p.value)
    vals.update(values or {})
    if ground is None:
        ground = HILLY if any(e.name == "grade" for e in effects) else Ground()
    T = program.duration if duration is None else float(duration)
    if not (T > 0 and math.isfinite(T)):
        raise InputError(f"duration {T} s must be positive and finite", param="duration")
    if T / dt > MAX_STEPS:  # the step arrays and log rows would not fit in memory
        raise InputError(
            f"duration {T:g} s at step {dt:g} s is {T / dt:.3g} steps (about {T / dt * 100 / 1e9:.3g} GB and "
            f"{T / dt / 6e4 / 60:.2g} h of computing); at most {MAX_STEPS:.0e}: shorten `duration` or lengthen `dt`", param="duration"
        )
    n_steps = int(round(T / dt))
    t_steps = np.arange(n_steps + 1) * dt
    v_cmd, r_cmd = program.commands(t_steps)
    wl_cmd, wr_cmd = commanded_wheel_speeds(v_cmd, r_cmd, vehicle.r, vehicle.B)
    pitch_steps = None
    if pitch_series is not None:
        tp, pp = (np.asarray(a, float) for a in pitch_series)
        ok = np.isfinite(tp) & np.isfinite(pp)
        if not ok.any():
            raise InputError("pitch_series has no finite samples", param="pitch_series")
        pitch_steps = np.interp(t_steps, tp[ok], pp[ok]).tolist()
    return _Run(vehicle, terrain, program, effects, vals, controller, dt, n_sub, n_steps,
                wl_cmd.tolist(), wr_cmd.tolist(), pitch_steps, ground, _plant(vehicle, terrain))


# ---------------------------------------------------------------------------------------
# The step: controller and drive, dynamics, pose


def _control_side(cmd: float, w: float, integral: float, e_prev: float, first: bool, aff: tuple[float, float, float, float],
                  gains: Controller, p: _Plant, dt: float) -> tuple[float, bool, bool, float, float]:
    """One side's sampled speed loop and drive over a step.

    ``U = kp e + ki integral(e) + kd de/dt`` from the state at the step's start (error
    ``e = cmd - w`` [rad/s]), delivered as the motor torque whose reported voltage is ``U``
    within the drive's limits ``|U| <= U_max`` and ``U i <= P_max``; ``aff = (a_u, b_u, a_i,
    b_i)`` gives the reported voltage ``a_u + b_u tau`` and current ``a_i + b_i tau`` as
    functions of the torque. Anti-windup by conditional integration: the integral stops
    while the output is clipped and the error would push it further. (The drive is inline:
    this runs twice per step, 1000 times per simulated second.)

    Returns
    -------
    tuple
        ``(tau [N m], voltage-limited, power-limited, integral [rad], error [rad/s])``.
    """
    e = cmd - w
    U = gains.kp * e + gains.ki * integral + (gains.kd * (e - e_prev) / dt if not first else 0.0)
    a_u, b_u, a_i, b_i = aff
    tau = (U - a_u) / b_u
    sat_v = sat_p = False
    Umax, Pmax = p.Umax, p.Pmax
    if math.isfinite(Umax):
        t_hi, t_lo = (Umax - a_u) / b_u, (-Umax - a_u) / b_u
        if tau > t_hi:
            tau, sat_v = t_hi, True
        elif tau < t_lo:
            tau, sat_v = t_lo, True
    if math.isfinite(Pmax):
        # P(tau) = (a_u + b_u tau)(a_i + b_i tau) <= Pmax: a convex quadratic in tau
        A = b_u * b_i
        Bq = a_u * b_i + a_i * b_u
        Cq = a_u * a_i - Pmax
        if (a_u + b_u * tau) * (a_i + b_i * tau) > Pmax and A > 0:
            disc = math.sqrt(max(Bq * Bq - 4 * A * Cq, 0.0))
            lo, hi = (-Bq - disc) / (2 * A), (-Bq + disc) / (2 * A)
            tau = min(max(tau, lo), hi)
            sat_p, sat_v = True, False
    if not ((sat_v or sat_p) and e * (U - (a_u + b_u * tau)) > 0):
        integral += e * dt
    return tau, sat_v, sat_p, integral, e


class _ElectricalMap:
    """The drive's view of the motors under the effects' ``electrical`` hooks.

    The hooks evaluated at two torques per side give their affine map torque -> reported
    (U, i), ``(a_u, b_u, a_i, b_i)`` per side. The step loop refreshes it every
    ``REFRESH`` steps, when a speed moved by more than ``MOVE`` [rad/s] or when a torque
    changed sign (the hooks' kinks), and moves its back-EMF part with the speed in between.
    """

    REFRESH = 10
    MOVE = 0.02

    def __init__(self, elec: Sequence[Any], run: _Run, extra: dict[str, Any]) -> None:
        self.elec, self.vals, self.p = elec, run.vals, run.plant
        self.buf = np.zeros((6, 2))
        self.tq = np.zeros((2, 2))
        b = self.buf
        self.ctx = StepContext(t=b[0], omega_l=b[1], omega_r=b[2], domega_l=b[3], domega_r=b[4], pitch=b[5],
                               vehicle=run.vehicle, terrain=run.terrain, extra=extra)

    def maps(self, t: float, wl: float, wr: float, dwl: float, dwr: float, pitch: float, El: float, Er: float,
             tau_l: float, tau_r: float) -> tuple[tuple[float, float, float, float], tuple[float, float, float, float]]:
        """Both sides' maps at time ``t`` [s], from the state at the step's start (speeds
        [rad/s], accelerations [rad/s^2], pitch [rad]), the back-EMFs ``El``, ``Er`` [V],
        linearised about the previous step's torques ``tau_*`` [N m]."""
        self.buf[:, 0] = self.buf[:, 1] = (t, wl, wr, dwl, dwr, pitch)
        tq = self.tq
        tq[0, 0], tq[1, 0] = tau_l, tau_r
        tq[0, 1], tq[1, 1] = tau_l + 1.0, tau_r + 1.0
        im = tq / self.p.Kc
        Re = self.p.Re
        il_o, ir_o, ul_o, ur_o = apply_electrical(self.elec, self.ctx, self.vals, im[0], im[1], El + Re * im[0], Er + Re * im[1])
        ul0, ul1 = _pair(ul_o)
        ur0, ur1 = _pair(ur_o)
        il0, il1 = _pair(il_o)
        ir0, ir1 = _pair(ir_o)
        return ((ul0 - tau_l * (ul1 - ul0), ul1 - ul0, il0 - tau_l * (il1 - il0), il1 - il0),
                (ur0 - tau_r * (ur1 - ur0), ur1 - ur0, ir0 - tau_r * (ir1 - ir0), ir1 - ir0))


def _pair(a: Any) -> tuple[float, float]:
    if isinstance(a, np.ndarray) and a.shape == (2,):
        return float(a[0]), float(a[1])
    a = np.broadcast_to(np.asarray(a, float), (2,))
    return float(a[0]), float(a[1])


def _dynamics(wl: float, wr: float, tau_l: float, tau_r: float, dtl: float, dtr: float, loads: tuple[float, float, float, float],
              p: _Plant, dt: float) -> tuple[float, float, float, float, float, float, float, float]:
    """One step of the mechanics (eq 26): ``M domega = tau - tau_Res - dtau_effects``.

    The sliding friction comes from the per-patch tables at the direction of the
    wheel-speed vector (none when both wheels are at rest) under the patch loads ``loads``
    (front-left, rear-left, front-right, rear-right fractions); ``dtl``, ``dtr`` are the
    effects' extra torques [N m]. The speeds advance by a linearly implicit Euler step in
    the friction (its stiffness grows as 1/|omega| near rest), then the stick-slip rule: a
    wheel whose speed would change sign within the step stops at zero (static friction
    decides at the next step whether it breaks away, ``_accelerations``).

    Returns
    -------
    tuple of float
        ``(dwl, dwr, wl_next, wr_next, Fl, Fr, roll_l, roll_r)``: accelerations at the step's
        start [rad/s^2], speeds at its end [rad/s], sliding friction and rolling (or static)
        torques that act [N m].
    """
    lfl, lrl, lfr, lrr = loads
    both = wl != 0.0 and wr != 0.0
    Fl = Fr = 0.0
    J11 = J12 = J21 = J22 = 0.0
    if wl != 0.0 or wr != 0.0:
        (ffl, frl, ffr, frr), (sfl, srl, sfr, srr) = p.patch_friction(wl, wr)
        pu = p.p_unit
        Fl = pu * (lfl * ffl + lrl * frl)
        Fr = pu * (lfr * ffr + lrr * frr)
        if both:
            # d/d(omega) of the friction through theta = atan2(wr, wl), for the implicit step
            sFl = pu * (lfl * sfl + lrl * srl)
            sFr = pu * (lfr * sfr + lrr * srr)
            q = wl * wl + wr * wr
            J11, J12 = -sFl * wr / q, sFl * wl / q
            J21, J22 = -sFr * wr / q, sFr * wl / q
    ru = p.roll_unit
    Rl_mag = ru * (lfl + lrl)
    Rr_mag = ru * (lfr + lrr)
    m11, m12, m22 = p.m11, p.m12, p.m22
    # net torques without rolling resistance
    dwl, dwr, rl_t, rr_t = _accelerations(wl, wr, tau_l - Fl - dtl, tau_r - Fr - dtr, Rl_mag, Rr_mag, m11, m12, m22)
    if both:
        a11, a12, a21, a22 = m11 + dt * J11, m12 + dt * J12, m12 + dt * J21, m22 + dt * J22
        bl = dt * (m11 * dwl + m12 * dwr)  # = dt * net torque
        br = dt * (m12 * dwl + m22 * dwr)
        det = a11 * a22 - a12 * a21
        wl_new = wl + (a22 * bl - a12 * br) / det
        wr_new = wr + (-a21 * bl + a11 * br) / det
    else:
        wl_new, wr_new = wl + dt * dwl, wr + dt * dwr
    if wl != 0.0 and wl_new * wl < 0.0:
        wl_new = 0.0
    if wr != 0.0 and wr_new * wr < 0.0:
        wr_new = 0.0
    return dwl, dwr, wl_new, wr_new, Fl, Fr, rl_t, rr_t


def _accelerations(wl: float, wr: float, nl: float, nr: float, Rl: float, Rr: float, m11: float, m12: float, m22: float):
    """Wheel accelerations under net torques ``nl``, ``nr`` (without rolling resistance) and
    rolling resistance of breakaway magnitude ``Rl``, ``Rr``; a wheel at rest sticks while
    the holding torque is within its breakaway torque (Karnopp). Returns (dwl, dwr, roll_l,
    roll_r) with the rolling (or static) torque that acts."""
    det = m11 * m22 - m12 * m12
    stuck_l, stuck_r = wl == 0.0, wr == 0.0
    # rolling resistance of a moving wheel opposes its rotation
    rl = math.copysign(Rl, wl) if not stuck_l else 0.0
    rr = math.copysign(Rr, wr) if not stuck_r else 0.0
    for _ in range(3):
        if stuck_l and stuck_r:
            # holding torques = the net drive torques
            if abs(nl) <= Rl and abs(nr) <= Rr:
                return 0.0, 0.0, nl, nr
            if abs(nl) > Rl:
                stuck_l, rl = False, math.copysign(Rl, nl)
            if abs(nr) > Rr:
                stuck_r, rr = False, math.copysign(Rr, nr)
            continue
        if stuck_l:
            dwr = (nr - rr) / m22
            hold = nl - m12 * dwr  # static torque the ground must supply to keep omega_l = 0
            if abs(hold) <= Rl:
                return 0.0, dwr, hold, rr
            stuck_l, rl = False, math.copysign(Rl, hold)
            continue
        if stuck_r:
            dwl = (nl - rl) / m11
            hold = nr - m12 * dwl
            if abs(hold) <= Rr:
                return dwl, 0.0, rl, hold
            stuck_r, rr = False, math.copysign(Rr, hold)
            continue
        break
    bl, br = nl - rl, nr - rr
    return (m22 * bl - m12 * br) / det, (-m12 * bl + m11 * br) / det, rl, rr


# ---------------------------------------------------------------------------------------
# Recording and the loop

#: one log row of the step loop, in the order it is written
_RECORD = np.dtype([(n, float) for n in (
    "t", "cmd_omega_l", "cmd_omega_r", "omega_l", "omega_r", "domega_l", "domega_r", "tau_l", "tau_r",
    "i_l", "i_r", "u_l", "u_r", "x", "y", "heading", "pitch")] + [(n, bool) for n in (
    "sat_l", "sat_r", "sat_power_l", "sat_power_r", "sat_voltage_l", "sat_voltage_r")])


def _integrate(run: _Run) -> tuple[np.ndarray, dict[str, float], list[str]]:
    """Step the closed loop over the run; returns the log rows (``_RECORD``), the energy
    bookkeeping [J] and the messages (divergence)."""
    p, dt, n_sub, n_steps, gains = run.plant, run.dt, run.n_sub, run.n_steps, run.controller
    effects, vals, vehicle, terrain = run.effects, run.vals, run.vehicle, run.terrain
    r, B, alpha, Ke, Re = p.r, p.B, p.alpha, p.Ke, p.Re
    b_u, b_i = Re / p.Kc, 1.0 / p.Kc  # the motor's own map tau -> (U, i) without electrical hooks
    has_torques = any(has_hook(e, "torques") for e in effects)
    has_loads = any(has_hook(e, "loads") for e in effects)
    stateful = with_hook(effects, "advance")
    memory: dict[str, float] = {}
    extra = {"memory": memory}
    elec = with_hook(effects, "electrical")
    emap = _ElectricalMap(elec, run, extra) if elec else None
    last_eval, w_eval, off_l, off_r = -(10**9), (0.0, 0.0, 0.0, 0.0), 0.0, 0.0
    loads = tuple(float(a) for a in (EVEN_LOADS.front_left, EVEN_LOADS.rear_left, EVEN_LOADS.front_right, EVEN_LOADS.rear_right))
    wl = wr = dwl = dwr = x = y = h = 0.0  # state
    Il = Ir = el_prev = er_prev = tau_l = tau_r = 0.0
    E_elec = E_mech = E_cu = W_motor = W_res = 0.0
    rec = np.zeros(n_steps // n_sub + 1, _RECORD)
    messages: list[str] = []
    pitch_steps, ground, ctx = run.pitch_steps, run.ground, None
    flat = pitch_steps is None and ground.flat
    wl_cmd, wr_cmd = run.wl_cmd, run.wr_cmd
    dtl = dtr = 0.0
    for k in range(n_steps + 1):
        t = k * dt
        if pitch_steps is not None:
            pitch = pitch_steps[k]
        else:
            pitch = 0.0 if flat else ground.pitch(x, y, h)  # flat: what Ground.pitch returns, without the call
        cl, cr = wl_cmd[k], wr_cmd[k]
        if effects:  # the effects see the state at the step's start
            ctx = StepContext(t=t, omega_l=wl, omega_r=wr, domega_l=dwl, domega_r=dwr, pitch=pitch, vehicle=vehicle, terrain=terrain, extra=extra)
        # --- controller and drive: the map torque -> reported (U, i) per side, then the loops
        El, Er = Ke * wl, Ke * wr
        if emap is not None:
            if (k - last_eval >= emap.REFRESH or abs(wl - w_eval[0]) > emap.MOVE or abs(wr - w_eval[1]) > emap.MOVE
                    or tau_l * w_eval[2] <= 0.0 or tau_r * w_eval[3] <= 0.0):
                last_eval, w_eval = k, (wl, wr, tau_l, tau_r)
                affl, affr = emap.maps(t, wl, wr, dwl, dwr, pitch, El, Er, tau_l, tau_r)
                off_l, off_r = affl[0] - El, affr[0] - Er
            else:  # the back-EMF part follows the speed between refreshes
                affl = (El + off_l, affl[1], affl[2], affl[3])
                affr = (Er + off_r, affr[1], affr[2], affr[3])
        else:
            affl, affr = (El, b_u, 0.0, b_i), (Er, b_u, 0.0, b_i)
        tau_l, sat_v_l, sat_p_l, Il, el_prev = _control_side(cl, wl, Il, el_prev, k == 0, affl, gains, p, dt)
        tau_r, sat_v_r, sat_p_r, Ir, er_prev = _control_side(cr, wr, Ir, er_prev, k == 0, affr, gains, p, dt)
        i_l, u_l = affl[2] + affl[3] * tau_l, affl[0] + affl[1] * tau_l
        i_r, u_r = affr[2] + affr[3] * tau_r, affr[0] + affr[1] * tau_r
        # --- resistance and dynamics
        if has_loads:
            ld = combined_loads(effects, ctx, vals)
            loads = (float(ld.front_left), float(ld.rear_left), float(ld.front_right), float(ld.rear_right))
        if has_torques:
            a, b = extra_torques(effects, ctx, vals)
            dtl, dtr = float(a), float(b)
        dwl, dwr, wl_new, wr_new, Fl, Fr, rl_t, rr_t = _dynamics(wl, wr, tau_l, tau_r, dtl, dtr, loads, p, dt)
        # --- record (at the log rate) the state at the step's start, in _RECORD's order
        if k % n_sub == 0:
            rec[k // n_sub] = (t, cl, cr, wl, wr, dwl, dwr, tau_l, tau_r, i_l, i_r, u_l, u_r, x, y, h, pitch,
                               sat_v_l or sat_p_l, sat_v_r or sat_p_r, sat_p_l, sat_p_r, sat_v_l, sat_v_r)
        if k == n_steps:
            break
        # --- energy over the step (rectangle rule at its start; work: trapezoid in speed)
        E_elec += (u_l * i_l + u_r * i_r) * dt
        E_mech += (tau_l * wl + tau_r * wr) / p.eta * dt
        E_cu += Re * (i_l * i_l + i_r * i_r) * dt
        wml, wmr = 0.5 * (wl + wl_new), 0.5 * (wr + wr_new)
        W_motor += (tau_l * wml + tau_r * wmr) * dt
        W_res += ((Fl + dtl + rl_t) * wml + (Fr + dtr + rr_t) * wmr) * dt
        wl, wr = wl_new, wr_new
        # --- pose: exact arc of eq (3) over the step with the mean speeds
        v, yaw = body_velocity(wml, wmr, r, B, alpha)
        x, y, h = arc_pose(x, y, h, v * dt, yaw * dt)
        for e in stateful:
            e.advance(memory, dt, vals, vehicle, i_l, i_r)
        if not (math.isfinite(wl) and math.isfinite(wr)):
            messages.append(f"the state diverged at t = {t:.3f} s")
            rec = rec[: k // n_sub + 1]
            break
    KE = 0.5 * (p.m11 * wl * wl + 2 * p.m12 * wl * wr + p.m22 * wr * wr)
    energy = {"electrical": E_elec, "mechanical": E_mech, "copper": E_cu, "motor_work": W_motor, "resistance_work": W_res, "kinetic_final": KE}
    return rec, energy, messages


def _result(run: _Run, rec: np.ndarray, energy: dict[str, float], messages: list[str]) -> SimResult:
    """The ``SimResult`` of a run from its log rows."""
    col = {n: np.ascontiguousarray(rec[n]) for n in _RECORD.names}
    cmd_v, cmd_radius = run.program.commands(col["t"])
    return SimResult(
        status=SimStatus.DIVERGED if messages else SimStatus.OK,
        cmd_v=cmd_v, cmd_radius=cmd_radius, P_l=col["u_l"] * col["i_l"], P_r=col["u_r"] * col["i_r"], **col,
        energy=energy, vehicle=run.vehicle, terrain=run.terrain, program=run.program, effects=run.effects,
        values=run.vals, dt=run.dt, messages=tuple(messages),
    )


def simulate(
    vehicle: Vehicle,
    terrain: Terrain,
    program: Program,
    *,
    effects: Sequence[Any] = (),
    values: Mapping[str, float] | None = None,
    controller: Controller = Controller(),
    dt: float = 1e-3,
    rate_hz: float = 50.0,
    ground: Ground | None = None,
    duration: float | None = None,
    pitch_series: tuple[Any, Any] | None = None,
) -> SimResult:
    """Run ``program`` in closed loop (the model of the module docstring).

    Parameters
    ----------
    vehicle : Vehicle
    terrain : Terrain
        The chapter's parameters of the plant.
    program : Program
        Commanded speed and radius over time.
    effects : sequence of effects
        Effects acting in the plant (``skidsteer.model.effects``).
    values : mapping of str to float, optional
        Values of the effects' parameters (default: each parameter's ``value``, which is
        the fit's starting value; ``effects.parse_effect_specs`` gives the ``typical`` ones).
    controller : Controller
        PI(D) gains of each side's speed loop.
    dt : float
        Integration and control step [s] (1 ms: the chapter's 1 kHz controller).
    rate_hz : float
        Output (log) rate [Hz]; ``1/rate_hz`` must be a multiple of ``dt``.
    ground : Ground, optional
        Ground shape (pitch along the path); the hilly ``HILLY`` when the ``grade`` effect
        is on and no ground is given, else flat.
    duration : float, optional
        Simulated time [s] (default: the program's duration).
    pitch_series : (t, pitch) arrays, optional
        The pitch [rad] as a function of time [s] (e.g. a log's IMU pitch, linearly
        interpolated), used instead of the ground's pitch along the path. Gravity acts
        through the ``grade`` effect only, as in the one-step prediction.

    Returns
    -------
    SimResult
        The run at the log rate, arrays (N,) with ``N = duration * rate_hz + 1``.

    Raises
    ------
    InputError
        For a step, rate, duration or pitch series that cannot be run.
    """
    run = _setup(vehicle, terrain, program, effects, values, controller, dt, rate_hz, ground, duration, pitch_series)
    rec, energy, messages = _integrate(run)
    return _result(run, rec, energy, messages)


# ---------------------------------------------------------------------------------------
# Writing a measurement log


@dataclass(frozen=True)
class Noise:
    """Standard deviations of white Gaussian measurement noise added to the log columns.

    Attributes
    ----------
    omega : float
        Wheel speeds [rad/s].
    i : float
        Currents [A].
    u : float
        Voltages [V].
    pitch : float
        Pitch [rad].
    """

    omega: float = 0.0
    i: float = 0.0
    u: float = 0.0
    pitch: float = 0.0

    @classmethod
    def realistic(cls) -> "Noise":
        """The noise levels of the synthetic practice logs (a robot's logger)."""
        return cls(omega=0.01, i=0.05, u=0.05, pitch=0.002)

    @classmethod
    def parse(cls, text: str | None) -> "Noise":
        """Noise levels from text.

        Parameters
        ----------
        text : str or None
            ``none`` (or empty, ``0``, None), ``realistic``, or
            ``omega=0.01,i=0.05,u=0.05,pitch=0.002`` (SI units; keys left out are 0).

        Returns
        -------
        Noise

        Raises
        ------
        InputError
            For an unknown key, a value that is not a number, negative or larger than any
            signal of a log (``NOISE_MAX``).
        """
        if text is None or str(text).strip().lower() in ("", "none", "0"):
            return cls()
        t = str(text).strip().lower()
        if t in ("realistic", "default", "practice"):
            return cls.realistic()
        kw: dict[str, float] = {}
        for tok in t.split(","):
            key, sep, val = tok.partition("=")
            key = key.strip()
            if not sep or key not in ("omega", "i", "u", "pitch"):
                raise InputError(f"noise {text!r}: expected none, realistic or omega=..,i=..,u=..,pitch=.. (got {tok!r})", param="noise")
            try:
                x = float(val)
            except ValueError:
                raise InputError(f"noise {text!r}: {val!r} is not a number", param="noise") from None
            if not (math.isfinite(x) and x >= 0):
                raise InputError(f"noise {text!r}: {key} = {val} must be >= 0", param="noise")
            if x > NOISE_MAX[key]:  # more than any sensor's noise: the log would be noise
                raise InputError(f"noise {text!r}: {key} = {val} exceeds {NOISE_MAX[key]:g} {NOISE_UNIT[key]}, larger than any signal of a log", param="noise")
            kw[key] = x
        return cls(**kw)

    def to_dict(self) -> dict[str, float]:
        """The JSON form (``simulate --json``'s ``noise``)."""
        return {"omega": self.omega, "i": self.i, "u": self.u, "pitch": self.pitch}


NOISE_MAX = {"omega": 10.0, "i": 50.0, "u": 50.0, "pitch": 0.5}  # standard deviations beyond any drive's signal
NOISE_UNIT = {"omega": "rad/s", "i": "A", "u": "V", "pitch": "rad"}

LOG_COLUMNS = ("t", "omega_l", "omega_r", "i_l", "i_r", "u_l", "u_r", "cmd_v", "cmd_radius", "x", "y", "heading", "pitch")


def log_columns(result: SimResult, noise: Noise = Noise(), seed: int = 0) -> dict[str, np.ndarray]:
    """The log's columns of a run with measurement noise added.

    Parameters
    ----------
    result : SimResult
        The run.
    noise : Noise
        Standard deviations of the white Gaussian noise added to the measured channels;
        the pose and the commands are written exactly.
    seed : int
        Seed of the noise.

    Returns
    -------
    dict of ndarray (N,)
        ``LOG_COLUMNS``, SI units (new arrays: ``result`` is not changed).
    """
    rng = np.random.default_rng(seed)
    n = result.t.size

    def noisy(a: np.ndarray, s: float) -> np.ndarray:
        return a + rng.normal(0.0, s, n) if s > 0 else a.copy()

    return {
        "t": result.t.copy(),
        "omega_l": noisy(result.omega_l, noise.omega),
        "omega_r": noisy(result.omega_r, noise.omega),
        "i_l": noisy(result.i_l, noise.i),
        "i_r": noisy(result.i_r, noise.i),
        "u_l": noisy(result.u_l, noise.u),
        "u_r": noisy(result.u_r, noise.u),
        "cmd_v": result.cmd_v.copy(),
        "cmd_radius": result.cmd_radius.copy(),
        "x": result.x.copy(),
        "y": result.y.copy(),
        "heading": result.heading.copy(),
        "pitch": noisy(result.pitch, noise.pitch),
    }


def write_simulated_log(path: Any, result: SimResult, noise: Noise = Noise(), seed: int = 0, description: str | None = None) -> dict[str, np.ndarray]:
    """Write a simulated run as a measurement log (``docs/measurement-log.md``), with noise.

    The metadata names the vehicle, terrain and rate only: which effects acted in the plant
    (and the noise) is *not* written, so the log can test ``diagnose`` blind. The file is
    written atomically (``fileio.atomic_write``). For columns of your own, use
    ``logs.write_log``.

    Parameters
    ----------
    path : str or Path
        The log file to write.
    result : SimResult
        The run.
    noise : Noise
        Standard deviations of the measurement noise added (``log_columns``).
    seed : int
        Seed of the noise.
    description : str, optional
        The ``# description:`` line (default: the program's description or name).

    Returns
    -------
    dict of ndarray (N,)
        The columns written (``LOG_COLUMNS``), SI units.
    """
    cols = log_columns(result, noise, seed)
    rate = 1.0 / float(np.median(np.diff(result.t))) if result.t.size > 1 else 0.0
    lines = [
        f"# vehicle: {result.vehicle.name if result.vehicle else ''}",
        f"# terrain: {result.terrain.name if result.terrain else ''}",
        f"# rate_hz: {rate:g}",
        "# source: skidsteer simulate (closed loop)",
        f"# description: {description if description is not None else (result.program.description or result.program.name if result.program else '')}",
        ",".join(LOG_COLUMNS),
    ]
    data = np.column_stack([cols[c] for c in LOG_COLUMNS])
    # Whole or not at all: an interrupted or concurrent run never leaves a partial log.
    with atomic_write(path) as fh:
        fh.write("\n".join(lines) + "\n")
        for row in data:
            fh.write(",".join(_fmt(v) for v in row) + "\n")
    return cols


def _fmt(v: float) -> str:
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.7g}"


__all__ = ["Controller", "Ground", "HILLY", "SimResult", "simulate", "Noise", "log_columns", "write_simulated_log", "LOG_COLUMNS"]
