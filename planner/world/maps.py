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
from dataclasses import fields, replace
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.validate import known_keys, number

from .maps_model import ElevationGrid, Hill, Pose, Shape, TerrainMap, with_max_slope
from .worldmap import WORLD_KEYS, has_world, layer_changes, read_world, relative_to_map, terrain_classes, with_layers

DEFAULT_MAP = "outdoor"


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
    data = relative_to_map(data, path)
    if not has_world(data):
        return _toml_map(data, path)
    layers = read_world(data, path)  # ROS occupancy maps and rasters, read before the rest
    m = _toml_map(layers.table, path)
    changes = layer_changes(m, layers, data, path)
    if "terrain_raster" in data or "terrain_legend" in data:
        changes.update(_raster_terrains(data, path, m))
    return with_layers(m, changes, layers.elevation)


def _raster_terrains(data: Mapping[str, Any], path: Path, m: TerrainMap) -> dict[str, Any]:
    """The terrains and regions a terrain raster adds (its classes named by the legend)."""
    terrains = list(m.terrains)
    names = [t.name for t in terrains]
    inline = data.get("terrains", {}) if isinstance(data.get("terrains"), Mapping) else {}
    regions = []
    for code, name, shape in terrain_classes(data, path, tuple(m.bounds)):
        if name not in names:
            try:
                veh = P.vehicle(m.vehicle_name)  # embedded terrains: this vehicle's values
                terrains.append(_terrain(path, name, inline[name], veh) if name in inline else P.terrain(name, vehicle=veh))
            except InputError as e:
                raise InputError(f"{path}: terrain_legend.{code}: {e}") from None
            names.append(name)
        regions.append((shape, names.index(name)))
    # the raster first: [[regions]] in the TOML drawn over it win (later regions win)
    return {"terrains": tuple(terrains), "regions": tuple(regions) + tuple(m.regions)}


def _bounds(path: Path, data: Mapping[str, Any]) -> tuple[float, float, float, float]:
    b = data.get("bounds_m")
    if not isinstance(b, list) or len(b) != 4:
        raise InputError(f"{path}: bounds_m must be [x_min, y_min, x_max, y_max] in metres")
    bounds = tuple(_num(path, "bounds_m", v) for v in b)
    if not (bounds[2] > bounds[0] and bounds[3] > bounds[1]):
        raise InputError(f"{path}: bounds_m = {list(bounds)} must have x_max > x_min and y_max > y_min")
    return bounds  # type: ignore[return-value]


def _terrains(path: Path, data: Mapping[str, Any], veh: P.Vehicle) -> tuple[tuple[P.Terrain, ...], tuple[tuple[Shape, int], ...]]:
    """The map's terrains (the default first, then each region's) and its regions."""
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
    return tuple(terrains), regions


def _hills(path: Path, elev: Mapping[str, Any]) -> tuple[Hill, ...]:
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
    return tuple(hills)


def _grid(path: Path, elev: Mapping[str, Any], bounds: tuple[float, float, float, float]) -> ElevationGrid | None:
    if "grid" not in elev:
        return None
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
    return ElevationGrid(origin[0], origin[1], spacing, z)


def _flag(path: Path, data: Mapping[str, Any], key: str, default: bool) -> bool:
    v = data.get(key, default)
    if not isinstance(v, bool):
        raise InputError(f"{path}: {key} must be true or false, got {v!r}")
    return v


def _radii(path: Path, data: Mapping[str, Any], tip: bool) -> tuple[float, ...]:
    """The map's arc radii [m] > 0, sorted (a listed 0 is a turn in place)."""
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
    return radii_t


def _toml_map(data: Mapping[str, Any], path: Path) -> TerrainMap:
    """The map a TOML table describes itself (no world layers), fields checked in file order."""
    known_keys(data, _KNOWN | WORLD_KEYS | {"elevation"}, str(path))  # world keys: for the nearest name only
    bounds = _bounds(path, data)
    veh = _map_vehicle(path, data)  # embedded terrains hold one table of values per vehicle
    terrains, regions = _terrains(path, data, veh)
    obstacles = tuple(_shape(path, f"obstacles[{k}]", o) for k, o in enumerate(_list(path, data, "obstacles")))
    nogo = tuple(_shape(path, f"nogo[{k}]", o) for k, o in enumerate(_list(path, data, "nogo")))
    elev = data.get("elevation", {})
    if not isinstance(elev, Mapping):
        raise InputError(f"{path}: elevation must be a table")
    known_keys(elev, ("hills", "grid"), f"{path}: elevation")
    hills = _hills(path, elev)
    grid = _grid(path, elev, bounds)
    tip = _flag(path, data, "turn_in_place", True)
    rev = _flag(path, data, "reverse", False)
    radii_t = _radii(path, data, tip)
    start = _pose(path, "start", data["start"]) if "start" in data else None
    goal = _pose(path, "goal", data["goal"]) if "goal" in data else None
    rr = _num(path, "robot_radius_m", data.get("robot_radius_m", 0.3))
    if rr < 0:
        raise InputError(f"{path}: robot_radius_m must be >= 0, got {rr}")
    vname = data.get("vehicle", "pioneer3at")
    crs = _map_crs(path, data.get("crs"))
    m = TerrainMap(
        name=str(data.get("name", path.stem)), bounds=bounds, terrains=terrains, regions=regions,
        obstacles=obstacles, nogo=nogo, hills=hills, grid=grid, robot_radius_m=rr, radii_m=radii_t, turn_in_place=tip, arcs=bool(radii_t) or "radii_m" not in data, reverse=rev,
        vehicle_name=vname, start=start, goal=goal, description=str(data.get("description", "")), source=str(path), crs=crs,
    )
    return with_max_slope(m)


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

__all__ = ["parse_pose", "load_map", "map_from_dict", "available", "DEFAULT_MAP", "map_with_values", "map_file", "maps_dir", "MIN_RADIUS_M"]
