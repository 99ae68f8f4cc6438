"""Sampled trajectories as a user's file gives them: the unit of a heading column, and
positions smoothed to their own resolution before they are differentiated.

**Headings.** A heading column is radians by the file formats, but a file written in
degrees is common and reads as a robot spinning 57 times too fast. :func:`heading_radians`
tells the unit from the data itself, and converts (with a note) or refuses:

- the course: where the positions move and turn, the heading turns with the direction of
  travel (up to sideslip, modulo pi for driving backwards, whatever offset its frame has):
  whichever unit makes it turn one radian per radian of course is the file's;
- the steps: a heading read in radians may not turn faster than the vehicle can
  (``yaw_rate_max``), nor jump by 360 at a wrap;
- the range: beyond 2 pi with nothing else to tell, a heading within +-360 is degrees and
  one beyond is refused (its unit cannot be told).

**Noisy samples.** Differentiating an interpolating spline twice amplifies the positions'
noise by about ``sqrt(6) sigma / dt^2``: positions rounded to 1 mm at 100 Hz (sigma = 0.29
mm) give accelerations of 7 m/s^2 and powers of 1e7 W. :func:`smooth_samples` fits a quintic
smoothing spline whose residual rms is the samples' noise ``sigma`` (``s = N sigma^2``,
scipy ``UnivariateSpline``), with ``sigma`` estimated from the data: the larger of the
quantisation (the samples' resolution ``q``, decimal or the step of a lattice such as
encoder ticks, in the file's own unit: a heading in degrees to 0.01 has ``q`` = 0.01 deg;
``sigma = q / sqrt(12)``) and a robust estimate from the 4th differences (MAD, white-noise
variance ``70 sigma^2``; it underestimates a regular rounding pattern, hence the first). It is applied
only where an interpolating spline's acceleration noise exceeds ``ACCEL_TOLERANCE`` (exact
samples are left exactly as given).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from skidsteer.model.errors import InputError

#: acceleration noise [m/s^2] (or [rad/s^2] for a heading) an interpolating spline may
#: carry before the samples are smoothed: well under any manoeuvre's (0.01 g)
ACCEL_TOLERANCE = 1e-3 * 9.81
#: samples a smoothing fit needs (a quintic spline and the 4th differences)
MIN_SMOOTH_SAMPLES = 12


@dataclass(frozen=True)
class Smoothed:
    """Samples smoothed to their resolution.

    Attributes
    ----------
    values : ndarray (N,)
        The smoothed values at the sample times (the input itself when not smoothed).
    sigma : float
        The noise estimated (the units of the values).
    quantum : float
        The decimal resolution found (0: none, full precision).
    smoothed : bool
        Whether a smoothing fit replaced the samples.
    """

    values: np.ndarray
    sigma: float
    quantum: float
    smoothed: bool


def quantum(a: np.ndarray) -> float:
    """The resolution of samples (0 when they have none).

    The larger of: the largest ``10^-d`` (d = 0..9) every value is a whole multiple of,
    within the float's own rounding, and the step of a lattice every value lies on (encoder
    ticks in metres: every gap between distinct values a whole number of the smallest gap).

    Parameters
    ----------
    a : ndarray
        Values.

    Returns
    -------
    float
    """
    a = np.asarray(a, float)
    decimal = 0.0
    for d in range(10):
        q = 10.0 ** -d
        # a decimal printed to d places: a whole multiple of q up to the float's own rounding
        if np.all(np.abs(a / q - np.round(a / q)) <= 64.0 * np.finfo(float).eps * np.maximum(np.abs(a) / q, 1.0)):
            decimal = q
            break
    return max(decimal, _lattice_step(a))


def _lattice_step(a: np.ndarray) -> float:
    """The step of a lattice the values lie on, 0 for none (or too few distinct values)."""
    u = np.unique(a[np.isfinite(a)])
    if u.size < 8:
        return 0.0
    d = np.diff(u)
    q = float(d.min())
    scale = float(np.max(np.abs(u)))
    if not q > 1e-9 * max(scale, 1e-300):
        return 0.0
    m = d / q
    return q if np.all(np.abs(m - np.round(m)) <= 1e-6 * np.maximum(m, 1.0)) else 0.0


def noise_sigma(a: np.ndarray) -> float:
    """Robust white-noise level of samples from their 4th differences.

    Parameters
    ----------
    a : ndarray (N,)
        Values at (near) uniform steps.

    Returns
    -------
    float
        ``1.4826 MAD(diff4) / sqrt(70)`` (0 for fewer than 6 samples).
    """
    a = np.asarray(a, float)
    if a.size < 6:
        return 0.0
    d = np.diff(a, 4)
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / math.sqrt(70.0))


def smooth_samples(t: np.ndarray, a: np.ndarray, resolution: float | None = None) -> Smoothed:
    """Samples smoothed to their own resolution (see the module docstring).

    Parameters
    ----------
    t : ndarray (N,)
        Increasing times [s].
    a : ndarray (N,)
        Values (positions [m], an unwrapped heading [rad]).
    resolution : float, optional
        Their quantisation step in the values' unit, when the file's own unit differs (a
        heading written in degrees to 0.01: 0.01 pi/180 rad); else found by :func:`quantum`.

    Returns
    -------
    Smoothed
    """
    from scipy.interpolate import UnivariateSpline

    t = np.asarray(t, float)
    a = np.asarray(a, float)
    if a.size < MIN_SMOOTH_SAMPLES:
        return Smoothed(a, 0.0, 0.0, False)
    q = quantum(a) if resolution is None else float(resolution)
    sigma = max(q / math.sqrt(12.0), noise_sigma(a))
    dt = float(np.median(np.diff(t)))
    if not (dt > 0 and math.sqrt(6.0) * sigma / dt**2 > ACCEL_TOLERANCE):
        return Smoothed(a, sigma, q, False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # FITPACK's knot warnings: the fit is still within s
        fit = UnivariateSpline(t, a, k=5, s=a.size * sigma**2)(t)
    return Smoothed(np.asarray(fit, float), sigma, q, True)


def smoothing_note(name: str, sm: Smoothed, unit: str = "m") -> str:
    """The check's note for a smoothed column.

    Parameters
    ----------
    name : str
        The column.
    sm : Smoothed
        Its smoothing.
    unit : str
        Its unit.

    Returns
    -------
    str
    """
    res = f"resolution {sm.quantum:g} {unit}, " if sm.quantum else ""
    return (f"{name} smoothed to its noise before differentiating ({res}sigma {sm.sigma:.3g} {unit}: "
            f"quintic smoothing spline, residual rms = sigma)")


def _turn_ratio(h: np.ndarray, course: np.ndarray) -> float:
    """How fast a heading [rad] turns per radian of course turned (least squares slope):
    1 when they agree, whatever constant offset the heading's frame has."""
    cu = np.unwrap(2.0 * course) / 2.0  # modulo pi: driving backwards flips the course
    hu = np.unwrap(h)
    c0, h0 = cu - cu.mean(), hu - hu.mean()
    return float(np.dot(c0, h0) / np.dot(c0, c0))


