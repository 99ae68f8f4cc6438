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
from typing import Any, Mapping, Sequence

import numpy as np

from .power import back_emf, torque_from_current
from .fastpath import FastModel
from .dynamics import EVEN_LOADS, mass_matrix, patch_area
from .effect_api import StepContext, has_hook, with_hook
from .effects import apply_electrical, combined_loads, extra_torques
from .errors import InputError
from .kinematics import body_velocity, commanded_wheel_speeds
from .params import G, Terrain, Vehicle
from .programs import Program


# ---------------------------------------------------------------------------------------
# Configuration


@dataclass(frozen=True)
class Controller:
    """Per-side wheel-speed loop on the drive voltage: gains in V/(rad/s), V/rad, V s/rad."""

    kp: float = 4.0
    ki: float = 40.0
    kd: float = 0.0

    def __post_init__(self) -> None:
        for k in ("kp", "ki", "kd"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise InputError(f"controller gain {k} = {v} must be finite and >= 0")


@dataclass(frozen=True)
class Ground:
    """Ground height ``h(x, y)`` [m]: a Gaussian hill plus a planar ramp. ``pitch`` is the
    grade along the heading, ``atan(grad h . (cos heading, sin heading))``, nose-up positive."""

    hill_height: float = 0.0  # [m]
    hill_x: float = 0.0
    hill_y: float = 3.0
    hill_sigma: float = 2.0  # [m]
    ramp_x: float = 0.0  # slope dh/dx [1]
    ramp_y: float = 0.0

    @property
    def flat(self) -> bool:
        return self.hill_height == 0.0 and self.ramp_x == 0.0 and self.ramp_y == 0.0

    def pitch(self, x: float, y: float, heading: float) -> float:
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
    """A closed-loop run sampled at the log rate; arrays (N,), SI units.

    ``i_*``, ``u_*`` are what the drive reports (after any effect's ``electrical`` hook);
    ``tau_*`` the motor torque at the wheel; ``P_* = u_* i_*``; ``sat_*`` True where that
    side's drive was at its voltage or power limit (``sat_power_*``, ``sat_voltage_*``).
    ``energy`` holds step-rate integrals over the run [J] for bookkeeping.
    """

    status: str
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

    def summary(self) -> dict[str, Any]:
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
# Simulation


MAX_STEPS = 1e7  # largest run (~1 GB of step arrays; 2.8 h of simulated time at 1 kHz)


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
    """Run ``program`` in closed loop.

    Parameters
    ----------
    vehicle, terrain : the chapter's parameters of the plant.
    program : Program
        Commanded speed and radius over time.
    effects : sequence of effects
        Effects acting in the plant (``skidsteer.model.effects``).
    values : mapping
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
    pitch_series : (t, pitch) arrays, optional
        The pitch [rad] as a function of time (e.g. a log's IMU pitch, linearly interpolated),
        used instead of the ground's pitch along the path. Gravity acts through the ``grade``
        effect only, as in the one-step prediction.
    """
    if not (dt > 0 and math.isfinite(dt)):
        raise InputError(f"step dt = {dt} must be positive")
    n_sub = int(round(1.0 / (rate_hz * dt)))
    if n_sub < 1 or abs(n_sub * dt * rate_hz - 1.0) > 1e-9:
        raise InputError(f"log rate {rate_hz} Hz is not a whole number of {dt} s steps")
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
        raise InputError(f"duration {T} s must be positive and finite")
    if T / dt > MAX_STEPS:  # the step arrays and log rows would not fit in memory
        raise InputError(
            f"duration {T:g} s at step {dt:g} s is {T / dt:.3g} steps (about {T / dt * 100 / 1e9:.3g} GB and "
            f"{T / dt / 6e4 / 60:.2g} h of computing); at most {MAX_STEPS:.0e}: shorten `duration` or lengthen `dt`", param="duration"
        )
    n_steps = int(round(T / dt))
    t_steps = np.arange(n_steps + 1) * dt
    v_cmd, r_cmd = program.commands(t_steps)
    wl_cmd_a, wr_cmd_a = commanded_wheel_speeds(v_cmd, r_cmd, vehicle.r, vehicle.B)
    wl_cmd_a, wr_cmd_a = wl_cmd_a.tolist(), wr_cmd_a.tolist()

    patch_friction = _fast_model(vehicle, terrain).patch_scalar
    M = mass_matrix(vehicle, terrain.alpha)
    m11, m12, m22 = float(M[0, 0]), float(M[0, 1]), float(M[1, 1])
    r, B, alpha = vehicle.r, vehicle.B, terrain.alpha
    # the motor model (eqs 27, 36, 37) is linear: take its coefficients from model.power once
    # and step with plain floats (this loop runs 1000 times per simulated second)
    Kc = float(torque_from_current(1.0, vehicle))  # wheel torque per ampere
    Ke = float(back_emf(1.0, vehicle))  # back-EMF per rad/s of wheel speed
    Re = vehicle.R_e
    Umax, Pmax = vehicle.U_max, vehicle.P_max
    weight = vehicle.m * G
    p_unit = weight / patch_area(vehicle)  # pressure [Pa] per unit load fraction of a patch
    roll_unit = r * terrain.c_rr * weight  # rolling torque [N m] per unit side load fraction
    kp, ki, kd = controller.kp, controller.ki, controller.kd

    has_torques = any(has_hook(e, "torques") for e in effects)
    has_loads = any(has_hook(e, "loads") for e in effects)
    elec = with_hook(effects, "electrical")
    stateful = with_hook(effects, "advance")
    memory: dict[str, float] = {}
    extra = {"memory": memory}
    buf = np.zeros((6, 2))
    last_eval, w_eval = -(10**9), (0.0, 0.0, 0.0, 0.0)
    off_l = off_r = 0.0
    affl = affr = (0.0, 1.0, 0.0, 1.0)
    tq = np.zeros((2, 2))
    ctx2 = StepContext(t=buf[0], omega_l=buf[1], omega_r=buf[2], domega_l=buf[3], domega_r=buf[4], pitch=buf[5], vehicle=vehicle, terrain=terrain, extra=extra)

    # state
    wl = wr = 0.0
    Il = Ir = 0.0
    el_prev = er_prev = 0.0
    x = y = h = 0.0
    dwl = dwr = 0.0
    tau_l_prev = tau_r_prev = 0.0
    E_elec = E_mech = E_cu = W_motor = W_res = 0.0
    KE0 = 0.0
    n_out = n_steps // n_sub + 1
    rec = np.zeros((n_out, 23))
    messages: list[str] = []
    loads = EVEN_LOADS

    pitch_steps = None
    if pitch_series is not None:
        tp, pp = (np.asarray(a, float) for a in pitch_series)
        ok = np.isfinite(tp) & np.isfinite(pp)
        if not ok.any():
            raise InputError("pitch_series has no finite samples")
        pitch_steps = np.interp(t_steps, tp[ok], pp[ok]).tolist()
    for k in range(n_steps + 1):
        t = k * dt
        pitch = ground.pitch(x, y, h) if pitch_steps is None else pitch_steps[k]
        cl, cr = wl_cmd_a[k], wr_cmd_a[k]
        # --- controller (sampled, held over the step)
        e_l, e_r = cl - wl, cr - wr
        U_pi_l = kp * e_l + ki * Il + (kd * (e_l - el_prev) / dt if k else 0.0)
        U_pi_r = kp * e_r + ki * Ir + (kd * (e_r - er_prev) / dt if k else 0.0)
        el_prev, er_prev = e_l, e_r
        # --- context for the effects at this instant
        ctx = None
        if effects:
            ctx = StepContext(t=t, omega_l=wl, omega_r=wr, domega_l=dwl, domega_r=dwr, pitch=pitch, vehicle=vehicle, terrain=terrain, extra=extra)
        # --- drive: map torque -> reported (i, U), affine per side
        El, Er = Ke * wl, Ke * wr
        if elec and (
            k - last_eval >= 10 or abs(wl - w_eval[0]) > 0.02 or abs(wr - w_eval[1]) > 0.02
            or tau_l_prev * w_eval[2] <= 0.0 or tau_r_prev * w_eval[3] <= 0.0
        ):
            # the hooks evaluated at two torques per side give their affine map tau -> (i, U);
            # refreshed every 10 steps, when a speed moved or a torque changed sign (kinks)
            last_eval, w_eval = k, (wl, wr, tau_l_prev, tau_r_prev)
            buf[0], buf[1], buf[2], buf[3], buf[4], buf[5] = t, wl, wr, dwl, dwr, pitch
            object.__setattr__(ctx2, "extra", extra)
            tq[0, 0], tq[1, 0] = tau_l_prev, tau_r_prev
            tq[0, 1], tq[1, 1] = tau_l_prev + 1.0, tau_r_prev + 1.0
            im = tq / Kc
            il_o, ir_o, ul_o, ur_o = apply_electrical(elec, ctx2, vals, im[0], im[1], El + Re * im[0], Er + Re * im[1])
            ul0, ul1 = _pair(ul_o)
            ur0, ur1 = _pair(ur_o)
            il0, il1 = _pair(il_o)
            ir0, ir1 = _pair(ir_o)
            affl = (ul0 - tau_l_prev * (ul1 - ul0), ul1 - ul0, il0 - tau_l_prev * (il1 - il0), il1 - il0)
            affr = (ur0 - tau_r_prev * (ur1 - ur0), ur1 - ur0, ir0 - tau_r_prev * (ir1 - ir0), ir1 - ir0)
            # the back-EMF part moves with the speed between refreshes
            off_l, off_r = affl[0] - El, affr[0] - Er
        elif elec:
            affl = (El + off_l, affl[1], affl[2], affl[3])
            affr = (Er + off_r, affr[1], affr[2], affr[3])
        else:
            affl = (El, Re / Kc, 0.0, 1.0 / Kc)
            affr = (Er, Re / Kc, 0.0, 1.0 / Kc)
        tau_l, sat_v_l, sat_p_l = _drive(U_pi_l, affl, Umax, Pmax)
        tau_r, sat_v_r, sat_p_r = _drive(U_pi_r, affr, Umax, Pmax)
        # conditional integration (anti-windup)
        sl, sr = sat_v_l or sat_p_l, sat_v_r or sat_p_r
        if not (sl and e_l * (U_pi_l - (affl[0] + affl[1] * tau_l)) > 0):
            Il += e_l * dt
        if not (sr and e_r * (U_pi_r - (affr[0] + affr[1] * tau_r)) > 0):
            Ir += e_r * dt
        i_l = affl[2] + affl[3] * tau_l
        i_r = affr[2] + affr[3] * tau_r
        u_l = affl[0] + affl[1] * tau_l
        u_r = affr[0] + affr[1] * tau_r
        tau_l_prev, tau_r_prev = tau_l, tau_r

        # --- resistance
        if has_loads:
            loads = combined_loads(effects, ctx, vals)
        lfl, lrl, lfr, lrr = (float(loads.front_left), float(loads.rear_left), float(loads.front_right), float(loads.rear_right))
        dtl = dtr = 0.0
        if has_torques:
            a, b = extra_torques(effects, ctx, vals)
            dtl, dtr = float(a), float(b)
        # sliding friction at the direction of motion (none when both wheels are at rest)
        moving = wl != 0.0 or wr != 0.0
        Fl = Fr = 0.0
        J11 = J12 = J21 = J22 = 0.0
        if moving:
            (ffl, frl, ffr, frr), (sfl, srl, sfr, srr) = patch_friction(wl, wr)
            Fl = p_unit * (lfl * ffl + lrl * frl)
            Fr = p_unit * (lfr * ffr + lrr * frr)
            if wl != 0.0 and wr != 0.0:
                # d/d(omega) of the friction through theta = atan2(wr, wl), for the linearly
                # implicit step
                sFl = p_unit * (lfl * sfl + lrl * srl)
                sFr = p_unit * (lfr * sfr + lrr * srr)
                q = wl * wl + wr * wr
                J11, J12 = -sFl * wr / q, sFl * wl / q
                J21, J22 = -sFr * wr / q, sFr * wl / q
        Rl_mag = roll_unit * (lfl + lrl)
        Rr_mag = roll_unit * (lfr + lrr)
        # net torque without rolling resistance
        nl = tau_l - Fl - dtl
        nr = tau_r - Fr - dtr
        dwl, dwr, rl_t, rr_t = _accelerations(wl, wr, nl, nr, Rl_mag, Rr_mag, m11, m12, m22)

        # --- record (at the log rate), before the state advances
        if k % n_sub == 0:
            rec[k // n_sub] = (t, cl, cr, wl, wr, dwl, dwr, tau_l, tau_r, i_l, i_r, u_l, u_r, x, y, h, pitch, sl, sr, sat_p_l, sat_p_r, sat_v_l, sat_v_r)
        if k == n_steps:
            break

        # --- energy bookkeeping over the step (rectangle rule at the step's start)
        E_elec += (u_l * i_l + u_r * i_r) * dt
        E_mech += (tau_l * wl + tau_r * wr) / vehicle.eta * dt
        E_cu += Re * (i_l * i_l + i_r * i_r) * dt

        # --- advance: linearly implicit in the friction, then the stick-slip rule
        wl_old, wr_old = wl, wr
        if moving and wl != 0.0 and wr != 0.0:
            a11, a12, a21, a22 = m11 + dt * J11, m12 + dt * J12, m12 + dt * J21, m22 + dt * J22
            bl = dt * (m11 * dwl + m12 * dwr)  # = dt * net torque
            br = dt * (m12 * dwl + m22 * dwr)
            det = a11 * a22 - a12 * a21
            dl = (a22 * bl - a12 * br) / det
            dr = (-a21 * bl + a11 * br) / det
        else:
            dl, dr = dt * dwl, dt * dwr
        wl_new, wr_new = wl + dl, wr + dr
        # a wheel whose speed changes sign within the step stops at zero (static friction
        # decides next step whether it breaks away)
        if wl != 0.0 and wl_new * wl < 0.0:
            wl_new = 0.0
        if wr != 0.0 and wr_new * wr < 0.0:
            wr_new = 0.0
        wl, wr = wl_new, wr_new
        # work of the motors and of the resistances over the step (trapezoid in speed)
        wml, wmr = 0.5 * (wl_old + wl), 0.5 * (wr_old + wr)
        W_motor += (tau_l * wml + tau_r * wmr) * dt
        W_res += ((Fl + dtl + rl_t) * wml + (Fr + dtr + rr_t) * wmr) * dt
        # pose: exact arc of eq (3) over the step with the mean speeds
        v, yaw = body_velocity(wml, wmr, r, B, alpha)  # eq (3)
        dh = yaw * dt
        if abs(dh) < 1e-12:
            x += v * dt * math.cos(h)
            y += v * dt * math.sin(h)
        else:
            rad = v / yaw
            x += rad * (math.sin(h + dh) - math.sin(h))
            y -= rad * (math.cos(h + dh) - math.cos(h))
        h += dh
        for e in stateful:
            e.advance(memory, dt, vals, vehicle, i_l, i_r)
        if not (math.isfinite(wl) and math.isfinite(wr)):
            messages.append(f"the state diverged at t = {t:.3f} s")
            rec = rec[: k // n_sub + 1]
            break

    KE = 0.5 * (m11 * wl * wl + 2 * m12 * wl * wr + m22 * wr * wr) - KE0
    energy = {"electrical": E_elec, "mechanical": E_mech, "copper": E_cu, "motor_work": W_motor, "resistance_work": W_res, "kinetic_final": KE}
    R = rec.T
    status = "diverged" if messages else "ok"
    return SimResult(
        status=status,
        t=R[0],
        cmd_v=program.commands(R[0])[0],
        cmd_radius=program.commands(R[0])[1],
        cmd_omega_l=R[1],
        cmd_omega_r=R[2],
        omega_l=R[3],
        omega_r=R[4],
        domega_l=R[5],
        domega_r=R[6],
        tau_l=R[7],
        tau_r=R[8],
        i_l=R[9],
        i_r=R[10],
        u_l=R[11],
        u_r=R[12],
        P_l=R[11] * R[9],
        P_r=R[12] * R[10],
        x=R[13],
        y=R[14],
        heading=R[15],
        pitch=R[16],
        sat_l=R[17] > 0.5,
        sat_r=R[18] > 0.5,
        sat_power_l=R[19] > 0.5,
        sat_power_r=R[20] > 0.5,
        sat_voltage_l=R[21] > 0.5,
        sat_voltage_r=R[22] > 0.5,
        energy=energy,
        vehicle=vehicle,
        terrain=terrain,
        program=program,
        effects=effects,
        values=vals,
        dt=dt,
        messages=tuple(messages),
    )


def _pair(a: Any) -> tuple[float, float]:
    if isinstance(a, np.ndarray) and a.shape == (2,):
        return float(a[0]), float(a[1])
    a = np.broadcast_to(np.asarray(a, float), (2,))
    return float(a[0]), float(a[1])


def _drive(U_cmd: float, aff: tuple[float, float, float, float], Umax: float, Pmax: float) -> tuple[float, bool, bool]:
    """The motor torque [N m] the drive delivers for a voltage command, with its limits.

    ``aff = (a_u, b_u, a_i, b_i)``: reported voltage ``a_u + b_u tau`` and current
    ``a_i + b_i tau`` as functions of the torque. Returns (tau, voltage-limited, power-limited).
    """
    a_u, b_u, a_i, b_i = aff
    tau = (U_cmd - a_u) / b_u
    sat_v = sat_p = False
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
    return tau, sat_v, sat_p


def _accelerations(wl: float, wr: float, nl: float, nr: float, Rl: float, Rr: float, m11: float, m12: float, m22: float):
    """Wheel accelerations under net torques ``nl``, ``nr`` (without rolling resistance) and
    rolling resistance of breakaway magnitude ``Rl``, ``Rr``; a wheel at rest sticks while
    the holding torque is within its breakaway torque. Returns (dwl, dwr, roll_l, roll_r)
    with the rolling (or static) torque that acts."""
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
# Writing a measurement log


@dataclass(frozen=True)
class Noise:
    """Standard deviations of white Gaussian measurement noise added to the log columns:
    wheel speeds [rad/s], currents [A], voltages [V], pitch [rad]."""

    omega: float = 0.0
    i: float = 0.0
    u: float = 0.0
    pitch: float = 0.0

    #: the practice logs' levels (shared/data/synthetic/README.md)
    @classmethod
    def realistic(cls) -> "Noise":
        return cls(omega=0.01, i=0.05, u=0.05, pitch=0.002)

    @classmethod
    def parse(cls, text: str | None) -> "Noise":
        """``none``, ``realistic``, or ``omega=0.01,i=0.05,u=0.05,pitch=0.002`` (SI)."""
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
        return {"omega": self.omega, "i": self.i, "u": self.u, "pitch": self.pitch}


NOISE_MAX = {"omega": 10.0, "i": 50.0, "u": 50.0, "pitch": 0.5}  # standard deviations beyond any drive's signal
NOISE_UNIT = {"omega": "rad/s", "i": "A", "u": "V", "pitch": "rad"}

LOG_COLUMNS = ("t", "omega_l", "omega_r", "i_l", "i_r", "u_l", "u_r", "cmd_v", "cmd_radius", "x", "y", "heading", "pitch")


def log_columns(result: SimResult, noise: Noise = Noise(), seed: int = 0) -> dict[str, np.ndarray]:
    """The log's columns (``LOG_COLUMNS``) with measurement noise added; the pose and the
    commands are written exactly."""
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


def write_log(path: Any, result: SimResult, noise: Noise = Noise(), seed: int = 0, description: str | None = None) -> dict[str, np.ndarray]:
    """Write ``result`` as a measurement log (docs/measurement-log.md).

    The metadata names the vehicle, terrain and rate only: which effects acted in the plant
    (and the noise) is *not* written, so the log can test ``diagnose`` blind.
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
    from .fileio import atomic_write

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


__all__ = ["Controller", "Ground", "HILLY", "SimResult", "simulate", "Noise", "log_columns", "write_log", "LOG_COLUMNS"]
