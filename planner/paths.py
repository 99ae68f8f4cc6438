"""Paths for velocity profiles: geometric curvature over arc length, with the terrain and
grade under each point.

A :class:`Path` is what the vehicle's centre follows on the ground. Its curvature is the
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
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from skidsteer.model.errors import InputError

DEFAULT_TRANSITION_M = 0.2  # curvature ramp between constant-curvature pieces [m]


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
        return int(self.s.size)

    @property
    def length(self) -> float:
        return float(self.s[-1])


@dataclass(frozen=True)
class Path:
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
    """

    s_knots: np.ndarray
    kappa_knots: np.ndarray
    zone_ends: np.ndarray
    zone_terrain: tuple[str, ...]
    zone_pitch: np.ndarray
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str = ""
    notes: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        if self.s_knots.size < 2 or not self.length > 0:
            raise InputError(f"{self.source or 'path'}: the path has zero length")
        if not (np.all(np.isfinite(self.kappa_knots)) and np.all(np.diff(self.s_knots) >= 0)):
            raise InputError(f"{self.source or 'path'}: curvature is not finite along the path")

    @property
    def length(self) -> float:
        return float(self.s_knots[-1])

    def curvature(self, s: Any) -> np.ndarray:
        """Geometric curvature [1/m] at arc lengths ``s`` [m]."""
        return np.interp(np.asarray(s, float), self.s_knots, self.kappa_knots)

    def zone_index(self, s: Any) -> np.ndarray:
        idx = np.searchsorted(self.zone_ends, np.asarray(s, float), side="left")
        return np.clip(idx, 0, len(self.zone_ends) - 1)

    def grid(self, n: int) -> PathGrid:
        """Sample the path at ``n`` equally spaced nodes (``n >= 3``)."""
        if int(n) != n or n < 3:
            raise InputError(f"--nodes {n}: need at least 3 nodes")
        n = int(n)
        s = np.linspace(0.0, self.length, n)
        kap = self.curvature(s)
        z = self.zone_index(s)
        x, y, h = _integrate(self, s)
        return PathGrid(s, kap, tuple(self.zone_terrain[k] for k in z), self.zone_pitch[z].astype(float), x, y, h)

    def default_nodes(self, spacing_m: float = 0.05, lo: int = 50, hi: int = 400) -> int:
        """A node count from the length: one node per ``spacing_m`` within [lo, hi]."""
        return int(min(hi, max(lo, math.ceil(self.length / spacing_m) + 1)))

    def to_dict(self) -> dict[str, Any]:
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
        }


