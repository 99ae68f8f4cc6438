"""The ground path through a user's waypoints (``x,y[,heading]``): a cubic spline in chord
length, C2 (interpolating or smoothing), or a cubic Hermite spline along given headings, so
the curvature a profile sees is continuous.

scipy is imported when a spline is built (``import skidsteer.planner`` stays light).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from skidsteer.model.errors import InputError

from .ground_path import GroundPath


def from_waypoints(
    x: Sequence[float],
    y: Sequence[float],
    heading: Sequence[float] | None = None,
    *,
    terrain: str = "vinyl",
    pitch: float = 0.0,
    smoothing: float = 0.0,
    source: str = "waypoints",
    samples_per_span: int = 40,
) -> GroundPath:
    """A smooth path through waypoints.

    Without headings: a parametric cubic spline in chord length, interpolating
    (``smoothing = 0``) or a smoothing spline (``smoothing`` = scipy's ``s``, sum of squared
    distances [m^2]). With headings: a cubic Hermite spline whose tangents follow them.
    Both are C1 or better; the interpolating and smoothing cubic splines are C2, so the
    curvature is continuous.

    Parameters
    ----------
    x, y : sequence (M,)
        Waypoints [m], M >= 2, consecutive points distinct.
    heading : sequence (M,), optional
        Heading at each waypoint [rad].
    terrain : str
        Terrain name of the whole path.
    pitch : float
        Grade of the whole path [rad].
    smoothing : float
        Without headings: 0 interpolates the waypoints; > 0 is scipy's smoothing factor
        ``s`` (sum of squared distances [m^2]).
    source : str
        Where the waypoints came from (file name), named in errors and kept on the path.
    samples_per_span : int
        Spline samples per span between consecutive waypoints, at which the curvature is
        evaluated (the path's curvature knots).

    Returns
    -------
    GroundPath
        Starting at the first waypoint with the spline's initial heading.

    Raises
    ------
    InputError
        Fewer than two waypoints, a non-finite coordinate or heading, coincident
        consecutive waypoints, or a cusp in the spline.
    """
    X = np.asarray(x, float)
    Y = np.asarray(y, float)
    n = X.size
    if n == 0:
        raise InputError(f"{source}: no waypoints (empty path)")
    if n == 1:
        raise InputError(f"{source}: only one waypoint; a path needs at least 2")
    for name, arr in (("x", X), ("y", Y)) + ((("heading", np.asarray(heading, float)),) if heading is not None else ()):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise InputError(f"{source}: waypoint {bad[0]}: {name} is not a finite number")
    chord = np.hypot(np.diff(X), np.diff(Y))
    dup = np.flatnonzero(chord <= 1e-9)
    if dup.size:
        raise InputError(f"{source}: waypoints {dup[0]} and {dup[0] + 1} coincide (zero-length step)")
    u = np.concatenate([[0.0], np.cumsum(chord)])
    uf = np.concatenate([np.linspace(u[k], u[k + 1], samples_per_span, endpoint=False) for k in range(n - 1)] + [[u[-1]]])
    d1, d2, h0 = _spline_derivatives(X, Y, heading, u, uf, smoothing)
    speed = np.hypot(d1[0], d1[1])
    if np.any(speed < 1e-6 * max(1.0, float(np.max(speed)))):
        k = int(np.argmin(speed))
        raise InputError(f"{source}: the path has a cusp near waypoint {np.searchsorted(u, uf[k])} (it stops and turns on the spot)")
    kap = (d1[0] * d2[1] - d1[1] * d2[0]) / speed**3
    s = np.concatenate([[0.0], np.cumsum(np.diff(uf) * (speed[1:] + speed[:-1]) / 2)])
    start = (float(X[0]), float(Y[0]), h0)
    return GroundPath(s, kap, np.array([s[-1]]), (terrain,), np.array([float(pitch)]), start=start, source=source, knot_nodes=False,
                notes=(f"{n} waypoints turned into a cubic spline" + (f" (smoothing {smoothing:g} m^2)" if smoothing else ""),))


def _spline_derivatives(X: np.ndarray, Y: np.ndarray, heading: Any, u: np.ndarray, uf: np.ndarray, smoothing: float) -> tuple[np.ndarray, np.ndarray, float]:
    """First and second derivatives (2, len(uf)) of the waypoints' spline in chord length ``u``
    at ``uf``, and its initial heading [rad]: Hermite along given headings, else a line (two
    points), a quadratic (three, interpolated), a natural cubic or a smoothing cubic."""
    from scipy import interpolate

    n = X.size
    if heading is not None:
        H = np.asarray(heading, float)
        sx = interpolate.CubicHermiteSpline(u, X, np.cos(H))
        sy = interpolate.CubicHermiteSpline(u, Y, np.sin(H))
        return np.stack([sx(uf, 1), sy(uf, 1)]), np.stack([sx(uf, 2), sy(uf, 2)]), float(H[0])
    if n == 2 or (smoothing == 0 and n == 3):
        kind = 1 if n == 2 else 2
        tck, _ = interpolate.splprep([X, Y], u=u, k=kind, s=0)
        d1 = np.asarray(interpolate.splev(uf, tck, der=1))
        d2 = np.asarray(interpolate.splev(uf, tck, der=2)) if kind > 1 else np.zeros_like(d1)
    elif smoothing == 0:
        spl = interpolate.CubicSpline(u, np.stack([X, Y], axis=1), bc_type="natural")
        d1 = spl(uf, 1).T
        d2 = spl(uf, 2).T
    else:
        tck, _ = interpolate.splprep([X, Y], u=u, k=3, s=float(smoothing))
        d1 = np.asarray(interpolate.splev(uf, tck, der=1))
        d2 = np.asarray(interpolate.splev(uf, tck, der=2))
    return d1, d2, math.atan2(d1[1, 0], d1[0, 0])


__all__ = ["from_waypoints"]
