"""Maps from the robot's world: ROS ``map_server`` occupancy grids, elevation rasters
(GeoTIFF or any raster GDAL reads, through ``rasterio``) and terrain-class rasters, as
parts of a map TOML (``planner/maps.py``)::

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

Occupancy (ROS map_server, trinary mode): a pixel's occupancy probability is
``p = 1 - value / white`` (``value / white`` with ``negate: 1``); ``p > occupied_thresh``
is occupied, ``p < free_thresh`` free, anything between unknown; the value is scaled by the
image's own full scale (8- or 16-bit PNG, a PGM's maxval, 1-bit, palette), colour averaged,
and a pixel that is not fully opaque is unknown. Occupied and unknown cells
are one no-go :class:`GridShape` whose signed distance is that of the union of its cells.
The image's first row is the top (largest y); ``origin: [x, y, yaw]`` is the pose of its
lower-left corner in the map frame.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping

import numpy as np

from skidsteer.model.errors import InputError
from skidsteer.model.validate import number

WORLD_KEYS = frozenset({"occupancy", "terrain_raster", "terrain_legend"})

#: most cells read from one image or raster (5000 x 5000): the window under ``bounds_m``,
#: or the whole file without them. A header may declare any size (a 100000 x 100000 PGM of
#: a few bytes): it is refused before anything is read or allocated.
MAX_READ_CELLS = 25_000_000


def _check_cells(path: Path, w: int, h: int, bounded: bool) -> None:
    if w * h > MAX_READ_CELLS:
        how = "the window under bounds_m" if bounded else "the whole image (no bounds_m)"
        raise InputError(f"{path}: {how} is {w} x {h} = {w * h:,} cells, more than the {MAX_READ_CELLS:,} a map reads; "
                         "give bounds_m for the planning area, or downsample the image")


# ---------------------------------------------------------------------------------------
# a raster as a shape


@dataclass(frozen=True, eq=False)
class GridShape:
    """Cells of a raster as a shape: the union of the cells where ``inside`` is True.

    Attributes
    ----------
    x0, y0 : float
        Map-frame position [m] of the grid's lower-left corner.
    res_m : float
        Cell size [m].
    yaw : float
        Rotation [rad] of the grid about (x0, y0), CCW.
    inside : ndarray (ny, nx) of bool
        Row 0 is the bottom row (smallest y in the grid frame).
    sdf : ndarray (ny, nx)
        Signed distance [m] from each cell centre to the union's boundary (negative inside).
    beyond_inside : bool
        Whether points beyond the grid count as inside (unknown space is no-go).
    label : str
    """

    x0: float
    y0: float
    res_m: float
    yaw: float
    inside: np.ndarray
    sdf: np.ndarray
    beyond_inside: bool = True
    label: str = ""
    kind: str = "grid"

    def _uv(self, x: Any, y: Any) -> tuple[np.ndarray, np.ndarray]:
        dx, dy = np.asarray(x, float) - self.x0, np.asarray(y, float) - self.y0
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (c * dx + s * dy) / self.res_m, (-s * dx + c * dy) / self.res_m  # in cells

    def signed_distance(self, x: Any, y: Any) -> np.ndarray:
        """Signed distance to the union's boundary, bilinear between cell centres (exact at the centres).

        Parameters
        ----------
        x, y : array
            Points [m], broadcast together.

        Returns
        -------
        array
            [m], negative inside.
        """
        u, v = self._uv(x, y)
        ny, nx = self.sdf.shape
        fu, fv = u - 0.5, v - 0.5
        i = np.clip(np.floor(fu).astype(np.intp), 0, max(nx - 2, 0))
        j = np.clip(np.floor(fv).astype(np.intp), 0, max(ny - 2, 0))
        a = np.clip(fu - i, 0.0, 1.0)
        b = np.clip(fv - j, 0.0, 1.0)
        i1, j1 = np.minimum(i + 1, nx - 1), np.minimum(j + 1, ny - 1)
        d = (self.sdf[j, i] * (1 - a) * (1 - b) + self.sdf[j, i1] * a * (1 - b)
             + self.sdf[j1, i] * (1 - a) * b + self.sdf[j1, i1] * a * b)
        beyond = (u < 0) | (v < 0) | (u > nx) | (v > ny)
        if self.beyond_inside:  # outside the grid is unknown: as deep inside as it is out
            d = np.where(beyond, -np.maximum(np.maximum(-u, u - nx), np.maximum(-v, v - ny)) * self.res_m, d)
        return d

    def contains(self, x: Any, y: Any) -> np.ndarray:
        """Whether points lie in the cells of the union (nearest cell).

        Parameters
        ----------
        x, y : array
            Points [m], broadcast together.

        Returns
        -------
        array of bool
        """
        u, v = self._uv(x, y)
        ny, nx = self.inside.shape
        i, j = np.floor(u).astype(np.intp), np.floor(v).astype(np.intp)
        ok = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
        hit = self.inside[np.clip(j, 0, ny - 1), np.clip(i, 0, nx - 1)]
        return np.where(ok, hit, self.beyond_inside)

    def outline(self) -> np.ndarray:
        """Not drawn as one polygon (plots show the map's free space instead)."""
        return np.zeros((0, 2))

    def to_dict(self) -> dict[str, Any]:
        """The shape as a JSON-ready summary (its source and cell grid, not the cells)."""
        ny, nx = self.inside.shape
        return {"kind": "grid", "label": self.label, "cells": [nx, ny], "resolution_m": self.res_m,
                "origin_m": [self.x0, self.y0], "yaw_rad": self.yaw, "cells_inside": int(self.inside.sum())}


def grid_shape(inside: np.ndarray, x0: float, y0: float, res_m: float, yaw: float = 0.0, *, beyond_inside: bool = True, label: str = "") -> GridShape:
    """A :class:`GridShape` of a boolean grid.

    With the exact distance from every cell centre to the nearest cell of the other kind (a
    box distance, via the Euclidean distance transform).

    Parameters
    ----------
    inside : array of bool, shape (ny, nx)
        Cells of the union (row 0 at ``y0``).
    x0, y0 : float
        Corner of cell (0, 0) [m].
    res_m : float
        Cell size [m].
    yaw : float
        Rotation of the grid [rad].
    beyond_inside : bool
        Points outside the grid count as inside (a map's edge is no-go).
    label : str

    Returns
    -------
    GridShape
    """
    from scipy.ndimage import distance_transform_edt

    inside = np.ascontiguousarray(inside, bool)
    sdf = np.empty(inside.shape)
    for want, sign in ((True, 1.0), (False, -1.0)):
        region = ~inside if want else inside  # cells whose distance to the other kind we need
        if not region.any():
            continue
        other = ~region
        if not other.any():
            sdf[region] = sign * 1e6
            continue
        _, (jj, ii) = distance_transform_edt(region, return_indices=True)
        J, I = np.nonzero(region)
        di = np.maximum(np.abs(ii[J, I] - I) - 0.5, 0.0)
        dj = np.maximum(np.abs(jj[J, I] - J) - 0.5, 0.0)
        sdf[J, I] = sign * np.hypot(di, dj) * res_m
    return GridShape(float(x0), float(y0), float(res_m), float(yaw), inside, sdf, beyond_inside, label)


# ---------------------------------------------------------------------------------------
# files


def _rel(base: Path, value: str) -> Path:
    p = Path(value).expanduser()
    return p if p.is_absolute() else (base.parent / p)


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
        out["vehicle"] = str(_rel(path, v))
    for k in ("occupancy", "terrain_raster") + (("elevation",) if isinstance(out.get("elevation"), str) else ()):
        if isinstance(out.get(k), str) and str(path) != "<map>":
            out[k] = str(_rel(path, out[k]))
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
    import tomllib

    from skidsteer.model import params as P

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
            img = _yaml(Path(occ)).get("image")
        except InputError:
            img = None
        if isinstance(img, str):
            out.append(_rel(Path(occ), img))
    return out


def _yaml(path: Path) -> dict[str, Any]:
    from ruamel.yaml import YAML, YAMLError

    try:
        d = YAML(typ="safe", pure=True).load(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}") from None
    except YAMLError as e:
        raise InputError(f"{path}: not valid YAML: {str(e).splitlines()[0]}") from None
    if not isinstance(d, dict):
        raise InputError(f"{path}: expected a map_server YAML mapping (image, resolution, origin, ...)")
    return d


def _num(where: str, d: Mapping[str, Any], key: str, default: float | None = None) -> float:
    v = d.get(key, default)
    if v is None:
        raise InputError(f"{where}: missing {key!r}")
    return number(v, f"{where}: {key}")


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """No NotGeoreferencedWarning for a plain PGM/PNG: map_server images carry no CRS."""
    from rasterio.errors import NotGeoreferencedWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NotGeoreferencedWarning)
        yield


