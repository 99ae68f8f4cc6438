"""The simulator's controller and drive: each side's sampled PI(D) wheel-speed loop on the
drive voltage within the drive's voltage and power limits, and the drive's view of the
motors under the effects' ``electrical`` hooks (an affine map torque -> reported U, i).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .effect_api import StepContext
from .effects import apply_electrical
from .errors import InputError
from .robot import DriveModel
from .simulate_plant import Plant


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


def control_side(cmd: float, w: float, integral: float, e_prev: float, first: bool, aff: tuple[float, float, float, float],
                  gains: Controller, p: Plant, dt: float) -> tuple[float, bool, bool, float, float]:
    """One side's sampled speed loop and drive over a step.

    ``U = kp e + ki integral(e) + kd de/dt`` from the state at the step's start (error
    ``e = cmd - w`` [rad/s]), delivered as the motor torque whose reported voltage is ``U``
    within the drive's limits ``|U| <= U_max`` and ``U i <= P_max``; ``aff = (a_u, b_u, a_i,
    b_i)`` gives the reported voltage ``a_u + b_u tau`` and current ``a_i + b_i tau`` as
    functions of the torque. Anti-windup by conditional integration: the integral stops
    while the output is clipped and the error would push it further. (The drive is inline:
    this runs twice per step, 1000 times per simulated second.)

    Parameters
    ----------
    cmd, w : float
        Commanded and actual wheel speed [rad/s].
    integral, e_prev : float
        The loop's error integral [rad] and last error [rad/s].
    first : bool
        The run's first step (no derivative term).
    aff : (float, float, float, float)
        ``(a_u, b_u, a_i, b_i)``: reported voltage [V] and current [A] as affine functions
        of the torque [N m].
    gains : Controller
    p : Plant
        The drive's limits ``Umax`` [V], ``Pmax`` [W].
    dt : float
        Step [s].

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


class ElectricalMap:
    """The drive's view of the motors under the effects' ``electrical`` hooks.

    The hooks evaluated at two torques per side give their affine map torque -> reported
    (U, i), ``(a_u, b_u, a_i, b_i)`` per side (``maps``). ``affine`` refreshes it every
    ``REFRESH`` steps, when a speed moved by more than ``MOVE`` [rad/s] or when a torque
    changed sign (the hooks' kinks), and moves its back-EMF part with the speed in between;
    the map and when it was last refreshed are its state between steps.
    """

    REFRESH = 10
    MOVE = 0.02

    def __init__(self, elec: Sequence[Any], model: DriveModel, plant: Plant, extra: dict[str, Any]) -> None:
        self.elec, self.vals, self.p = elec, model.values, plant
        self.buf = np.zeros((6, 2))
        self.tq = np.zeros((2, 2))
        b = self.buf
        self.ctx = StepContext(t=b[0], omega_l=b[1], omega_r=b[2], domega_l=b[3], domega_r=b[4], pitch=b[5],
                               vehicle=model.vehicle, terrain=model.terrain, extra=extra)
        self.last_eval, self.w_eval, self.off_l, self.off_r = -(10**9), (0.0, 0.0, 0.0, 0.0), 0.0, 0.0
        self.affl = self.affr = (0.0, 0.0, 0.0, 0.0)

    def affine(self, k: int, t: float, wl: float, wr: float, dwl: float, dwr: float, pitch: float, El: float, Er: float,
               tau_l: float, tau_r: float) -> tuple[tuple[float, float, float, float], tuple[float, float, float, float]]:
        """Both sides' maps at the step ``k``, time ``t`` [s]: refreshed (``maps``) when due,
        else the last ones with their back-EMF part at the back-EMFs ``El``, ``Er`` [V]. The
        arguments are those of ``maps``: the state at the step's start and the previous
        step's torques ``tau_*`` [N m]."""
        w_eval = self.w_eval
        if (k - self.last_eval >= self.REFRESH or abs(wl - w_eval[0]) > self.MOVE or abs(wr - w_eval[1]) > self.MOVE
                or tau_l * w_eval[2] <= 0.0 or tau_r * w_eval[3] <= 0.0):
            self.last_eval, self.w_eval = k, (wl, wr, tau_l, tau_r)
            affl, affr = self.maps(t, wl, wr, dwl, dwr, pitch, El, Er, tau_l, tau_r)
            self.off_l, self.off_r = affl[0] - El, affr[0] - Er
        else:  # the back-EMF part follows the speed between refreshes
            a, b = self.affl, self.affr
            affl, affr = (El + self.off_l, a[1], a[2], a[3]), (Er + self.off_r, b[1], b[2], b[3])
        self.affl, self.affr = affl, affr
        return affl, affr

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


__all__ = ["Controller", "ElectricalMap", "control_side"]
