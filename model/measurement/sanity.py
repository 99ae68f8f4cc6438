"""Sanity checks of a measurement log before any fit: patterns that are not motion, units
that disagree with the other channels, and what could not be checked for lack of a channel.

Each check gives a ``SanityNote`` (``ok``, ``flagged``, ``refused`` or ``not checked``);
``compare``, ``fit`` and ``diagnose`` print them and refuse a log whose answer would be
meaningless (``require_sane``). The checks:

* **time stamps**: steps of 1.5-2.5 median steps (a dropped sample; longer gaps already
  split the log into segments) and the repeated stamps the reader dropped.
* **aliasing**: a wheel speed that reads about half of its two neighbours (which agree
  with each other) while that side's current stays flat is no motion: no torque halves a
  wheel's speed for one sample and restores it the next. A logger that samples a counter
  out of phase does (every 3rd-4th sample). Refused when a few per cent of the moving
  samples do it: the derivatives, hence every one-step prediction, would be noise.
* **wheel speed units against the yaw rate**: with a gyro's ``yaw_rate`` [rad/s] or a
  logged heading, the wheel-speed
  difference per measured yaw rate is the expansion factor ``alpha = r (omega_r -
  omega_l) / (B yaw_rate)``, at least 1 for any skid-steered vehicle (the chapter's eq. 3:
  the wheels slip outwards in a turn). Below 0.9 the wheel speeds are too slow for the
  vehicle's own turning: refused (wheel speeds in m/s read as rad/s give ``alpha`` times
  ``r``). Far above the terrain's ``alpha`` is flagged.
* **wheel speed units against the pose**: with a logged x, y, the wheels' travel
  ``sum r |omega_l + omega_r| / 2 dt`` against the pose's path length: slip makes the
  wheels travel at least the path, so a ratio below 0.8 is refused (too slow), above 3
  flagged.
* **currents against the stall current**: ``U_max / R_e`` bounds what a drive delivers;
  currents beyond 1.2x it at more than 1 % of the samples are flagged (a scale or unit).
* **voltages against U_max** likewise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..errors import InputError
from .signals import noise_level
from ..status import SanityStatus

# shares of the moving samples that read about half their neighbours with a flat current
ALIAS_FLAG = 0.005
ALIAS_REFUSE = 0.03
ALPHA_REFUSE = 0.9  # implied expansion factor below which the wheel speeds are too slow
TRAVEL_REFUSE = 0.8  # wheels' travel per pose path length below which they are too slow


@dataclass(frozen=True)
class SanityNote:
    """One check of a log.

    Attributes
    ----------
    check : str
        ``"time stamps"``, ``"aliasing"``, ``"wheel speeds vs yaw rate"``, ``"wheel
        speeds vs pose"``, ``"currents vs stall current"``, ``"voltages vs U_max"``.
    status : SanityStatus
        ``ok``, ``flagged`` (look at it), ``refused`` (the answer would be meaningless) or
        ``not checked`` (a channel it needs is not logged).
    text : str
        What was found, in words.
    """

    check: str
    status: SanityStatus
    text: str

    def to_dict(self) -> dict[str, str]:
        """The JSON form: ``check``, ``status``, ``text``."""
        return {"check": self.check, "status": str(self.status), "text": self.text}


@dataclass(frozen=True)
class SanityReport:
    """Every sanity check of one log.

    Attributes
    ----------
    file : str
        The log.
    notes : tuple of SanityNote
        One per check.
    """

    file: str
    notes: tuple[SanityNote, ...]

    @property
    def status(self) -> SanityStatus:
        """The worst note's status (``refused`` over ``flagged`` over ``ok``)."""
        for s in (SanityStatus.REFUSED, SanityStatus.FLAGGED):
            if any(n.status == s for n in self.notes):
                return s
        return SanityStatus.OK

    @property
    def refused(self) -> list[SanityNote]:
        """The notes that refuse the log."""
        return [n for n in self.notes if n.status == SanityStatus.REFUSED]

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: ``file``, ``status``, ``notes`` and ``not_checked`` (the checks a
        missing channel prevented)."""
        return {"file": self.file, "status": str(self.status), "notes": [n.to_dict() for n in self.notes],
                "not_checked": [n.check for n in self.notes if n.status == SanityStatus.NOT_CHECKED]}

    def lines(self) -> list[str]:
        """Lines for a text report: the flagged and refused notes, then what was not checked."""
        out = [f"sanity {n.status}: {n.check}: {n.text}" for n in self.notes if n.status in (SanityStatus.FLAGGED, SanityStatus.REFUSED)]
        miss = [n for n in self.notes if n.status == SanityStatus.NOT_CHECKED]
        if miss:
            out.append("sanity: not checked for lack of a channel: " + "; ".join(f"{n.check} ({n.text})" for n in miss))
        return out


def _time_stamps(log: Any) -> SanityNote:
    t = np.asarray(log.t, float)
    dt = np.diff(t)
    if dt.size < 3:
        return SanityNote("time stamps", SanityStatus.OK, "too few samples to judge")
    step = float(np.median(dt))
    dropped = int(np.sum((dt > 1.5 * step) & (dt <= 2.5 * step)))
    repeated = sum(r.count for r in getattr(log, "repairs", ()) if "repeat" in (r.rule + r.detail).lower() or "duplicate" in r.rule.lower())
    parts = []
    if dropped:
        parts.append(f"{dropped} step(s) of 1.5-2.5 median steps ({step:.4g} s): dropped samples ({100 * dropped / dt.size:.1f} % of the steps)")
    if repeated:
        parts.append(f"{repeated} repeated stamp(s) dropped by the reader")
    if not parts:
        return SanityNote("time stamps", SanityStatus.OK, f"regular steps of {step:.4g} s")
    bad = dropped > 0.01 * dt.size or repeated > 0.01 * t.size
    return SanityNote("time stamps", SanityStatus.FLAGGED if bad else SanityStatus.OK, "; ".join(parts))


def alias_share(omega: np.ndarray, current: np.ndarray, segments: Sequence[tuple[int, int]] | None = None) -> tuple[float, int, int]:
    """The share of the moving samples whose speed reads half its neighbours while the current stays flat.

    Half: 0.25-0.75 of the neighbours' mean, the neighbours within 20 % of each other;
    flat: within 3 noise levels and 10 % of its neighbours' mean.

    Parameters
    ----------
    omega : ndarray (N,)
        A wheel speed [rad/s].
    current : ndarray (N,)
        That side's current [A].
    segments : sequence of (start, stop), optional
        Contiguous index ranges (no neighbour across a gap).

    Returns
    -------
    share : float
        Of the moving samples (0..1).
    count : int
        The samples that do it.
    spacing : int
        Median number of samples between them (0 when fewer than two).
    """
    w = np.asarray(omega, float)
    i = np.asarray(current, float)
    segs = list(segments) if segments else [(0, w.size)]
    hits: list[int] = []
    moving = 0
    # moving: the neighbours' mean above 5 % of the log's typical top speed (a noise level
    # of the speeds themselves would be inflated by the very pattern looked for)
    still = max(0.05 * float(np.percentile(np.abs(w), 95)), 1e-6) if w.size else 1e-6
    si = noise_level(i)
    for a, b in segs:
        if b - a < 3:
            continue
        m = 0.5 * (w[a:b - 2] + w[a + 2:b])
        q = w[a + 1:b - 1] / np.where(m != 0, m, np.nan)
        agree = np.abs(w[a:b - 2] - w[a + 2:b]) < 0.2 * np.abs(m)
        mov = np.abs(m) > still
        mi = 0.5 * (i[a:b - 2] + i[a + 2:b])
        flat = np.abs(i[a + 1:b - 1] - mi) < 3.0 * si + 0.1 * np.abs(mi)
        hit = mov & agree & flat & (q > 0.25) & (q < 0.75)
        moving += int(mov.sum())
        hits += list(np.flatnonzero(hit) + a + 1)
    share = len(hits) / moving if moving else 0.0
    spacing = int(np.median(np.diff(hits))) if len(hits) > 1 else 0
    return share, len(hits), spacing


def _aliasing(log: Any) -> SanityNote:
    worst = (0.0, 0, 0, "")
    for s in ("l", "r"):
        share, n, spacing = alias_share(log[f"omega_{s}"], log[f"i_{s}"], getattr(log, "segments", None))
        if share > worst[0]:
            worst = (share, n, spacing, f"omega_{s}")
    share, n, spacing, col = worst
    if n < 5 or share < ALIAS_FLAG:
        return SanityNote("aliasing", SanityStatus.OK, "no wheel speed reads half its neighbours with a flat current")
    every = f", about every {spacing} samples" if spacing else ""
    text = (f"{col}: {n} moving samples ({100 * share:.1f} %) read about half of their neighbours while the current stays flat{every}: "
            "no torque does that for one sample; the logger aliases its speed counter (sample it in phase, or average it over the "
            "sample period)")
    return SanityNote("aliasing", SanityStatus.REFUSED if share >= ALIAS_REFUSE else SanityStatus.FLAGGED, text)


def implied_alpha(log: Any, vehicle: Any, min_yaw: float = 0.1) -> tuple[float, int] | None:
    """The expansion factor the wheel speeds imply against the measured yaw rate.

    ``alpha = r (omega_r - omega_l) / (B yaw_rate)``, the median of the per-sample ratios
    over the samples turning faster than ``min_yaw`` [rad/s] (robust to a
    glitch or a jump of the heading); the yaw rate is a gyro's ``yaw_rate`` column
    [rad/s] or else the logged heading, unwrapped and differentiated within each segment.

    Parameters
    ----------
    log : MeasurementLog
        With a ``yaw_rate`` or ``heading`` column.
    vehicle : Vehicle
        Its ``r`` and ``B``.
    min_yaw : float
        Smallest |yaw rate| [rad/s] counted.

    Returns
    -------
    (float, int) or None
        The implied alpha and the samples used; None without a heading or with fewer than
        20 turning samples.
    """
    t = np.asarray(log.t, float)
    wy = vehicle.r * (np.asarray(log["omega_r"], float) - np.asarray(log["omega_l"], float)) / vehicle.B
    if log.has("yaw_rate"):  # a gyro's z rate [rad/s]
        rate = np.asarray(log["yaw_rate"], float)
    elif log.has("heading"):
        h = np.asarray(log["heading"], float)
        rate = np.full(t.size, np.nan)
        for a, b in (getattr(log, "segments", None) or [(0, t.size)]):
            ok = np.isfinite(h[a:b])
            if b - a >= 3 and ok.all():
                rate[a:b] = np.gradient(np.unwrap(h[a:b]), t[a:b])
    else:
        return None
    sel = np.isfinite(rate) & (np.abs(rate) > min_yaw)
    if sel.sum() < 20:
        return None
    # the median of the per-sample ratios: a glitch or a jump of the heading (one sample at
    # a huge rate) must not decide it, as it would a least-squares slope
    return float(np.median(wy[sel] / rate[sel])), int(sel.sum())


def _yaw_units(log: Any, vehicle: Any, terrain: Any) -> SanityNote:
    name = "wheel speeds vs yaw rate"
    got = implied_alpha(log, vehicle)
    if got is None:
        why = ("no yaw_rate (gyro) or heading logged" if not (log.has("heading") or log.has("yaw_rate"))
               else "fewer than 20 samples turning faster than 0.1 rad/s")
        return SanityNote(name, SanityStatus.NOT_CHECKED, why)
    a, n = got
    if a < 0:
        return SanityNote(name, SanityStatus.FLAGGED, (
            f"the logged yaw rate turns against the wheel-speed difference (ratio {a:.3g} over {n} turning samples): "
            "a heading or yaw rate positive clockwise (the log format's is counter-clockwise), or the sides swapped"))
    if a < ALPHA_REFUSE:
        return SanityNote(name, SanityStatus.REFUSED, (
            f"the wheel-speed difference per logged yaw rate implies alpha = {a:.3g} over {n} turning samples; alpha >= 1 for a "
            f"skid-steered vehicle (its wheels slip outwards in a turn), so the wheel speeds are about {1 / max(a, 1e-9):.2g}x too slow "
            f"(speeds in m/s read as rad/s are r = {vehicle.r:g} m times too small), B = {vehicle.B:g} m is not this vehicle's, "
            "or the yaw rate is not in rad/s"))
    ref = getattr(terrain, "alpha", None)
    if ref is not None and a > 3.0 * ref:
        return SanityNote(name, SanityStatus.FLAGGED, (
            f"the wheel-speed difference per logged yaw rate implies alpha = {a:.3g}, more than 3x the terrain's {ref:g}: "
            "wheel speeds too fast (a unit or gear ratio), or a heading that lags"))
    return SanityNote(name, SanityStatus.OK, f"implied alpha = {a:.3g} over {n} turning samples" + (f" (terrain's {ref:g})" if ref is not None else ""))


def _pose_units(log: Any, vehicle: Any) -> SanityNote:
    name = "wheel speeds vs pose"
    if not (log.has("x") and log.has("y")):
        return SanityNote(name, SanityStatus.NOT_CHECKED, "no x, y logged")
    t = np.asarray(log.t, float)
    x, y = np.asarray(log["x"], float), np.asarray(log["y"], float)
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 10:
        return SanityNote(name, SanityStatus.NOT_CHECKED, "fewer than 10 finite x, y")
    path = float(np.sum(np.hypot(np.diff(x[ok]), np.diff(y[ok]))))
    v = vehicle.r * np.abs(np.asarray(log["omega_l"], float) + np.asarray(log["omega_r"], float)) / 2.0
    wheel = float(np.sum(v[ok][:-1] * np.diff(t[ok])))
    if path < 1.0:
        return SanityNote(name, SanityStatus.NOT_CHECKED, f"the pose moves {path:.2g} m only")
    ratio = wheel / path
    if ratio < TRAVEL_REFUSE:
        return SanityNote(name, SanityStatus.REFUSED, (
            f"the wheels travel {ratio:.3g}x the pose's path ({wheel:.1f} m against {path:.1f} m); slip makes them travel at least "
            f"the path, so the wheel speeds are too slow (speeds in m/s read as rad/s are r = {vehicle.r:g} m times too small)"))
    if ratio > 3.0:
        return SanityNote(name, SanityStatus.FLAGGED, f"the wheels travel {ratio:.3g}x the pose's path: too fast for slip alone (a unit or gear ratio)")
    return SanityNote(name, SanityStatus.OK, f"the wheels travel {ratio:.3g}x the pose's path")


def _currents(log: Any, vehicle: Any) -> SanityNote:
    name = "currents vs stall current"
    U, R = getattr(vehicle, "U_max", math.inf), getattr(vehicle, "R_e", math.nan)
    if not (math.isfinite(U) and R > 0):
        return SanityNote(name, SanityStatus.NOT_CHECKED, "the vehicle has no finite U_max (no stall current U_max/R_e)")
    stall = U / R
    i = np.abs(np.concatenate([np.asarray(log["i_l"], float), np.asarray(log["i_r"], float)]))
    share = float(np.mean(i > 1.2 * stall))
    if share > 0.01:
        return SanityNote(name, SanityStatus.FLAGGED, (
            f"{100 * share:.1f} % of the current samples exceed 1.2x the stall current U_max/R_e = {stall:.3g} A "
            f"(peak {float(np.max(i)):.3g} A): a scale or unit (per motor vs per side, dA)"))
    return SanityNote(name, SanityStatus.OK, f"within the stall current {stall:.3g} A")


def _voltages(log: Any, vehicle: Any) -> SanityNote:
    name = "voltages vs U_max"
    if not (log.has("u_l") and log.has("u_r")):
        return SanityNote(name, SanityStatus.NOT_CHECKED, "no voltages logged")
    U = getattr(vehicle, "U_max", math.inf)
    if not math.isfinite(U):
        return SanityNote(name, SanityStatus.NOT_CHECKED, "the vehicle has no finite U_max")
    u = np.abs(np.concatenate([np.asarray(log["u_l"], float), np.asarray(log["u_r"], float)]))
    u = u[np.isfinite(u)]
    share = float(np.mean(u > 1.1 * U)) if u.size else 0.0
    if share > 0.01:
        return SanityNote(name, SanityStatus.FLAGGED, f"{100 * share:.1f} % of the voltage samples exceed 1.1x U_max = {U:g} V: a scale or unit")
    return SanityNote(name, SanityStatus.OK, f"within U_max = {U:g} V")


def check_log(log: Any, vehicle: Any, terrain: Any = None) -> SanityReport:
    """Every sanity check of one log (see the module docstring).

    Parameters
    ----------
    log : MeasurementLog
        The log, as read (SI units).
    vehicle : Vehicle
        The vehicle it is of (``r``, ``B``, ``R_e``, ``U_max``).
    terrain : Terrain, optional
        Its terrain (its ``alpha`` for the yaw-rate check).

    Returns
    -------
    SanityReport
    """
    notes = (_time_stamps(log), _aliasing(log), _yaw_units(log, vehicle, terrain), _pose_units(log, vehicle),
             _currents(log, vehicle), _voltages(log, vehicle))
    return SanityReport(str(getattr(log, "path", "")), notes)


def require_sane(logs: Sequence[Any], vehicle: Any, terrain: Any = None) -> list[SanityReport]:
    """Check every log and refuse the first one whose answer would be meaningless.

    Parameters
    ----------
    logs : sequence of MeasurementLog
    vehicle : Vehicle
    terrain : Terrain, optional

    Returns
    -------
    list of SanityReport
        One per log (none refused).

    Raises
    ------
    InputError
        Naming the log and the check that refuses it.
    """
    reports = [check_log(L, vehicle, terrain) for L in logs]
    for r in reports:
        for n in r.refused:
            raise InputError(f"{r.file}: {n.check}: {n.text}")
    return reports


__all__ = ["SanityNote", "SanityReport", "check_log", "require_sane", "alias_share", "implied_alpha",
           "ALIAS_FLAG", "ALIAS_REFUSE", "ALPHA_REFUSE", "TRAVEL_REFUSE"]
