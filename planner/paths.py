"""Paths for velocity profiles: geometric curvature over arc length, with the terrain and
grade under each point.

A :class:`GroundPath` is what the vehicle's centre follows on the ground. Its curvature is the
*geometric* curvature ``kappa = yaw rate / speed`` [1/m]; the wheels see the *commanded*
(differential-drive) curvature ``alpha * kappa`` by the chapter's eq (3), with the expansion
factor ``alpha`` of the terrain under that point.

Sources:

- ``skidsteer plan --json``: a list of ``segments`` (start pose, length, signed radius,
  terrain, ...). Constant-curvature pieces meet with curvature jumps, which no vehicle can
  follow at non-zero speed (the wheel speeds would have to jump), so the pieces are joined
  by linear curvature ramps of length ``transition_m`` centred on each junction (the
  moving average of the piecewise-constant curvature, a clothoid-like transition); this
  keeps the profile independent of the node count.
- a file of ``x,y[,heading]`` waypoints: an interpolating (or smoothing) cubic spline, C2,
  so the curvature is continuous.

Curvature is stored as a piecewise-linear function of arc length (knots ``s_knots``,
values ``kappa_knots``); terrain and pitch are piecewise constant over ``zone_ends``.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path as FsPath
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from skidsteer.model.errors import InputError
from skidsteer.model.kinematics import arc_pose
from skidsteer.model.validate import number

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


def map_reference(data: Any) -> str | None:
    """What a plan or profile JSON names as its map.

    Its ``map_file`` (a user's TOML file, ``maps.map_file``), else its ``scenario`` (a map
    name, a TOML path or ``{"name": ...}``).

    Parameters
    ----------
    data : Any
        The JSON object.

    Returns
    -------
    str or None
        What ``load_map`` takes; None when it names no map.
    """
    if not isinstance(data, Mapping):
        return None
    ref = data.get("map_file") if isinstance(data.get("map_file"), str) else data.get("scenario")
    ref = ref.get("name") if isinstance(ref, Mapping) else ref
    return ref if isinstance(ref, str) else None


def scenario_map(name: Any, vehicle: str | None = None) -> Any:
    """The map a plan or profile names in its ``scenario``.

    Parameters
    ----------
    name : Any
        A map name, a TOML path, or ``{"name": ...}``.
    vehicle : str, optional
        The vehicle whose terrain values the map's embedded terrains take (``load_map``);
        default the map's own.

    Returns
    -------
    TerrainMap or None
        ``None`` when it names none or the map cannot be read.
    """
    from .maps import load_map

    name = name.get("name") if isinstance(name, Mapping) else name
    if not isinstance(name, str):
        return None
    try:
        return load_map(name, vehicle=vehicle)
    except InputError:
        return None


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


# ---------------------------------------------------------------------------------------
# constant-curvature pieces (the planner's segments)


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


def _radius_to_curvature(value: Any, where: str) -> float:
    if value is None:
        return 0.0
    if isinstance(value, str):
        low = value.strip().lower()
        if low in ("inf", "+inf", "-inf", "infinity", "straight", ""):
            return 0.0
        try:
            value = float(low)
        except ValueError:
            raise InputError(f"{where}: radius {value!r} is not a number") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{where}: radius {value!r} is not a number")
    r = float(value)
    if math.isnan(r):
        raise InputError(f"{where}: radius is NaN")
    if math.isinf(r):
        return 0.0
    if r == 0.0:
        return math.inf  # point turn
    return 1.0 / r


def _first(seg: Mapping[str, Any], keys: Sequence[str], default: Any = None) -> Any:
    for k in keys:
        if k in seg:
            return seg[k]
    return default


def _number(value: Any, where: str) -> float:
    # a plan or path JSON may be written by hand: numeric strings are accepted
    return number(value, where, text=True)


def is_turn_in_place(seg: Mapping[str, Any]) -> bool:
    """Whether a plan segment turns on the spot.

    ``"kind": "turn-in-place"``, or zero length with an angle: it has no arc length, so a
    profile over arc length stops there.

    Parameters
    ----------
    seg : mapping
        One segment of a plan JSON.

    Returns
    -------
    bool
    """
    kind = str(seg.get("kind", "")).lower().replace("_", "-")
    if kind in ("turn-in-place", "point-turn", "turn"):
        return True
    length = seg.get("length_m", 1.0)
    return isinstance(length, (int, float)) and length == 0 and any(k in seg for k in ("angle_rad", "angle", "turn_rad"))


def is_reverse(seg: Mapping[str, Any]) -> bool:
    """Whether a plan segment is driven backwards.

    ``direction`` reverse/-1, ``reverse`` true, or a negative ``speed_mps``.

    Parameters
    ----------
    seg : mapping
        One segment of a plan JSON.

    Returns
    -------
    bool
    """
    d = seg.get("direction")
    if isinstance(d, str) and d.lower() in ("reverse", "backward", "backwards", "-1"):
        return True
    if isinstance(d, (int, float)) and not isinstance(d, bool) and d < 0:
        return True
    if seg.get("reverse") is True:
        return True
    sp = seg.get("speed_mps")
    return isinstance(sp, (int, float)) and not isinstance(sp, bool) and sp < 0


def from_plan(data: Mapping[str, Any], *, source: str = "plan", transition_m: float = DEFAULT_TRANSITION_M) -> GroundPath:
    """A path from ``skidsteer plan --json`` output (a dict with ``segments``).

    Each segment is read defensively: length from ``length_m``/``length``; geometric radius
    from ``radius_m``/``radius`` (signed, ``inf``/null straight, 0 a point turn); if the
    segment gives only a commanded radius (``commanded_radius_m``/``radius_cmd_m``) it is
    divided by the terrain's ``alpha`` (eq 3) when that is known. A turn in place or a change
    of direction cannot be parameterised by one arc length: such a plan is refused (it is a
    route of several runs: ``route.Route``); a reversed plan is the ground track travelled
    forward (heading + pi).

    Parameters
    ----------
    data : mapping
        The plan.
    source : str
        Its name, for messages.
    transition_m : float
        Length of the curvature ramp between pieces [m].

    Returns
    -------
    GroundPath

    Raises
    ------
    InputError
        No segments, or a segment that cannot be read (naming it and the field).
    """
    segs = data.get("segments") if isinstance(data, Mapping) else None
    if not isinstance(segs, list):
        got = "" if not isinstance(data, Mapping) or "segments" not in data else f" ('segments' is {type(segs).__name__})"
        raise InputError(f"{source}: no 'segments' list{got} (expected the output of `skidsteer plan --json`)")
    if not segs:
        raise InputError(f"{source}: the plan has no segments (empty path)")
    lengths, kaps, terrs, pits, notes = [], [], [], [], []
    stops: list[float] = []
    last_rev = False
    start = None
    default_terrain = str(data.get("terrain", "vinyl")) if isinstance(data.get("terrain", None), str) else "vinyl"
    for k, seg in enumerate(segs):
        where = f"{source}: segment {k}"
        if not isinstance(seg, Mapping):
            raise InputError(f"{where}: not an object")
        length = _first(seg, ("length_m", "length", "arc_length_m"))
        try:
            length = float(length)
        except (TypeError, ValueError):
            raise InputError(f"{where}: length {length!r} is not a number") from None
        if not math.isfinite(length) or length < 0:
            raise InputError(f"{where}: length {length} must be a finite number >= 0 m")
        terrain = seg.get("terrain", default_terrain)
        if isinstance(terrain, Mapping):
            terrain = terrain.get("name", default_terrain)
        terrain = str(terrain)
        if "radius_m" in seg or "radius" in seg:
            kap = _radius_to_curvature(_first(seg, ("radius_m", "radius")), where)
        elif "curvature_per_m" in seg or "curvature" in seg:
            kap = _number(_first(seg, ("curvature_per_m", "curvature")), f"{where}: curvature")
        elif "commanded_radius_m" in seg or "radius_cmd_m" in seg:
            kc = _radius_to_curvature(_first(seg, ("commanded_radius_m", "radius_cmd_m")), where)
            from skidsteer.model import params as P

            kap = kc / P.terrain(terrain).alpha if math.isfinite(kc) else kc
        else:
            kap = 0.0
        if start is None:
            st = _first(seg, ("start", "start_pose", "from"))
            if isinstance(st, Mapping):
                start = tuple(_number(st.get(c, 0.0), f"{where}: start {c}") for c in ("x", "y", "heading"))
            elif isinstance(st, (list, tuple)) and len(st) >= 2:
                start = (_number(st[0], f"{where}: start x"), _number(st[1], f"{where}: start y"), _number(st[2], f"{where}: start heading") if len(st) > 2 else 0.0)
        if not math.isfinite(kap) and length > 0 and not is_turn_in_place(seg):
            raise InputError(f"{where}: radius 0 (a point turn) with length {length:g} m: a point turn has no arc length")
        if is_turn_in_place(seg) or (length == 0.0 and not math.isfinite(kap)):
            # one path over arc length cannot hold a heading change at no length: a path
            # through it would run on in the old heading (not the route the plan drew)
            raise InputError(f"{where}: a turn in place: one path over arc length cannot hold it; the plan is a route of runs "
                             "between its turns in place (`skidsteer profile PLAN.json` drives it, `route.Route.from_dict` reads it)")
        if length == 0.0:
            notes.append(f"segment {k}: zero length: left out")
            continue
        rev = is_reverse(seg)
        if lengths and rev != last_rev:
            raise InputError(f"{where}: the direction of travel changes: one path over arc length cannot hold it; the plan is a route of runs "
                             "(`skidsteer profile PLAN.json` drives it, `route.Route.from_dict` reads it)")
        last_rev = rev
        lengths.append(length)
        kaps.append(kap)
        terrs.append(terrain)
        pit = _number(_first(seg, ("pitch_rad", "pitch", "grade_rad"), 0.0), f"{where}: pitch")
        if abs(pit) >= MAX_PITCH_RAD:
            raise InputError(f"{where}: pitch {pit:g} rad is not a grade (|pitch| < {MAX_PITCH_RAD:g} rad)")
        pits.append(pit)
    if not lengths:
        raise InputError(f"{source}: the plan has no segment of positive length")
    start = start or (0.0, 0.0, 0.0)
    if last_rev:  # driven backwards: the same ground track in the direction of travel, its grade the other way round
        start = (start[0], start[1], start[2] + math.pi)
        pits = [-p for p in pits]
    path = from_pieces(lengths, kaps, terrs, pits, start=start, transition_m=transition_m, source=source, notes=notes)
    inner = tuple(sorted({x for x in stops if 0.0 < x < path.length}))
    return replace(path, stops=inner) if inner else path


# ---------------------------------------------------------------------------------------
# waypoints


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
    from scipy import interpolate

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
    if heading is not None:
        H = np.asarray(heading, float)
        sx = interpolate.CubicHermiteSpline(u, X, np.cos(H))
        sy = interpolate.CubicHermiteSpline(u, Y, np.sin(H))
        d1 = np.stack([sx(uf, 1), sy(uf, 1)])
        d2 = np.stack([sx(uf, 2), sy(uf, 2)])
        h0 = float(H[0])
    elif n == 2 or (smoothing == 0 and n == 3):
        kind = 1 if n == 2 else 2
        tck, _ = interpolate.splprep([X, Y], u=u, k=kind, s=0)
        d1 = np.asarray(interpolate.splev(uf, tck, der=1))
        d2 = np.asarray(interpolate.splev(uf, tck, der=2)) if kind > 1 else np.zeros_like(d1)
        h0 = math.atan2(d1[1, 0], d1[0, 0])
    elif smoothing == 0:
        spl = interpolate.CubicSpline(u, np.stack([X, Y], axis=1), bc_type="natural")
        d1 = spl(uf, 1).T
        d2 = spl(uf, 2).T
        h0 = math.atan2(d1[1, 0], d1[0, 0])
    else:
        tck, _ = interpolate.splprep([X, Y], u=u, k=3, s=float(smoothing))
        d1 = np.asarray(interpolate.splev(uf, tck, der=1))
        d2 = np.asarray(interpolate.splev(uf, tck, der=2))
        h0 = math.atan2(d1[1, 0], d1[0, 0])
    speed = np.hypot(d1[0], d1[1])
    if np.any(speed < 1e-6 * max(1.0, float(np.max(speed)))):
        k = int(np.argmin(speed))
        raise InputError(f"{source}: the path has a cusp near waypoint {np.searchsorted(u, uf[k])} (it stops and turns on the spot)")
    kap = (d1[0] * d2[1] - d1[1] * d2[0]) / speed**3
    s = np.concatenate([[0.0], np.cumsum(np.diff(uf) * (speed[1:] + speed[:-1]) / 2)])
    start = (float(X[0]), float(Y[0]), h0)
    return GroundPath(s, kap, np.array([s[-1]]), (terrain,), np.array([float(pitch)]), start=start, source=source, knot_nodes=False,
                notes=(f"{n} waypoints turned into a cubic spline" + (f" (smoothing {smoothing:g} m^2)" if smoothing else ""),))


# ---------------------------------------------------------------------------------------
# files


def read_columns(path: str | FsPath, required: Sequence[str], optional: Sequence[str] = (), *, text_columns: Sequence[str] = ()) -> dict[str, Any]:
    """Read a CSV or whitespace-separated table with a header naming its columns.

    This reads the generic trajectory tables that ``check`` and the waypoint readers take
    (``t, v, radius``; ``t, x, y``; ``x, y`` ...: any columns in any order, comma- or
    whitespace-separated, ``inf`` allowed), not the measurement-log format
    (``docs/measurement-log.md``), which ``model.logs.read_log`` reads with its metadata
    schema, units and repairs.

    Parameters
    ----------
    path : str or Path
    required, optional : sequence of str
        Column names (lower case) that must / may be present.
    text_columns : sequence of str
        Columns returned (when present) as lists of strings rather than parsed as numbers.

    Returns
    -------
    dict
        One float array of shape (N,) per present numeric column (a list of strings per
        text column), plus ``"_meta"`` (the ``# key: value`` lines) and ``"_rows"`` (the
        1-based line number of each row).

    Raises
    ------
    InputError
        An unreadable or empty file, a missing header or column, a row of the wrong width,
        or an empty, NaN or non-numeric cell (naming the file, line and column).
    """
    p = FsPath(path)
    try:
        text = p.read_text(encoding="utf-8-sig")  # a byte-order mark before the header is not part of it
    except FileNotFoundError:
        raise InputError(f"{p}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{p}: cannot read: {e}") from None
    meta: dict[str, str] = {}
    body: list[tuple[int, str]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped.startswith("#"):
            k, colon, v = stripped.lstrip("#").partition(":")
            if colon:
                meta[k.strip()] = v.strip()
        elif stripped:
            body.append((lineno, stripped))
    if not body:
        raise InputError(f"{p}: empty file (no header, no rows)")
    # the header decides the separator: commas (the csv module, quoting and all) or blanks
    if "," in body[0][1]:
        cells = [[c.strip() for c in row] for row in csv.reader(line for _, line in body)]
    else:
        cells = [line.split() for _, line in body]
    header_line, header = body[0][0], cells[0]
    names = [h.lower() for h in header]
    try:
        [float(h) for h in header]
    except ValueError:
        pass  # a cell that is not a number: a header
    else:
        raise InputError(f"{p}: line {header_line}: the first line must be a header naming the columns ({', '.join(required)})")
    missing = [c for c in required if c not in names]
    if missing:
        raise InputError(f"{p}: missing column(s) {', '.join(missing)} (header has {', '.join(header)})")
    rows = [ln for ln, _ in body[1:]]
    for lineno, row in zip(rows, cells[1:]):
        if len(row) != len(names):
            raise InputError(f"{p}: line {lineno}: {len(row)} cells but the header has {len(names)} columns")
    data: dict[str, Any] = {"_meta": meta, "_rows": rows}
    for c in dict.fromkeys(c for c in (*required, *optional, *text_columns) if c in names):
        col = [row[names.index(c)] for row in cells[1:]]
        data[c] = col if c in text_columns else _numeric_column(p, c, col, rows)
    return data


def _numeric_column(p: FsPath, name: str, col: list[str], rows: list[int]) -> np.ndarray:
    """A column's cells as floats (numpy parses them; a failure is located for the message)."""
    try:
        vals = np.array(col, dtype=float)
    except ValueError:
        for lineno, cell in zip(rows, col):
            if cell == "":
                raise InputError(f"{p}: line {lineno}: column {name!r} is empty") from None
            try:
                float(cell)
            except ValueError:
                raise InputError(f"{p}: line {lineno}: column {name!r}: {cell!r} is not a number") from None
        raise
    bad = np.flatnonzero(np.isnan(vals))
    if bad.size:
        raise InputError(f"{p}: line {rows[bad[0]]}: column {name!r} is NaN")
    return vals


