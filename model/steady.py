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
from .kinematics import body_velocity, commanded_wheel_speeds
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


__all__ = ["SteadyState", "steady_state", "steady_state_wheels"]
