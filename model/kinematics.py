"""Kinematics of a skid-steered vehicle (chapter section 2, eqs 1-5).

Conventions: body frame x to the right, y forward; yaw rate positive CCW (left turn);
a positive radius turns left (CCW), a negative one right (CW), ``inf`` is straight.
Wheel speeds in rad/s, positive forward.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .backend import backend_of, safe_div, sinc


def icr_velocities(omega_l: Any, omega_r: Any, r: float, x_icr_l: float, x_icr_r: float, y_icr: float = 0.0):
    """Eq (1): body velocities from wheel speeds and the measured ICRs.

    Parameters
    ----------
    omega_l, omega_r : float or array or CasADi expression
        Wheel speeds [rad/s], positive forward.
    r : float
        Wheel radius [m].
    x_icr_l, x_icr_r : float
        Lateral coordinates of the left and right tread ICRs [m] (x to the right).
    y_icr : float
        Longitudinal coordinate of the vehicle ICR [m].

    Returns
    -------
    v_x, v_y, yaw_rate
        Lateral and forward speed [m/s] and yaw rate [rad/s] (CCW positive), shaped as the
        wheel speeds.
    """
    k = r / (x_icr_r - x_icr_l)
    v_x = k * (-y_icr * omega_l + y_icr * omega_r)
    v_y = k * (x_icr_r * omega_l - x_icr_l * omega_r)
    yaw_rate = k * (-omega_l + omega_r)
    return v_x, v_y, yaw_rate


def body_velocity(omega_l: Any, omega_r: Any, r: float, B: float, alpha: float):
    """Eq (3): forward speed and yaw rate of the symmetric model.

    Parameters
    ----------
    omega_l, omega_r : float or array or CasADi expression
        Wheel speeds [rad/s], positive forward.
    r, B : float
        Wheel radius and track width [m].
    alpha : float
        The terrain's ICR expansion factor (actual radius / commanded radius).

    Returns
    -------
    v_y, yaw_rate
        Forward speed [m/s] and yaw rate [rad/s], shaped as the wheel speeds.
    """
    v_y = r * (omega_l + omega_r) / 2.0
    yaw_rate = r * (omega_r - omega_l) / (alpha * B)
    return v_y, yaw_rate


def slip_velocity(omega_l: Any, omega_r: Any, r: float, B: float, i_l: Any, i_r: Any):
    """Eq (4): forward speed and yaw rate from the longitudinal slip ratios.

    Parameters
    ----------
    omega_l, omega_r : float or array or CasADi expression
        Wheel speeds [rad/s], positive forward.
    r, B : float
        Wheel radius and track width [m].
    i_l, i_r : float or array
        Longitudinal slip ratios of the left and right side [-].

    Returns
    -------
    v, yaw_rate
        Forward speed [m/s] and yaw rate [rad/s].
    """
    vl = (1.0 - i_l) * r * omega_l
    vr = (1.0 - i_r) * r * omega_r
    return (vl + vr) / 2.0, (vr - vl) / B


def equivalent_slip_ratios(omega_l: Any, omega_r: Any, alpha: float):
    """Eq (5): slip ratios for which (4) equals (3) with expansion factor alpha.

    (5) requires i_l/i_r = -omega_r/omega_l and alpha = 1 / (1 - 2 i_l i_r/(i_l + i_r));
    solving both gives i_r = (1 - 1/alpha)(omega_r - omega_l)/(2 omega_r) and
    i_l = -i_r omega_r/omega_l.

    Parameters
    ----------
    omega_l, omega_r : float or array or CasADi expression
        Wheel speeds [rad/s], positive forward.
    alpha : float
        ICR expansion factor [-].

    Returns
    -------
    i_l, i_r : array
        Slip ratios [-]; NaN where a wheel is at rest (undefined).
    """
    wl = np.asarray(omega_l, dtype=float)
    wr = np.asarray(omega_r, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (1.0 - 1.0 / alpha) * (wr - wl) / (2.0 * wr)
        i_r = s
        i_l = -s * wr / wl
    return i_l, i_r


def commanded_wheel_speeds(v: Any, radius: Any, r: float, B: float):
    """Wheel speeds of a commanded linear speed and commanded radius.

    This is the chapter's commanded radius r_c: the no-slip differential-drive radius of the
    commanded wheel speeds. ``radius = 0`` is a point turn (defined by ``v``'s sign as the
    yaw direction is ambiguous: use :func:`point_turn_wheel_speeds`).

    Parameters
    ----------
    v : float or array or CasADi expression
        Linear speed [m/s].
    radius : float or array or CasADi expression
        Commanded radius r_c [m], signed (CCW positive), ``inf`` straight.
    r, B : float
        Wheel radius and track width [m].

    Returns
    -------
    omega_l, omega_r
        Wheel speeds [rad/s].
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
    """Wheel speeds from a linear speed and a commanded curvature.

    Parameters
    ----------
    v : float or array or CasADi expression
        Linear speed [m/s].
    curvature : float or array or CasADi expression
        Commanded curvature 1/r_c [1/m], signed (CCW positive), 0 straight.
    r, B : float
        Wheel radius and track width [m].

    Returns
    -------
    omega_l, omega_r
        Wheel speeds [rad/s].
    """
    omega_l = v * (1.0 - curvature * B / 2.0) / r
    omega_r = v * (1.0 + curvature * B / 2.0) / r
    return omega_l, omega_r


