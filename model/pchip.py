"""Shape-preserving piecewise-cubic Hermite interpolation (PCHIP, Fritsch & Butland 1984) in
NumPy alone: the polynomial pieces of ``scipy.interpolate.PchipInterpolator``, computed by
the same operations in the same order (so the coefficients are the same to the bit), without
importing ``scipy.interpolate`` (about 0.3 s of start-up, the whole of scipy's share in a
planning run: ``fastpath`` tabulates the friction with these pieces)."""

from __future__ import annotations

import numpy as np

__all__ = ["pchip_pieces"]


def _end_slope(h0: np.ndarray, h1: np.ndarray, m0: np.ndarray, m1: np.ndarray) -> np.ndarray:
    """One-sided three-point slope at an end, kept shape-preserving (Moler, pchiptx.m)."""
    d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    flip = np.sign(d) != np.sign(m0)  # overshoots the data's direction: flat
    steep = (np.sign(m0) != np.sign(m1)) & (np.abs(d) > 3.0 * np.abs(m0))
    d[flip] = 0.0
    d[~flip & steep] = 3.0 * m0[~flip & steep]
    return d


def _slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """PCHIP's node slopes: the weighted harmonic mean of the neighbouring secants, zero where
    they differ in sign or one is flat, one-sided at the ends."""
    xs, ys = x[:, None], y[:, None]
    hk = xs[1:] - xs[:-1]
    mk = (ys[1:] - ys[:-1]) / hk
    dk = np.zeros_like(ys)
    if ys.shape[0] == 2:  # two points: the straight line
        dk[0] = mk
        dk[1] = mk
        return dk[:, 0]
    smk = np.sign(mk)
    flat = (smk[1:] != smk[:-1]) | (mk[1:] == 0) | (mk[:-1] == 0)
    w1 = 2 * hk[1:] + hk[:-1]
    w2 = hk[1:] + 2 * hk[:-1]
    with np.errstate(divide="ignore", invalid="ignore"):  # the divisions by zero are the flat nodes, dropped below
        whmean = (w1 / mk[:-1] + w2 / mk[1:]) / (w1 + w2)
    dk[1:-1][~flat] = 1.0 / whmean[~flat]
    dk[0] = _end_slope(hk[0], hk[1], mk[0], mk[1])
    dk[-1] = _end_slope(hk[-1], hk[-2], mk[-1], mk[-2])
    return dk[:, 0]


def pchip_pieces(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The PCHIP interpolant of ``y(x)`` as polynomial pieces (``PPoly``'s ``x`` and ``c``).

    Parameters
    ----------
    x : ndarray, shape (n,)
        Strictly increasing nodes, n >= 2.
    y : ndarray, shape (n,)
        Real values at the nodes.

    Returns
    -------
    x : ndarray, shape (n,)
        The breakpoints (``x`` as float64).
    c : ndarray, shape (4, n - 1)
        Coefficients: on ``[x[i], x[i+1]]`` the interpolant is
        ``sum(c[m, i] * (t - x[i]) ** (3 - m))``.

    Raises
    ------
    ValueError
        If the shapes differ, there are fewer than two nodes or ``x`` is not strictly
        increasing.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if x.ndim != 1 or y.shape != x.shape or x.size < 2:
        raise ValueError(f"pchip_pieces: x and y must be 1-D of the same length >= 2 (got {x.shape} and {y.shape})")
    dx = np.diff(x)
    if not np.all(dx > 0):
        raise ValueError("pchip_pieces: x must be strictly increasing")
    dydx = _slopes(x, y)
    slope = np.diff(y) / dx
    t = (dydx[:-1] + dydx[1:] - 2 * slope) / dx
    c = np.stack((t / dx, (slope - dydx[:-1]) / dx - t, dydx[:-1], y[:-1]))
    return x, c