def _open_raster(path: Path) -> Any:
    import rasterio

    try:
        return rasterio.open(path)
    except rasterio.errors.RasterioIOError as e:
        raise InputError(f"{path}: cannot read as a raster: {str(e).splitlines()[0]}") from None


def _window(ds_w: int, ds_h: int, col0: float, row0: float, col1: float, row1: float) -> tuple[int, int, int, int]:
    """Integer window (col, row, width, height) covering the fractional one plus one cell."""
    c0 = max(int(math.floor(min(col0, col1))) - 1, 0)
    r0 = max(int(math.floor(min(row0, row1))) - 1, 0)
    c1 = min(int(math.ceil(max(col0, col1))) + 1, ds_w)
    r1 = min(int(math.ceil(max(row0, row1))) + 1, ds_h)
    if c1 <= c0 or r1 <= r0:
        return 0, 0, 0, 0
    return c0, r0, c1 - c0, r1 - r0


@dataclass(frozen=True)
class RasterWindow:
    """Cells read from a north-up raster, row 0 the southernmost.

    Attributes
    ----------
    values : array, shape (ny, nx)
        ``values[j, i]`` at centre ``(x0 + (i + 0.5) res, y0 + (j + 0.5) res)``.
    x0, y0 : float
        Corner [m].
    res_m : float
        Cell size [m].
    nodata : array of bool, shape (ny, nx)
    shape_full : (int, int)
        (rows, cols) of the whole raster.
    crs : str or None
        The raster's coordinate reference system (``"EPSG:32617"``, or WKT), None without one.
    """

    values: np.ndarray
    x0: float
    y0: float
    res_m: float
    nodata: np.ndarray  # (ny, nx) bool
    shape_full: tuple[int, int]  # (rows, cols) of the whole raster
    crs: str | None = None


