"""The units of a log's columns told from the log itself (``logs``' table): a time in ms,
us or ns or as epoch stamps, wheel speeds in rpm, a heading, pitch or roll in degrees;
converted (a ``Repair``) when the evidence is clear, refused in one line when it is not."""

from __future__ import annotations

import math
from decimal import Decimal, InvalidOperation
from typing import Sequence

import numpy as np

from ..errors import InputError
from .log_format import Repair

RPM = 2.0 * math.pi / 60.0  # rad/s per rpm
DEG = math.pi / 180.0  # rad per degree


_TIME_UNITS = (("s", 1), ("ms", 1_000), ("us", 1_000_000), ("ns", 1_000_000_000))


def time_in_seconds(where: str, cells: Sequence[str], t: np.ndarray, meta: dict[str, str], repairs: list) -> np.ndarray:
    """Column ``t`` in seconds from 0: a time in ms, us or ns (ROS stamps such as
    1700000000020000000) is told by its magnitude and step and converted; an epoch time
    (1973-2286) is shifted to start at 0 with the offset kept as ``meta['time_offset_s']``.
    Exact decimal arithmetic on the cells: a nanosecond epoch does not fit a float64.
    Refuses, in one line, a time that is plausible in none of these units."""
    ok = np.isfinite(t)
    if ok.sum() < 2:
        return t
    tv = t[ok]
    d = np.diff(tv)
    if np.sum(d < 0) > np.sum(d > 0):
        # judged before the unit: a reversed file has no positive step to measure
        raise InputError(
            f"{where}: column 't' decreases in {int(np.sum(d < 0))} of {d.size} steps (from {tv[0]:g} to {tv[-1]:g}): "
            "the rows are in reverse time order (not in time order); sort the file by t"
        )
    if not np.any(d > 0):
        raise InputError(f"{where}: column 't' is {tv[0]:g} in every row: not a time (no step between rows)")
    step = float(np.median(d[d > 0]))

    def plausible(div: int) -> tuple[bool, bool]:
        first, top, dt = tv[0] / div, float(np.max(np.abs(tv))) / div, step / div
        epoch = 1e8 <= first <= 1e10
        return (epoch or top < 1e7) and 1e-5 <= dt < 5.0, epoch  # a wheel log samples faster than 0.2 Hz

    for unit, div in _TIME_UNITS:
        good, epoch = plausible(div)
        if good:
            break
    else:
        j = int(np.flatnonzero(ok)[0])
        raise InputError(
            f"{where}: column 't' starts at {cells[j].strip()} with a median step of {step:g}: not a time in s, ms, us or ns "
            "(expected seconds from the start, or epoch stamps, with a step of 10 us to 5 s)"
        )
    if div == 1 and not epoch:
        return t
    j0 = int(np.flatnonzero(ok)[0])
    try:
        origin = Decimal(cells[j0].strip()) if epoch else Decimal(0)
        out = np.array([float((Decimal(c.strip()) - origin) / div) if k else math.nan for c, k in zip(cells, ok)])
    except InvalidOperation:  # pragma: no cover - the cells parsed as numbers already
        out = (t - (tv[0] if epoch else 0.0)) / div
    what = []
    if div != 1:
        do = np.diff(out[ok])
        dts = float(np.median(do[do > 0]))
        what.append(f"column 't' is in {unit} (median step {dts * div:.6g} {unit} = {dts:.6g} s): divided by {div}")
    if epoch:
        meta["time_offset_s"] = f"{origin / div:.9f}"
        what.append(f"epoch time shifted to start at 0 (offset {meta['time_offset_s']} s kept in the metadata as time_offset_s)")
    repairs.append(Repair("time-unit", "t", int(ok.sum()), "converted", "; ".join(what), ((float(out[ok][0]), float(out[ok][-1])),)))
    return out


def check_wheel_units(where, data, t, vehicle, repairs, line) -> None:
    """Wheel speeds in rpm converted to rad/s when the pose's path (the wheels travel
    60/2pi times farther) or the vehicle's top wheel speed (|omega| beyond 3 x it, but not
    as rpm) says so; refused, naming the line (``line(j)``), when implausible in both."""
    wl, wr = data["omega_l"], data["omega_r"]
    peak = float(max(np.max(np.abs(wl)), np.max(np.abs(wr))))
    r = getattr(vehicle, "r", None)
    omega_max = getattr(vehicle, "omega_max", math.inf) if vehicle is not None else math.inf
    # independent evidence: the pose speed, if logged
    if r and "x" in data and "y" in data and np.isfinite(data["x"]).sum() > 10:
        ok = np.isfinite(data["x"]) & np.isfinite(data["y"])
        path_len = float(np.sum(np.hypot(np.diff(data["x"][ok]), np.diff(data["y"][ok]))))
        wheel_len = float(np.sum(np.abs((wl + wr)[ok][:-1] / 2.0 * r * np.diff(t[ok]))))
        if path_len > 0.5 and wheel_len > 0:
            ratio = wheel_len / path_len
            if 6.0 < ratio < 14.0:
                _convert_rpm(data, t, repairs, f"the wheels travel {ratio:.1f} x the pose's path length (60/2pi = 9.55 for rpm)")
                wl, wr = data["omega_l"], data["omega_r"]
                peak *= RPM
            pose_says = f"; the pose's path makes rpm implausible too (the wheels travel {ratio:.3g} x its length)"
        else:
            pose_says = ""
    else:
        pose_says = None
    limit = 3.0 * omega_max if math.isfinite(omega_max) else 60.0
    if peak > limit:
        if pose_says is None and peak * RPM <= limit:
            why = (f"|omega| reaches {peak:.4g}, more than {limit:.3g} rad/s "
                   f"({'3 x the vehicle top wheel speed' if math.isfinite(omega_max) else 'any wheel of this class'}), "
                   f"and {peak * RPM:.3g} rad/s as rpm")
            _convert_rpm(data, t, repairs, why)
        else:
            col = "omega_l" if np.max(np.abs(wl)) >= np.max(np.abs(wr)) else "omega_r"
            j = int(np.argmax(np.abs(data[col])))
            raise InputError(
                f"{where}: line {line(j)}: column {col!r} = {data[col][j]:g} is implausible in rad/s and in rpm "
                f"(limit {limit:.3g} rad/s){pose_says or ''}"
            )


