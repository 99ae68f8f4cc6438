"""The pixels of a ROS ``map_server`` occupancy image (PGM/PNM, PNG, any image GDAL or
Pillow reads): the window under the planning area, its brightness and opacity scaled by the
image's own full scale, and a refusal of an image that holds fewer pixels than its header
declares.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from skidsteer.model.errors import InputError

from .worldmap_raster import MAX_READ_CELLS, cell_window, check_cells, quiet_rasterio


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


def read_image_window(image: Path, where: Path, bounds: tuple[float, float, float, float] | None, ox: float, oy: float, yaw: float,
                      res: float) -> tuple[np.ndarray, np.ndarray, int, int, int, int]:
    """Brightness and opacity in [0, 1] of an occupancy image's window under ``bounds``.

    rasterio (windowed) for formats GDAL reads, else Pillow (whole image); see
    :func:`image_shade`. An image shorter than its header declares is refused first.

    Parameters
    ----------
    image : Path
        The image file.
    where : Path
        The map_server YAML naming it (for messages).
    bounds : (float, float, float, float), optional
        ``(x0, y0, x1, y1)`` [m] of the map (None: the whole image).
    ox, oy, yaw : float
        Pose of the image's lower-left corner in the map frame [m, m, rad].
    res : float
        Cell size [m].

    Returns
    -------
    shade, opacity : ndarray, shape (h, w)
        Brightness and opacity of the window's pixels (row 0 the top).
    full_h, full_w : int
        The whole image's rows and columns.
    col0, row0 : int
        The window's first column and row in the image.
    """
    win = None
    _check_whole(image, where)
    try:
        import rasterio
        from rasterio.windows import Window

        with quiet_rasterio(), rasterio.open(image) as ds:
            full_h, full_w = ds.height, ds.width
            win = (0, 0, full_w, full_h)
            if bounds is not None:
                win = cell_window(full_w, full_h, *_image_cols_rows(bounds, ox, oy, yaw, res, full_h))
                if win[2] == 0:
                    raise InputError(f"{where}: the occupancy image does not cover bounds_m {list(bounds)}")
            c, r, w, h = win
            check_cells(image, w, h, bounds is not None)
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
        arr, interp, scale, full_h, full_w, c, r = _read_with_pillow(image, where, bounds, ox, oy, yaw, res)
    return *image_shade(arr, interp, scale), full_h, full_w, c, r


def _read_with_pillow(image: Path, where: Path, bounds: tuple[float, float, float, float] | None, ox: float, oy: float, yaw: float,
                      res: float) -> tuple[np.ndarray, list[str], float, int, int, int, int]:
    """An image GDAL does not read, through Pillow (whole): its window's bands, their colour
    interpretation and full scale, the whole image's rows and columns, the window's corner."""
    from PIL import Image

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # the size is checked here
            with Image.open(image) as im:
                check_cells(image, im.size[0], im.size[1], False)  # Pillow reads it whole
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
    c, r, w, h = (0, 0, full_w, full_h) if bounds is None else cell_window(full_w, full_h, *_image_cols_rows(bounds, ox, oy, yaw, res, full_h))
    if w == 0:
        raise InputError(f"{where}: the occupancy image does not cover bounds_m {list(bounds)}")
    arr = full[:, r:r + h, c:c + w]
    return arr, interp, scale, full_h, full_w, c, r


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


__all__ = ["image_shade", "read_image_window"]