def load_json(path: str | FsPath) -> Any:
    """A JSON file's content.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Any

    Raises
    ------
    InputError
        A missing, unreadable or invalid file.
    """
    p = FsPath(path)
    try:
        with open(p, encoding="utf-8") as fh:
            return json.load(fh)
    except FileNotFoundError:
        raise InputError(f"{p}: no such file") from None
    except json.JSONDecodeError as e:
        raise InputError(f"{p}: not valid JSON: {e}") from None
    except OSError as e:
        raise InputError(f"{p}: cannot read: {e.strerror}") from None


def _array(d: Mapping[str, Any], key: str, src: str) -> np.ndarray:
    if key not in d:
        raise InputError(f"{src}: field {key!r} is missing")
    v = d[key]
    if isinstance(v, (str, bytes, Mapping)) or not isinstance(v, (list, tuple)):
        raise InputError(f"{src}: field {key!r} must be a list of numbers, got {type(v).__name__}")
    try:
        a = np.asarray(v, float)
    except (TypeError, ValueError):
        raise InputError(f"{src}: field {key!r} must be a list of numbers") from None
    if a.ndim != 1 or not np.all(np.isfinite(a)):
        raise InputError(f"{src}: field {key!r} must be a flat list of finite numbers")
    return a


def path_from_dict(d: Mapping[str, Any], src: str, terrain: str = "vinyl") -> GroundPath:
    """A path from the ``path`` object of ``skidsteer profile --json`` (``GroundPath.to_dict``).

    Parameters
    ----------
    d : mapping
    src : str
        Its source, for messages.
    terrain : str
        Terrain of zones that name none.

    Returns
    -------
    GroundPath
    """
    src = f"{src}: path"
    sk = _array(d, "s_knots_m", src)
    kk = _array(d, "curvature_knots_per_m", src)
    length = _number(d.get("length_m", sk[-1] if sk.size else 0.0), f"{src}: length_m")
    zones = d.get("zones") or [{"end_m": length, "terrain": terrain, "pitch_rad": 0.0}]
    if not isinstance(zones, list) or not all(isinstance(z, Mapping) for z in zones):
        raise InputError(f"{src}: 'zones' must be a list of objects")
    ends = np.array([_number(z.get("end_m"), f"{src}: zone end_m") for z in zones])
    pitch = np.array([_number(z.get("pitch_rad", 0.0), f"{src}: zone pitch_rad") for z in zones])
    st = d.get("start", (0, 0, 0))
    if not isinstance(st, (list, tuple)) or len(st) != 3:
        raise InputError(f"{src}: 'start' must be [x, y, heading]")
    start = tuple(_number(c, f"{src}: start") for c in st)
    ps = pv = None
    if isinstance(d.get("pitch_profile"), Mapping):
        ps, pv = _array(d["pitch_profile"], "s_m", src), _array(d["pitch_profile"], "pitch_rad", src)
    notes = d.get("notes", ())
    return GroundPath(sk, kk, ends, tuple(str(z.get("terrain", terrain)) for z in zones), pitch, start=start,  # type: ignore[arg-type]
                source=src, notes=tuple(str(n) for n in notes) if isinstance(notes, list) else (), pitch_s=ps, pitch_values=pv,
                knot_nodes=bool(d.get("knot_nodes", True)),
                stops=tuple(float(x) for x in _array(d, "stops_m", src)) if "stops_m" in d else ())