def read_raster_window(path: Path, bounds: tuple[float, float, float, float] | None) -> RasterWindow:
    """Band 1 of a north-up raster with square cells, only the window under ``bounds``.

    Parameters
    ----------
    path : Path
    bounds : (float, float, float, float), optional
        ``(x0, y0, x1, y1)`` [m] of the map (None: the whole file).

    Returns
    -------
    RasterWindow

    Raises
    ------
    InputError
        Rotated or sheared rasters, non-square cells, geographic (degree) coordinates,
        or no overlap with ``bounds``.
    """
    from rasterio.windows import Window

    with _quiet(), _open_raster(path) as ds:
        T = ds.transform
        if T.b != 0 or T.d != 0 or T.a <= 0 or T.e >= 0:
            raise InputError(f"{path}: only north-up rasters are read (the transform {tuple(T)[:6]} is rotated or flipped)")
        if not math.isclose(T.a, -T.e, rel_tol=1e-9):
            raise InputError(f"{path}: cells are {T.a:g} x {-T.e:g} m; square cells are needed (resample the raster)")
        if ds.crs is not None and ds.crs.is_geographic:
            raise InputError(f"{path}: coordinates are in degrees ({ds.crs}); reproject it to a metric CRS")
        res = float(T.a)
        if bounds is None:
            win = (0, 0, ds.width, ds.height)
        else:
            x0, y0, x1, y1 = bounds
            win = _window(ds.width, ds.height, (x0 - T.c) / res, (T.f - y1) / res, (x1 - T.c) / res, (T.f - y0) / res)
            if win[2] == 0:
                raise InputError(f"{path}: the raster (x {T.c:g}..{T.c + res * ds.width:g}, y {T.f - res * ds.height:g}..{T.f:g} m) does not cover bounds_m {list(bounds)}")
        c, r, w, h = win
        _check_cells(path, w, h, bounds is not None)
        a = ds.read(1, window=Window(c, r, w, h), masked=True)
        vals = np.asarray(a.filled(0) if np.ma.isMaskedArray(a) else a)[::-1]
        nod = np.asarray(np.ma.getmaskarray(a))[::-1]
        x0w = T.c + c * res
        y0w = T.f - (r + h) * res
        crs = ds.crs.to_string() if ds.crs is not None else None
        return RasterWindow(np.ascontiguousarray(vals), x0w, y0w, res, np.ascontiguousarray(nod), (ds.height, ds.width), crs or None)


#: the keys of a map_server YAML (ROS 1 map_server, nav2 map_io)
MAP_YAML_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")


def _misspelt_keys(where: str, d: Mapping[str, Any]) -> None:
    """Refuse a key that is a misspelling of a map_server key (``occupied_tresh``: its
    default would be used silently); other keys are left to the tools that write them."""
    from skidsteer.model.validate import nearest

    for k in d:
        if k not in MAP_YAML_KEYS:
            near = nearest(str(k), MAP_YAML_KEYS)
            if near is not None:
                raise InputError(f"{where}: unknown key {k!r}; did you mean {near!r}? (map_server keys: {', '.join(MAP_YAML_KEYS)})")


