"""A ROS ``map_server`` occupancy map (YAML + image) as one no-go shape of grid cells,
with the exact signed distance of the union of its occupied and unknown cells.

Occupancy (ROS map_server, trinary mode): a pixel's occupancy probability is
``p = 1 - value / white`` (``value / white`` with ``negate: 1``); ``p > occupied_thresh``
is occupied, ``p < free_thresh`` free, anything between unknown. The image's first row is
the top (largest y); ``origin: [x, y, yaw]`` is the pose of its lower-left corner in the
map frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from skidsteer.model.errors import InputError
from skidsteer.model.validate import nearest, number

from .worldmap_image import read_image_window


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


def relative_path(base: Path, value: str) -> Path:
    """``value`` as a path: as given when absolute, else from the folder of the file ``base``."""
    p = Path(value).expanduser()
    return p if p.is_absolute() else (base.parent / p)


def read_map_yaml(path: Path) -> dict[str, Any]:
    """A map_server YAML file as a mapping (one-line errors naming the file)."""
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


#: the keys of a map_server YAML (ROS 1 map_server, nav2 map_io)
MAP_YAML_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")


def _misspelt_keys(where: str, d: Mapping[str, Any]) -> None:
    """Refuse a key that is a misspelling of a map_server key (``occupied_tresh``: its
    default would be used silently); other keys are left to the tools that write them."""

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
    d = read_map_yaml(yaml_path)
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
    image = relative_path(yaml_path, img)
    if not image.exists():
        raise InputError(f"{where}: image {img!r}: no such file ({image})")
    px, opacity, full_h, full_w, c0, r_top = read_image_window(image, yaml_path, bounds, ox, oy, yaw, res)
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


__all__ = ["GridShape", "MAP_YAML_KEYS", "grid_shape", "read_occupancy"]
