"""Per-motor electrical model and power (chapter section 4, eqs 27-47).

For each side, from the wheel torque ``tau`` [N m] and wheel speed ``omega`` [rad/s]:

    i   = tau / (K_T gear eta)                  (37)   motor current [A]
    E   = K_T gear omega                         back-EMF [V] (so that E i = tau omega / eta)
    U   = E + R_e i                             (27)   drive output voltage [V]
    P_m = tau omega / eta                       (34, 41) mechanical part [W]
    P_e = R_e i^2                               (35, 42) electrical (copper) part [W]
    P   = U i = P_m + P_e                       (33, 39, 40, 45)

and for the vehicle ``P = sigma(P_l) + sigma(P_r)`` (46-47), where sigma drops generated
power unless the vehicle recovers it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .backend import Backend, backend_of
from .params import Vehicle


def current(tau: Any, vehicle: Vehicle) -> Any:
    """Eq (37): motor current for a wheel torque.

    Parameters
    ----------
    tau : array_like or CasADi expression
        Wheel torque [N m].
    vehicle : Vehicle
        The motor parameters (torque constant, gear ratio, efficiency, resistance).

    Returns
    -------
    array_like
        Current [A], ``tau / (K_T gear eta)``.
    """
    return tau / vehicle.motor_constant


def torque_from_current(i: Any, vehicle: Vehicle) -> Any:
    """Eq (36): wheel torque delivered by a motor current.

    Parameters
    ----------
    i : array_like or CasADi expression
        Current [A].
    vehicle : Vehicle
        The motor parameters (torque constant, gear ratio, efficiency, resistance).

    Returns
    -------
    array_like
        Wheel torque [N m].
    """
    return i * vehicle.motor_constant


def back_emf(omega: Any, vehicle: Vehicle) -> Any:
    """Back-EMF at a wheel speed: K_T times the motor speed (gear times omega).

    Parameters
    ----------
    omega : array_like or CasADi expression
        Wheel speed [rad/s].
    vehicle : Vehicle
        The motor parameters (torque constant, gear ratio, efficiency, resistance).

    Returns
    -------
    array_like
        Back-EMF [V].
    """
    return vehicle.K_T * vehicle.gear * omega


def voltage(tau: Any, omega: Any, vehicle: Vehicle) -> Any:
    """Eq (27): drive output voltage ``U = E + R_e i``.

    Parameters
    ----------
    tau : array_like or CasADi expression
        Wheel torque [N m].
    omega : array_like or CasADi expression
        Wheel speed [rad/s].
    vehicle : Vehicle
        The motor parameters (torque constant, gear ratio, efficiency, resistance).

    Returns
    -------
    array_like
        Voltage [V].
    """
    return back_emf(omega, vehicle) + vehicle.R_e * current(tau, vehicle)


def mechanical_power(tau: Any, omega: Any, vehicle: Vehicle) -> Any:
    """Eqs (34), (41): the mechanical part of a motor's power, ``tau omega / eta``.

    Parameters
    ----------
    tau : array_like or CasADi expression
        Wheel torque [N m].
    omega : array_like or CasADi expression
        Wheel speed [rad/s].
    vehicle : Vehicle
        The motor parameters (torque constant, gear ratio, efficiency, resistance).

    Returns
    -------
    array_like
        Power [W].
    """
    return tau * omega / vehicle.eta


def electrical_power(tau: Any, vehicle: Vehicle) -> Any:
    """Eqs (35), (38), (42), (44): the electrical (copper) part, ``R_e i^2``.

    Parameters
    ----------
    tau : array_like or CasADi expression
        Wheel torque [N m].
    vehicle : Vehicle
        The motor parameters (torque constant, gear ratio, efficiency, resistance).

    Returns
    -------
    array_like
        Power [W], >= 0.
    """
    i = current(tau, vehicle)
    return vehicle.R_e * i * i


def motor_power(tau: Any, omega: Any, vehicle: Vehicle) -> Any:
    """Eqs (39), (45): the power a side's drive supplies, ``P = P_m + P_e``.

    Parameters
    ----------
    tau : array_like or CasADi expression
        Wheel torque [N m].
    omega : array_like or CasADi expression
        Wheel speed [rad/s].
    vehicle : Vehicle
        The motor parameters (torque constant, gear ratio, efficiency, resistance).

    Returns
    -------
    array_like
        Power [W], negative when the motor generates.
    """
    return mechanical_power(tau, omega, vehicle) + electrical_power(tau, vehicle)


def sigma(P: Any, xp: Backend | None = None) -> Any:
    """Eq (46): ``P`` where ``P >= 0``, else 0.

    Parameters
    ----------
    P : array_like or CasADi expression
        Power [W].
    xp : Backend, optional
        Default: from ``P``.

    Returns
    -------
    array_like
        ``max(P, 0)`` [W].
    """
    xp = xp or backend_of(P)
    return xp.fmax(P, 0.0)


def drawn_power(P: Any, vehicle: Vehicle, xp: Backend | None = None) -> Any:
    """Power drawn from the battery by one side.

    ``sigma(P)`` (eq 47), or ``P`` itself when the vehicle recovers generated power.

    Parameters
    ----------
    P : array_like (N,) or CasADi expression
        The side's power [W].
    vehicle : Vehicle
        Its ``recover_regen`` says whether generated power is recovered.
    xp : Backend, optional
        Array back end (numpy or CasADi); default: the one of ``P``.

    Returns
    -------
    array_like
        Power drawn [W].
    """
    return battery_draw(P, vehicle.recover_regen, xp)


def battery_draw(P: Any, recover: bool, xp: Backend | None = None) -> Any:
    """Eq 47 for one side: ``sigma(P)``, or ``P`` itself when generated power is recovered.

    Parameters
    ----------
    P : array_like (N,) or CasADi expression
        The side's power [W].
    recover : bool
        Whether generated power is recovered (a vehicle's ``recover_regen``).
    xp : Backend, optional
        Array back end (numpy or CasADi); default: the one of ``P``.

    Returns
    -------
    array_like
        Power drawn [W].
    """
    return P if recover else sigma(P, xp)


def total_power(P_l: Any, P_r: Any, vehicle: Vehicle) -> Any:
    """The vehicle's power drawn from the battery (eq 47).

    ``sigma(P_l) + sigma(P_r)`` unless generated power is recovered (then ``P_l + P_r``).

    Parameters
    ----------
    P_l, P_r : array_like (N,) or CasADi expression
        Each side's power [W].
    vehicle : Vehicle
        Its ``recover_regen`` says whether generated power is recovered.

    Returns
    -------
    array_like
        Power drawn [W].
    """
    return drawn_power(P_l, vehicle) + drawn_power(P_r, vehicle)


@dataclass(frozen=True)
class MotorState:
    """Electrical state of one side, arrays of one shape (SI units).

    Attributes
    ----------
    tau : array_like
        Wheel torque [N m].
    omega : array_like
        Wheel speed [rad/s].
    i : array_like
        Motor current [A].
    U : array_like
        Drive output voltage [V].
    E : array_like
        Back-EMF [V].
    P : array_like
        Power supplied by the drive [W] (negative when generating).
    P_m : array_like
        Mechanical part ``tau omega / eta`` [W].
    P_e : array_like
        Electrical part ``P - P_m`` [W] (the copper loss ``R_e i^2`` of the chapter's motor).
    """

    tau: Any
    omega: Any
    i: Any
    U: Any
    E: Any
    P: Any
    P_m: Any
    P_e: Any


def motor_state(tau: Any, omega: Any, vehicle: Vehicle, *, i: Any = None, U: Any = None, P: Any = None) -> MotorState:
    """Everything electrical about one side at wheel torque ``tau`` and speed ``omega``.

    Works on numpy arrays and CasADi expressions alike.

    Parameters
    ----------
    tau, omega : array_like (N,) or CasADi expression
        Wheel torque [N m] and wheel speed [rad/s] of the side.
    vehicle : Vehicle
        The motor and gear parameters.
    i, U, P : array_like (N,), optional
        Current [A], voltage [V] and power [W] when something other than the chapter's motor
        model sets them (an effect's electrical hook, a simulation's record): then ``P``
        defaults to ``U i`` and ``P_e = P - P_m``.

    Returns
    -------
    MotorState
        ``tau`` [N m], ``omega`` [rad/s], current ``i`` [A], voltage ``U`` [V], back EMF
        ``E`` [V], power ``P`` [W] and its mechanical ``P_m`` and electrical ``P_e`` parts [W].
    """
    # each quantity from its one equation above (eqs 27, 34/41, 35/42), never retyped
    P_m = mechanical_power(tau, omega, vehicle)
    if i is None and U is None and P is None:
        P_e = electrical_power(tau, vehicle)
        return MotorState(tau=tau, omega=omega, i=current(tau, vehicle), U=voltage(tau, omega, vehicle), E=back_emf(omega, vehicle),
                          P=P_m + P_e, P_m=P_m, P_e=P_e)
    i = current(tau, vehicle) if i is None else i
    U = voltage(tau, omega, vehicle) if U is None else U
    P = U * i if P is None else P
    return MotorState(tau=tau, omega=omega, i=i, U=U, E=back_emf(omega, vehicle), P=P, P_m=P_m, P_e=P - P_m)


def regime(P: Any, tau: Any, omega: Any) -> np.ndarray:
    """The chapter's case of a motor (section 4.1).

    ``"consuming"`` (P > 0 and tau omega >= 0, case 1 / outer motor), ``"generating"``
    (P < 0, case 2) or ``"consuming-braking"`` (P > 0 while the shaft returns mechanical
    power, tau omega < 0, case 3).

    Parameters
    ----------
    P : array_like
        Power [W].
    tau : array_like
        Wheel torque [N m].
    omega : array_like
        Wheel speed [rad/s].

    Returns
    -------
    ndarray of str
        The case of each point.
    """
    P = np.asarray(P, float)
    mech = np.asarray(tau, float) * np.asarray(omega, float)
    out = np.where(P < 0, "generating", np.where(mech < 0, "consuming-braking", "consuming"))
    return out


__all__ = [
    "current",
    "torque_from_current",
    "back_emf",
    "voltage",
    "mechanical_power",
    "electrical_power",
    "motor_power",
    "sigma",
    "drawn_power",
    "battery_draw",
    "total_power",
    "MotorState",
    "motor_state",
    "regime",
]
