"""The simulator's step loop: a validated run stepped in closed loop (controller and drive,
effects, mechanics, energy bookkeeping, pose) and recorded at the log rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .dynamics import EVEN_LOADS
from .effect_api import StepContext, has_hook, with_hook
from .effects import combined_loads, extra_torques
from .kinematics import arc_pose, body_velocity
from .programs import Program
from .robot import DriveModel
from .simulate_control import Controller, ElectricalMap, control_side
from .simulate_plant import Plant, step_mechanics


@dataclass(frozen=True)
class Run:
    """A validated run: the inputs of ``simulate`` resolved to what the step loop needs.

    Attributes
    ----------
    model : DriveModel
        The plant: vehicle, terrain, effects, and every effect parameter's value.
    program : Program
        Commanded speed [m/s] and radius [m] over time.
    controller : Controller
        The speed loops' gains.
    dt : float
        Step [s].
    n_sub, n_steps : int
        Steps per log row, and in the run.
    wl_cmd, wr_cmd : list of float
        Commanded wheel speeds at every step [rad/s].
    pitch_steps : list of float or None
        Pitch at every step [rad] (None: from the ground).
    ground : object
        The ground shape: ``flat`` and ``pitch(x, y, heading)`` [rad] (``simulate.Ground``).
    plant : Plant
        The plant's constants for the loop.
    """

    model: DriveModel
    program: Program
    controller: Controller
    dt: float
    n_sub: int
    n_steps: int
    wl_cmd: list[float]
    wr_cmd: list[float]
    pitch_steps: list[float] | None
    ground: Any
    plant: Plant


#: one log row of the step loop, in the order it is written
RECORD = np.dtype([(n, float) for n in (
    "t", "cmd_omega_l", "cmd_omega_r", "omega_l", "omega_r", "domega_l", "domega_r", "tau_l", "tau_r",
    "i_l", "i_r", "u_l", "u_r", "x", "y", "heading", "pitch")] + [(n, bool) for n in (
    "sat_l", "sat_r", "sat_power_l", "sat_power_r", "sat_voltage_l", "sat_voltage_r")])


def _effect_hooks(run: Run) -> tuple[bool, bool, list[Any], ElectricalMap | None, dict[str, Any]]:
    """The effects' hooks the step loop calls: whether any has ``loads``, whether any has
    ``torques``, those with ``advance``, the drive's ``ElectricalMap`` of those with
    ``electrical`` (None without), and the steps' ``extra`` (its ``memory``: the state of
    the effects with ``advance``)."""
    effects = run.model.effects
    elec = with_hook(effects, "electrical")
    extra: dict[str, Any] = {"memory": {}}
    return (any(has_hook(e, "loads") for e in effects), any(has_hook(e, "torques") for e in effects),
            with_hook(effects, "advance"), ElectricalMap(elec, run.model, run.plant, extra) if elec else None, extra)


def integrate(run: Run) -> tuple[np.ndarray, dict[str, float], list[str]]:
    """Step the closed loop over the run.

    Parameters
    ----------
    run : Run

    Returns
    -------
    rows : ndarray of ``RECORD``
        The log rows, the state at the start of every ``n_sub``-th step.
    energy : dict of str to float
        The energy bookkeeping [J]: ``electrical``, ``mechanical``, ``copper``,
        ``motor_work``, ``resistance_work``, ``kinetic_final``.
    messages : list of str
        Why the run stopped early (divergence).
    """
    # all the loop reads are locals, the speed loops' state too: it runs 1000 times per simulated second
    p, dt, n_sub, n_steps, gains = run.plant, run.dt, run.n_sub, run.n_steps, run.controller
    effects, vals, vehicle, terrain = run.model.effects, run.model.values, run.model.vehicle, run.model.terrain
    r, B, alpha, Ke, Re, eta = p.r, p.B, p.alpha, p.Ke, p.Re, p.eta
    b_u, b_i = Re / p.Kc, 1.0 / p.Kc  # the motor's own map tau -> (U, i) without electrical hooks
    has_loads, has_torques, stateful, emap, extra = _effect_hooks(run)
    memory = extra["memory"]
    loads = tuple(float(a) for a in (EVEN_LOADS.front_left, EVEN_LOADS.rear_left, EVEN_LOADS.front_right, EVEN_LOADS.rear_right))
    wl = wr = dwl = dwr = x = y = h = tau_l = tau_r = dtl = dtr = 0.0  # state
    Il = Ir = el_prev = er_prev = E_elec = E_mech = E_cu = W_motor = W_res = 0.0
    rec = np.zeros(n_steps // n_sub + 1, RECORD)
    messages: list[str] = []
    pitch_steps, ground, wl_cmd, wr_cmd, ctx = run.pitch_steps, run.ground, run.wl_cmd, run.wr_cmd, None
    flat = pitch_steps is None and ground.flat
    for k in range(n_steps + 1):
        t = k * dt
        # flat: what Ground.pitch returns, without the call
        pitch = pitch_steps[k] if pitch_steps is not None else 0.0 if flat else ground.pitch(x, y, h)
        cl, cr = wl_cmd[k], wr_cmd[k]
        if effects:  # the effects see the state at the step's start
            ctx = StepContext(t=t, omega_l=wl, omega_r=wr, domega_l=dwl, domega_r=dwr, pitch=pitch, vehicle=vehicle, terrain=terrain, extra=extra)
        # --- controller and drive: the map torque -> reported (U, i) per side, then the loops
        El, Er = Ke * wl, Ke * wr
        if emap is not None:
            affl, affr = emap.affine(k, t, wl, wr, dwl, dwr, pitch, El, Er, tau_l, tau_r)
        else:
            affl, affr = (El, b_u, 0.0, b_i), (Er, b_u, 0.0, b_i)
        tau_l, sat_v_l, sat_p_l, Il, el_prev = control_side(cl, wl, Il, el_prev, k == 0, affl, gains, p, dt)
        tau_r, sat_v_r, sat_p_r, Ir, er_prev = control_side(cr, wr, Ir, er_prev, k == 0, affr, gains, p, dt)
        i_l, u_l, i_r, u_r = affl[2] + affl[3] * tau_l, affl[0] + affl[1] * tau_l, affr[2] + affr[3] * tau_r, affr[0] + affr[1] * tau_r
        # --- resistance and dynamics
        if has_loads:
            ld = combined_loads(effects, ctx, vals)
            loads = (float(ld.front_left), float(ld.rear_left), float(ld.front_right), float(ld.rear_right))
        if has_torques:
            a, b = extra_torques(effects, ctx, vals)
            dtl, dtr = float(a), float(b)
        dwl, dwr, wl_new, wr_new, Fl, Fr, rl_t, rr_t = step_mechanics(wl, wr, tau_l, tau_r, dtl, dtr, loads, p, dt)
        # --- record (at the log rate) the state at the step's start, in RECORD's order
        if k % n_sub == 0:
            rec[k // n_sub] = (t, cl, cr, wl, wr, dwl, dwr, tau_l, tau_r, i_l, i_r, u_l, u_r, x, y, h, pitch,
                               sat_v_l or sat_p_l, sat_v_r or sat_p_r, sat_p_l, sat_p_r, sat_v_l, sat_v_r)
        if k == n_steps:
            break
        # --- energy over the step (rectangle rule at its start; work: trapezoid in speed)
        E_elec += (u_l * i_l + u_r * i_r) * dt
        E_mech += (tau_l * wl + tau_r * wr) / eta * dt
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
    return rec, {"electrical": E_elec, "mechanical": E_mech, "copper": E_cu, "motor_work": W_motor, "resistance_work": W_res, "kinetic_final": KE}, messages


__all__ = ["RECORD", "Run", "integrate"]
