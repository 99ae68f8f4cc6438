"""The simulator's plant: the vehicle's constants as plain floats for the step loop, and one
step of the mechanics (eq 26) with the per-patch friction tables, a linearly implicit Euler
step in the friction and Karnopp's stick-slip rule at rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Callable

from .dynamics import mass_matrix, patch_area
from .fastpath import FastModel
from .params import G, Terrain, Vehicle
from .power import back_emf, torque_from_current


@lru_cache(maxsize=16)
def _fast_model(vehicle: Vehicle, terrain: Terrain) -> FastModel:
    return FastModel.build(vehicle, terrain, check_points=0)


@dataclass(frozen=True)
class Plant:
    """The plant's constants as plain floats for the step loop.

    The loop runs 1000 times per simulated second: the mass matrix (eq 26) [kg m^2], the
    motor model's linear coefficients (eqs 27, 36, 37, taken from ``power`` once), the
    drive's limits and the resistance scales.
    """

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


def plant(vehicle: Vehicle, terrain: Terrain) -> Plant:
    """The plant's constants of a vehicle on a terrain.

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain

    Returns
    -------
    Plant
    """
    M = mass_matrix(vehicle, terrain.alpha)
    weight = vehicle.m * G
    return Plant(
        m11=float(M[0, 0]), m12=float(M[0, 1]), m22=float(M[1, 1]), r=vehicle.r, B=vehicle.B, alpha=terrain.alpha,
        Kc=float(torque_from_current(1.0, vehicle)), Ke=float(back_emf(1.0, vehicle)), Re=vehicle.R_e,
        Umax=vehicle.U_max, Pmax=vehicle.P_max, eta=vehicle.eta,
        p_unit=weight / patch_area(vehicle), roll_unit=vehicle.r * terrain.c_rr * weight,
        patch_friction=_fast_model(vehicle, terrain).patch_scalar,
    )


def step_mechanics(wl: float, wr: float, tau_l: float, tau_r: float, dtl: float, dtr: float, loads: tuple[float, float, float, float],
              p: Plant, dt: float) -> tuple[float, float, float, float, float, float, float, float]:
    """One step of the mechanics (eq 26): ``M domega = tau - tau_Res - dtau_effects``.

    The sliding friction comes from the per-patch tables at the direction of the
    wheel-speed vector (none when both wheels are at rest) under the patch loads ``loads``
    (front-left, rear-left, front-right, rear-right fractions); ``dtl``, ``dtr`` are the
    effects' extra torques [N m]. The speeds advance by a linearly implicit Euler step in
    the friction (its stiffness grows as 1/|omega| near rest), then the stick-slip rule: a
    wheel whose speed would change sign within the step stops at zero (static friction
    decides at the next step whether it breaks away, ``_accelerations``).

    Parameters
    ----------
    wl, wr : float
        Wheel speeds at the step's start [rad/s].
    tau_l, tau_r : float
        Motor torques at the wheels [N m].
    dtl, dtr : float
        The effects' extra resistance torques [N m].
    loads : (float, float, float, float)
        Patch load fractions (front-left, rear-left, front-right, rear-right).
    p : Plant
    dt : float
        Step [s].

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


__all__ = ["Plant", "plant", "step_mechanics"]
