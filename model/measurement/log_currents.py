"""The currents of a log judged by physics (``logs``' table): a current no drive of the
vehicle can carry is refused, a magnitude that is negative is refused, and a signed current
that opposes its wheel where that side must be motoring (``motoring_samples``) is the
opposite sign convention, flipped."""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from ..errors import InputError
from .log_format import Repair


def check_current_range(where, data, vehicle, line) -> None:
    """Refuse currents no drive of this vehicle can carry: 10 x its stall current
    ``U_max / R_e`` (eq 45 at rest), or 1e4 A without a vehicle or a voltage limit."""
    U, R = getattr(vehicle, "U_max", math.inf), getattr(vehicle, "R_e", math.nan)
    limit = 10.0 * U / R if (vehicle is not None and math.isfinite(U) and R > 0) else 1e4
    for col in ("i_l", "i_r"):
        a = np.abs(data[col])
        if a.size and float(np.max(a)) > limit:
            j = int(np.argmax(a))
            raise InputError(
                f"{where}: line {line(j)}: column {col!r} = {data[col][j]:g} A is implausible "
                f"(more than {limit:.3g} A{', 10 x the stall current U_max/R_e' if limit != 1e4 else ''}); give currents in A"
            )


def _speed_trend(w: np.ndarray, t: np.ndarray, k: int = 2) -> np.ndarray:
    """d|omega|/dt [rad/s^2] by a centred difference over 2k steps (one-sided at the ends)."""
    a = np.abs(w)
    n = a.size
    i = np.arange(n)
    lo, hi = np.maximum(i - k, 0), np.minimum(i + k, n - 1)
    dt = t[hi] - t[lo]
    return np.where(dt > 0, (a[hi] - a[lo]) / np.where(dt > 0, dt, 1.0), 0.0)


def motoring_samples(data: Mapping[str, np.ndarray], t: np.ndarray, side: str) -> np.ndarray:
    """Samples where one side must push in its wheel's direction of motion.

    Physics, with no parameter of the model: the wheel torque is ``M domega + tau_Res``
    (eq 26) and the current has its sign (eq 36). A side's torque is certainly in its
    direction of motion when

    * it is the **outer** side of a turn (its wheel turns clearly faster than the other) and
      its speed is not falling: the sliding friction and the rolling resistance of the outer
      wheels both oppose their motion, so the outer motor always consumes (the chapter's
      Figs. 6-9: only the *inner* side brakes, in its three regimes); or
    * the vehicle goes straight and this wheel **speeds up** (> 0.5 rad/s^2): inertia and
      rolling resistance both take torque in the direction of motion.

    Plain straight travel at constant speed is not used: there the torque is the small
    rolling resistance and decelerations brake both sides.

    Parameters
    ----------
    data : mapping of ndarray (N,)
        Columns with ``omega_l`` and ``omega_r`` [rad/s].
    t : ndarray (N,)
        Time [s].
    side : {"l", "r"}
        The side judged.

    Returns
    -------
    ndarray (N,) of bool
    """
    w = data[f"omega_{side}"]
    o = data["omega_r" if side == "l" else "omega_l"]
    peak = max(float(np.max(np.abs(w))), 1e-9)
    moving = np.abs(w) > 0.05 * peak
    trend = _speed_trend(w, t)
    outer = moving & (np.abs(w) > 1.2 * np.abs(o) + 0.02 * peak) & (trend >= 0.0)
    straight = moving & (w * o > 0) & (np.abs(w - o) < 0.1 * np.abs(w + o) / 2)
    return outer | (straight & (trend > 0.5))


def check_currents(where, data, t, magnitude: bool, repairs, line) -> None:
    """The current rules of each side: a negative magnitude refused; a signed current that
    opposes its wheel in more than 80 % of the samples where that side must be motoring
    (``motoring_samples``, at least 20) flipped, 20-80 % noted as ambiguous; a current never
    negative while its wheel turns backwards noted (perhaps a magnitude)."""
    for side in ("l", "r"):
        i, w = data[f"i_{side}"], data[f"omega_{side}"]
        col = f"i_{side}"
        if magnitude:
            if np.any(i < 0):
                j = int(np.flatnonzero(i < 0)[0])
                raise InputError(
                    f"{where}: line {line(j)}: column {col!r} = {i[j]:g} is negative but the log declares "
                    "'# current: magnitude' (remove that line if the current is signed)"
                )
            continue
        moving = (np.abs(w) > 0.05 * max(np.max(np.abs(w)), 1e-9)) & (np.abs(i) > 0.05 * max(np.max(np.abs(i)), 1e-9))
        # judged where this side must be motoring (outer wheel of a turn, or speeding up on a
        # straight): on arcs the inner side brakes and its current opposes its motion by design
        judged = motoring_samples(data, t, side) & moving
        n = int(judged.sum())
        if n < 20:
            continue
        agree = float(np.mean(np.sign(i[judged]) == np.sign(w[judged])))
        if agree < 0.2:
            data[col] = -i
            repairs.append(Repair(
                "current-sign", col, int(i.size), "flipped",
                f"{col} opposes its wheel's motion in {100 * (1 - agree):.0f} % of {n} samples where that side must be motoring "
                "(outer wheel of a turn, or speeding up on a straight): the log's sign convention is the opposite of "
                "'positive pushes forward'; sign flipped at all rows",
                ((float(t[0]), float(t[-1])),),
            ))
        elif agree < 0.8:
            repairs.append(Repair(
                "note", col, n, "noted",
                f"{col} agrees in sign with its wheel in only {100 * agree:.0f} % of {n} samples where that side must be motoring "
                "(outer wheel of a turn, or speeding up on a straight): its sign convention cannot be told; check the log",
            ))
        elif np.all(i >= 0) and np.mean(w[moving] < 0) > 0.1:
            repairs.append(Repair(
                "note", col, int(np.sum(moving & (w < 0))), "noted",
                f"{col} is never negative although its wheel turns backwards in {int(np.sum(moving & (w < 0)))} moving samples: "
                "if the drive reports magnitudes, add '# current: magnitude' to the log",
            ))


__all__ = ["motoring_samples"]
