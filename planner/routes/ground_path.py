"""The ground path a velocity profile runs along: geometric curvature over arc length, with
the terrain and grade under each point.

A :class:`GroundPath` is what the vehicle's centre follows on the ground. Its curvature is the
*geometric* curvature ``kappa = yaw rate / speed`` [1/m]; the wheels see the *commanded*
(differential-drive) curvature ``alpha * kappa`` by the chapter's eq (3), with the expansion
factor ``alpha`` of the terrain under that point.

Built from constant-curvature pieces (the planner's segments, :func:`from_pieces`): they meet
with curvature jumps, which no vehicle can follow at non-zero speed (the wheel speeds would
have to jump), so the pieces are joined by linear curvature ramps of length ``transition_m``
centred on each junction (the moving average of the piecewise-constant curvature, a
clothoid-like transition); this keeps the profile independent of the node count. A plan's
JSON becomes pieces in ``ground_path_plan``, waypoints a spline in ``ground_path_waypoints``,
a file a path in ``ground_path_files``.

Curvature is stored as a piecewise-linear function of arc length (knots ``s_knots``,
values ``kappa_knots``); terrain and pitch are piecewise constant over ``zone_ends``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Iterable, Sequence

import numpy as np

from skidsteer.model.errors import InputError
from skidsteer.model.kinematics import arc_pose

DEFAULT_TRANSITION_M = 0.2  # curvature ramp between constant-curvature pieces [m]
MIN_LENGTH_M = 1e-3  # a path shorter than 1 mm is not profiled (the NLP gets ill-posed or stalls below ~0.1 mm)
MAX_PITCH_RAD = 1.0  # grades beyond ~57 deg are not a ground vehicle's (and mostly unit mistakes)


@dataclass(frozen=True)
class PathGrid:
    """A path sampled at ``N`` nodes (what the optimiser and the checker use).

    Attributes
    ----------
    s : ndarray (N,)
        Arc length [m], strictly increasing from 0.
    curvature : ndarray (N,)
        Geometric curvature [1/m], signed (positive turns left).
    terrain : tuple of str (N,)
        Terrain name under each node.
    pitch : ndarray (N,)
        Grade along the heading [rad], nose-up positive.
    x, y, heading : ndarray (N,)
        Pose of each node [m, m, rad] (for plots).
    """

    s: np.ndarray
    curvature: np.ndarray
    terrain: tuple[str, ...]
    pitch: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray

    @property
    def n(self) -> int:
        """Number of nodes."""
        return int(self.s.size)

    @property
    def length(self) -> float:
        """Length of the path [m]."""
        return float(self.s[-1])


@dataclass(frozen=True)
class GroundPath:
    """A planar path over arc length.

    Attributes
    ----------
    s_knots, kappa_knots : ndarray (K,)
        Piecewise-linear geometric curvature [1/m] against arc length [m].
    zone_ends : ndarray (Z,)
        Arc length [m] where each terrain/pitch zone ends (last = total length).
    zone_terrain : tuple of str (Z,)
    zone_pitch : ndarray (Z,)
        Grade of each zone [rad].
    start : (x, y, heading)
        Initial pose [m, m, rad].
    source : str
        Where the path came from (file name, ``plan``), for messages.
    notes : tuple of str
        What was done to the input (ramps, skipped point turns), shown to the user.
    pitch_s, pitch_values : ndarray (P,), optional
        The grade [rad] along the path sampled densely from a map (piecewise linear in
        arc length [m]); when given it replaces the zones' pitch (:func:`with_map`).
    """

    s_knots: np.ndarray
    kappa_knots: np.ndarray
    zone_ends: np.ndarray
    zone_terrain: tuple[str, ...]
    zone_pitch: np.ndarray
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str = ""
    notes: tuple[str, ...] = field(default=())
    pitch_s: np.ndarray | None = None
    pitch_values: np.ndarray | None = None
    knot_nodes: bool = True  # False: the knots sample a smooth curve (a spline), not breakpoints
    stops: tuple[float, ...] = ()  # arc lengths [m] where the vehicle stops (turn in place, reversing)

    def __post_init__(self) -> None:
        src = self.source or "path"
        if self.s_knots.ndim != 1 or self.kappa_knots.shape != self.s_knots.shape:
            raise InputError(f"{src}: {self.s_knots.size} curvature knots (s) but {self.kappa_knots.size} curvature values")
        if self.s_knots.size < 2 or not np.all(np.isfinite(self.s_knots)) or not self.length > MIN_LENGTH_M:
            raise InputError(f"{src}: the path has zero length (or shorter than {MIN_LENGTH_M:g} m): nothing to profile")
        if not (np.all(np.isfinite(self.kappa_knots)) and np.all(np.diff(self.s_knots) >= 0)):
            raise InputError(f"{src}: curvature is not finite along the path (or its knots do not increase)")
        if abs(float(self.s_knots[0])) > 1e-12:
            raise InputError(f"{src}: the curvature knots must start at s = 0 m, not {float(self.s_knots[0]):g}")
        if self.zone_ends.size == 0 or len(self.zone_terrain) != self.zone_ends.size or self.zone_pitch.shape != self.zone_ends.shape:
            raise InputError(f"{src}: {self.zone_ends.size} zone ends, {len(self.zone_terrain)} terrains, {self.zone_pitch.size} pitches: they must match")
        if not (np.all(np.isfinite(self.zone_pitch)) and np.all(np.abs(self.zone_pitch) < MAX_PITCH_RAD)):
            raise InputError(f"{src}: a zone pitch is not a grade in (-{MAX_PITCH_RAD:g}, {MAX_PITCH_RAD:g}) rad")
        if any(not (0.0 < float(x) < self.length) for x in self.stops):
            raise InputError(f"{src}: a stop must lie inside the path (0 < s < {self.length:g} m)")
        if self.pitch_s is not None:
            ps, pv = np.asarray(self.pitch_s, float), np.asarray(self.pitch_values, float)
            if ps.shape != pv.shape or ps.size < 2 or not (np.all(np.isfinite(pv)) and np.all(np.diff(ps) > 0)):
                raise InputError(f"{src}: the pitch profile must be increasing s with one finite pitch each")
            if np.any(np.abs(pv) >= MAX_PITCH_RAD):
                raise InputError(f"{src}: the pitch profile has a grade beyond {MAX_PITCH_RAD:g} rad")

    @property
    def length(self) -> float:
        """Length of the path [m]."""
        return float(self.s_knots[-1])

    def curvature(self, s: Any) -> np.ndarray:
        """Geometric curvature at arc lengths ``s``.

        Parameters
        ----------
        s : float or array
            Arc lengths [m] along the path.

        Returns
        -------
        array
            Curvature [1/m] (left positive), linear between the knots.
        """
        return np.interp(np.asarray(s, float), self.s_knots, self.kappa_knots)

    def curvature_slope(self, s: Any, toward: Any = None) -> np.ndarray:
        """d kappa / ds at ``s``: the knot segment containing it.

        Parameters
        ----------
        s : float or array
            Arc lengths [m] along the path.
        toward : float or array, optional
            At a knot, take the segment on this side of ``s`` (default the right).

        Returns
        -------
        array
            [1/m^2].
        """
        s = np.asarray(s, float)
        probe = s if toward is None else s + 1e-9 * np.sign(np.asarray(toward, float) - s)
        k = np.clip(np.searchsorted(self.s_knots, probe, side="right") - 1, 0, self.s_knots.size - 2)
        ds = np.diff(self.s_knots)[k]
        dk = np.diff(self.kappa_knots)[k]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(ds > 0, dk / np.where(ds > 0, ds, 1.0), 0.0)

    def zone_index(self, s: Any) -> np.ndarray:
        """Index of the zone containing each arc length (a zone end belongs to its zone).

        Parameters
        ----------
        s : float or array
            Arc length [m].

        Returns
        -------
        array of int
        """
        idx = np.searchsorted(self.zone_ends, np.asarray(s, float), side="left")
        return np.clip(idx, 0, len(self.zone_ends) - 1)

    def pitch(self, s: Any) -> np.ndarray:
        """Grade at arc lengths ``s``: the map's (``pitch_s``) or the zone's.

        Parameters
        ----------
        s : float or array
            Arc lengths [m] along the path.

        Returns
        -------
        array
            Pitch [rad], nose-up positive.
        """
        s = np.asarray(s, float)
        if self.pitch_s is not None:
            return np.interp(s, self.pitch_s, self.pitch_values)
        return self.zone_pitch[self.zone_index(s)].astype(float)

    def terrain_at(self, s: Any) -> tuple[str, ...]:
        """Terrain name under each arc length ``s`` (a zone end belongs to its zone).

        Parameters
        ----------
        s : float or array
            Arc lengths [m] along the path.

        Returns
        -------
        tuple of str
        """
        return tuple(self.zone_terrain[k] for k in np.atleast_1d(self.zone_index(s)))

    def breakpoints(self) -> np.ndarray:
        """Arc lengths [m] where the curvature's slope or the terrain/zone changes: nodes
        of a profile must sit here (between them everything is linear or constant)."""
        knots = self.s_knots if self.knot_nodes else np.zeros(0)
        return np.unique(np.concatenate([knots, self.zone_ends, np.asarray(self.stops, float), [0.0, self.length]]))

    def node_positions(self, n: int, extra: Sequence[float] = ()) -> np.ndarray:
        """``n`` equally spaced arc lengths plus every breakpoint and ``extra``.

        Positions closer than 1e-9 of the length are merged.

        Parameters
        ----------
        n : int
        extra : sequence of float
            More arc lengths [m] to include.

        Returns
        -------
        array
            Increasing arc lengths [m] from 0 to the length.
        """
        s = np.unique(np.concatenate([np.linspace(0.0, self.length, int(n)), self.breakpoints(), np.asarray(extra, float)]))
        s = s[(s >= 0) & (s <= self.length)]
        keep = np.concatenate([[True], np.diff(s) > 1e-9 * max(self.length, 1e-3)])
        s = s[keep]
        s[-1] = self.length
        return s

    def grid(self, n: int, extra: Sequence[float] = ()) -> PathGrid:
        """The path sampled at nodes (what the optimiser and the checker use).

        ``n`` equally spaced nodes (``n >= 3``), plus its breakpoints (curvature knots,
        terrain/grade zone ends) and ``extra`` arc lengths [m].

        Parameters
        ----------
        n : int
        extra : sequence of float

        Returns
        -------
        PathGrid

        Raises
        ------
        InputError
            ``n < 3`` or not a whole number (``param="n"``).
        """
        if int(n) != n or n < 3:
            raise InputError(f"nodes {n}: need at least 3 nodes", param="nodes")
        s = self.node_positions(int(n), extra)
        kap = self.curvature(s)
        x, y, h = _integrate(self, s)
        return PathGrid(s, kap, self.terrain_at(s), self.pitch(s), x, y, h)

    def poses(self, s: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Poses at arc lengths ``s``.

        Parameters
        ----------
        s : float or array
            Arc lengths [m] along the path.

        Returns
        -------
        x, y, heading : array
            [m, m, rad].
        """
        return _integrate(self, np.asarray(s, float))

    def default_nodes(self, spacing_m: float = 0.05, lo: int = 50, hi: int = 400) -> int:
        """A node count from the length: one node per ``spacing_m`` within [lo, hi].

        Parameters
        ----------
        spacing_m : float
            [m].
        lo, hi : int
            Bounds of the count.

        Returns
        -------
        int
        """
        return int(min(hi, max(lo, math.ceil(self.length / spacing_m) + 1)))

    def to_dict(self) -> dict[str, Any]:
        """The path as a JSON-ready dict (``path_from_dict`` reads it back)."""
        return {
            "source": self.source,
            "length_m": self.length,
            "start": list(self.start),
            "s_knots_m": self.s_knots,
            "curvature_knots_per_m": self.kappa_knots,
            "zones": [
                {"end_m": float(e), "terrain": t, "pitch_rad": float(p)}
                for e, t, p in zip(self.zone_ends, self.zone_terrain, self.zone_pitch)
            ],
            "notes": list(self.notes),
            "knot_nodes": self.knot_nodes,
            "stops_m": list(self.stops),
        } | ({"pitch_profile": {"s_m": self.pitch_s, "pitch_rad": self.pitch_values}} if self.pitch_s is not None else {})


