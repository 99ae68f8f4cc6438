"""The terrain map's data model: shapes, hills, an elevation grid, poses and the
:class:`TerrainMap`, with the look-ups a planner asks of it (free space and clearance for a
disc robot, the terrain under a point, elevation, gradient and the grade along a heading).

Maps are read from TOML files by ``planner.maps`` (``load_map``); the raster the planner's
callbacks look up is ``planner.maps_raster``. All lengths in metres, angles in radians;
the look-ups are vectorised over numpy arrays of points of shape (N,).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from skidsteer.model import params as P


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


def with_max_slope(m: TerrainMap) -> TerrainMap:
    """The map with its steepest grade, sampled finely (used by the admissible heuristic).

    Parameters
    ----------
    m : TerrainMap

    Returns
    -------
    TerrainMap
        ``m`` with ``max_slope`` [rad] set (unchanged without elevation).
    """
    if not m.has_elevation:
        return m
    x0, y0, x1, y1 = m.bounds
    xs, ys = np.meshgrid(np.linspace(x0, x1, 241), np.linspace(y0, y1, 241))
    gx, gy = m.gradient(xs.ravel(), ys.ravel())
    slope = float(np.arctan(np.max(np.hypot(gx, gy))))
    # 5 % head-room: the sampled maximum can miss the true one between grid points
    return replace(m, max_slope=min(slope * 1.05 + 1e-4, math.pi / 2 - 1e-3))


__all__ = ["Shape", "Hill", "ElevationGrid", "Pose", "TerrainMap", "with_max_slope"]