def _convert_rpm(data, t, repairs, why: str) -> None:
    for c in ("omega_l", "omega_r"):
        data[c] = data[c] * RPM
    repairs.append(Repair(
        "rpm", "omega_l,omega_r", int(t.size), "converted",
        f"wheel speeds are in rpm ({why}): multiplied by 2pi/60 at all {t.size} rows", ((float(t[0]), float(t[-1])),),
    ))


def _wheel_yaw_rate(data, vehicle) -> np.ndarray | None:
    if vehicle is None:
        return None
    return vehicle.r * (data["omega_r"] - data["omega_l"]) / vehicle.B  # alpha = 1 bound on the yaw rate


def check_angles(where, data, t, vehicle, repairs, line) -> None:
    """The unit of the heading (``_check_heading``), then of the pitch and roll
    (``_check_tilt``)."""
    _check_heading(where, data, t, vehicle, repairs, line)
    _check_tilt(where, data, t, repairs, line)


def _heading_in_degrees(h: np.ndarray, t: np.ndarray, data, vehicle) -> str | None | bool:
    """Evidence that a heading exceeding 2 pi is in degrees (a sentence), False when its
    rate says radians (unwrapped over several turns), None when the unit cannot be told."""
    ok = np.isfinite(h)
    hv = h[ok]
    wraps360 = np.sum(np.abs(np.abs(np.diff(hv)) - 360.0) < 30.0)
    if wraps360 > 0:
        return f"{wraps360} wrap jump(s) of 360"
    yaw = _wheel_yaw_rate(data, vehicle)
    if yaw is not None:
        rate = np.gradient(hv, t[ok])
        yw = yaw[ok]
        moving = np.abs(yw) > 0.05
        if moving.sum() > 10:
            # heading rate per wheel yaw rate: alpha^-1 in rad (0.2..1.2), 57.3/alpha in degrees
            s = float(np.sum(rate[moving] * yw[moving]) / np.sum(yw[moving] ** 2))
            if 8.0 < s < 80.0:
                return f"its rate is {s:.1f} x the wheel-speed yaw rate (degrees: 57.3/alpha)"
            if 0.1 < s < 1.5:
                return False
    if float(np.nanmax(np.abs(h))) <= 360.0 + 1e-9:
        return "it stays within +-360 while exceeding 2 pi"
    return None


def _check_heading(where, data, t, vehicle, repairs, line) -> None:
    """A heading beyond 2 pi is converted from degrees when the log's own turning confirms
    it (``_heading_in_degrees``), kept when its rate says radians, refused otherwise."""
    if "heading" not in data or not np.isfinite(data["heading"]).any():
        return
    h = data["heading"]
    peak = float(np.nanmax(np.abs(h)))
    if peak <= 2.0 * math.pi + 0.05:
        return
    evidence = _heading_in_degrees(h, t, data, vehicle)
    if evidence is False:
        return  # radians, unwrapped over several turns: fine
    if evidence is None:
        j = int(np.nanargmax(np.abs(h)))
        raise InputError(f"{where}: line {line(j)}: column 'heading' = {h[j]:g} exceeds 2 pi and its unit cannot be told; give it in rad")
    n = int(np.isfinite(h).sum())
    data["heading"] = h * DEG
    repairs.append(Repair(
        "degrees", "heading", n, "converted",
        f"heading reaches {peak:.4g} > 2 pi and {evidence}: read as degrees, multiplied by pi/180 at {n} rows",
        ((float(t[0]), float(t[-1])),),
    ))


def _check_tilt(where, data, t, repairs, line) -> None:
    """A pitch or roll beyond pi/2 is no slope a wheeled vehicle drives: converted from
    degrees up to 90, refused beyond."""
    for c in ("pitch", "roll"):
        if c in data and np.isfinite(data[c]).any():
            a = data[c]
            peak = float(np.nanmax(np.abs(a)))
            if peak > math.pi / 2:
                j = int(np.nanargmax(np.abs(a)))
                if peak <= 90.0:
                    n = int(np.isfinite(a).sum())
                    data[c] = a * DEG
                    repairs.append(Repair(
                        "degrees", c, n, "converted",
                        f"{c} reaches {peak:.4g}, more than pi/2 rad (no wheeled vehicle drives that slope): read as degrees, multiplied by pi/180 at {n} rows",
                        ((float(t[0]), float(t[-1])),),
                    ))
                else:
                    raise InputError(f"{where}: line {line(j)}: column {c!r} = {a[j]:g} is not an angle in rad or degrees")