def _course(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The direction of travel at the samples that move (index, angle), None if too few."""
    dx, dy = np.gradient(x), np.gradient(y)
    step = np.hypot(dx, dy)
    if not step.size or float(np.max(step)) <= 0:
        return None
    moving = np.flatnonzero(step > 0.2 * float(np.median(step[step > 0])))
    if moving.size < 5:
        return None
    return moving, np.arctan2(dy[moving], dx[moving])


def heading_radians(h: np.ndarray, x: np.ndarray, y: np.ndarray, t: np.ndarray | None = None, *,
                    yaw_rate_max: float | None = None, source: str = "trajectory") -> tuple[np.ndarray, str | None]:
    """A heading column in radians, converted from degrees where the data says so.

    Parameters
    ----------
    h : ndarray (N,)
        The heading column as read.
    x, y : ndarray (N,)
        Positions [m] (the course).
    t : ndarray (N,), optional
        Times [s] (the heading's rate).
    yaw_rate_max : float, optional
        The vehicle's top yaw rate [rad/s].
    source : str
        The file, for messages.

    Returns
    -------
    heading : ndarray (N,)
        [rad].
    note : str or None
        What was converted and why (None when the column is radians).

    Raises
    ------
    InputError
        A heading whose unit cannot be told (beyond +-360 and not radians by the course or
        the rate), or that no unit makes plausible.
    """
    h = np.asarray(h, float)
    deg = h * (math.pi / 180.0)
    peak = float(np.max(np.abs(h))) if h.size else 0.0
    course = _course(np.asarray(x, float), np.asarray(y, float))
    if course is not None and np.ptp(np.unwrap(2.0 * course[1]) / 2.0) > 0.2:
        # the course turns: the heading turns with it, one radian per radian in its unit
        idx, c = course
        s_rad, s_deg = _turn_ratio(h[idx], c), _turn_ratio(deg[idx], c)
        if abs(s_deg - 1.0) < 0.3 and abs(s_rad - 1.0) > 0.5:
            return deg, (f"heading read as degrees: read so it turns {s_deg:.2f} rad per radian of the direction of travel, "
                         f"read as radians {s_rad:.3g}; multiplied by pi/180")
        if abs(s_rad - 1.0) < 0.3 and abs(s_deg - 1.0) > 0.5:
            return h, None
    if t is not None and yaw_rate_max and h.size >= 3:
        dt = np.diff(np.asarray(t, float))
        rate_rad = float(np.max(np.abs(np.diff(np.unwrap(h)) / dt)))
        rate_deg = float(np.max(np.abs(np.diff(np.unwrap(deg)) / dt)))
        if rate_rad > 1.5 * yaw_rate_max and rate_deg <= 1.5 * yaw_rate_max:
            return deg, (f"heading read as degrees: in radians it would turn at {rate_rad:.3g} rad/s, beyond the vehicle's "
                         f"{yaw_rate_max:.3g} rad/s, in degrees at {rate_deg:.3g} rad/s; multiplied by pi/180")
    if peak <= 2.0 * math.pi + 0.05:
        return h, None
    jumps = int(np.sum(np.abs(np.abs(np.diff(h)) - 360.0) < 30.0))
    if jumps or peak <= 360.0 + 1e-9:
        why = f"{jumps} wrap jump(s) of 360" if jumps else "it stays within +-360 while exceeding 2 pi"
        return deg, f"heading read as degrees: it reaches {peak:.4g} > 2 pi and {why}; multiplied by pi/180"
    raise InputError(f"{source}: column 'heading' reaches {peak:g}, beyond 2 pi and 360, and neither the course nor the "
                     "turning rate tells its unit; give it in rad")


__all__ = ["ACCEL_TOLERANCE", "MIN_SMOOTH_SAMPLES", "Smoothed", "quantum", "noise_sigma", "smooth_samples",
           "smoothing_note", "heading_radians"]
