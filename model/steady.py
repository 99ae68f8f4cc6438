"""Steady-state circular motion (chapter eq 48): at constant wheel speeds the motor torques
equal the resistance torques (plus gravity on a grade). This is what Figs. 4, 6-12 and 17
plot and what ``skidsteer steady`` prints."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .dynamics import EVEN_LOADS, Loads, gravity_torques, resistance_torques
from .friction import DEFAULT_QUADRATURE, FrictionLaw, Quadrature
from .kinematics import body_velocity, commanded_wheel_speeds, point_turn_wheel_speeds
from .limits import Violation, check_limits, roles_from_speeds
from .params import Terrain, Vehicle, parameters_dict
from .power import MotorState, motor_state, regime, total_power


@dataclass(frozen=True)
class SteadyState:
    """Steady operating points, all arrays of shape (N,), SI units at the wheel."""

    speed: np.ndarray  # commanded linear speed [m/s]
    radius: np.ndarray  # commanded radius r_c [m], signed, inf straight
    pitch: np.ndarray  # grade along heading [rad]
    left: MotorState
    right: MotorState
    P_total: np.ndarray  # sigma(P_l) + sigma(P_r) [W]
    yaw_rate: np.ndarray  # actual yaw rate by eq (3) [rad/s]
    actual_radius: np.ndarray  # alpha * r_c [m]
    vehicle: Vehicle = field(repr=False)
    terrain: Terrain = field(repr=False)
    law: str = "exponential"

    def violations(self, index: int | None = None) -> list[Violation]:
        """Limits violated at point ``index`` (or anywhere)."""
        sl = slice(None) if index is None else slice(index, index + 1)
        roles = roles_from_speeds(self.left.omega[sl], self.right.omega[sl])
        L = _slice_state(self.left, sl)
        R = _slice_state(self.right, sl)
        return check_limits(L, R, self.vehicle, roles=roles)

    def points(self) -> list[dict[str, Any]]:
        """One dict per point with the ``steady --json`` keys."""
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
        return parameters_dict(self.vehicle, self.terrain) | {"friction": self.law}


def _slice_state(s: MotorState, sl: slice) -> MotorState:
    return MotorState(*(np.asarray(getattr(s, f))[sl] for f in ("tau", "omega", "i", "U", "E", "P", "P_m", "P_e")))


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
) -> SteadyState:
    """Steady motion at commanded linear speed ``speed`` [m/s] and commanded radius
    ``radius`` [m] (signed; ``inf`` straight; broadcast against each other and ``pitch``).
    """
    v, rc, th = np.broadcast_arrays(np.asarray(speed, float), np.asarray(radius, float), np.asarray(pitch, float))
    v, rc, th = v.ravel(), rc.ravel(), th.ravel()
    wl, wr = commanded_wheel_speeds(v, rc, vehicle.r, vehicle.B)
    return steady_state_wheels(vehicle, terrain, wl, wr, pitch=th, law=law, loads=loads, quadrature=quadrature, speed=v, radius=rc)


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
) -> SteadyState:
    """Steady motion at constant wheel speeds [rad/s]."""
    wl, wr, th = (a.ravel() for a in np.broadcast_arrays(np.asarray(omega_l, float), np.asarray(omega_r, float), np.asarray(pitch, float)))
    res_l, res_r = resistance_torques(wl, wr, vehicle, terrain, pitch=th, law=law, loads=loads, quadrature=quadrature)
    g_l, g_r = gravity_torques(vehicle, th)
    left = motor_state(res_l + g_l, wl, vehicle)
    right = motor_state(res_r + g_r, wr, vehicle)
    v_y, yaw = body_velocity(wl, wr, vehicle.r, vehicle.B, terrain.alpha)
    if speed is None:
        speed = v_y
    if radius is None:
        from .kinematics import commanded_radius

        radius = commanded_radius(wl, wr, vehicle.B)
    with np.errstate(divide="ignore", invalid="ignore"):
        R = np.where(yaw == 0, math.inf, v_y / np.where(yaw == 0, 1.0, yaw))
    return SteadyState(
        speed=np.asarray(speed, float),
        radius=np.asarray(radius, float),
        pitch=th,
        left=left,
        right=right,
        P_total=np.asarray(total_power(left.P, right.P, vehicle)),
        yaw_rate=yaw,
        actual_radius=R,
        vehicle=vehicle,
        terrain=terrain,
        law=law,
    )


def turn_in_place_wheel_speeds(vehicle: Vehicle, terrain: Terrain, yaw_rate: Any) -> tuple[np.ndarray, np.ndarray]:
    """Wheel speeds [rad/s] of a turn in place (r_c = 0) at *actual* yaw rate
    ``yaw_rate`` [rad/s] (CCW positive): by eq (3) the body turns ``1/alpha`` as fast as
    the differential-drive command, so the command is ``alpha * yaw_rate``."""
    return point_turn_wheel_speeds(terrain.alpha * np.asarray(yaw_rate, float), vehicle.r, vehicle.B)


def turn_in_place(
    vehicle: Vehicle,
    terrain: Terrain,
    yaw_rate: Any,
    *,
    pitch: Any = 0.0,
    law: FrictionLaw = "exponential",
    loads: Loads = EVEN_LOADS,
    quadrature: Quadrature = DEFAULT_QUADRATURE,
) -> SteadyState:
    """Steady turn in place (commanded radius 0, linear speed 0) at actual yaw rate
    ``yaw_rate`` [rad/s] (signed, CCW positive; arrays broadcast with ``pitch``).

    The wheels turn at ``-w, +w`` (``turn_in_place_wheel_speeds``) and the friction is the
    model's eq 9-23 at r_c = 0; both motors motor. The friction is rate-independent, so
    the torques do not depend on the yaw rate and the energy per radian
    ``P_total / |yaw_rate|`` falls with the rate (copper ``R_e i^2`` is paid per second).
    """
    w, th = np.broadcast_arrays(np.asarray(yaw_rate, float), np.asarray(pitch, float))
    wl, wr = turn_in_place_wheel_speeds(vehicle, terrain, w.ravel())
    n = wl.size
    return steady_state_wheels(vehicle, terrain, wl, wr, pitch=th.ravel(), law=law, loads=loads, quadrature=quadrature, speed=np.zeros(n), radius=np.zeros(n))


__all__ = ["SteadyState", "steady_state", "steady_state_wheels", "turn_in_place", "turn_in_place_wheel_speeds"]
