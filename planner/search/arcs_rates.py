"""The rate each chunk of a route is driven at, from per-sample tables of energy per unit
(metre, or radian turning in place) on a geometric grid of rates: the grid, interpolation
on it, and the least-cost choice within the feasible rates (used with the calibrated robot's
effects, where the energy per metre is no longer monotone in the speed; ``arcs`` module
docstring).
"""

from __future__ import annotations

import math

import numpy as np

MIN_SPEED = 0.05  # slowest speed a piece may be planned at [m/s]


#: number of rates of the tables of a model with effects (geometric from MIN_SPEED)
RATE_GRID_N = 40
#: top of the yaw-rate grid of a turn in place with effects [rad/s]
TURN_RATE_MAX = 2.0 * math.pi


def rate_grid(top: float, n: int = RATE_GRID_N) -> np.ndarray:
    """Geometric grid of rates from ``MIN_SPEED`` to ``top``.

    Parameters
    ----------
    top : float
        Highest rate [m/s or rad/s].
    n : int

    Returns
    -------
    ndarray (n,)
    """
    return np.geomspace(MIN_SPEED, max(float(top), 2.0 * MIN_SPEED), n)


def interp_rate(e: np.ndarray, grid: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Each row of ``e`` (values on ``grid``) at its own rate ``v``, linear in log rate.

    Parameters
    ----------
    e : ndarray (N, K)
    grid : ndarray (K,)
        Geometric.
    v : ndarray (N,)
        Rates, clipped to the grid.

    Returns
    -------
    ndarray (N,)
    """
    lr = math.log(grid[1] / grid[0])
    u = np.clip(np.log(np.maximum(v, grid[0]) / grid[0]) / lr, 0.0, len(grid) - 1.0)
    k = np.minimum(u.astype(np.intp), len(grid) - 2)
    f = u - k
    rows = np.arange(len(v))
    return e[rows, k] * (1.0 - f) + e[rows, k + 1] * f


def choose_rates(e: np.ndarray, lo: np.ndarray, hi: np.ndarray, ds: np.ndarray, starts: np.ndarray, grid: np.ndarray, cap: np.ndarray,
                 objective: str, weight_w: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The rate of each chunk that minimises its cost, from per-sample tables.

    Parameters
    ----------
    e : ndarray (N, K)
        Each sample's energy per unit (J/m, or J/rad turning in place) at the rates
        ``grid``.
    lo, hi : ndarray (N,)
        Each sample's feasible rates.
    ds : ndarray (N,)
        Length (or angle) each sample stands for.
    starts : ndarray of int
        First sample of each chunk.
    grid : ndarray (K,)
        Geometric rates.
    cap : ndarray (chunks,)
        Highest rate of each chunk (the speed cap; ``inf`` turning in place).
    objective : str
        ``"time"`` (and ``"length"``): the fastest feasible rate; ``"energy"``: the least
        energy; ``"weighted"``: the least ``E + weight_w T``.
    weight_w : float
        Price of a second [J/s] of the weighted objective.

    Returns
    -------
    rate : ndarray (chunks,)
        1 where infeasible (so that costs stay finite).
    ok : ndarray of bool (chunks,)
        Feasible at some rate.
    """
    lo_c = np.maximum.reduceat(lo, starts)
    top = np.minimum(np.minimum(np.minimum.reduceat(hi, starts), cap), grid[-1])
    ok = top >= np.maximum(lo_c, MIN_SPEED)
    if objective in ("time", "length"):
        return np.where(ok, top, 1.0), ok
    n_of = np.diff(np.append(starts, len(ds)))
    chunk = np.repeat(np.arange(len(starts)), n_of)
    bottom = np.maximum(lo_c, MIN_SPEED)
    Ec = np.add.reduceat(ds[:, None] * e, starts, axis=0)
    # the cost at both ends of the feasible rates: the least cost may lie at either bound,
    # between grid rates (the grid rates inside the bounds alone miss it by up to a step)
    E_top = np.add.reduceat(ds * interp_rate(e, grid, top[chunk]), starts)
    E_bottom = np.add.reduceat(ds * interp_rate(e, grid, bottom[chunk]), starts)
    if objective == "weighted":
        L = np.add.reduceat(ds, starts)
        Ec = Ec + weight_w * L[:, None] / grid[None, :]
        E_top = E_top + weight_w * L / np.where(top > 0, top, 1.0)
        E_bottom = E_bottom + weight_w * L / bottom
    allowed = (grid[None, :] >= lo_c[:, None]) & (grid[None, :] <= top[:, None])
    Em = np.where(allowed, Ec, np.inf)
    k = np.argmin(Em, axis=1)
    rows = np.arange(len(starts))
    best = Em[rows, k]
    # a parabola through the best grid point and its allowed neighbours (in log rate)
    kk = np.clip(k, 1, len(grid) - 2)
    a, b, c = Em[rows, kk - 1], Em[rows, kk], Em[rows, kk + 1]
    with np.errstate(invalid="ignore", divide="ignore"):  # inf - inf where a neighbour is not allowed: not inner
        curv = a - 2.0 * b + c
        inner = (kk == k) & np.isfinite(a) & np.isfinite(c) & (curv > 0)
        du = np.where(inner, np.clip(0.5 * (a - c) / np.where(inner, curv, 1.0), -1.0, 1.0), 0.0)
    lr = math.log(grid[1] / grid[0])
    v = grid[k] * np.exp(du * lr)
    v = np.where(E_top <= best, top, np.clip(v, bottom, top))
    v = np.where((E_bottom < best) & (E_bottom < E_top), bottom, v)
    return np.where(ok, v, 1.0), ok


__all__ = ["rate_grid", "interp_rate", "choose_rates", "RATE_GRID_N", "TURN_RATE_MAX", "MIN_SPEED"]
