"""Dynamics of the skid-steered vehicle in wheel coordinates (chapter section 3, eqs 6-8, 20,
23, 25, 26): ``M qdd + C(qd) + G = tau`` with ``q = (theta_l, theta_r)``.

The chapter sets ``G = 0`` for planar motion. For travel on a grade along the heading
(``pitch`` nose-up positive) this module adds ``G = r m g sin(pitch)/2`` on each side and
reduces every normal load (hence sliding friction and rolling resistance) by ``cos(pitch)``.

All torques are at the wheel [N m]; speeds are wheel speeds [rad/s].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .backend import Backend, backend_of, is_symbolic
from .errors import InputError
from .friction import DEFAULT_QUADRATURE, FrictionLaw, Quadrature, sliding_friction_side
from .params import G, Terrain, Vehicle


@dataclass(frozen=True)
class Loads:
    """Normal-load distribution over the four patches, as fractions of the vehicle weight.

    The chapter has the CG at the centre, 1/4 each. Effects such as a CG offset change it.

    Attributes
    ----------
    front_left, rear_left, front_right, rear_right : float or array_like (N,)
        Fraction of the weight on each patch (they sum to 1).
    """

    front_left: Any = 0.25
    rear_left: Any = 0.25
    front_right: Any = 0.25
    rear_right: Any = 0.25


EVEN_LOADS = Loads()


@dataclass(frozen=True, eq=False)
class Contact:
    """How the wheels meet the ground in one evaluation of the resistance.

    Attributes
    ----------
    pitch : float, array_like (N,) or CasADi expression
        Grade along the heading [rad], nose-up positive: every normal load is
        ``m g cos(pitch)`` times its fraction (and ``inverse_dynamics`` adds the gravity
        ``r m g sin(pitch) / 2`` per side).
    law : {"exponential", "coulomb"}
        Law of the shear stress in the patches (eq 9, or eq 24's Coulomb limit).
    loads : Loads
        Fractions [-] of the weight on the four patches.
    quadrature : Quadrature
        Quadrature rule of the friction integral over each patch.
    """

    pitch: Any = 0.0
    law: FrictionLaw = "exponential"
    loads: Loads = EVEN_LOADS
    quadrature: Quadrature = DEFAULT_QUADRATURE


#: flat ground, the exponential law, even loads, the default quadrature
FLAT = Contact()


def patch_area(vehicle: Vehicle) -> float:
    """Area of one contact patch: width b times length (L - C)/2.

    Parameters
    ----------
    vehicle : Vehicle
        Gives the tread width b and the patch distances L and C [m].

    Returns
    -------
    float
        Area [m^2].
    """
    return vehicle.b * (vehicle.L - vehicle.C) / 2.0


def mass_matrix(vehicle: Vehicle, alpha: float) -> np.ndarray:
    """Eq (7): the 2x2 mass matrix in wheel coordinates.

    Parameters
    ----------
    vehicle : Vehicle
        Mass m [kg], yaw inertia I [kg m^2], wheel radius r and track B [m].
    alpha : float
        The terrain's expansion factor (eq 3).

    Returns
    -------
    ndarray (2, 2)
        ``M`` [kg m^2], symmetric: ``m r^2/4 +- r^2 I/(alpha B^2)`` on and off the diagonal.
    """
    m, I, r, B = vehicle.m, vehicle.I, vehicle.r, vehicle.B
    a = m * r**2 / 4.0
    c = r**2 * I / (alpha * B**2)
    return np.array([[a + c, a - c], [a - c, a + c]])


def rolling_resistance(
    omega: Any, vehicle: Vehicle, c_rr: Any, load_fraction: Any = 0.5, cos_pitch: Any = 1.0, xp: Backend | None = None
) -> Any:
    """Rolling resistance of one side, ``c_rr load_fraction m g cos(pitch)``.

    It opposes the wheel's rotation (zero for a wheel at rest, where static friction holds).

    Parameters
    ----------
    omega : array_like (N,) or CasADi expression
        Wheel speed [rad/s] (only its sign is used).
    vehicle : Vehicle
        Gives the mass ``m`` [kg].
    c_rr : float
        Rolling-resistance coefficient [-].
    load_fraction : float or array_like (N,)
        The side's share of the weight [-].
    cos_pitch : float or array_like (N,)
        cos of the grade [-].
    xp : Backend, optional
        Array back end (numpy or CasADi); default: the one of the inputs.

    Returns
    -------
    array_like
        Force f_r [N].
    """
    xp = xp or backend_of(omega, c_rr, load_fraction, cos_pitch)
    return c_rr * load_fraction * vehicle.m * G * cos_pitch * xp.sign(omega)


def resistance_torques(
    omega_l: Any,
    omega_r: Any,
    vehicle: Vehicle,
    terrain: Terrain,
    contact: Contact = FLAT,
    *,
    terrain_right: Terrain | None = None,
) -> tuple[Any, Any]:
    """Resistance torques (tau_l_Res, tau_r_Res) [N m] at the wheels, eqs (20), (23), (25).

    ``r (F_f + f_r)`` per side: sliding friction from the shear-displacement integral plus
    rolling resistance, both scaled by the normal load ``m g cos(pitch)``. Gravity along the
    grade is *not* included here (see ``gravity_torques``).

    Parameters
    ----------
    omega_l, omega_r : array_like (N,) or CasADi scalar
        Wheel speeds [rad/s].
    vehicle : Vehicle
        Geometry (r, B, b, L, C) [m] and mass [kg].
    terrain : Terrain
        Terrain under the left wheels (mu, K, c_rr), and under the right ones unless
        ``terrain_right`` is given; its ``alpha`` is used on both sides.
    contact : Contact
        Grade [rad], friction law, normal-load split and quadrature (default flat, even).
    terrain_right : Terrain, optional
        A different terrain under the right wheels (mu, K, c_rr); alpha is always the
        left terrain's (one kinematic model per vehicle).

    Returns
    -------
    tau_l_Res, tau_r_Res : like the inputs
        Resistance torques [N m].
    """
    pitch, loads = contact.pitch, contact.loads
    xp = backend_of(omega_l, omega_r, pitch)
    tl, tr = terrain, terrain_right or terrain
    cp = xp.cos(pitch) if xp.name != "numpy" else np.cos(np.asarray(pitch, float))
    weight = vehicle.m * G * cp
    area = patch_area(vehicle)
    geo = dict(r=vehicle.r, B=vehicle.B, b=vehicle.b, L=vehicle.L, C=vehicle.C, alpha=terrain.alpha, law=contact.law, quadrature=contact.quadrature, xp=xp)
    F_l = sliding_friction_side(
        omega_l, omega_r, -1, mu=tl.mu, K=tl.K, p_front=loads.front_left * weight / area, p_rear=loads.rear_left * weight / area, **geo
    )
    F_r = sliding_friction_side(
        omega_l, omega_r, +1, mu=tr.mu, K=tr.K, p_front=loads.front_right * weight / area, p_rear=loads.rear_right * weight / area, **geo
    )
    f_l = rolling_resistance(omega_l, vehicle, tl.c_rr, loads.front_left + loads.rear_left, cp, xp)
    f_r = rolling_resistance(omega_r, vehicle, tr.c_rr, loads.front_right + loads.rear_right, cp, xp)
    r = vehicle.r
    return r * (F_l + f_l), r * (F_r + f_r)


def gravity_torques(vehicle: Vehicle, pitch: Any) -> tuple[Any, Any]:
    """G(q) for a grade along the heading: ``r m g sin(pitch) / 2`` per side.

    Parameters
    ----------
    vehicle : Vehicle
        Gives the wheel radius r [m] and the mass m [kg].
    pitch : float, array_like or CasADi expression
        Grade [rad], nose-up positive.

    Returns
    -------
    g_l, g_r : like ``pitch``
        Gravity torque of each side [N m] (equal).
    """
    xp = backend_of(pitch)
    s = xp.sin(pitch) if xp.name != "numpy" else np.sin(np.asarray(pitch, float))
    g = vehicle.r * vehicle.m * G * s / 2.0
    return g, g


def _no_gravity(pitch: Any) -> bool:
    """True for a plain numeric zero grade (the gravity term then adds nothing)."""
    return not is_symbolic(pitch) and np.ndim(pitch) == 0 and float(pitch) == 0.0


def inverse_dynamics(
    omega_l: Any,
    omega_r: Any,
    domega_l: Any,
    domega_r: Any,
    vehicle: Vehicle,
    terrain: Terrain | None = None,
    contact: Contact = FLAT,
    *,
    resistance: tuple[Any, Any] | None = None,
    mass: tuple[Any, Any] | None = None,
) -> tuple[Any, Any]:
    """Motor torques that produce wheel accelerations ``domega`` at wheel speeds ``omega``.

    Eq (26) per side plus gravity: ``tau = M domega + tau_Res + G(pitch)``.

    The one implementation of the inverse dynamics: the one-step predictor, the feasibility
    checks and the velocity-profile NLP all call it, each supplying its own resistance.
    Works on numpy arrays and on CasADi symbols alike (any argument may be symbolic).

    Parameters
    ----------
    omega_l, omega_r : array_like (N,) or CasADi expression
        Wheel speeds [rad/s]; used only to compute the resistance when ``resistance`` is
        not given.
    domega_l, domega_r : array_like (N,) or CasADi expression
        Wheel accelerations [rad/s^2].
    vehicle : Vehicle
        The chapter's vehicle parameters (mass matrix, gravity term, resistance).
    terrain : Terrain, optional
        Gives ``alpha`` of the mass matrix (eq 7) and the friction; needed unless both
        ``mass`` and ``resistance`` are given.
    contact : Contact
        Its ``pitch`` [rad] gives gravity ``r m g sin(pitch)/2`` per side (a plain 0 adds no
        gravity term); all of it (grade, law, loads, quadrature) gives a computed
        resistance (``resistance_torques``).
    resistance : (tau_l_Res, tau_r_Res), optional
        Resistance torques [N m] supplied by the caller (cached per-patch friction,
        rate-independent limits at rest, NLP parameters); default
        ``resistance_torques(omega_l, omega_r, ...)``.
    mass : (M_diag, M_off), optional
        The two distinct entries of the symmetric mass matrix [kg m^2] (e.g. CasADi
        parameters); default ``mass_matrix(vehicle, terrain.alpha)``.

    Returns
    -------
    tau_l, tau_r : like the inputs
        Motor torques at the wheels [N m].
    """
    if (mass is None or resistance is None) and terrain is None:
        raise InputError("inverse_dynamics: give a terrain, or both mass= and resistance=", param="terrain")
    if mass is None:
        M = mass_matrix(vehicle, terrain.alpha)  # type: ignore[union-attr]
        m_d, m_o = M[0, 0], M[0, 1]
    else:
        m_d, m_o = mass
    if resistance is None:
        resistance = resistance_torques(omega_l, omega_r, vehicle, terrain, contact)  # type: ignore[arg-type]
    tau_l = m_d * domega_l + m_o * domega_r + resistance[0]
    tau_r = m_o * domega_l + m_d * domega_r + resistance[1]
    if not _no_gravity(contact.pitch):
        g_l, g_r = gravity_torques(vehicle, contact.pitch)
        tau_l, tau_r = tau_l + g_l, tau_r + g_r
    return tau_l, tau_r


def forward_dynamics(
    omega_l: Any,
    omega_r: Any,
    tau_l: Any,
    tau_r: Any,
    vehicle: Vehicle,
    terrain: Terrain,
    contact: Contact = FLAT,
    *,
    resistance: tuple[Any, Any] | None = None,
) -> tuple[Any, Any]:
    """Eq (26) solved for the wheel accelerations under motor torques ``tau``.

    Parameters
    ----------
    omega_l, omega_r : array_like (N,)
        Wheel speeds [rad/s].
    tau_l, tau_r : array_like (N,)
        Motor torques at the wheels [N m].
    vehicle, terrain : Vehicle, Terrain
        The chapter's vehicle and terrain parameters.
    contact : Contact
        As ``inverse_dynamics``.
    resistance : (tau_l_Res, tau_r_Res), optional
        Precomputed resistance torques [N m], e.g. from the fast path.

    Returns
    -------
    domega_l, domega_r : array_like (N,)
        Wheel accelerations [rad/s^2].
    """
    Minv = np.linalg.inv(mass_matrix(vehicle, terrain.alpha))
    if resistance is None:
        resistance = resistance_torques(omega_l, omega_r, vehicle, terrain, contact)
    g_l, g_r = gravity_torques(vehicle, contact.pitch)
    nl = tau_l - resistance[0] - g_l
    nr = tau_r - resistance[1] - g_r
    return Minv[0, 0] * nl + Minv[0, 1] * nr, Minv[1, 0] * nl + Minv[1, 1] * nr


__all__ = [
    "Loads",
    "EVEN_LOADS",
    "Contact",
    "FLAT",
    "patch_area",
    "mass_matrix",
    "rolling_resistance",
    "resistance_torques",
    "gravity_torques",
    "inverse_dynamics",
    "forward_dynamics",
]