def point_turn_wheel_speeds(yaw_rate_cmd: Any, r: float, B: float):
    """Wheel speeds of a commanded point turn.

    Parameters
    ----------
    yaw_rate_cmd : float or array
        Differential-drive yaw rate [rad/s] (CCW positive).
    r, B : float
        Wheel radius and track width [m].

    Returns
    -------
    omega_l, omega_r
        Equal and opposite wheel speeds [rad/s].
    """
    w = yaw_rate_cmd * B / (2.0 * r)
    return -w, w


def commanded_radius(omega_l: Any, omega_r: Any, B: float):
    """The differential-drive radius r_c of wheel speeds.

    Parameters
    ----------
    omega_l, omega_r : float or array or CasADi expression
        Wheel speeds [rad/s], positive forward.
    B : float
        Track width [m].

    Returns
    -------
    array
        r_c [m], signed (CCW positive); ``inf`` straight, 0 for a point turn.
    """
    wl = np.asarray(omega_l, dtype=float)
    wr = np.asarray(omega_r, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        rc = B / 2.0 * (wr + wl) / (wr - wl)
    return np.where(wr == wl, math.inf, rc)


def commanded_curvature(omega_l: Any, omega_r: Any, B: float):
    """The differential-drive curvature 1/r_c [1/m] of wheel speeds (signed, CCW positive).

    Parameters
    ----------
    omega_l, omega_r : float or array or CasADi expression
        Wheel speeds [rad/s].
    B : float
        Track width [m].

    Returns
    -------
    float or array
        ``2 (omega_r - omega_l) / (B (omega_r + omega_l))``; 0 for straight motion. A point
        turn (``omega_r = -omega_l != 0``: radius 0, as :func:`commanded_radius` gives) has
        infinite curvature, signed by its yaw direction: ``+inf`` CCW, ``-inf`` CW (the
        ``inf`` a plan segment of radius 0 reads as). Both wheels at rest: NaN (no motion,
        no curvature).
    """
    xp = backend_of(omega_l, omega_r)
    if xp.name == "numpy":
        omega_l, omega_r = np.asarray(omega_l, dtype=float), np.asarray(omega_r, dtype=float)
    diff = omega_r - omega_l
    point_turn = xp.where(diff > 0, math.inf, xp.where(diff < 0, -math.inf, math.nan))
    return safe_div(xp, 2.0 * diff, B * (omega_r + omega_l), fill=point_turn)


def actual_radius(omega_l: Any, omega_r: Any, B: float, alpha: float):
    """Actual turning radius R = v_y / yaw rate by eq (3): alpha times r_c.

    Parameters
    ----------
    omega_l, omega_r : float or array or CasADi expression
        Wheel speeds [rad/s], positive forward.
    B : float
        Track width [m].
    alpha : float
        ICR expansion factor [-].

    Returns
    -------
    array
        R [m], signed; ``inf`` straight.
    """
    return alpha * commanded_radius(omega_l, omega_r, B)


def commanded_speed(omega_l: Any, omega_r: Any, r: float):
    """The differential-drive linear speed of wheel speeds.

    Parameters
    ----------
    omega_l, omega_r : float or array or CasADi expression
        Wheel speeds [rad/s], positive forward.
    r : float
        Wheel radius [m].

    Returns
    -------
    float or array
        ``r (omega_l + omega_r) / 2`` [m/s].
    """
    return r * (omega_l + omega_r) / 2.0


#: exact types taken as plain numbers (a set look-up is quicker than isinstance)
_SCALAR = frozenset((float, int, np.float64))


def arc_pose(x: Any, y: Any, heading: Any, length: Any, turn: Any) -> tuple[Any, Any, Any]:
    """Pose after driving a circular arc: the one exact pose update of the library.

    Over the arc the centre moves ``length`` along its path while the heading turns by
    ``turn`` (so the geometric curvature is ``turn / length``). The centre then moves by
    the chord ``length * sinc(turn / 2)`` along the mean heading ``heading + turn / 2``,
    which covers the straight line (``turn = 0``, no division by a small curvature: sinc
    by its series near 0) and a turn in place (``length = 0``) alike. Heading is
    measured from the world x axis, CCW positive; the centre moves along the heading.

    Parameters
    ----------
    x, y, heading : float or array or CasADi expression
        Start pose [m, m, rad].
    length : float or array
        Distance driven along the arc [m] (negative: along ``-heading``).
    turn : float or array
        Heading change over the arc [rad]: ``curvature * length`` for an arc of curvature
        [1/m], ``yaw_rate * dt`` for a twist held over ``dt``, the angle of a turn in place.

    Returns
    -------
    tuple
        ``(x, y, heading)`` at the end [m, m, rad], broadcast over the inputs (floats for
        float inputs). Pass arrays of arc lengths ``s`` and turns ``curvature * s`` to get
        the poses at many points along one arc.
    """
    S = _SCALAR
    if type(turn) in S and type(length) in S and type(heading) in S:
        # numbers (the simulator's and the local planner's inner loops): math, some 20
        # times faster than numpy on one number; the same sinc as backend.sinc (x and y
        # are only added to, so they may be arrays)
        half = 0.5 * turn
        sin, cos = math.sin, math.cos
        chord = length * (1.0 - half * half / 6.0 if -1e-4 < half < 1e-4 else sin(half) / half)
    else:
        xp = backend_of(x, y, heading, length, turn)
        if xp.name == "numpy":
            x, y, heading, length, turn = (np.asarray(a, dtype=float) for a in (x, y, heading, length, turn))
        half = 0.5 * turn
        sin, cos = xp.sin, xp.cos
        chord = length * sinc(xp, half)
    mid = heading + half
    return x + chord * cos(mid), y + chord * sin(mid), heading + turn


def integrate_pose(t: np.ndarray, v: np.ndarray, yaw_rate: np.ndarray, x0: float = 0.0, y0: float = 0.0, heading0: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Planar pose by exact integration of piecewise-constant twists (:func:`arc_pose`).

    Parameters
    ----------
    t : array, shape (N,)
        Sample times [s]; the twist of sample ``k`` is held over ``[t_k, t_k+1)``.
    v, yaw_rate : array, shape (N,)
        Forward speed [m/s] and yaw rate [rad/s] (the last sample is not used).
    x0, y0, heading0 : float
        Pose at ``t[0]`` [m, m, rad].

    Returns
    -------
    x, y, heading : array, shape (N,)
        Pose at each sample time [m, m, rad]; the first is the initial pose.
    """
    t = np.asarray(t, float)
    dt = np.diff(t)
    length = np.asarray(v, float)[:-1] * dt
    turn = np.asarray(yaw_rate, float)[:-1] * dt
    # the headings are cumulative sums; every step's arc then starts at its own heading
    h = heading0 + np.concatenate([[0.0], np.cumsum(turn)])
    dx, dy, _ = arc_pose(0.0, 0.0, h[:-1], length, turn)
    x = x0 + np.concatenate([[0.0], np.cumsum(dx)])
    y = y0 + np.concatenate([[0.0], np.cumsum(dy)])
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
    "arc_pose",
]
