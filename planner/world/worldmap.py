"""Maps from the robot's world: ROS ``map_server`` occupancy grids, elevation rasters
(GeoTIFF or any raster GDAL reads, through ``rasterio``) and terrain-class rasters, as
parts of a map TOML (``planner/world/maps.py``)::

    occupancy = "site.yaml"          # map_server YAML + PGM/PNG; unknown cells are no-go
    elevation = "dem.tif"            # heights [m]; slopes -> pitch as elevation.grid does
    terrain_raster = "classes.tif"   # integer classes ...
    [terrain_legend]                 # ... named: class code = terrain name
    1 = "asphalt"
    2 = "grass"

Relative paths (these and ``vehicle = "..."``) resolve from the map file's folder.
``bounds_m`` may be left out: the occupancy grid's extent (else the elevation raster's)
is used. A raster larger than the planning area is read by window (``rasterio.windows``):
only the cells under ``bounds_m`` (plus one cell) are read.

This module reads those layers and lays them over the map the rest of the TOML describes
(``planner.maps.map_from_dict`` composes the two): the occupancy map is read by
``worldmap_occupancy`` (its image by ``worldmap_image``), rasters by ``worldmap_raster``.

Occupancy (ROS map_server, trinary mode): a pixel's occupancy probability is
``p = 1 - value / white`` (``value / white`` with ``negate: 1``); ``p > occupied_thresh``
is occupied, ``p < free_thresh`` free, anything between unknown; the value is scaled by the
image's own full scale (8- or 16-bit PNG, a PGM's maxval, 1-bit, palette), colour averaged,
and a pixel that is not fully opaque is unknown. Occupied and unknown cells
are one no-go :class:`~skidsteer.planner.world.worldmap_occupancy.GridShape` whose signed distance
is that of the union of its cells.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from skidsteer.model import params as P
from skidsteer.model.errors import InputError

from .maps_model import ElevationGrid, TerrainMap, with_max_slope
from .worldmap_occupancy import GridShape, read_map_yaml, read_occupancy, relative_path
from .worldmap_raster import RasterWindow, read_raster_window

WORLD_KEYS = frozenset({"occupancy", "terrain_raster", "terrain_legend"})


def has_world(data: Mapping[str, Any]) -> bool:
    """Whether a map's table names a world layer (occupancy map, elevation or terrain raster).

    Parameters
    ----------
    data : mapping
        The parsed map TOML.

    Returns
    -------
    bool
    """
    return bool(WORLD_KEYS & set(data)) or isinstance(data.get("elevation"), str)


def relative_to_map(data: Mapping[str, Any], path: Path) -> dict[str, Any]:
    """The map's table with ``vehicle = "file.toml"`` and the raster paths resolved from the map file's folder.

    Parameters
    ----------
    data : mapping
        The parsed map TOML.
    path : Path
        The map file.

    Returns
    -------
    dict
    """
    out = dict(data)
    v = out.get("vehicle")
    if isinstance(v, str) and (v.endswith(".toml") or "/" in v) and str(path) != "<map>":
        out["vehicle"] = str(relative_path(path, v))
    for k in ("occupancy", "terrain_raster") + (("elevation",) if isinstance(out.get("elevation"), str) else ()):
        if isinstance(out.get(k), str) and str(path) != "<map>":
            out[k] = str(relative_path(path, out[k]))
    return out


def map_input_files(name_or_path: str | Path) -> list[Path]:
    """Every file reading a map reads (the map TOML and the files it names).

    Those are a vehicle file, the occupancy YAML and its image, the elevation and terrain
    rasters, and terrain files named by path. Best effort and cheap (the TOML and the YAML are parsed, no raster is opened): a map
    that cannot be parsed gives what was found so far; loading it reports the problem.
    Used to refuse an output that would overwrite one of them (``fileio.check_outputs``).

    Parameters
    ----------
    name_or_path : str or Path
        An embedded map name or a map TOML file.

    Returns
    -------
    list of Path
    """
    try:
        path = P.resolve("maps", name_or_path)
    except InputError:
        return []
    out = [path]
    try:
        with open(path, "rb") as fh:
            data = relative_to_map(tomllib.load(fh), path)
    except (OSError, ValueError):
        return out
    for k in ("vehicle", "occupancy", "terrain_raster", "elevation"):
        v = data.get(k)
        if isinstance(v, str) and Path(v).exists():
            out.append(Path(v))
    terrains = data.get("terrains")
    if isinstance(terrains, Mapping):
        out += [Path(v) for v in terrains.values() if isinstance(v, str) and Path(v).exists()]
    occ = data.get("occupancy")
    if isinstance(occ, str) and Path(occ).is_file():
        try:
            img = read_map_yaml(Path(occ)).get("image")
        except InputError:
            img = None
        if isinstance(img, str):
            out.append(relative_path(Path(occ), img))
    return out


@dataclass(frozen=True)
class WorldLayers:
    """The layers a map's world files give before the rest of its TOML is read.

    Attributes
    ----------
    table : dict
        The map's table without the world keys, with ``bounds_m`` (the occupancy grid's or
        the rasters' extent when the file leaves them out).
    occupancy : GridShape or None
        Occupied and unknown cells: one more no-go area.
    elevation : ElevationGrid or None
        Heights [m] at the elevation raster's cell centres.
    elevation_crs : str or None
        The elevation raster's coordinate reference system.
    """

    table: dict[str, Any]
    occupancy: GridShape | None = None
    elevation: ElevationGrid | None = None
    elevation_crs: str | None = None


def _elevation(path: Path, bounds: tuple[float, float, float, float] | None) -> tuple[ElevationGrid, RasterWindow]:
    rw = read_raster_window(path, bounds)
    if rw.values.shape[0] < 2 or rw.values.shape[1] < 2:
        raise InputError(f"{path}: fewer than 2 x 2 cells under bounds_m {list(bounds) if bounds else ''}")
    z = rw.values.astype(float)
    if rw.nodata.any() or not np.all(np.isfinite(z)):
        j, i = np.argwhere(rw.nodata | ~np.isfinite(z))[0]
        raise InputError(f"{path}: no height (nodata) at x = {rw.x0 + (i + 0.5) * rw.res_m:g} m, y = {rw.y0 + (j + 0.5) * rw.res_m:g} m "
                         "inside the planning area; fill it or make bounds_m smaller")
    # heights at the cell centres, as elevation.grid's nodes
    return ElevationGrid(rw.x0 + 0.5 * rw.res_m, rw.y0 + 0.5 * rw.res_m, rw.res_m, z), rw


def _extent(rw: RasterWindow) -> tuple[float, float, float, float]:
    return (rw.x0, rw.y0, rw.x0 + rw.res_m * rw.values.shape[1], rw.y0 + rw.res_m * rw.values.shape[0])


def read_world(data: Mapping[str, Any], path: Path) -> WorldLayers:
    """Read the occupancy map and the elevation raster a map's table names.

    Parameters
    ----------
    data : mapping
        The map's table, paths resolved (:func:`relative_to_map`).
    path : Path
        The map file.

    Returns
    -------
    WorldLayers

    Raises
    ------
    InputError
        A missing or unreadable file, or no ``bounds_m`` and no layer to take them from.
    """
    table = {k: v for k, v in data.items() if k not in WORLD_KEYS and not (k == "elevation" and isinstance(v, str))}
    bounds = tuple(data["bounds_m"]) if isinstance(data.get("bounds_m"), list) and len(data["bounds_m"]) == 4 else None
    if bounds is not None and not all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in bounds):
        bounds = None  # the map's own reading reports it
    occ = None
    if "occupancy" in data:
        if not isinstance(data["occupancy"], str):
            raise InputError(f"{path}: occupancy must be the path of a map_server YAML file")
        yp = Path(data["occupancy"])
        if not yp.exists():
            raise InputError(f"{path}: occupancy {yp}: no such file")
        occ, extent = read_occupancy(yp, bounds)
        if bounds is None:
            bounds = extent
    elev, crs = None, None
    if isinstance(data.get("elevation"), str):
        ep = Path(data["elevation"])
        if not ep.exists():
            raise InputError(f"{path}: elevation {ep}: no such file")
        elev, rw = _elevation(ep, bounds)
        crs = rw.crs
        if bounds is None:
            bounds = _extent(rw)
    if bounds is None and "terrain_raster" in data:
        bounds = _extent(read_raster_window(Path(data["terrain_raster"]), None))
    if "bounds_m" not in table:
        if bounds is None:
            raise InputError(f"{path}: bounds_m is missing (and no occupancy or elevation raster gives them)")
        table["bounds_m"] = [float(b) for b in bounds]
    return WorldLayers(table, occ, elev, crs)


def layer_changes(m: TerrainMap, layers: WorldLayers, data: Mapping[str, Any], path: Path) -> dict[str, Any]:
    """The map's fields the occupancy and elevation layers change (``nogo``, ``grid``, ``crs``).

    Parameters
    ----------
    m : TerrainMap
        The map the rest of the TOML describes.
    layers : WorldLayers
    data : mapping
        The map's table (for the elevation raster's path in messages).
    path : Path
        The map file.

    Returns
    -------
    dict
        Field name -> new value, for ``dataclasses.replace``.

    Raises
    ------
    InputError
        A ``crs`` in the map file that is not the elevation raster's.
    """
    changes: dict[str, Any] = {}
    if layers.occupancy is not None:
        changes["nogo"] = m.nogo + (layers.occupancy,)
    if layers.elevation is not None:
        changes["grid"] = layers.elevation
        crs = _same_crs(path, m.crs, layers.elevation_crs, Path(data["elevation"]))
        if crs != m.crs:
            changes["crs"] = crs
    return changes


def with_layers(m: TerrainMap, changes: Mapping[str, Any], elevation: ElevationGrid | None) -> TerrainMap:
    """The map with the world layers' changes and, with an elevation raster, its steepest grade.

    Parameters
    ----------
    m : TerrainMap
    changes : mapping
        Field name -> new value (:func:`layer_changes`, terrain regions).
    elevation : ElevationGrid or None
        The elevation raster's grid.

    Returns
    -------
    TerrainMap
    """
    if not changes:
        return m
    m2 = replace(m, **changes)
    if elevation is not None:
        m2 = with_max_slope(m2)
        m2 = replace(m2, max_slope=max(m2.max_slope, min(_grid_max_slope(elevation) + 1e-4, math.pi / 2 - 1e-3)))
    return m2


def _grid_max_slope(g: Any) -> float:
    """Largest |grad z| of a bilinear grid: it is reached at a cell corner."""
    z, s = g.z_m, g.spacing_m
    dx = np.diff(z, axis=1) / s  # (ny, nx-1): along x, on each row
    dy = np.diff(z, axis=0) / s  # (ny-1, nx)
    best = 0.0
    for gx in (dx[:-1, :], dx[1:, :]):
        for gy in (dy[:, :-1], dy[:, 1:]):
            best = max(best, float(np.max(np.hypot(gx, gy))))
    return math.atan(best)


def terrain_classes(data: Mapping[str, Any], path: Path, bounds: tuple[float, float, float, float]) -> list[tuple[int, str, GridShape]]:
    """The classes of a terrain raster under ``bounds``, named by the map's ``[terrain_legend]``.

    Parameters
    ----------
    data : mapping
        The map's table (``terrain_raster``, ``terrain_legend``).
    path : Path
        The map file.
    bounds : (float, float, float, float)
        ``(x0, y0, x1, y1)`` [m] of the map.

    Returns
    -------
    list of (int, str, GridShape)
        Class code, terrain name and the class's cells, for each class present, by code.

    Raises
    ------
    InputError
        A legend that is missing or malformed, non-integer values, or a class the legend
        does not name.
    """
    rp, legend = data.get("terrain_raster"), data.get("terrain_legend")
    if not isinstance(rp, str) or not isinstance(legend, Mapping) or not legend:
        raise InputError(f"{path}: terrain_raster = \"classes.tif\" needs a [terrain_legend] table (class code = \"terrain name\") and the other way round")
    codes: dict[int, str] = {}
    for k, v in legend.items():
        try:
            code = int(k)
        except ValueError:
            raise InputError(f"{path}: terrain_legend key {k!r} is not an integer class code") from None
        if not isinstance(v, str):
            raise InputError(f"{path}: terrain_legend.{k} must be a terrain name")
        codes[code] = v
    rw = read_raster_window(Path(rp), tuple(bounds))
    vals = rw.values
    if not np.issubdtype(vals.dtype, np.integer) and not np.all(np.mod(vals[~rw.nodata], 1) == 0):
        raise InputError(f"{rp}: class raster holds non-integer values; a terrain raster holds class codes")
    present = set(np.unique(vals[~rw.nodata]).astype(int).tolist())
    unknown = sorted(present - set(codes))
    if unknown:
        j, i = np.argwhere((vals == unknown[0]) & ~rw.nodata)[0]
        raise InputError(f"{rp}: class {unknown[0]} (at x = {rw.x0 + (i + 0.5) * rw.res_m:g}, y = {rw.y0 + (j + 0.5) * rw.res_m:g} m) "
                         f"is not in [terrain_legend] ({', '.join(map(str, sorted(codes)))})")
    return [(code, name, _mask_shape((vals == code) & ~rw.nodata, rw, f"{Path(rp).name}: class {code}"))
            for code, name in sorted(codes.items()) if code in present]


def _same_crs(path: Path, declared: str | None, raster: str | None, raster_path: Path) -> str | None:
    """The map's CRS: the raster's, which a ``crs`` key in the map file must agree with."""
    if raster is None:
        return declared
    if declared is not None:
        from rasterio.crs import CRS

        if CRS.from_user_input(declared) != CRS.from_user_input(raster):
            raise InputError(f"{path}: crs = {declared!r} but {raster_path} is in {raster}: the map's x, y are the raster's coordinates")
    return raster


def _mask_shape(mask: np.ndarray, rw: RasterWindow, label: str) -> GridShape:
    """A class mask (only ``contains`` is used for terrain; the distance is a by-product)."""
    return GridShape(rw.x0, rw.y0, rw.res_m, 0.0, np.ascontiguousarray(mask), np.where(mask, -rw.res_m, rw.res_m), False, label)


__all__ = ["WORLD_KEYS", "WorldLayers", "has_world", "layer_changes", "map_input_files", "read_world", "relative_to_map", "terrain_classes",
           "with_layers"]
