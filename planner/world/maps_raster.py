"""A map on a grid of cells for fast look-ups inside the planner's callbacks, and the
clearance that path samples need for the continuous path between them to be clear.

The raster is conservative (a cell is free only when the robot disc is clear at every point
of it); the final route is re-evaluated on the exact map (``maps_model.TerrainMap``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from skidsteer.model.errors import InputError

from .maps_model import TerrainMap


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


__all__ = ["MapRaster", "raster", "sample_radius_m", "MAX_RASTER_CELLS"]
