"""Smoothing and differentiating measured wheel speeds (the derivative filter of ``compare``).

Wheel accelerations of a real log come from noisy, often quantised speeds (the Husky's are
steps of 1/127 m/s at 6.5 Hz). Finite differences of such a signal are mostly quantisation
noise, so ``smooth_derivative`` uses a **local polynomial (Savitzky-Golay) fit on the actual
sample times**: at every sample a polynomial of degree ``order`` is fitted by least squares
to the samples within the window around it, and its value and slope there are the smoothed
speed and the acceleration. On uniform samples this is exactly the Savitzky-Golay filter; it
also copes with jittered time stamps. Windows never cross a segment boundary (a dropped run
of rows or a time gap); near an end the window is shifted inside the segment (as
``scipy.signal.savgol_filter(mode="interp")``). A segment shorter than the window gives no
estimate: those samples are *excluded*, and counted.

The window is ``max(window_s, min_points samples)``: 0.1 s or 5 samples by default, which is
5 samples (0.1 s) at 50 Hz and 5 samples (0.62 s) on the Husky's 6.5 Hz logs. A quadratic through 5
points leaves a derivative noise of ``q / (sqrt(12) dt sqrt(10))`` for quantisation step
``q``: about 0.03 rad/s^2 on the Husky, well under the 1-6 rad/s^2 of its manoeuvres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import InputError


@dataclass(frozen=True)
class DerivativeFilter:
    """Local polynomial smoothing/differentiation settings.

    Attributes
    ----------
    window_s : float
        Window length [s] (at least ``min_points`` samples are used regardless).
    order : int
        Polynomial degree (2: quadratic).
    min_points : int
        Smallest window in samples (odd).
    """

    window_s: float = 0.1
    order: int = 2
    min_points: int = 5

    def points(self, dt: float) -> int:
        """Window length in samples.

        Parameters
        ----------
        dt : float
            Sample time [s].

        Returns
        -------
        int
            Odd, at least ``min_points`` and ``order + 2``.
        """
        ratio = min(self.window_s / dt, 1e15) if dt > 0 else 0.0  # capped: a window this long fits no log
        n = max(self.min_points, int(round(ratio)) if dt > 0 else self.min_points)
        n = max(n, self.order + 2)
        return n if n % 2 == 1 else n + 1

    def describe(self, dt: float) -> str:
        """One line naming the filter and its window.

        Parameters
        ----------
        dt : float
            Sample time [s].

        Returns
        -------
        str
        """
        n = self.points(dt)
        return (f"local degree-{self.order} polynomial (Savitzky-Golay) fit over {n} samples "
                f"(spanning {(n - 1) * dt:.3g} s at {1 / dt:.3g} Hz)")


@dataclass(frozen=True)
class Smoothed:
    """Result of ``smooth_derivative``.

    Attributes
    ----------
    y : ndarray (N,)
        The smoothed signal (NaN where not valid).
    dy : ndarray (N,)
        Its time derivative [unit of y per s] (NaN where not valid).
    valid : ndarray (N,) of bool
        False where the segment is shorter than the window (no estimate).
    window : int
        Window length in samples.
    """

    y: np.ndarray
    dy: np.ndarray
    valid: np.ndarray
    window: int


def _local_fit(t: np.ndarray, y: np.ndarray, n: int, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Value and slope of the local polynomial fit at each sample of one segment (len >= n)."""
    N = t.size
    half = n // 2
    scale = max(float(np.median(np.abs(np.diff(t)))) * half, 1e-12)
    val, slope = np.empty(N), np.empty(N)
    # in chunks of rows, so that a wide window never needs an (N, n) array at once
    chunk = max(1, _CHUNK_VALUES // (n * (order + 1)))
    for lo in range(0, N, chunk):
        rows = np.arange(lo, min(lo + chunk, N))
        # window start for every sample, shifted inside the segment near its ends
        start = np.clip(rows - half, 0, N - n)
        idx = start[:, None] + np.arange(n)[None, :]  # (rows, n)
        x = (t[idx] - t[rows, None]) / scale  # times relative to the evaluation sample
        V = x[:, :, None] ** np.arange(order + 1)[None, None, :]  # (rows, n, p+1)
        A = np.einsum("nki,nkj->nij", V, V)
        b = np.einsum("nki,nk->ni", V, y[idx])
        c = np.linalg.solve(A, b[..., None])[..., 0]
        val[rows], slope[rows] = c[:, 0], c[:, 1] / scale
    return val, slope


_CHUNK_VALUES = 4_000_000  # floats per chunk of local fits (32 MB)


def require_window_fits(filt: DerivativeFilter, t: np.ndarray, segments: Sequence[tuple[int, int]], where: str = "") -> int:
    """The filter's window in samples, refused when it is longer than every segment.

    Parameters
    ----------
    filt : DerivativeFilter
    t : ndarray (N,)
        Sample times [s].
    segments : sequence of (int, int)
        Contiguous index ranges ``[start, stop)``.
    where : str
        The log's name, for the message.

    Returns
    -------
    int
        The window in samples.

    Raises
    ------
    InputError
        When the window is longer than every segment (then no sample could be
        differentiated, and every later step would work on nothing).
    """
    t = np.asarray(t, float)
    dt = float(np.median(np.diff(t))) if t.size > 1 else math.nan
    n = filt.points(dt)
    seg = max(segments, key=lambda s: s[1] - s[0], default=(0, 0))
    longest = seg[1] - seg[0]
    if longest < n:
        span = f", {float(t[seg[1] - 1] - t[seg[0]]):.3g} s" if longest else ""
        raise InputError(
            f"{where + ': ' if where else ''}the derivative filter window ({filt.window_s:g} s = {n} samples at "
            f"{1 / dt if dt > 0 else math.nan:.3g} Hz) is longer than the longest contiguous stretch of the log "
            f"({longest} samples{span}): no sample can be differentiated; use a shorter `window_s`"
            + (", or a log without gaps and dropped rows" if len(segments) > 1 else ""), param="window_s"
        )
    return n


def smooth_derivative(
    t: np.ndarray, y: np.ndarray, segments: Sequence[tuple[int, int]], filt: DerivativeFilter = DerivativeFilter()
) -> Smoothed:
    """Smoothed signal and its time derivative by local polynomial fits within segments.

    Parameters
    ----------
    t : ndarray (N,)
        Sample times [s], increasing.
    y : ndarray (N,)
        Signal (e.g. wheel speed [rad/s]).
    segments : sequence of (start, stop)
        Contiguous index ranges; windows never cross their boundaries.
    filt : DerivativeFilter
        Window and polynomial degree.

    Returns
    -------
    Smoothed
        ``y`` smoothed, ``dy`` [unit of y per s], ``valid`` mask, window in samples.

    Raises
    ------
    InputError
        When the window is longer than every segment: nothing could be estimated.
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    ys = np.full_like(y, np.nan)
    dys = np.full_like(y, np.nan)
    valid = np.zeros(y.size, bool)
    dt = float(np.median(np.diff(t))) if t.size > 1 else math.nan
    n = filt.points(dt)
    require_window_fits(filt, t, segments)
    for a, b in segments:
        if b - a < n:
            continue
        ys[a:b], dys[a:b] = _local_fit(t[a:b], y[a:b], n, filt.order)
        valid[a:b] = True
    return Smoothed(ys, dys, valid, n)


def quantum(y: np.ndarray, tol: float = 0.01) -> float:
    """The grid step of a quantised signal (``nan`` when it is not on a grid).

    The step is the smallest difference between neighbouring distinct values (ignoring
    differences below 1e-3 of the median, the file's rounding), accepted when
    every such difference is a whole number of steps within ``tol`` of a step (which allows
    the rounding of a file's decimals) and the signal takes few distinct values.

    Parameters
    ----------
    y : array_like (N,)
        The signal (non-finite values ignored).
    tol : float
        Tolerance on the whole-number ratio, in steps.

    Returns
    -------
    float
        The step, in the unit of ``y``, or NaN.
    """
    y = np.asarray(y, float)
    y = y[np.isfinite(y)]
    v = np.unique(y)
    if v.size < 3 or v.size > 0.5 * y.size:
        return math.nan
    d = np.diff(v)
    med = float(np.median(d))
    if med <= 0:
        return math.nan
    q = float(np.min(d[d > 1e-3 * med]))
    k = d / q
    if np.all(np.round(k) >= 1) and np.max(np.abs(k - np.round(k))) < tol:
        return float(np.mean(d[np.round(k) == 1]))
    return math.nan


def noise_level(r: np.ndarray) -> float:
    """The white-noise standard deviation of a residual series.

    A robust (MAD) estimate from second differences, ``d = r[k] - (r[k-1] + r[k+1])/2`` with
    ``var(d) = 1.5 sigma^2``.

    Parameters
    ----------
    r : array_like (N,)
        The series.

    Returns
    -------
    float
        The noise std in the unit of ``r`` (the plain std, or 1, when the estimate is 0).
    """
    r = np.asarray(r, float)
    if r.size < 5:
        return float(np.std(r)) or 1.0
    d = r[1:-1] - 0.5 * (r[:-2] + r[2:])
    mad = float(np.median(np.abs(d - np.median(d))))
    s = 1.4826 * mad / math.sqrt(1.5)
    return s if s > 0 else (float(np.std(r)) or 1.0)


__all__ = ["DerivativeFilter", "Smoothed", "smooth_derivative", "require_window_fits", "quantum", "noise_level"]