def read_occupancy(yaml_path: Path, bounds: tuple[float, float, float, float] | None) -> tuple[GridShape, tuple[float, float, float, float]]:
    """A map_server occupancy map as a no-go :class:`GridShape` (occupied and unknown cells).

    Parameters
    ----------
    yaml_path : Path
        The map's YAML (``image``, ``resolution``, ``origin``, thresholds).
    bounds : (float, float, float, float), optional
        ``(x0, y0, x1, y1)`` [m] of the map (None: the whole file).

    Returns
    -------
    shape : GridShape
    extent : (float, float, float, float)
        Its axis-aligned extent [m].
    """
    d = _yaml(yaml_path)
    where = str(yaml_path)
    _misspelt_keys(where, d)
    img = d.get("image")
    if not isinstance(img, str):
        raise InputError(f"{where}: missing 'image' (the PGM/PNG file)")
    res = _num(where, d, "resolution")
    if res <= 0:
        raise InputError(f"{where}: resolution must be > 0 m per cell, got {res}")
    origin = d.get("origin", [0.0, 0.0, 0.0])
    if not isinstance(origin, list) or len(origin) not in (2, 3) or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in origin):
        raise InputError(f"{where}: origin must be [x, y, yaw] in m and rad, got {origin!r}")
    # a NaN (YAML .nan) or inf is named here, as the user wrote it, not later as bounds
    ox, oy = (number(v, f"{where}: origin[{k}]") for k, v in enumerate(origin[:2]))
    yaw = number(origin[2], f"{where}: origin[2] (yaw)") if len(origin) == 3 else 0.0
    occ = _num(where, d, "occupied_thresh", 0.65)
    free = _num(where, d, "free_thresh", 0.196)
    if not 0 <= free <= occ <= 1:
        raise InputError(f"{where}: need 0 <= free_thresh ({free}) <= occupied_thresh ({occ}) <= 1")
    negate = d.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise InputError(f"{where}: negate must be 0 or 1, got {negate!r}")
    mode = d.get("mode", "trinary")
    if mode not in ("trinary", "scale"):
        raise InputError(f"{where}: mode {mode!r} is not supported (trinary or scale)")
    image = _rel(yaml_path, img)
    if not image.exists():
        raise InputError(f"{where}: image {img!r}: no such file ({image})")
    px, opacity, full_h, full_w, c0, r_top = _read_image(image, yaml_path, bounds, ox, oy, yaw, res)
    p = px if negate else 1.0 - px
    # occupied and unknown: no-go (robots do not drive into the unknown); a pixel that is
    # not fully opaque is unknown, as in map_server's scale mode (its trinary mode averages
    # the opacity in as a fourth channel: every cell it calls free is free here too)
    blocked = ~(p < free) | (opacity < 1.0)
    h = px.shape[0]
    # image row 0 is the top; the grid's row 0 the bottom. The window's lower-left corner:
    c, s = math.cos(yaw), math.sin(yaw)
    u0, v0 = c0 * res, (full_h - (r_top + h)) * res
    gx0, gy0 = ox + c * u0 - s * v0, oy + s * u0 + c * v0
    shape = grid_shape(blocked[::-1], gx0, gy0, res, yaw, beyond_inside=True, label=f"{yaml_path.name}: occupied or unknown")
    corners = np.array([[0, 0], [full_w, 0], [0, full_h], [full_w, full_h]], float) * res
    xs = ox + c * corners[:, 0] - s * corners[:, 1]
    ys = oy + s * corners[:, 0] + c * corners[:, 1]
    return shape, (float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max()))


def _pnm_header(data: bytes) -> tuple[bytes, list[int], int] | None:
    """A PNM's magic, its numeric header fields (width, height and, but for a bitmap,
    maxval) and the offset of its pixel data; None when the header is not whole."""
    magic, fields, k = data[:2], [], 2
    need = 2 if magic in (b"P1", b"P4") else 3
    while len(fields) < need:
        while k < len(data) and data[k:k + 1].isspace():
            k += 1
        if data[k:k + 1] == b"#":  # a comment runs to the end of its line
            while k < len(data) and data[k:k + 1] not in (b"\n", b"\r"):
                k += 1
            continue
        j = k
        while j < len(data) and data[j:j + 1].isdigit():
            j += 1
        if j == k:
            return None
        fields.append(int(data[k:j]))
        k = j
    return magic, fields, k + 1  # one whitespace byte ends the header