def _integrate(path: Path, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pose along the path by integrating heading (trapezoid on a fine grid)."""
    # the knots are in the grid, so the heading (integral of a piecewise-linear curvature) is exact
    fine = np.union1d(np.union1d(np.linspace(0.0, path.length, 2001), s), path.s_knots)
    k = path.curvature(fine)
    h = path.start[2] + np.concatenate([[0.0], np.cumsum(np.diff(fine) * (k[1:] + k[:-1]) / 2)])
    dx, dy = np.cos(h), np.sin(h)
    x = path.start[0] + np.concatenate([[0.0], np.cumsum(np.diff(fine) * (dx[1:] + dx[:-1]) / 2)])
    y = path.start[1] + np.concatenate([[0.0], np.cumsum(np.diff(fine) * (dy[1:] + dy[:-1]) / 2)])
    return np.interp(s, fine, x), np.interp(s, fine, y), np.interp(s, fine, h)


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
) -> Path:
    """A path of constant-curvature pieces joined by curvature ramps.

    Parameters
    ----------
    lengths : sequence (K,)
        Length of each piece [m], > 0.
    curvatures : sequence (K,)
        Geometric curvature of each piece [1/m] (0 straight, positive left).
    terrains, pitches : sequence (K,) or scalar
        Terrain name and grade [rad] of each piece.
    transition_m : float
        Length of the linear curvature ramp centred on each junction [m] (0: jumps kept,
        which makes the optimal profile depend on the node count).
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
    return Path(sk, kk, ends, terr, pit, start=start, source=source, notes=tuple(notes))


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


def from_plan(data: Mapping[str, Any], *, source: str = "plan", transition_m: float = DEFAULT_TRANSITION_M) -> Path:
    """A path from ``skidsteer plan --json`` output (a dict with ``segments``).

    Each segment is read defensively: length from ``length_m``/``length``; geometric radius
    from ``radius_m``/``radius`` (signed, ``inf``/null straight, 0 a point turn); if the
    segment gives only a commanded radius (``commanded_radius_m``/``radius_cmd_m``) it is
    divided by the terrain's ``alpha`` (eq 3) when that is known. Point turns (zero length)
    cannot be parameterised by arc length; they are left out of the profile and listed in
    the path's notes.
    """
    segs = data.get("segments") if isinstance(data, Mapping) else None
    if not isinstance(segs, list):
        raise InputError(f"{source}: no 'segments' list (expected the output of `skidsteer plan --json`)")
    if not segs:
        raise InputError(f"{source}: the plan has no segments (empty path)")
    lengths, kaps, terrs, pits, notes = [], [], [], [], []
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
        if math.isnan(length) or length < 0:
            raise InputError(f"{where}: length {length} must be >= 0 m")
        terrain = seg.get("terrain", default_terrain)
        if isinstance(terrain, Mapping):
            terrain = terrain.get("name", default_terrain)
        terrain = str(terrain)
        if "radius_m" in seg or "radius" in seg:
            kap = _radius_to_curvature(_first(seg, ("radius_m", "radius")), where)
        elif "curvature_per_m" in seg or "curvature" in seg:
            kap = float(_first(seg, ("curvature_per_m", "curvature")))
        elif "commanded_radius_m" in seg or "radius_cmd_m" in seg:
            kc = _radius_to_curvature(_first(seg, ("commanded_radius_m", "radius_cmd_m")), where)
            from skidsteer.model import params as P

            kap = kc / P.terrain(terrain).alpha if math.isfinite(kc) else kc
        else:
            kap = 0.0
        if start is None:
            st = _first(seg, ("start", "start_pose", "from"))
            if isinstance(st, Mapping):
                start = tuple(float(st.get(c, 0.0)) for c in ("x", "y", "heading"))
            elif isinstance(st, (list, tuple)) and len(st) >= 2:
                start = (float(st[0]), float(st[1]), float(st[2]) if len(st) > 2 else 0.0)
        if length == 0.0 or not math.isfinite(kap):
            notes.append(f"segment {k}: point turn or zero-length segment left out of the speed profile")
            continue
        lengths.append(length)
        kaps.append(kap)
        terrs.append(terrain)
        pit = _first(seg, ("pitch_rad", "pitch", "grade_rad"), 0.0)
        try:
            pits.append(float(pit))
        except (TypeError, ValueError):
            raise InputError(f"{where}: pitch {pit!r} is not a number") from None
    if not lengths:
        raise InputError(f"{source}: the plan has no segment of positive length")
    return from_pieces(lengths, kaps, terrs, pits, start=start or (0.0, 0.0, 0.0), transition_m=transition_m, source=source, notes=notes)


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
) -> Path:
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
    return Path(s, kap, np.array([s[-1]]), (terrain,), np.array([float(pitch)]), start=start, source=source,
                notes=(f"{n} waypoints turned into a cubic spline" + (f" (smoothing {smoothing:g} m^2)" if smoothing else ""),))


# ---------------------------------------------------------------------------------------
# files


