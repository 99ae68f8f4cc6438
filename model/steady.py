"""Steady-state circular motion (chapter eq 48): at constant wheel speeds the motor torques
equal the resistance torques (plus gravity on a grade). This is what Figs. 4, 6-12 and 17
plot and what ``skidsteer steady`` prints."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from .backend import backend_of, is_symbolic, safe_div
from .dynamics import Contact, EVEN_LOADS, inverse_dynamics, Loads
from .errors import InputError
from .friction import DEFAULT_QUADRATURE, FrictionLaw, Quadrature
from .kinematics import body_velocity, commanded_radius, commanded_wheel_speeds, point_turn_wheel_speeds
from .limits import Violation, check_limits, roles_from_speeds
from .params import Terrain, Vehicle, parameters_dict
from .power import MotorState, motor_state, regime, total_power


@dataclass(frozen=True)
class SteadyState:
    """Steady operating points, SI units at the wheel.

    Attributes
    ----------
    speed : ndarray (N,)
        Commanded linear speed [m/s].
    radius : ndarray (N,)
        Commanded radius r_c [m], signed, ``inf`` straight.
    pitch : ndarray (N,)
        Grade along the heading [rad].
    left, right : MotorState
        Each motor's state, arrays (N,).
    P_total : ndarray (N,)
        Power drawn by the vehicle, ``sigma(P_l) + sigma(P_r)`` (eq 47) [W].
    yaw_rate : ndarray (N,)
        Actual yaw rate by eq (3) [rad/s].
    actual_radius : ndarray (N,)
        ``alpha * r_c`` [m].
    vehicle, terrain : Vehicle, Terrain
    law : str
        Friction law.

    Built from CasADi scalars, every array field is a CasADi expression instead.
    """

    speed: np.ndarray
    radius: np.ndarray
    pitch: np.ndarray
    left: MotorState
    right: MotorState
    P_total: np.ndarray
    yaw_rate: np.ndarray
    actual_radius: np.ndarray
    vehicle: Vehicle = field(repr=False)
    terrain: Terrain = field(repr=False)
    law: str = "exponential"

    def violations(self, index: int | None = None) -> list[Violation]:
        """Limits violated at point ``index`` (or anywhere).

        Parameters
        ----------
        index : int, optional
            One point; default all.

        Returns
        -------
        list of Violation
        """
        sl = slice(None) if index is None else slice(index, index + 1)
        roles = roles_from_speeds(self.left.omega[sl], self.right.omega[sl])
        L = _slice_state(self.left, sl)
        R = _slice_state(self.right, sl)
        return check_limits(L, R, self.vehicle, roles=roles)

    def points(self) -> list[dict[str, Any]]:
        """One dict per point with the ``steady --json`` keys.

        Returns
        -------
        list of dict
        """
        out = []
        regime_l = regime(self.left.P, self.left.tau, self.left.omega)
        regime_r = regime(self.right.P, self.right.tau, self.right.omega)
        for k in range(len(self.radius)):
            viol = self.violations(k)
            rad = float(self.radius[k])
            out.append(
                {
                    "speed_mps": float(self.speed[k]),
                    "radius_m": rad if math.isfinite(rad) else ("inf" if rad > 0 else "-inf"),
                    "pitch_rad": float(self.pitch[k]),
                    "yaw_rate_rps": float(self.yaw_rate[k]),
                    "omega_l": float(self.left.omega[k]),
                    "omega_r": float(self.right.omega[k]),
                    "tau_l": float(self.left.tau[k]),
                    "tau_r": float(self.right.tau[k]),
                    "i_l": float(self.left.i[k]),
                    "i_r": float(self.right.i[k]),
                    "u_l": float(self.left.U[k]),
                    "u_r": float(self.right.U[k]),
                    "emf_l": float(self.left.E[k]),
                    "emf_r": float(self.right.E[k]),
                    "P_l": float(self.left.P[k]),
                    "P_r": float(self.right.P[k]),
                    "P_l_mech": float(self.left.P_m[k]),
                    "P_l_elec": float(self.left.P_e[k]),
                    "P_r_mech": float(self.right.P_m[k]),
                    "P_r_elec": float(self.right.P_e[k]),
                    "P_total": float(self.P_total[k]),
                    "regime_l": str(regime_l[k]),
                    "regime_r": str(regime_r[k]),
                    "feasible": not viol,
                    "violations": [v.to_dict() for v in viol],
                }
            )
        return out

    def parameters(self) -> dict[str, Any]:
        """The vehicle's and terrain's parameters and the friction law.

        Returns
        -------
        dict
            ``steady --json``'s ``parameters``.
        """
        return parameters_dict(self.vehicle, self.terrain) | {"friction": self.law}


def _slice_state(s: MotorState, sl: slice) -> MotorState:
    return MotorState(*(np.asarray(getattr(s, f))[sl] for f in ("tau", "omega", "i", "U", "E", "P", "P_m", "P_e")))


def _symbolic(*args: Any) -> bool:
    """True if any argument is a CasADi expression; such arguments must be scalars (1x1):
    the model's CasADi form evaluates one operating point (``casadi.Function.map`` evaluates
    many)."""
    sym = [a for a in args if is_symbolic(a)]
    for a in sym:
        if a.numel() != 1:
            raise InputError(f"steady state with CasADi inputs: give scalar (1x1) expressions, got shape {a.shape}; "
                             "build one point and use casadi.Function.map for many", param="speed")
    return bool(sym)


def steady_state(
    vehicle: Vehicle,
    terrain: Terrain,
    speed: Any,
    radius: Any,
    *,
    pitch: Any = 0.0,
    law: FrictionLaw = "exponential",
    loads: Loads = EVEN_LOADS,
    quadrature: Quadrature = DEFAULT_QUADRATURE,
    effects: Sequence[Any] = (),
    values: Mapping[str, float] | None = None,
) -> SteadyState:
    """Steady motion at commanded linear speed ``speed`` and commanded radius ``radius``.

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The chapter's vehicle and terrain parameters.
    speed : array_like or CasADi scalar
        Commanded linear speed [m/s].
    radius : array_like or CasADi scalar
        Commanded radius r_c [m] (signed, positive left; ``inf`` straight).
    pitch : array_like or CasADi scalar
        Grade along the heading [rad]; ``speed``, ``radius`` and ``pitch`` broadcast.
    law, loads, quadrature
        Friction law, normal-load split and quadrature of the resistance.
    effects, values : sequence of effects, mapping, optional
        A calibrated robot's effects and their values (``model.robot.steady_wheels``: every
        hook of the effects that draw power; the reporting-only ones are left out).

    Returns
    -------
    SteadyState
        Arrays (N,) for numpy inputs. With CasADi (SX or MX) scalars every field is a CasADi
        expression of them (``points`` and ``violations`` need numbers).
    """
    kw = dict(pitch=pitch, law=law, loads=loads, quadrature=quadrature, effects=effects, values=values)
    if _symbolic(speed, radius, pitch):
        wl, wr = commanded_wheel_speeds(speed, radius, vehicle.r, vehicle.B)
        return steady_state_wheels(vehicle, terrain, wl, wr, speed=speed, radius=radius, **kw)
    v, rc, th = np.broadcast_arrays(np.asarray(speed, float), np.asarray(radius, float), np.asarray(pitch, float))
    v, rc, th = v.ravel(), rc.ravel(), th.ravel()
    wl, wr = commanded_wheel_speeds(v, rc, vehicle.r, vehicle.B)
    kw["pitch"] = th
    return steady_state_wheels(vehicle, terrain, wl, wr, speed=v, radius=rc, **kw)


def steady_state_wheels(
    vehicle: Vehicle,
    terrain: Terrain,
    omega_l: Any,
    omega_r: Any,
    *,
    pitch: Any = 0.0,
    law: FrictionLaw = "exponential",
    loads: Loads = EVEN_LOADS,
    quadrature: Quadrature = DEFAULT_QUADRATURE,
    speed: Any = None,
    radius: Any = None,
    effects: Sequence[Any] = (),
    values: Mapping[str, float] | None = None,
) -> SteadyState:
    """Steady motion at constant wheel speeds (eq 48).

    The motor torques equal the resistance plus gravity (``dynamics.inverse_dynamics`` at
    zero acceleration).

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The chapter's vehicle and terrain parameters.
    omega_l, omega_r : array_like (N,) or CasADi scalar
        Left and right wheel speeds [rad/s].
    pitch : array_like (N,) or CasADi scalar
        Grade along the heading [rad].
    law, loads, quadrature : FrictionLaw, Loads, Quadrature
        Friction law, normal-load split and quadrature of the resistance, as
        ``steady_state``.
    speed, radius : array_like, optional
        The commanded speed [m/s] and radius [m] to report (default: from the wheel speeds).
    effects, values : sequence of effects, mapping, optional
        As ``steady_state``.

    Returns
    -------
    SteadyState
        numpy arrays (N,), or CasADi expressions for CasADi inputs.
    """
    symbolic = _symbolic(omega_l, omega_r, pitch)
    if symbolic:
        wl, wr, th = omega_l, omega_r, pitch
    else:
        wl, wr, th = (a.ravel() for a in np.broadcast_arrays(np.asarray(omega_l, float), np.asarray(omega_r, float), np.asarray(pitch, float)))
    xp = backend_of(wl, wr, th)
    if any(not getattr(e, "reporting_only", False) for e in effects):
        from .robot import steady_wheels

        left, right = steady_wheels(vehicle, terrain, wl, wr, pitch=th, effects=effects, values=values, law=law, quadrature=quadrature)
    else:
        tau_l, tau_r = inverse_dynamics(wl, wr, 0.0, 0.0, vehicle, terrain, contact=Contact(pitch=th, law=law, loads=loads, quadrature=quadrature))
        left = motor_state(tau_l, wl, vehicle)
        right = motor_state(tau_r, wr, vehicle)
    v_y, yaw = body_velocity(wl, wr, vehicle.r, vehicle.B, terrain.alpha)
    if speed is None:
        speed = v_y
    if radius is None:
        radius = safe_div(xp, vehicle.B / 2.0 * (wr + wl), wr - wl, fill=math.inf) if symbolic else commanded_radius(wl, wr, vehicle.B)
    R = safe_div(xp, v_y, yaw, fill=math.inf)
    P_total = total_power(left.P, right.P, vehicle)
    if not symbolic:
        speed, radius, P_total = np.asarray(speed, float), np.asarray(radius, float), np.asarray(P_total)
    return SteadyState(
        speed=speed,
        radius=radius,
        pitch=th,
        left=left,
        right=right,
        P_total=P_total,
        yaw_rate=yaw,
        actual_radius=R,
        vehicle=vehicle,
        terrain=terrain,
        law=law,
    )


def turn_in_place_wheel_speeds(vehicle: Vehicle, terrain: Terrain, yaw_rate: Any) -> tuple[np.ndarray, np.ndarray]:
    """Wheel speeds of a turn in place (r_c = 0) at an *actual* yaw rate.

    By eq (3) the body turns ``1/alpha`` as fast as the differential-drive command, so the
    command is ``alpha * yaw_rate``.

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The chapter's vehicle and terrain parameters.
    yaw_rate : array_like or CasADi expression
        Actual yaw rate [rad/s], CCW positive.

    Returns
    -------
    omega_l, omega_r : like ``yaw_rate``
        Wheel speeds [rad/s].
    """
    w = yaw_rate if is_symbolic(yaw_rate) else np.asarray(yaw_rate, float)
    return point_turn_wheel_speeds(terrain.alpha * w, vehicle.r, vehicle.B)


def turn_in_place(
    vehicle: Vehicle,
    terrain: Terrain,
    yaw_rate: Any,
    *,
    pitch: Any = 0.0,
    law: FrictionLaw = "exponential",
    loads: Loads = EVEN_LOADS,
    quadrature: Quadrature = DEFAULT_QUADRATURE,
    effects: Sequence[Any] = (),
    values: Mapping[str, float] | None = None,
) -> SteadyState:
    """Steady turn in place (commanded radius 0, linear speed 0) at an actual yaw rate.

    The wheels turn at ``-w, +w`` (``turn_in_place_wheel_speeds``) and the friction is the
    model's eq 9-23 at r_c = 0; both motors motor. The friction is rate-independent, so the
    torques do not depend on the yaw rate and the energy per radian ``P_total / |yaw_rate|``
    falls with the rate (copper ``R_e i^2`` is paid per second).

    Parameters
    ----------
    vehicle, terrain : Vehicle, Terrain
        The chapter's vehicle and terrain parameters.
    yaw_rate : array_like or CasADi scalar
        Actual yaw rate [rad/s], signed (CCW positive); broadcast with ``pitch``.
    pitch : array_like or CasADi scalar
        Grade along the heading [rad].
    law, loads, quadrature, effects, values
        As ``steady_state``.

    Returns
    -------
    SteadyState
        CasADi expressions for CasADi inputs, as in ``steady_state``.
    """
    kw = dict(law=law, loads=loads, quadrature=quadrature, effects=effects, values=values)
    if _symbolic(yaw_rate, pitch):
        wl, wr = turn_in_place_wheel_speeds(vehicle, terrain, yaw_rate)
        return steady_state_wheels(vehicle, terrain, wl, wr, pitch=pitch, speed=0.0, radius=0.0, **kw)
    w, th = np.broadcast_arrays(np.asarray(yaw_rate, float), np.asarray(pitch, float))
    wl, wr = turn_in_place_wheel_speeds(vehicle, terrain, w.ravel())
    n = wl.size
    return steady_state_wheels(vehicle, terrain, wl, wr, pitch=th.ravel(), speed=np.zeros(n), radius=np.zeros(n), **kw)


__all__ = ["SteadyState", "steady_state", "steady_state_wheels", "turn_in_place", "turn_in_place_wheel_speeds"]