def _png_pixels(data: bytes) -> tuple[int, int, int, int, bool] | None:
    """A PNG's width, height, the bytes its pixel rows need once inflated, the bytes its
    IDAT chunks inflate to, and whether its IEND chunk is there (None: no IHDR)."""
    import struct
    import zlib

    if len(data) < 33 or data[12:16] != b"IHDR":
        return None
    w, h, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", data[16:29])
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}.get(colour, 1)
    row = 1 + (w * channels * depth + 7) // 8  # a filter byte per row
    if interlace:  # Adam7: seven passes, each its own rows
        need = 0
        for x0, y0, dx, dy in ((0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2), (0, 1, 1, 2)):
            pw, ph = (w - x0 + dx - 1) // dx, (h - y0 + dy - 1) // dy
            need += ph * (1 + (pw * channels * depth + 7) // 8) if pw and ph else 0
    else:
        need = h * row
    inflate, got, k, end = zlib.decompressobj(), 0, 8, False
    while k + 8 <= len(data):
        n, kind = struct.unpack(">I4s", data[k:k + 8])
        chunk = data[k + 8:k + 8 + n]
        if kind == b"IDAT":
            try:
                while chunk and got <= need:  # inflated in pieces: a bomb cannot fill memory
                    got += len(inflate.decompress(chunk, 1 << 20))
                    chunk = inflate.unconsumed_tail
            except zlib.error:
                break
        elif kind == b"IEND":
            end = True
            break
        if len(data) < k + 12 + n:
            break  # the chunk runs past the end of the file
        k += 12 + n
    return w, h, need, got, end


def _check_whole(image: Path, where: Path) -> None:
    """Refuse an occupancy image that holds fewer pixels than its header declares.

    GDAL reads the missing part of a truncated binary PGM as zeros (occupied, silently) and
    Pillow fails mid-way on a short ASCII one or a cut PNG; either way the map would not be
    the file's. Formats other than PNM and PNG are left to their readers."""
    import os

    try:
        size = os.path.getsize(image)
        with open(image, "rb") as f:
            data = f.read(4096)
    except OSError as e:
        raise InputError(f"{where}: image {image.name}: cannot read: {e}") from None
    if data[:1] == b"P" and data[1:2] in (b"1", b"2", b"3", b"4", b"5", b"6"):
        head = _pnm_header(data)
        if head is None:
            raise InputError(f"{where}: image {image.name} is truncated or not a PNM: its header (magic, width, height, maxval) is incomplete "
                             f"({size} bytes in the file)")
        magic, fields, off = head
        w, h = fields[0], fields[1]
        maxval = fields[2] if len(fields) > 2 else 1
        channels = 3 if magic in (b"P3", b"P6") else 1
        if magic in (b"P1", b"P2", b"P3"):  # ASCII: one number per sample (P1's may touch)
            if w * h > MAX_READ_CELLS:
                return  # Pillow reads it whole and refuses the size first
            data = image.read_bytes()
            body = data[off - 1:]
            found = len(body.replace(b" ", b"").replace(b"\n", b"").replace(b"\r", b"").replace(b"\t", b"")) if magic == b"P1" \
                else len(body.split())
            need = w * h * channels
            if found < need:
                raise InputError(f"{where}: image {image.name} is truncated: its header declares {w} x {h} = {w * h:,} pixels "
                                 f"({need:,} samples), the file holds {found:,} samples ({found // channels:,} pixels)")
            return
        per = (w + 7) // 8 * h if magic == b"P4" else w * h * channels * (1 if maxval < 256 else 2)
        found = size - off
        if found < per:
            px = found * 8 if magic == b"P4" else found // (channels * (1 if maxval < 256 else 2))
            raise InputError(f"{where}: image {image.name} is truncated: its header declares {w} x {h} = {w * h:,} pixels "
                             f"({per:,} bytes of pixel data), the file holds {max(found, 0):,} bytes (about {min(max(px, 0), w * h):,} pixels)")
    elif data[:8] == b"\x89PNG\r\n\x1a\n":
        if len(data) >= 24 and int.from_bytes(data[16:20], "big") * int.from_bytes(data[20:24], "big") > MAX_READ_CELLS:
            return  # the size is refused (or windowed) by the reader; inflating it here would cost as much
        data = image.read_bytes()
        info = _png_pixels(data)
        if info is None:
            raise InputError(f"{where}: image {image.name} is truncated or not a PNG: no image header (IHDR) ({len(data)} bytes in the file)")
        w, h, need, got, end = info
        if got < need or not end:
            rows = min(h, got * h // need) if need else 0
            raise InputError(f"{where}: image {image.name} is truncated: its header declares {w} x {h} = {w * h:,} pixels "
                             f"({need:,} bytes once inflated), the file holds {got:,} of them (about {rows * w:,} pixels, {size:,} bytes"
                             + ("" if end else ", no IEND chunk") + ")")


def _read_image(image: Path, where: Path, bounds, ox: float, oy: float, yaw: float, res: float):
    """Brightness and opacity in [0, 1] of the window under ``bounds``: rasterio (windowed)
    for formats GDAL reads, else Pillow (whole image). See :func:`image_shade`."""
    win = None
    _check_whole(image, where)
    try:
        import rasterio
        from rasterio.windows import Window

        with _quiet(), rasterio.open(image) as ds:
            full_h, full_w = ds.height, ds.width
            win = (0, 0, full_w, full_h)
            if bounds is not None:
                win = _window(full_w, full_h, *_image_cols_rows(bounds, ox, oy, yaw, res, full_h))
                if win[2] == 0:
                    raise InputError(f"{where}: the occupancy image does not cover bounds_m {list(bounds)}")
            c, r, w, h = win
            _check_cells(image, w, h, bounds is not None)
            arr = ds.read(window=Window(c, r, w, h))
            interp = [ci.name for ci in ds.colorinterp]
            if interp and interp[0] == "palette":
                cmap = ds.colormap(1)
                lut = np.array([cmap.get(i, (0, 0, 0, 255)) for i in range(256)], float)
                arr = np.moveaxis(lut[np.clip(arr[0], 0, 255).astype(int)], -1, 0)
                interp, scale = ["red", "green", "blue", "alpha"], 255.0
            else:
                scale = _full_scale(image, arr.dtype)
    except InputError:
        raise
    except Exception:  # a format GDAL does not read (ASCII PGM, ...): Pillow, whole
        from PIL import Image

        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # the size is checked here
                with Image.open(image) as im:
                    _check_cells(image, im.size[0], im.size[1], False)  # Pillow reads it whole
                    if im.mode in ("P", "PA"):
                        im = im.convert("RGBA")
                    elif im.mode == "1":
                        im = im.convert("L")
                    # Pillow scales a PNM's maxval to 8 or 16 bits full scale
                    scale = 255.0 if im.mode in ("L", "LA", "RGB", "RGBA") else 65535.0
                    bands = {"L": ["gray"], "LA": ["gray", "alpha"], "RGB": ["red", "green", "blue"], "RGBA": ["red", "green", "blue", "alpha"]}
                    interp = bands.get(im.mode, ["gray"])
                    full = np.asarray(im, float)
        except Image.DecompressionBombError:  # declares more than twice Pillow's own limit
            raise InputError(f"{where}: image {image.name}: declares more pixels than an image may (a decompression bomb, or no map); "
                             f"a map reads at most {MAX_READ_CELLS:,} cells") from None
        except OSError as e:
            raise InputError(f"{where}: image {image.name}: cannot read: {e}") from None
        full = full[None] if full.ndim == 2 else np.moveaxis(full, -1, 0)
        full_h, full_w = full.shape[1:]
        c, r, w, h = (0, 0, full_w, full_h) if bounds is None else _window(full_w, full_h, *_image_cols_rows(bounds, ox, oy, yaw, res, full_h))
        if w == 0:
            raise InputError(f"{where}: the occupancy image does not cover bounds_m {list(bounds)}")
        arr = full[:, r:r + h, c:c + w]
    return *image_shade(arr, interp, scale), full_h, full_w, c, r


def _full_scale(image: Path, dtype: Any) -> float:
    """The pixel value of white: a PNM's maxval, a PNG's bit depth, else the type's range.

    GDAL hands PGM and low-bit-depth PNG samples over unscaled (a 1-bit PNG reads 0/1, a
    PGM with maxval 1023 up to 1023), so the file's own header says what full scale is."""
    try:
        with open(image, "rb") as f:
            head = f.read(64)
    except OSError:
        head = b""
    if head[:8] == b"\x89PNG\r\n\x1a\n" and len(head) >= 26:
        depth = head[24]
        return float(2 ** depth - 1) if head[25] != 3 else 255.0
    if head[:1] == b"P" and head[1:2] in (b"2", b"5"):
        import re

        text = re.sub(rb"#[^\n]*", b" ", head)
        fields = text[2:].split()
        if len(fields) >= 3 and fields[2].isdigit() and int(fields[2]) > 0:
            return float(int(fields[2]))
    kind = np.dtype(dtype)
    if kind.kind in "ui":
        return float(np.iinfo(kind).max)
    raise InputError(f"{image}: occupancy image of {kind} samples: map_server images are 8- or 16-bit integer grey or colour")


def image_shade(arr: np.ndarray, bands: list[str], full_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """A map_server image's brightness and opacity per pixel, each 0 to 1.

    Every bit depth the spec allows (8- and 16-bit grey or colour, with or without alpha,
    palette, 1-bit) is scaled by its own full scale, so a 16-bit wall (0) is as black as an
    8-bit one. Colour channels are averaged (map_server's grey value).

    Parameters
    ----------
    arr : ndarray, shape (B, H, W)
        The image's bands.
    bands : list of str
        Each band's colour interpretation (``gray``, ``red``, ``green``, ``blue``, ``alpha``).
    full_scale : float
        The value of white (255, 65535, a PGM's maxval).

    Returns
    -------
    shade : ndarray, shape (H, W)
        Brightness in [0, 1] of the colour channels.
    opacity : ndarray, shape (H, W)
        Alpha in [0, 1] (1 where the image has no alpha).
    """
    a = np.asarray(arr, float) / full_scale
    names = list(bands) + ["undefined"] * (a.shape[0] - len(bands))
    alpha = [k for k, n in enumerate(names) if n == "alpha"]
    if not alpha and a.shape[0] in (2, 4):
        alpha = [a.shape[0] - 1]  # grey+alpha, RGBA without a tag
    colour = [k for k in range(a.shape[0]) if k not in alpha][:3]
    grey = np.clip(a[colour].mean(axis=0), 0.0, 1.0)
    opacity = np.clip(a[alpha[0]], 0.0, 1.0) if alpha else np.ones_like(grey)
    return grey, opacity


def _image_cols_rows(bounds, ox, oy, yaw, res, full_h):
    x0, y0, x1, y1 = bounds
    c, s = math.cos(yaw), math.sin(yaw)
    pts = np.array([[x0, y0], [x1, y0], [x0, y1], [x1, y1]], float) - (ox, oy)
    u = (c * pts[:, 0] + s * pts[:, 1]) / res
    v = (-s * pts[:, 0] + c * pts[:, 1]) / res
    rows = full_h - v
    return float(u.min()), float(rows.min()), float(u.max()), float(rows.max())


def _elevation(path: Path, bounds, grid: Callable[..., Any]) -> Any:
    rw = read_raster_window(path, bounds)
    if rw.values.shape[0] < 2 or rw.values.shape[1] < 2:
        raise InputError(f"{path}: fewer than 2 x 2 cells under bounds_m {list(bounds) if bounds else ''}")
    z = rw.values.astype(float)
    if rw.nodata.any() or not np.all(np.isfinite(z)):
        j, i = np.argwhere(rw.nodata | ~np.isfinite(z))[0]
        raise InputError(f"{path}: no height (nodata) at x = {rw.x0 + (i + 0.5) * rw.res_m:g} m, y = {rw.y0 + (j + 0.5) * rw.res_m:g} m "
                         "inside the planning area; fill it or make bounds_m smaller")
    # heights at the cell centres, as elevation.grid's nodes
    return grid(rw.x0 + 0.5 * rw.res_m, rw.y0 + 0.5 * rw.res_m, rw.res_m, z), rw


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


def with_world(data: Mapping[str, Any], path: Path, build: Callable[[Mapping[str, Any], Path], Any], make_terrain: Callable[..., Any],
               grid: Callable[..., Any], with_max_slope: Callable[[Any], Any]) -> Any:
    """Build a map whose TOML names an occupancy map, an elevation raster and/or a terrain raster.

    ``build`` (``maps.map_from_dict``) makes the rest; this adds the rasters. The map's own
    pieces come from ``maps`` as arguments (this module imports nothing of it: no cycle).

    Parameters
    ----------
    data : mapping
    path : Path
        The map file.
    build : callable
        ``build(data, path)`` -> TerrainMap for the TOML without the world keys.
    make_terrain : callable
        ``make_terrain(path, name, table, vehicle)`` -> Terrain of a legend entry (``maps._terrain``).
    grid : callable
        ``grid(origin_x, origin_y, spacing_m, z_m)`` -> the map's elevation grid (``maps.ElevationGrid``).
    with_max_slope : callable
        The map with its steepest grade sampled (``maps._with_max_slope``).

    Returns
    -------
    TerrainMap
    """
    rest = {k: v for k, v in data.items() if k not in WORLD_KEYS and not (k == "elevation" and isinstance(v, str))}
    bounds = tuple(data["bounds_m"]) if isinstance(data.get("bounds_m"), list) and len(data["bounds_m"]) == 4 else None
    if bounds is not None and not all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in bounds):
        bounds = None  # build() reports it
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
    elev = None
    if isinstance(data.get("elevation"), str):
        ep = Path(data["elevation"])
        if not ep.exists():
            raise InputError(f"{path}: elevation {ep}: no such file")
        elev, rw = _elevation(ep, bounds, grid)
        if bounds is None:
            bounds = (rw.x0, rw.y0, rw.x0 + rw.res_m * rw.values.shape[1], rw.y0 + rw.res_m * rw.values.shape[0])
    if bounds is None and "terrain_raster" in data:
        rw = read_raster_window(Path(data["terrain_raster"]), None)
        bounds = (rw.x0, rw.y0, rw.x0 + rw.res_m * rw.values.shape[1], rw.y0 + rw.res_m * rw.values.shape[0])
    if "bounds_m" not in rest:
        if bounds is None:
            raise InputError(f"{path}: bounds_m is missing (and no occupancy or elevation raster gives them)")
        rest["bounds_m"] = [float(b) for b in bounds]
    m = build(rest, path)
    changes: dict[str, Any] = {}
    if occ is not None:
        changes["nogo"] = m.nogo + (occ,)
    if elev is not None:
        changes["grid"] = elev
        crs = _same_crs(path, m.crs, rw.crs, Path(data["elevation"]))
        if crs != m.crs:
            changes["crs"] = crs
    if "terrain_raster" in data or "terrain_legend" in data:
        changes.update(_terrain_raster(data, path, m, make_terrain))
    if not changes:
        return m
    m2 = replace(m, **changes)
    if elev is not None:
        m2 = with_max_slope(m2)
        m2 = replace(m2, max_slope=max(m2.max_slope, min(_grid_max_slope(elev) + 1e-4, math.pi / 2 - 1e-3)))
    return m2


def _terrain_raster(data: Mapping[str, Any], path: Path, m: Any, make_terrain: Callable) -> dict[str, Any]:
    from skidsteer.model import params as P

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
    rw = read_raster_window(Path(rp), tuple(m.bounds))
    vals = rw.values
    if not np.issubdtype(vals.dtype, np.integer) and not np.all(np.mod(vals[~rw.nodata], 1) == 0):
        raise InputError(f"{rp}: class raster holds non-integer values; a terrain raster holds class codes")
    present = set(np.unique(vals[~rw.nodata]).astype(int).tolist())
    unknown = sorted(present - set(codes))
    if unknown:
        j, i = np.argwhere((vals == unknown[0]) & ~rw.nodata)[0]
        raise InputError(f"{rp}: class {unknown[0]} (at x = {rw.x0 + (i + 0.5) * rw.res_m:g}, y = {rw.y0 + (j + 0.5) * rw.res_m:g} m) "
                         f"is not in [terrain_legend] ({', '.join(map(str, sorted(codes)))})")
    terrains = list(m.terrains)
    names = [t.name for t in terrains]
    inline = data.get("terrains", {}) if isinstance(data.get("terrains"), Mapping) else {}
    regions = []
    for code, name in sorted(codes.items()):
        if code not in present:
            continue
        if name not in names:
            try:
                veh = P.vehicle(m.vehicle_name)  # embedded terrains: this vehicle's values
                terrains.append(make_terrain(path, name, inline[name], veh) if name in inline else P.terrain(name, vehicle=veh))
            except InputError as e:
                raise InputError(f"{path}: terrain_legend.{code}: {e}") from None
            names.append(name)
        mask = (vals == code) & ~rw.nodata
        regions.append((_mask_shape(mask, rw, f"{Path(rp).name}: class {code}"), names.index(name)))
    # the raster first: [[regions]] in the TOML drawn over it win (later regions win)
    return {"terrains": tuple(terrains), "regions": tuple(regions) + tuple(m.regions)}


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


__all__ = ["GridShape", "MAX_READ_CELLS", "grid_shape", "map_input_files", "read_occupancy", "read_raster_window", "RasterWindow", "with_world", "relative_to_map", "WORLD_KEYS"]