def read_columns(path: str | FsPath, required: Sequence[str], optional: Sequence[str] = (), *, text_columns: Sequence[str] = ()) -> dict[str, Any]:
    """Read a CSV/whitespace table with a header naming its columns.

    Lines starting with ``#`` are metadata/comments. Returns a dict of float arrays (one
    per present numeric column) plus ``"_meta"`` (``# key: value`` lines). Empty, NaN and
    non-numeric cells are errors naming the file, the row (1-based line number) and the
    column. ``inf``/``-inf`` are accepted (e.g. a straight radius).
    """
    p = FsPath(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{p}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{p}: cannot read: {e}") from None
    meta: dict[str, str] = {}
    rows: list[tuple[int, list[str]]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            body = stripped.lstrip("#").strip()
            if ":" in body:
                k, v = body.split(":", 1)
                meta[k.strip()] = v.strip()
            continue
        cells = next(csv.reader([stripped])) if "," in stripped else stripped.split()
        rows.append((lineno, [c.strip() for c in cells]))
    if not rows:
        raise InputError(f"{p}: empty file (no header, no rows)")
    header_line, header = rows[0]
    names = [h.lower() for h in header]
    try:
        [float(h) for h in header]
        raise InputError(f"{p}: line {header_line}: the first line must be a header naming the columns ({', '.join(required)})")
    except ValueError:
        pass
    missing = [c for c in required if c not in names]
    if missing:
        raise InputError(f"{p}: missing column(s) {', '.join(missing)} (header has {', '.join(header)})")
    data: dict[str, Any] = {"_meta": meta, "_rows": [ln for ln, _ in rows[1:]]}
    wanted = [c for c in list(required) + list(optional) if c in names]
    cols: dict[str, list] = {c: [] for c in wanted}
    for lineno, cells in rows[1:]:
        if len(cells) != len(names):
            raise InputError(f"{p}: line {lineno}: {len(cells)} cells but the header has {len(names)} columns")
        for c in wanted:
            cell = cells[names.index(c)]
            if c in text_columns:
                cols[c].append(cell)
                continue
            if cell == "":
                raise InputError(f"{p}: line {lineno}: column {c!r} is empty")
            try:
                val = float(cell)
            except ValueError:
                raise InputError(f"{p}: line {lineno}: column {c!r}: {cell!r} is not a number") from None
            if math.isnan(val):
                raise InputError(f"{p}: line {lineno}: column {c!r} is NaN")
            cols[c].append(val)
    for c in wanted:
        data[c] = cols[c] if c in text_columns else np.asarray(cols[c], float)
    return data


def load_json(path: str | FsPath) -> Any:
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


def load_path(
    path: str | FsPath,
    *,
    terrain: str = "vinyl",
    pitch: float = 0.0,
    smoothing: float = 0.0,
    transition_m: float = DEFAULT_TRANSITION_M,
) -> Path:
    """A path from a file: ``skidsteer plan --json`` output (``.json`` with ``segments``,
    or a ``skidsteer profile --json`` output, whose path is re-read) or a table of
    ``x,y[,heading]`` waypoints (CSV with a header)."""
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
        if isinstance(data, Mapping) and isinstance(data.get("path"), Mapping) and "s_knots_m" in data["path"]:
            d = data["path"]
            zones = d.get("zones") or [{"end_m": d["length_m"], "terrain": terrain, "pitch_rad": 0.0}]
            return Path(np.asarray(d["s_knots_m"], float), np.asarray(d["curvature_knots_per_m"], float),
                        np.asarray([z["end_m"] for z in zones], float), tuple(str(z["terrain"]) for z in zones),
                        np.asarray([z.get("pitch_rad", 0.0) for z in zones], float), start=tuple(d.get("start", (0, 0, 0))),
                        source=str(p), notes=tuple(d.get("notes", ())))
        raise InputError(f"{p}: JSON without 'segments' (expected `skidsteer plan --json` output)")
    cols = read_columns(p, ["x", "y"], ["heading"])
    if cols["x"].size == 0:
        raise InputError(f"{p}: no waypoints (header only)")
    return from_waypoints(cols["x"], cols["y"], cols.get("heading"), terrain=terrain, pitch=pitch, smoothing=smoothing, source=str(p))


__all__ = [
    "Path",
    "PathGrid",
    "DEFAULT_TRANSITION_M",
    "from_pieces",
    "from_plan",
    "from_waypoints",
    "load_path",
    "read_columns",
    "load_json",
]
