"""Kinematics of a skid-steered vehicle (chapter section 2, eqs 1-5).

Conventions: body frame x to the right, y forward; yaw rate positive CCW (left turn);
a positive radius turns left (CCW), a negative one right (CW), ``inf`` is straight.
Wheel speeds in rad/s, positive forward.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .backend import backend_of, safe_div


def icr_velocities(omega_l: Any, omega_r: Any, r: float, x_icr_l: float, x_icr_r: float, y_icr: float = 0.0):
    """Eq (1): body velocities (v_x, v_y, yaw rate) from wheel speeds and measured ICRs.

    ``x_icr_l``, ``x_icr_r`` [m]: lateral coordinates of the left and right tread ICRs
    (x to the right); ``y_icr`` [m]: longitudinal coordinate of the vehicle ICR.
    """
    k = r / (x_icr_r - x_icr_l)
    v_x = k * (-y_icr * omega_l + y_icr * omega_r)
    v_y = k * (x_icr_r * omega_l - x_icr_l * omega_r)
    yaw_rate = k * (-omega_l + omega_r)
    return v_x, v_y, yaw_rate


def body_velocity(omega_l: Any, omega_r: Any, r: float, B: float, alpha: float):
    """Eq (3): forward speed v_y [m/s] and yaw rate [rad/s] of the symmetric model."""
    v_y = r * (omega_l + omega_r) / 2.0
    yaw_rate = r * (omega_r - omega_l) / (alpha * B)
    return v_y, yaw_rate


def slip_velocity(omega_l: Any, omega_r: Any, r: float, B: float, i_l: Any, i_r: Any):
    """Eq (4): forward speed and yaw rate from the longitudinal slip ratios i_l, i_r."""
    vl = (1.0 - i_l) * r * omega_l
    vr = (1.0 - i_r) * r * omega_r
    return (vl + vr) / 2.0, (vr - vl) / B


def equivalent_slip_ratios(omega_l: Any, omega_r: Any, alpha: float):
    """Eq (5): slip ratios (i_l, i_r) for which (4) equals (3) with expansion factor alpha.

    (5) requires i_l/i_r = -omega_r/omega_l and alpha = 1 / (1 - 2 i_l i_r/(i_l + i_r));
    solving both gives i_r = (1 - 1/alpha)(omega_r - omega_l)/(2 omega_r) and
    i_l = -i_r omega_r/omega_l. Undefined (NaN) where a wheel is at rest.
    """
    wl = np.asarray(omega_l, dtype=float)
    wr = np.asarray(omega_r, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (1.0 - 1.0 / alpha) * (wr - wl) / (2.0 * wr)
        i_r = s
        i_l = -s * wr / wl
    return i_l, i_r


def commanded_wheel_speeds(v: Any, radius: Any, r: float, B: float):
    """Wheel speeds [rad/s] that a differential-drive model with width B maps to
    linear speed ``v`` [m/s] and commanded radius ``radius`` [m] (signed, ``inf`` straight).

    This is the chapter's commanded radius r_c: the no-slip differential-drive radius of the
    commanded wheel speeds. ``radius = 0`` is a point turn (defined by ``v``'s sign as the
    yaw direction is ambiguous: use ``point_turn_wheel_speeds``).
    """
    xp = backend_of(v, radius)
    if xp.name == "numpy":
        v = np.asarray(v, dtype=float)
        radius = np.asarray(radius, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            curv = np.where(np.isinf(radius), 0.0, 1.0 / radius)
    else:
        curv = safe_div(xp, 1.0, radius)
    return wheel_speeds_from_curvature(v, curv, r, B)


def wheel_speeds_from_curvature(v: Any, curvature: Any, r: float, B: float):
    """Wheel speeds [rad/s] from linear speed [m/s] and commanded curvature 1/r_c [1/m]."""
    omega_l = v * (1.0 - curvature * B / 2.0) / r
    omega_r = v * (1.0 + curvature * B / 2.0) / r
    return omega_l, omega_r


def point_turn_wheel_speeds(yaw_rate_cmd: Any, r: float, B: float):
    """Wheel speeds for a commanded point turn: differential-drive yaw rate ``yaw_rate_cmd``."""
    w = yaw_rate_cmd * B / (2.0 * r)
    return -w, w


def commanded_radius(omega_l: Any, omega_r: Any, B: float):
    """The differential-drive radius r_c [m] of wheel speeds (signed; ``inf`` straight)."""
    wl = np.asarray(omega_l, dtype=float)
    wr = np.asarray(omega_r, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        rc = B / 2.0 * (wr + wl) / (wr - wl)
    return np.where(wr == wl, math.inf, rc)


def commanded_curvature(omega_l: Any, omega_r: Any, B: float):
    """1/r_c [1/m], zero for straight motion; NaN for both wheels at rest."""
    xp = backend_of(omega_l, omega_r)
    return safe_div(xp, 2.0 * (omega_r - omega_l), B * (omega_r + omega_l), fill=math.nan)


def actual_radius(omega_l: Any, omega_r: Any, B: float, alpha: float):
    """Actual turning radius R = v_y / yaw rate [m] by eq (3): alpha times r_c."""
    return alpha * commanded_radius(omega_l, omega_r, B)


def commanded_speed(omega_l: Any, omega_r: Any, r: float):
    return r * (omega_l + omega_r) / 2.0


def integrate_pose(t: np.ndarray, v: np.ndarray, yaw_rate: np.ndarray, x0=0.0, y0=0.0, heading0=0.0):
    """Planar pose (x, y, heading) [m, m, rad] by exact integration of piecewise-constant
    twists over the sample intervals of ``t`` (first sample is the initial pose)."""
    t = np.asarray(t, float)
    dt = np.diff(t)
    v = np.asarray(v, float)[:-1]
    w = np.asarray(yaw_rate, float)[:-1]
    n = len(t)
    x = np.empty(n)
    y = np.empty(n)
    h = np.empty(n)
    x[0], y[0], h[0] = x0, y0, heading0
    dh = w * dt
    # heading h measured from the world x axis; the body moves along its heading.
    small = np.abs(dh) < 1e-9
    dhs = np.where(small, 1.0, dh)
    for k in range(n - 1):
        hk = h[k]
        if small[k]:
            dx = v[k] * dt[k] * math.cos(hk + dh[k] / 2)
            dy = v[k] * dt[k] * math.sin(hk + dh[k] / 2)
        else:
            rad = v[k] * dt[k] / dhs[k]
            dx = rad * (math.sin(hk + dh[k]) - math.sin(hk))
            dy = -rad * (math.cos(hk + dh[k]) - math.cos(hk))
        x[k + 1] = x[k] + dx
        y[k + 1] = y[k] + dy
        h[k + 1] = hk + dh[k]
    return x, y, h


__all__ = [
    "icr_velocities",
    "body_velocity",
    "slip_velocity",
    "equivalent_slip_ratios",
    "commanded_wheel_speeds",
    "wheel_speeds_from_curvature",
    "point_turn_wheel_speeds",
    "commanded_radius",
    "commanded_curvature",
    "actual_radius",
    "commanded_speed",
    "integrate_pose",
]