def _integrate(path: GroundPath, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pose along the path: each interval of a fine grid driven as a circular arc
    (:func:`~skidsteer.model.kinematics.arc_pose`) with the interval's exact heading change."""
    # the knots are in the grid, so the heading (integral of a piecewise-linear curvature) is
    # exact; the position is exact on constant-curvature stretches (arcs, straights)
    fine = np.union1d(np.union1d(np.linspace(0.0, path.length, 2001), s), path.s_knots)
    k = path.curvature(fine)
    ds = np.diff(fine)
    turn = ds * (k[1:] + k[:-1]) / 2
    h = path.start[2] + np.concatenate([[0.0], np.cumsum(turn)])
    dx, dy, _ = arc_pose(0.0, 0.0, h[:-1], ds, turn)
    x = path.start[0] + np.concatenate([[0.0], np.cumsum(dx)])
    y = path.start[1] + np.concatenate([[0.0], np.cumsum(dy)])
    return np.interp(s, fine, x), np.interp(s, fine, y), np.interp(s, fine, h)


def with_map(path: GroundPath, tmap: Any, spacing_m: float = 0.01) -> GroundPath:
    """The path with the map's grade and terrain under it (not a segment's mean).

    The pose along the path (integrated from its curvature and start pose) is looked up in
    the map: the grade along the heading every ``spacing_m`` metres and at every curvature
    knot (``pitch_s``, ``pitch_values``, piecewise linear), and the terrain zones, whose ends
    are located by bisection to 1e-5 m.

    Parameters
    ----------
    path : GroundPath
    tmap : TerrainMap
    spacing_m : float
        Grade sample spacing [m].

    Returns
    -------
    GroundPath
    """
    L = path.length
    n = max(2, int(math.ceil(L / spacing_m)) + 1)
    s = np.union1d(np.linspace(0.0, L, n), path.s_knots)
    x, y, h = _integrate(path, s)
    pitch = np.asarray(tmap.pitch(x, y, h), float)
    tid = np.asarray(tmap.terrain_index(x, y), int)
    change = np.flatnonzero(np.diff(tid) != 0)
    ends = []
    for k in change:
        a, b = float(s[k]), float(s[k + 1])
        while b - a > 1e-5:
            m = 0.5 * (a + b)
            xm, ym, _ = _integrate(path, np.array([m]))
            if int(np.asarray(tmap.terrain_index(xm, ym)).ravel()[0]) == tid[k]:
                a = m
            else:
                b = m
        ends.append(0.5 * (a + b))
    zone_ends = np.array(ends + [L], float)
    zone_tid = [int(tid[0])] + [int(tid[k + 1]) for k in change]
    names = tuple(tmap.terrains[k].name for k in zone_tid)
    z = np.searchsorted(zone_ends, s, side="left").clip(0, len(zone_ends) - 1)
    zone_pitch = np.array([float(np.mean(pitch[z == k])) if np.any(z == k) else 0.0 for k in range(len(zone_ends))])
    note = f"grade and terrain from map {getattr(tmap, 'name', '?')!r} along the path (every {spacing_m:g} m)"
    return replace(path, zone_ends=zone_ends, zone_terrain=names, zone_pitch=zone_pitch, pitch_s=s, pitch_values=pitch, notes=tuple(path.notes) + (note,))


def from_pieces(
    lengths: Sequence[float],
    curvatures: Sequence[float],
    terrains: Sequence[str] | str = "vinyl",
    pitches: Sequence[float] | float = 0.0,
    *,
    start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    transition_m: float = DEFAULT_TRANSITION_M,
    source: str = "pieces",
    notes: Iterable[str] = (),
) -> GroundPath:
    """A path of constant-curvature pieces joined by curvature ramps.

    Parameters
    ----------
    lengths : sequence (K,)
        Length of each piece [m], > 0.
    curvatures : sequence (K,)
        Geometric curvature of each piece [1/m] (0 straight, positive left).
    terrains, pitches : sequence (K,) or scalar
        Terrain name and grade [rad] of each piece.
    start : (float, float, float)
        Initial pose (x [m], y [m], heading [rad]).
    transition_m : float
        Length of the linear curvature ramp centred on each junction [m] (0: jumps kept,
        which makes the optimal profile depend on the node count).
    source : str
        Where the path came from (file name, ``plan``), named in errors and kept on the path.
    notes : iterable of str
        What was done to the input, kept on the path (a note on the ramps is added when
        ``transition_m > 0``).

    Returns
    -------
    GroundPath

    Raises
    ------
    InputError
        No pieces, mismatched lengths, a non-positive or non-finite length, a non-finite
        curvature or pitch, or a negative ``transition_m``.
    """
    L = np.asarray(lengths, float)
    kap = np.asarray(curvatures, float)
    if L.size == 0:
        raise InputError(f"{source}: the path has no pieces")
    if L.shape != kap.shape:
        raise InputError(f"{source}: {L.size} lengths but {kap.size} curvatures")
    for k, (l, c) in enumerate(zip(L, kap)):
        if not (math.isfinite(l) and l > 0):
            raise InputError(f"{source}: piece {k}: length {l} must be a positive number of metres")
        if not math.isfinite(c):
            raise InputError(f"{source}: piece {k}: curvature {c} is not finite (point turns cannot be profiled over arc length)")
    terr = (terrains,) * L.size if isinstance(terrains, str) else tuple(str(t) for t in terrains)
    pit = np.broadcast_to(np.asarray(pitches, float), L.shape).copy()
    if len(terr) != L.size:
        raise InputError(f"{source}: {L.size} pieces but {len(terr)} terrain names")
    if not np.all(np.isfinite(pit)):
        raise InputError(f"{source}: a pitch is not finite")
    ends = np.cumsum(L)
    total = float(ends[-1])
    ell = float(transition_m)
    if not (math.isfinite(ell) and ell >= 0):
        raise InputError(f"transition length {transition_m} must be >= 0 m")
    bounds = ends[:-1]
    if ell == 0 or bounds.size == 0:
        # exact jumps: duplicate knots (np.interp takes the right value at a duplicate)
        sk = np.concatenate([[0.0], np.repeat(bounds, 2), [total]])
        kk = np.repeat(kap, 2)
    else:
        # moving average of width ell: piecewise linear with knots at each junction +- ell/2
        cand = np.concatenate([[0.0, total], bounds - ell / 2, bounds + ell / 2])
        sk = np.unique(np.clip(cand, 0.0, total))
        kk = _moving_average(sk, np.concatenate([[0.0], ends]), kap, ell)
        notes = tuple(notes) + (f"curvature jumps between pieces replaced by {ell:g} m linear ramps",)
    return GroundPath(sk, kk, ends, terr, pit, start=start, source=source, notes=tuple(notes))


def _moving_average(s: np.ndarray, edges: np.ndarray, kap: np.ndarray, ell: float) -> np.ndarray:
    """(1/ell) * integral of the piecewise-constant curvature over [s - ell/2, s + ell/2],
    the curvature extended as constant beyond both ends."""

    def theta(u: np.ndarray) -> np.ndarray:  # cumulative heading change, extended linearly
        out = np.zeros_like(u)
        for a, b, c in zip(edges[:-1], edges[1:], kap):
            out += c * (np.clip(u, a, b) - a)
        out += kap[0] * np.minimum(u - edges[0], 0.0) + kap[-1] * np.maximum(u - edges[-1], 0.0)
        return out

    return (theta(s + ell / 2) - theta(s - ell / 2)) / ell


__all__ = ["GroundPath", "PathGrid", "DEFAULT_TRANSITION_M", "MIN_LENGTH_M", "MAX_PITCH_RAD", "from_pieces", "with_map"]