def load_path(
    path: str | FsPath,
    *,
    terrain: str = "vinyl",
    pitch: float = 0.0,
    smoothing: float = 0.0,
    transition_m: float = DEFAULT_TRANSITION_M,
) -> GroundPath:
    """A path from a file.

    ``skidsteer plan --json`` output (``.json`` with ``segments``, or a ``skidsteer profile
    --json`` output, whose path is re-read), a table of ``x,y[,heading]`` waypoints (CSV
    with a header), or a route file (``route.mcap``, a bag's ``nav_msgs/msg/Path``,
    ``route.geojson``, ``route.local.json``: :mod:`skidsteer.planner.route_files`).

    Parameters
    ----------
    path : str or Path
    terrain, pitch : str, float
        Terrain and grade [rad] of a waypoint path.
    smoothing : float
        Spline smoothing of waypoints [m^2] (0: through every waypoint).
    transition_m : float
        Curvature ramp between a plan's pieces [m].

    Returns
    -------
    GroundPath

    Raises
    ------
    InputError
        A missing or unreadable file, or content that is not a path.
    """
    from .route_files import is_route_file, read_route, route_ground_path

    if is_route_file(path):  # route.mcap, a bag's nav_msgs/Path, route.geojson, route.local.json
        return route_ground_path(read_route(path), terrain=terrain)
    p = FsPath(path)
    if not p.exists():
        raise InputError(f"{p}: no such file")
    head = p.read_text(encoding="utf-8", errors="replace").lstrip()[:1]
    if p.suffix.lower() == ".json" or head in ("{", "["):
        data = load_json(p)
        if isinstance(data, Mapping) and isinstance(data.get("plan"), Mapping) and "segments" not in data:
            data = data["plan"]
        if isinstance(data, Mapping) and "segments" in data:
            return from_plan(data, source=str(p), transition_m=transition_m)
        if isinstance(data, Mapping) and isinstance(data.get("path"), Mapping):
            return path_from_dict(data["path"], str(p), terrain)
        raise InputError(f"{p}: JSON without 'segments' (expected `skidsteer plan --json` output)")
    cols = read_columns(p, ["x", "y"], ["heading"])
    if cols["x"].size == 0:
        raise InputError(f"{p}: no waypoints (header only)")
    heading, note = cols.get("heading"), None
    if heading is not None and np.all(np.isfinite(heading)):
        from .samples import heading_radians  # a heading column in degrees, told by the course

        heading, note = heading_radians(heading, cols["x"], cols["y"], source=str(p))
    path = from_waypoints(cols["x"], cols["y"], heading, terrain=terrain, pitch=pitch, smoothing=smoothing, source=str(p))
    return replace(path, notes=tuple(path.notes) + (note,)) if note else path


__all__ = [
    "map_reference",
    "GroundPath",
    "PathGrid",
    "DEFAULT_TRANSITION_M",
    "from_pieces",
    "from_plan",
    "from_waypoints",
    "with_map",
    "scenario_map",
    "path_from_dict",
    "is_turn_in_place",
    "is_reverse",
    "load_path",
    "read_columns",
    "load_json",
]
