"""Traction on grades: the steepest grade the tyres can hold on a terrain, and the samples of
a route or trajectory beyond it. A limit of the ground, not of a motor: the planner's edge
tables and ``check`` both read it from here."""

from __future__ import annotations

from typing import Any, Iterable

import numpy as np

from .limits import Violation


def traction_grade(terrain: Any) -> float:
    """The steepest grade the tyres can hold on a terrain, ``tan p = mu + c_rr`` [-].

    Beyond it the ground's friction cannot hold the vehicle on the slope whatever the
    motors do (downhill, the least strict direction: friction ``mu N`` and rolling
    resistance ``c_rr N`` both oppose the slope's pull ``N tan p``); the steady model's
    gravity is a torque load and has no such limit of its own. The one rule of traction on
    grades: the planner's tables (``local.EdgeTables.drivable_grade``) and ``check``
    (:func:`traction_violations`) both use it.

    Parameters
    ----------
    terrain : Terrain
        Its ``mu`` and ``c_rr``.

    Returns
    -------
    float
        ``tan`` of the steepest holdable grade.
    """
    return float(terrain.mu) + float(terrain.c_rr)


def traction_violations(pitch: Any, terrains: Any, at: Iterable[float] | None = None, rtol: float = 1e-9) -> list[Violation]:
    """The grades beyond the traction of the terrain under them (:func:`traction_grade`).

    Parameters
    ----------
    pitch : array_like (N,)
        Grade along the heading [rad].
    terrains : Terrain or sequence of Terrain (N,)
        The terrain under each sample.
    at : array_like (N,), optional
        Labels of the samples (time [s], arc length [m], heading change [rad]).
    rtol : float
        Relative tolerance on the limit.

    Returns
    -------
    list of Violation
        At most one per terrain, at its steepest sample: ``motor`` ``"both"``, ``quantity``
        ``"grade"``, ``required`` ``|tan p|`` and ``limit`` ``mu + c_rr`` (unit ``"1"``).
    """
    th = np.atleast_1d(np.asarray(pitch, float))
    terr = list(terrains) if isinstance(terrains, (list, tuple)) else [terrains] * th.size
    if len(terr) == 1 and th.size > 1:
        terr = terr * th.size
    need = np.abs(np.tan(th))
    lim = np.array([traction_grade(t) for t in terr], float)
    bad = need > lim * (1 + rtol)
    if not bad.any():
        return []
    at_arr = None if at is None else np.atleast_1d(np.asarray(list(at) if not isinstance(at, np.ndarray) else at, float))
    out = []
    names = np.array([t.name for t in terr], dtype=object)
    for name in dict.fromkeys(names[bad]):
        idx = np.flatnonzero(bad & (names == name))
        k = int(idx[np.argmax(need[idx])])
        out.append(Violation("both", "grade", float(need[k]), float(lim[k]), None if at_arr is None else float(at_arr[k]), None, "1"))
    return out


__all__ = ["traction_grade", "traction_violations"]
