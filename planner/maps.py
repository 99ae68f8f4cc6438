"""Terrain maps for planning: bounds, obstacles, no-go areas, terrain regions and an
elevation field, read from TOML scenario files (``scenarios/maps/*.toml``).

A map answers, for points (vectorised numpy arrays of shape (N,)):

- ``is_free(x, y)``: inside the bounds and clear of every obstacle and no-go area by the
  robot's radius (the robot is a disc of ``robot_radius_m`` for collision checking);
- ``terrain_index(x, y)``: which of ``terrains`` is under the point (later regions win;
  ``default_terrain`` elsewhere);
- ``elevation(x, y)`` [m] and ``gradient(x, y)`` [1]: a sum of Gaussian hills plus an
  optional grid (bilinear interpolation);
- ``pitch(x, y, heading)`` [rad]: the grade along the heading, nose-up positive, which
  enters the model through its gravity term (``dynamics.gravity_torques``) and the
  ``cos(pitch)`` reduction of every normal load. Cross-slope (roll) is not modelled.

File format (all lengths in metres, headings in degrees)::

    name = "outdoor"
    vehicle = "pioneer3at"            # embedded vehicle name or TOML path
    bounds_m = [0, 0, 30, 20]         # x_min, y_min, x_max, y_max
    robot_radius_m = 0.3
    default_terrain = "concrete"
    radii_m = [0.6, 1.0, 1.8, 3.0]    # candidate turning radii of the local planner (optional:
                                      # without it the planner picks each turn's radius; 0 = turn in place)
    turn_in_place = true              # default true
    reverse = false                   # driving backwards allowed (default false; plan --reverse)
    start = { x = 2, y = 10, heading_deg = 0 }
    goal  = { x = 28, y = 10, heading_deg = 0 }
    [terrains.concrete]               # inline terrain (else an embedded terrain by name)
    mu = 0.6; K = 0.004; c_rr = 0.08; alpha = 2.1; source = "..."
    [[regions]]   terrain = "grass"; rect = [x0, y0, x1, y1]   # or polygon = [[x, y], ...]
    [[obstacles]] circle = [cx, cy, r]                          # or rect / polygon
    [[nogo]]      rect = [...]; label = "pond"
    [[elevation.hills]] x = 15; y = 10; height_m = 1.2; sigma_m = 3
    [elevation.grid] origin_m = [0, 0]; spacing_m = 5; z_m = [[...], ...]   # rows along y
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.validate import known_keys, number

DEFAULT_MAP = "outdoor"


# ---------------------------------------------------------------------------------------
# shapes


@dataclass(frozen=True)
class Shape:
    """A rectangle, circle or simple polygon in the plane [m].

    Attributes
    ----------
    kind : str
        ``"rect"`` (``data`` = x0, y0, x1, y1), ``"circle"`` (cx, cy, r) or ``"polygon"``
        (flattened vertices x0, y0, x1, y1, ...).
    data : tuple of float
        [m].
    label : str
    """

    kind: str
    data: tuple[float, ...]
    label: str = ""

    def signed_distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Signed distance from points to the shape's boundary.

        Parameters
        ----------
        x, y : array
            Points [m], broadcast together.

        Returns
        -------
        array
            [m], negative inside.
        """
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        if self.kind == "circle":
            cx, cy, r = self.data
            return np.hypot(x - cx, y - cy) - r
        if self.kind == "rect":
            x0, y0, x1, y1 = self.data
            cx, cy, hx, hy = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2, (y1 - y0) / 2
            qx, qy = np.abs(x - cx) - hx, np.abs(y - cy) - hy
            outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
            return outside + np.minimum(np.maximum(qx, qy), 0.0)
        v = np.asarray(self.data, float).reshape(-1, 2)
        a, b = v, np.roll(v, -1, axis=0)
        px, py = x[..., None], y[..., None]
        ex, ey = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
        t = np.clip(((px - a[:, 0]) * ex + (py - a[:, 1]) * ey) / (ex * ex + ey * ey), 0.0, 1.0)
        d = np.min(np.hypot(px - a[:, 0] - t * ex, py - a[:, 1] - t * ey), axis=-1)
        # even-odd rule for inside
        cond = (a[:, 1] > py) != (b[:, 1] > py)
        xs = a[:, 0] + (py - a[:, 1]) * ex / np.where(ey == 0, 1.0, ey)
        inside = np.sum(cond & (px < xs), axis=-1) % 2 == 1
        return np.where(inside, -d, d)

    def contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Whether points lie inside (or on) the shape.

        Parameters
        ----------
        x, y : array
            Points [m], broadcast together.

        Returns
        -------
        array of bool
        """
        return self.signed_distance(x, y) <= 0.0

    def outline(self) -> np.ndarray:
        """Closed outline (M, 2) for plotting."""
        if self.kind == "circle":
            cx, cy, r = self.data
            t = np.linspace(0, 2 * math.pi, 65)
            return np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)])
        if self.kind == "rect":
            x0, y0, x1, y1 = self.data
            return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
        v = np.asarray(self.data, float).reshape(-1, 2)
        return np.vstack([v, v[:1]])

    def to_dict(self) -> dict[str, Any]:
        """The shape as its TOML table."""
        d: dict[str, Any] = {"kind": self.kind}
        if self.kind == "polygon":
            d["polygon"] = np.asarray(self.data).reshape(-1, 2).tolist()
        else:
            d[self.kind] = list(self.data)
        if self.label:
            d["label"] = self.label
        return d


@dataclass(frozen=True)
class Hill:
    """A Gaussian bump ``height_m * exp(-|p - c|^2 / (2 sigma_m^2))`` (negative: a hollow).

    Attributes
    ----------
    x, y : float
        Centre c [m].
    height_m, sigma_m : float
        [m].
    """

    x: float
    y: float
    height_m: float
    sigma_m: float


@dataclass(frozen=True)
class ElevationGrid:
    """Heights on a regular grid; bilinear inside, clamped to the edge values outside.

    Attributes
    ----------
    origin_x, origin_y : float
        Position of ``z_m[0][0]`` [m].
    spacing_m : float
    z_m : array, shape (ny, nx)
        Heights [m] at ``(origin_x + i*spacing, origin_y + j*spacing)``.
    """

    origin_x: float
    origin_y: float
    spacing_m: float
    z_m: np.ndarray  # (ny, nx)


@dataclass(frozen=True)
class Pose:
    """Planar pose: position and heading from the world x axis, CCW positive.

    Attributes
    ----------
    x, y : float
        [m].
    heading : float
        [rad].
    """

    x: float
    y: float
    heading: float

    def to_dict(self) -> dict[str, float]:
        """The pose as ``{"x", "y", "heading", "heading_deg"}`` ([m], [rad], [deg])."""
        return {"x": self.x, "y": self.y, "heading": self.heading, "heading_deg": math.degrees(self.heading)}


@dataclass(frozen=True)
class TerrainMap:
    """A planning scenario: the ground, what is in the way, and the default query.

    Attributes
    ----------
    name : str
    bounds : (float, float, float, float)
        x0, y0, x1, y1 [m].
    terrains : tuple of Terrain
        ``terrains[k]`` is the terrain of index ``k``; index 0 the default terrain.
    regions : tuple of (Shape, int)
        A shape and the terrain index inside it.
    obstacles, nogo : tuple of Shape
    hills : tuple of Hill
    grid : ElevationGrid or None
    robot_radius_m : float
    radii_m : tuple of float
        Actual arc radii [m] the local planner may use; empty: it picks each turn's radius
        itself (``local.FREE_RADII_M``).
    turn_in_place, arcs, reverse : bool
        Turns in place, arcs and driving backwards allowed.
    vehicle_name : str
    start, goal : Pose or None
        The default query.
    description, source : str
    max_slope : float
        Largest |grade| on the map [rad].
    """

    name: str
    bounds: tuple[float, float, float, float]
    terrains: tuple[P.Terrain, ...]
    regions: tuple[tuple[Shape, int], ...] = ()
    obstacles: tuple[Shape, ...] = ()
    nogo: tuple[Shape, ...] = ()
    hills: tuple[Hill, ...] = ()
    grid: ElevationGrid | None = None
    robot_radius_m: float = 0.3
    #: actual arc radii [m] the local planner may use; empty: it picks each turn's radius
    #: itself (``local.FREE_RADII_M``)
    radii_m: tuple[float, ...] = ()
    #: turns in place (commanded radius 0) allowed (map key ``turn_in_place``, default true)
    turn_in_place: bool = True
    #: arcs allowed (false when ``radii_m = [0]``: turns in place only)
    arcs: bool = True
    #: driving backwards (negative speed) allowed (map key ``reverse``, default false)
    reverse: bool = False
    vehicle_name: str = "pioneer3at"
    start: Pose | None = None
    goal: Pose | None = None
    description: str = ""
    source: str = ""
    max_slope: float = field(default=0.0)  # largest |grade| on the map [rad], set by build
    #: the coordinate reference system of x, y (a projected CRS in metres: an elevation
    #: GeoTIFF's, or the map file's ``crs = "EPSG:32617"``); None: a local frame
    crs: str | None = None

    # -------------------------------------------------------------- geometry queries
    def is_free(self, x: Any, y: Any) -> np.ndarray:
        """Whether the robot disc centred at points is inside the bounds and clear of obstacles and no-go areas.

        Parameters
        ----------
        x, y : array
            Points [m], broadcast together.

        Returns
        -------
        array of bool
        """
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        r = self.robot_radius_m
        x0, y0, x1, y1 = self.bounds
        ok = (x >= x0 + r) & (x <= x1 - r) & (y >= y0 + r) & (y <= y1 - r)
        for s in self.obstacles + self.nogo:
            ok &= s.signed_distance(x, y) > r
        return ok

    def clearance_m(self, x: Any, y: Any) -> np.ndarray:
        """Distance from points (the robot disc's centre) to the nearest bound, obstacle or no-go area.

        The one clearance rule of the planner: a point is free when this exceeds
        ``robot_radius_m`` (``is_free``); ``clearance_m - robot_radius_m`` is the gap between
        the robot's disc and the nearest thing it must not touch.

        Parameters
        ----------
        x, y : array
            Points [m], broadcast together.

        Returns
        -------
        array
            [m], negative inside an obstacle or outside the bounds.
        """
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        x0, y0, x1, y1 = self.bounds
        c = np.minimum(np.minimum(x - x0, x1 - x), np.minimum(y - y0, y1 - y))
        for s in self.obstacles + self.nogo:
            c = np.minimum(c, s.signed_distance(x, y))
        return c

    def blocked_by(self, x: float, y: float) -> str | None:
        """Why a point is not free (for messages).

        Parameters
        ----------
        x, y : float
            [m].

        Returns
        -------
        str or None
            ``None`` when the point is free.
        """
        r = self.robot_radius_m
        x0, y0, x1, y1 = self.bounds
        if not (x0 + r <= x <= x1 - r and y0 + r <= y <= y1 - r):
            return f"outside the map (bounds {list(self.bounds)} m less the robot radius {r} m)"
        for kind, shapes in (("obstacle", self.obstacles), ("no-go area", self.nogo)):
            for k, s in enumerate(shapes):
                if float(s.signed_distance(np.array([x]), np.array([y]))[0]) <= r:
                    lab = f" {s.label!r}" if s.label else f" #{k}"
                    return f"in {kind}{lab} (within the robot radius {r} m)"
        return None

    def terrain_index(self, x: Any, y: Any) -> np.ndarray:
        """Index into ``terrains`` of the terrain under points (the last region wins).

        Parameters
        ----------
        x, y : array
            Points [m], broadcast together.

        Returns
        -------
        array of int
        """
        x = np.asarray(x, float)
        idx = np.zeros(x.shape, dtype=np.intp)
        for shape, k in self.regions:
            idx = np.where(shape.contains(x, y), k, idx)
        return idx

    def elevation(self, x: Any, y: Any) -> np.ndarray:
        """Ground height at points.

        Parameters
        ----------
        x, y : array
            Points [m], broadcast together.

        Returns
        -------
        array
            z [m] (0 on a flat map).
        """
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        z = np.zeros(np.broadcast(x, y).shape)
        for h in self.hills:
            z = z + h.height_m * np.exp(-((x - h.x) ** 2 + (y - h.y) ** 2) / (2 * h.sigma_m**2))
        if self.grid is not None:
            z = z + _bilinear(self.grid, x, y)[0]
        return z

    def gradient(self, x: Any, y: Any) -> tuple[np.ndarray, np.ndarray]:
        """The ground's gradient at points: analytic for hills, piecewise for the grid.

        Parameters
        ----------
        x, y : array
            Points [m], broadcast together.

        Returns
        -------
        gx, gy : array
            dz/dx, dz/dy [-].
        """
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        gx = np.zeros(np.broadcast(x, y).shape)
        gy = np.zeros_like(gx)
        for h in self.hills:
            e = h.height_m * np.exp(-((x - h.x) ** 2 + (y - h.y) ** 2) / (2 * h.sigma_m**2))
            gx = gx - e * (x - h.x) / h.sigma_m**2
            gy = gy - e * (y - h.y) / h.sigma_m**2
        if self.grid is not None:
            _, dx, dy = _bilinear(self.grid, x, y)
            gx, gy = gx + dx, gy + dy
        return gx, gy

    def pitch(self, x: Any, y: Any, heading: Any) -> np.ndarray:
        """Grade along the heading, nose-up positive: ``atan(grad z . (cos h, sin h))``.

        Parameters
        ----------
        x, y : array
            Points [m], broadcast together.
        heading : array
            [rad].

        Returns
        -------
        array
            Pitch [rad].
        """
        if not self.hills and self.grid is None:
            return np.zeros(np.broadcast(np.asarray(x), np.asarray(heading)).shape)
        gx, gy = self.gradient(x, y)
        return np.arctan(gx * np.cos(heading) + gy * np.sin(heading))

    @property
    def has_elevation(self) -> bool:
        """The map has hills or an elevation grid."""
        return bool(self.hills) or self.grid is not None

    def terrain_names(self) -> list[str]:
        """Names of the map's terrains, in index order."""
        return [t.name for t in self.terrains]

    def to_dict(self) -> dict[str, Any]:
        """The map as a JSON-ready dict."""
        return {
            "name": self.name,
            "bounds_m": list(self.bounds),
            "terrains": self.terrain_names(),
            "robot_radius_m": self.robot_radius_m,
            "radii_m": list(self.radii_m),
            "turn_in_place": self.turn_in_place,
            "reverse": self.reverse,
            "max_slope_rad": self.max_slope,
            "obstacles": [s.to_dict() for s in self.obstacles],
            "nogo": [s.to_dict() for s in self.nogo],
            "crs": self.crs,
        }


def _bilinear(g: ElevationGrid, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ny, nx = g.z_m.shape
    u = np.clip((x - g.origin_x) / g.spacing_m, 0.0, nx - 1 - 1e-12)
    v = np.clip((y - g.origin_y) / g.spacing_m, 0.0, ny - 1 - 1e-12)
    inside_x = ((x - g.origin_x) / g.spacing_m >= 0) & ((x - g.origin_x) / g.spacing_m <= nx - 1)
    inside_y = ((y - g.origin_y) / g.spacing_m >= 0) & ((y - g.origin_y) / g.spacing_m <= ny - 1)
    i = np.floor(u).astype(int)
    j = np.floor(v).astype(int)
    fu, fv = u - i, v - j
    z00, z10 = g.z_m[j, i], g.z_m[j, i + 1]
    z01, z11 = g.z_m[j + 1, i], g.z_m[j + 1, i + 1]
    z = z00 * (1 - fu) * (1 - fv) + z10 * fu * (1 - fv) + z01 * (1 - fu) * fv + z11 * fu * fv
    dzdu = (z10 - z00) * (1 - fv) + (z11 - z01) * fv
    dzdv = (z01 - z00) * (1 - fu) + (z11 - z10) * fu
    # clamped outside: flat there
    return z, np.where(inside_x, dzdu / g.spacing_m, 0.0), np.where(inside_y, dzdv / g.spacing_m, 0.0)


# ---------------------------------------------------------------------------------------
# files


def available() -> list[str]:
    """Names of the embedded maps."""
    return P.available("maps")


def _num(path: Path, where: str, v: Any, positive: bool = False) -> float:
    return number(v, f"{path}: {where}", positive=positive)


def _shape(path: Path, where: str, d: Any) -> Shape:
    if not isinstance(d, Mapping):
        raise InputError(f"{path}: {where} must be a table with rect, circle or polygon")
    known_keys(d, ("rect", "circle", "polygon", "label") + (("terrain",) if where.startswith("regions") else ()), f"{path}: {where}")
    label = str(d.get("label", ""))
    kinds = [k for k in ("rect", "circle", "polygon") if k in d]
    if len(kinds) != 1:
        raise InputError(f"{path}: {where} needs exactly one of rect, circle, polygon (got {kinds or 'none'})")
    kind = kinds[0]
    raw = d[kind]
    if kind == "polygon":
        if not isinstance(raw, list) or len(raw) < 3 or not all(isinstance(p, list) and len(p) == 2 for p in raw):
            raise InputError(f"{path}: {where}.polygon must be a list of at least 3 [x, y] points")
        vals = tuple(_num(path, f"{where}.polygon", c) for p in raw for c in p)
        return Shape("polygon", vals, label)
    n = 4 if kind == "rect" else 3
    if not isinstance(raw, list) or len(raw) != n:
        raise InputError(f"{path}: {where}.{kind} must be a list of {n} numbers")
    vals = tuple(_num(path, f"{where}.{kind}", c) for c in raw)
    if kind == "rect" and not (vals[2] > vals[0] and vals[3] > vals[1]):
        raise InputError(f"{path}: {where}.rect = {list(vals)} must be [x_min, y_min, x_max, y_max] with x_max > x_min, y_max > y_min")
    if kind == "circle" and vals[2] <= 0:
        raise InputError(f"{path}: {where}.circle radius must be > 0, got {vals[2]}")
    return Shape(kind, vals, label)


def _pose(path: Path, where: str, d: Any) -> Pose:
    if not isinstance(d, Mapping) or "x" not in d or "y" not in d:
        raise InputError(f"{path}: {where} must be a table {{ x = .., y = .., heading_deg = .. }}")
    known_keys(d, ("x", "y", "heading_deg"), f"{path}: {where}")
    return Pose(_num(path, f"{where}.x", d["x"]), _num(path, f"{where}.y", d["y"]), math.radians(_num(path, f"{where}.heading_deg", d.get("heading_deg", 0.0))))


def _terrain(path: Path, name: str, d: Any, vehicle: P.Vehicle | None = None) -> P.Terrain:
    if isinstance(d, str):
        return P.terrain(d, vehicle=vehicle)
    if not isinstance(d, Mapping):
        raise InputError(f"{path}: terrains.{name} must be a table of mu, K, c_rr, alpha")
    known_keys(d, ("mu", "K", "c_rr", "alpha", "source", "description"), f"{path}: terrains.{name}")
    values, sources = {}, {}
    for key in ("mu", "K", "c_rr", "alpha"):
        if key not in d:
            raise InputError(f"{path}: terrains.{name} is missing {key!r}")
        values[key] = _num(path, f"terrains.{name}.{key}", d[key])
    unknown = set(d) - {"mu", "K", "c_rr", "alpha", "source", "description"}
    if unknown:
        raise InputError(f"{path}: terrains.{name}: unknown field(s) {', '.join(sorted(unknown))}")
    src = str(d.get("source", f"{path.name}"))
    sources = {k: src for k in values}
    try:
        return P.Terrain(name=name, sources=sources, **values)
    except InputError as e:
        raise InputError(f"{path}: {e}") from None


_KNOWN = {
    "name", "description", "source", "vehicle", "bounds_m", "robot_radius_m", "default_terrain", "radii_m",
    "start", "goal", "terrains", "regions", "obstacles", "nogo", "elevation", "turn_in_place", "reverse", "crs",
}

#: the smallest arc radius a map may list [m]: anything tighter is a turn in place (list 0)
MIN_RADIUS_M = 0.01


def map_file(tmap: TerrainMap) -> str | None:
    """The TOML file a map was read from, when it is not an embedded map.

    A plan or profile records it (JSON key ``map_file``) so that ``profile`` and ``check`` of
    that JSON load the same map again, whatever the working folder.

    Parameters
    ----------
    tmap : TerrainMap

    Returns
    -------
    str or None
        The file's absolute path; ``None`` for an embedded map or a map built in code.
    """
    if not tmap.source or tmap.source.startswith("<"):
        return None
    src = Path(tmap.source).expanduser().resolve()
    if not src.is_file() or (src.stem in P.available("maps") and P.resolve("maps", src.stem).resolve() == src):
        return None
    return str(src)


def load_map(name_or_path: str | Path = DEFAULT_MAP, vehicle: str | None = None) -> TerrainMap:
    """Load an embedded map by name (``lab``, ``outdoor``, ``narrow``) or a TOML file.

    Parameters
    ----------
    name_or_path : str or Path
    vehicle : str, optional
        A vehicle name or TOML file that replaces the map's ``vehicle``: the embedded
        terrains' values are that vehicle's (terrain values belong to a tyre on a ground).

    Returns
    -------
    TerrainMap

    Raises
    ------
    InputError
        Naming the file and field for anything malformed.
    """
    path = P.resolve("maps", name_or_path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{path}: not valid TOML: {e}") from None
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}") from None
    if vehicle is not None:  # a file named on the command line: from the working folder, not the map's
        v = Path(vehicle).expanduser()
        data = {**data, "vehicle": str(v.resolve()) if v.suffix == ".toml" or v.exists() else str(vehicle)}
    return map_from_dict(data, path)


def map_from_dict(data: Mapping[str, Any], path: Path | str = "<map>") -> TerrainMap:
    """A terrain map from its TOML table (or a ROS map / raster it names).

    Parameters
    ----------
    data : mapping
        The parsed TOML (schema in ``docs/maps.md``).
    path : Path or str
        Its source, for messages and to resolve relative file names.

    Returns
    -------
    TerrainMap

    Raises
    ------
    InputError
        A missing or bad field, naming the file and the field.
    """
    path = Path(path)
    from .worldmap import WORLD_KEYS, relative_to_map, with_world  # ROS occupancy maps and rasters

    data = relative_to_map(data, path)
    if WORLD_KEYS & set(data) or isinstance(data.get("elevation"), str):
        return with_world(data, path, map_from_dict, _terrain, ElevationGrid, _with_max_slope)
    known_keys(data, _KNOWN | WORLD_KEYS | {"elevation"}, str(path))  # world keys: for the nearest name only
    b = data.get("bounds_m")
    if not isinstance(b, list) or len(b) != 4:
        raise InputError(f"{path}: bounds_m must be [x_min, y_min, x_max, y_max] in metres")
    bounds = tuple(_num(path, "bounds_m", v) for v in b)
    if not (bounds[2] > bounds[0] and bounds[3] > bounds[1]):
        raise InputError(f"{path}: bounds_m = {list(bounds)} must have x_max > x_min and y_max > y_min")
    veh = _map_vehicle(path, data)  # embedded terrains hold one table of values per vehicle
    inline = data.get("terrains", {})
    if not isinstance(inline, Mapping):
        raise InputError(f"{path}: terrains must be a table of terrain tables")
    default = data.get("default_terrain")
    if not isinstance(default, str):
        raise InputError(f"{path}: default_terrain must be a terrain name")
    names: list[str] = [default]
    regions_raw = data.get("regions", [])
    if not isinstance(regions_raw, list):
        raise InputError(f"{path}: regions must be an array of tables ([[regions]])")
    for k, r in enumerate(regions_raw):
        if not isinstance(r, Mapping) or not isinstance(r.get("terrain"), str):
            raise InputError(f"{path}: regions[{k}] needs terrain = \"name\"")
        if r["terrain"] not in names:
            names.append(r["terrain"])
    terrains = []
    for n in names:
        try:
            terrains.append(_terrain(path, n, inline[n], veh) if n in inline else P.terrain(n, vehicle=veh))
        except InputError as e:
            msg = str(e)
            raise InputError(msg if msg.startswith(str(path)) else f"{path}: terrain {n!r}: {msg}") from None
    regions = tuple((_shape(path, f"regions[{k}]", r), names.index(r["terrain"])) for k, r in enumerate(regions_raw))
    obstacles = tuple(_shape(path, f"obstacles[{k}]", o) for k, o in enumerate(_list(path, data, "obstacles")))
    nogo = tuple(_shape(path, f"nogo[{k}]", o) for k, o in enumerate(_list(path, data, "nogo")))
    elev = data.get("elevation", {})
    if not isinstance(elev, Mapping):
        raise InputError(f"{path}: elevation must be a table")
    known_keys(elev, ("hills", "grid"), f"{path}: elevation")
    hills = []
    for k, h in enumerate(elev.get("hills", [])):
        if not isinstance(h, Mapping):
            raise InputError(f"{path}: elevation.hills[{k}] must be a table x, y, height_m, sigma_m")
        known_keys(h, ("x", "y", "height_m", "sigma_m"), f"{path}: elevation.hills[{k}]")
        for key in ("x", "y", "height_m", "sigma_m"):
            if key not in h:
                raise InputError(f"{path}: elevation.hills[{k}] is missing {key!r}")
        hills.append(Hill(_num(path, f"elevation.hills[{k}].x", h["x"]), _num(path, f"elevation.hills[{k}].y", h["y"]),
                          _num(path, f"elevation.hills[{k}].height_m", h["height_m"]), _num(path, f"elevation.hills[{k}].sigma_m", h["sigma_m"], positive=True)))
    grid = None
    if "grid" in elev:
        g = elev["grid"]
        if isinstance(g, Mapping):
            known_keys(g, ("origin_m", "spacing_m", "z_m"), f"{path}: elevation.grid")
        try:
            z = np.asarray(g["z_m"], float)
            origin = [float(v) for v in g.get("origin_m", [bounds[0], bounds[1]])]
            spacing = _num(path, "elevation.grid.spacing_m", g["spacing_m"], positive=True)
        except (KeyError, TypeError, ValueError) as e:
            raise InputError(f"{path}: elevation.grid needs spacing_m and a rectangular z_m table of numbers ({e})") from None
        if z.ndim != 2 or min(z.shape) < 2 or not np.all(np.isfinite(z)):
            raise InputError(f"{path}: elevation.grid.z_m must be a rectangular table (>= 2 x 2) of finite heights")
        grid = ElevationGrid(origin[0], origin[1], spacing, z)
    tip = data.get("turn_in_place", True)
    if not isinstance(tip, bool):
        raise InputError(f"{path}: turn_in_place must be true or false, got {tip!r}")
    rev = data.get("reverse", False)
    if not isinstance(rev, bool):
        raise InputError(f"{path}: reverse must be true or false, got {rev!r}")
    radii = data.get("radii_m", [])
    if not isinstance(radii, list) or ("radii_m" in data and not radii):
        raise InputError(f"{path}: radii_m must be a non-empty list of turning radii [m] (leave it out to let the planner choose)")
    vals = [_num(path, "radii_m", r) for r in radii]
    for r in vals:
        if r < 0 or 0 < r < MIN_RADIUS_M:
            raise InputError(f"{path}: radii_m: {r:g} m is not a turning radius: use radii >= {MIN_RADIUS_M} m, or 0 for a turn in place")
    if 0.0 in vals and not tip:
        raise InputError(f"{path}: radii_m lists 0 (a turn in place) but turn_in_place = false")
    radii_t = tuple(sorted({r for r in vals if r > 0}))
    if "radii_m" in data and not radii_t and not tip:
        raise InputError(f"{path}: radii_m has no radius > 0 and turn_in_place = false: the vehicle cannot turn")
    start = _pose(path, "start", data["start"]) if "start" in data else None
    goal = _pose(path, "goal", data["goal"]) if "goal" in data else None
    rr = _num(path, "robot_radius_m", data.get("robot_radius_m", 0.3))
    if rr < 0:
        raise InputError(f"{path}: robot_radius_m must be >= 0, got {rr}")
    vname = data.get("vehicle", "pioneer3at")
    crs = _map_crs(path, data.get("crs"))
    m = TerrainMap(
        name=str(data.get("name", path.stem)), bounds=bounds, terrains=tuple(terrains), regions=regions,
        obstacles=obstacles, nogo=nogo, hills=tuple(hills), grid=grid, robot_radius_m=rr, radii_m=radii_t, turn_in_place=tip, arcs=bool(radii_t) or "radii_m" not in data, reverse=rev,
        vehicle_name=vname, start=start, goal=goal, description=str(data.get("description", "")), source=str(path), crs=crs,
    )
    return _with_max_slope(m)


def _map_crs(path: Path, value: Any) -> str | None:
    """The map file's ``crs`` (any form rasterio's ``CRS.from_user_input`` reads), projected: x, y are metres."""
    if value is None:
        return None
    if not isinstance(value, str) or not value.strip():
        raise InputError(f"{path}: crs must name a projected coordinate reference system (\"EPSG:32617\", a WKT or PROJ string)")
    from rasterio.crs import CRS
    from rasterio.errors import CRSError

    try:
        crs = CRS.from_user_input(value)
    except CRSError as e:
        raise InputError(f"{path}: crs = {value!r} is not a coordinate reference system ({e})") from None
    if not crs.is_projected:
        raise InputError(f"{path}: crs = {value!r} is not projected: the map's x, y are metres (use a UTM zone or another metric CRS)")
    return value.strip()


def _map_vehicle(path: Path, data: Mapping[str, Any]) -> P.Vehicle:
    """The map's vehicle (``vehicle``, default pioneer3at): the embedded terrains' values are its."""
    vname = data.get("vehicle", "pioneer3at")
    if not isinstance(vname, str):
        raise InputError(f"{path}: vehicle must be a vehicle name or path")
    try:
        return P.vehicle(vname)
    except InputError as e:
        msg = str(e)
        raise InputError(msg if msg.startswith(str(path)) else f"{path}: vehicle: {msg}") from None


def _list(path: Path, data: Mapping[str, Any], key: str) -> list[Any]:
    v = data.get(key, [])
    if not isinstance(v, list):
        raise InputError(f"{path}: {key} must be an array of tables ([[{key}]])")
    return v


def _with_max_slope(m: TerrainMap) -> TerrainMap:
    """The steepest grade on the map, sampled finely (used by the admissible heuristic)."""
    if not m.has_elevation:
        return m
    x0, y0, x1, y1 = m.bounds
    xs, ys = np.meshgrid(np.linspace(x0, x1, 241), np.linspace(y0, y1, 241))
    gx, gy = m.gradient(xs.ravel(), ys.ravel())
    slope = float(np.arctan(np.max(np.hypot(gx, gy))))
    from dataclasses import replace

    # 5 % head-room: the sampled maximum can miss the true one between grid points
    return replace(m, max_slope=min(slope * 1.05 + 1e-4, math.pi / 2 - 1e-3))


def parse_pose(text: str, what: str = "--start") -> Pose:
    """A pose from the command line, ``X,Y,HEADING_DEG`` (metres, degrees CCW from x).

    The heading is in degrees. Because a radian value is easy to pass by mistake, a plain
    heading that is not a whole number and lies within 0 < |h| <= 2 pi (``1.57``,
    ``3.1416``) is refused as ambiguous; say which with a unit suffix (``1.5deg`` or
    ``1.57rad``). Headings beyond +-360 degrees are refused too.

    Parameters
    ----------
    text : str
    what : str
        The flag it came from, for messages.

    Returns
    -------
    Pose

    Raises
    ------
    InputError
    """
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 3:
        raise InputError(f"{what} {text!r}: give X,Y,HEADING_DEG (three comma-separated numbers: metres, metres, degrees)")
    try:
        x, y = float(parts[0]), float(parts[1])
    except ValueError:
        raise InputError(f"{what} {text!r}: X and Y must be numbers in metres") from None
    h = parts[2].lower()
    unit = "deg"
    for suffix in ("deg", "rad"):
        if h.endswith(suffix):
            h, unit = h[: -len(suffix)].strip(), suffix
            break
    try:
        hv = float(h)
    except ValueError:
        raise InputError(f"{what} {text!r}: the heading {parts[2]!r} must be a number of degrees") from None
    if not all(math.isfinite(v) for v in (x, y, hv)):
        raise InputError(f"{what} {text!r}: X, Y and the heading must be finite")
    if unit == "deg" and parts[2].lower() == h and hv != int(hv) and 0 < abs(hv) <= 2 * math.pi:
        raise InputError(
            f"{what} {text!r}: the heading {hv:g} looks like radians ({hv:g} rad = {math.degrees(hv):.1f} deg); "
            f"headings are in degrees: write {math.degrees(hv):.1f}, or {hv:g}deg / {hv:g}rad to say which"
        )
    deg = hv if unit == "deg" else math.degrees(hv)
    if abs(deg) > 360:
        raise InputError(f"{what} {text!r}: heading {deg:g} deg is beyond +-360 deg")
    return Pose(x, y, math.radians(deg))


def maps_dir() -> Path:
    """The directory of the embedded maps (``scenarios/maps``)."""
    return Path(str(resources.files("skidsteer.scenarios").joinpath("maps")))



def map_with_values(tmap: "TerrainMap", vehicle: P.Vehicle, values: dict[str, float], terrain_name: str | None) -> tuple["TerrainMap", P.Vehicle]:
    """A map and vehicle with chapter values applied (a calibrated model flows into planning).

    Vehicle symbols go to the vehicle, terrain symbols (mu, K, c_rr, alpha) to the map
    terrain ``terrain_name``; the other terrains keep theirs.

    Parameters
    ----------
    tmap : TerrainMap
    vehicle : Vehicle
    values : dict of str to float
        Parameter values by symbol.
    terrain_name : str, optional
        The map terrain the terrain values belong to.

    Returns
    -------
    tmap : TerrainMap
    vehicle : Vehicle
    """
    tnames = {f.name for f in fields(P.Terrain)} - {"name", "sources"}
    tvals = {k: v for k, v in values.items() if k in tnames}
    vvals = {k: v for k, v in values.items() if k not in tnames}
    vehicle, _ = P.with_values(vehicle, tmap.terrains[0], vvals)
    if tvals:
        names = [t.name for t in tmap.terrains]
        if terrain_name not in names:
            raise InputError(f"terrain {terrain_name!r} of the parameter file is not on map {tmap.name!r} (its terrains: {', '.join(names)}); set params_terrain")
        tmap = replace(tmap, terrains=tuple(P.with_values(vehicle, t, tvals)[1] if t.name == terrain_name else t for t in tmap.terrains))
    return tmap, vehicle

__all__ = ["TerrainMap", "Shape", "Hill", "ElevationGrid", "Pose", "parse_pose", "load_map", "map_from_dict", "available", "DEFAULT_MAP", "map_with_values", "sample_radius_m"]


# ---------------------------------------------------------------------------------------
# raster for the planner's callbacks


@dataclass(frozen=True)
class MapRaster:
    """The map on a grid of ``res_m`` cells, for fast look-ups inside OMPL callbacks.

    ``free`` is conservative: a cell is free only when the robot disc is clear at every point
    of the cell (signed distance at the centre beyond the robot radius plus the half
    diagonal). Terrain and grade are those at the cell centre. The final route is
    re-evaluated on the exact map (``TerrainMap``), not on the raster.

    Attributes
    ----------
    x0, y0 : float
        Corner [m].
    res_m : float
        Cell size [m].
    free, terrain, gx, gy : array, shape (ny, nx)
        Free cells, terrain index, dz/dx and dz/dy.
    clear_m : array, shape (ny, nx)
        A lower bound of ``TerrainMap.clearance_m`` at every point of the cell (at the
        centre less the half diagonal) [m]: ``clear_m > r'`` is the cell free for a disc of
        radius ``r'`` (``free`` is ``r' = robot_radius_m``).
    """

    x0: float
    y0: float
    res_m: float
    free: np.ndarray  # (ny, nx) bool
    terrain: np.ndarray  # (ny, nx) intp
    gx: np.ndarray  # (ny, nx) dz/dx
    gy: np.ndarray
    clear_m: np.ndarray  # (ny, nx) float32: least clearance of any point of the cell [m]

    def _ij(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        i = np.floor((x - self.x0) / self.res_m).astype(np.intp)
        j = np.floor((y - self.y0) / self.res_m).astype(np.intp)
        ny, nx = self.free.shape
        inside = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
        return np.clip(i, 0, nx - 1), np.clip(j, 0, ny - 1), inside

    def is_free(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Whether the cells under points are free (False outside the raster).

        Parameters
        ----------
        x, y : array
            Points [m], broadcast together.

        Returns
        -------
        array of bool
        """
        i, j, inside = self._ij(x, y)
        return self.free[j, i] & inside

    def terrain_index(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Terrain index of the cells under points.

        Parameters
        ----------
        x, y : array
            Points [m], broadcast together.

        Returns
        -------
        array of int
        """
        i, j, _ = self._ij(x, y)
        return self.terrain[j, i]

    def pitch(self, x: np.ndarray, y: np.ndarray, heading: np.ndarray) -> np.ndarray:
        """Grade along the heading [rad] from the cells' gradients, nose-up positive.

        Parameters
        ----------
        x, y : array
            Points [m], broadcast together.
        heading : array
            [rad].

        Returns
        -------
        array
            ``atan(grad z . (cos h, sin h))`` [rad].
        """
        i, j, _ = self._ij(x, y)
        return np.arctan(self.gx[j, i] * np.cos(heading) + self.gy[j, i] * np.sin(heading))


def sample_radius_m(robot_radius_m: float, ds_m: float, min_turn_radius_m: Any = math.inf) -> Any:
    """The clearance samples spaced ``ds_m`` along a path must have for the whole continuous path to clear ``robot_radius_m``.

    Two samples at most ``ds_m`` apart along a path whose curvature is at most
    ``1 / min_turn_radius_m`` bound a piece of it that lies within the sagitta
    ``s = R (1 - cos(ds / 2R))`` of their chord, the chord at most ``ds`` long. A point
    obstacle farther than ``r'`` from both ends of the chord is at least
    ``sqrt(r'^2 - (ds/2)^2)`` from the chord, so ``r' = sqrt((r + s)^2 + (ds/2)^2)`` keeps
    the path ``r`` clear (a straight chord: ``s = 0``); ``r + ds/2`` (every point of the
    path within ``ds/2`` of a sample) bounds it when the arc turns more than half a turn
    between samples.

    Parameters
    ----------
    robot_radius_m : float
        The clearance the continuous path must keep [m].
    ds_m : float
        Largest distance along the path between consecutive samples [m].
    min_turn_radius_m : float or array
        Smallest turning radius of the path between the samples [m] (``inf``: straight).

    Returns
    -------
    float or array
        [m], ``>= robot_radius_m`` (an array for an array of radii).
    """
    r, h = float(robot_radius_m), float(ds_m)
    big = np.asarray(min_turn_radius_m, float)
    loose = r + h / 2
    with np.errstate(divide="ignore", invalid="ignore"):
        half = h / (2 * big)
        sag = np.where(np.isinf(big), 0.0, big * (1.0 - np.cos(half)))
        out = np.where((big > 0) & (half <= math.pi / 2), np.minimum(loose, np.hypot(r + sag, h / 2)), loose)
    return float(out) if out.ndim == 0 else out


_RASTERS: dict[int, tuple[TerrainMap, MapRaster]] = {}


#: most cells of the planner's raster of a map (a 200 m x 200 m area at 5 cm)
MAX_RASTER_CELLS = 16_000_000


def raster(m: TerrainMap, res_m: float = 0.05) -> MapRaster:
    """The (cached) raster of a map.

    Parameters
    ----------
    m : TerrainMap
    res_m : float
        Cell size [m].

    Returns
    -------
    MapRaster
    """
    hit = _RASTERS.get(id(m))
    if hit is not None and hit[0] is m and hit[1].res_m == res_m:
        return hit[1]
    x0, y0, x1, y1 = m.bounds
    nx = max(1, int(math.ceil((x1 - x0) / res_m)))
    ny = max(1, int(math.ceil((y1 - y0) / res_m)))
    if nx * ny > MAX_RASTER_CELLS:  # bounded work: refuse before allocating (~100 bytes a cell)
        raise InputError(f"map {m.name!r}: bounds_m {[float(b) for b in m.bounds]} are {nx} x {ny} = {nx * ny:,} cells of {res_m:g} m, more than the "
                         f"{MAX_RASTER_CELLS:,} the planner tabulates; plan a smaller area (bounds_m) or split the route")
    xc = x0 + (np.arange(nx) + 0.5) * res_m
    yc = y0 + (np.arange(ny) + 0.5) * res_m
    X, Y = np.meshgrid(xc, yc)
    half_diag = res_m * math.sqrt(2) / 2
    r = m.robot_radius_m + half_diag
    free = (X >= x0 + r) & (X <= x1 - r) & (Y >= y0 + r) & (Y <= y1 - r)
    for s in m.obstacles + m.nogo:
        free &= s.signed_distance(X, Y) > r
    terr = m.terrain_index(X, Y)
    gx, gy = m.gradient(X, Y) if m.has_elevation else (np.zeros_like(X), np.zeros_like(X))
    clear = (m.clearance_m(X, Y) - half_diag).astype(np.float32)
    out = MapRaster(x0, y0, res_m, free, terr, gx, gy, clear)
    if len(_RASTERS) > 16:
        _RASTERS.clear()
    _RASTERS[id(m)] = (m, out)
    return out
