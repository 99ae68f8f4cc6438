"""Reading a window of a raster (GeoTIFF or any raster GDAL reads, through ``rasterio``):
only the cells under a map's planning area, bounded in size before anything is allocated.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from skidsteer.model.errors import InputError


#: most cells read from one image or raster (5000 x 5000): the window under ``bounds_m``,
#: or the whole file without them. A header may declare any size (a 100000 x 100000 PGM of
#: a few bytes): it is refused before anything is read or allocated.
MAX_READ_CELLS = 25_000_000


def check_cells(path: Path, w: int, h: int, bounded: bool) -> None:
    """Refuse reading more than ``MAX_READ_CELLS`` cells of an image or raster (before any is read)."""
    if w * h > MAX_READ_CELLS:
        how = "the window under bounds_m" if bounded else "the whole image (no bounds_m)"
        raise InputError(f"{path}: {how} is {w} x {h} = {w * h:,} cells, more than the {MAX_READ_CELLS:,} a map reads; "
                         "give bounds_m for the planning area, or downsample the image")


@contextlib.contextmanager
def quiet_rasterio() -> Iterator[None]:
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


def cell_window(ds_w: int, ds_h: int, col0: float, row0: float, col1: float, row1: float) -> tuple[int, int, int, int]:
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

    with quiet_rasterio(), _open_raster(path) as ds:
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
            win = cell_window(ds.width, ds.height, (x0 - T.c) / res, (T.f - y1) / res, (x1 - T.c) / res, (T.f - y0) / res)
            if win[2] == 0:
                raise InputError(f"{path}: the raster (x {T.c:g}..{T.c + res * ds.width:g}, y {T.f - res * ds.height:g}..{T.f:g} m) does not cover bounds_m {list(bounds)}")
        c, r, w, h = win
        check_cells(path, w, h, bounds is not None)
        a = ds.read(1, window=Window(c, r, w, h), masked=True)
        vals = np.asarray(a.filled(0) if np.ma.isMaskedArray(a) else a)[::-1]
        nod = np.asarray(np.ma.getmaskarray(a))[::-1]
        x0w = T.c + c * res
        y0w = T.f - (r + h) * res
        crs = ds.crs.to_string() if ds.crs is not None else None
        return RasterWindow(np.ascontiguousarray(vals), x0w, y0w, res, np.ascontiguousarray(nod), (ds.height, ds.width), crs or None)


__all__ = ["MAX_READ_CELLS", "RasterWindow", "read_raster_window"]
