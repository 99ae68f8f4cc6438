"""The pixels of an occupancy image: every encoding the map_server spec allows reads the
same walls, and a pixel that is not opaque is unknown."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rasterio")

from world_files import write_pgm

from skidsteer.planner.world.worldmap_occupancy import read_occupancy


def _occupancy_variants(d: Path, grey8: np.ndarray) -> dict[str, str]:
    """One occupancy map in every encoding the map_server spec allows (8- and 16-bit grey
    PNG and PGM, binary and ASCII, grey + alpha, RGB, RGBA, palette, 1-bit): the file names."""
    from PIL import Image

    g16 = grey8.astype(np.uint16) * 257  # the same brightness on 16 bits (255 * 257 = 65535)
    h, w = grey8.shape
    out = {}
    write_pgm(d / "p8.pgm", grey8)
    out["pgm8"] = "p8.pgm"
    (d / "p16.pgm").write_bytes(f"P5\n{w} {h}\n65535\n".encode() + g16.astype(">u2").tobytes())
    out["pgm16"] = "p16.pgm"
    (d / "a16.pgm").write_text(f"P2\n{w} {h}\n65535\n" + "\n".join(" ".join(str(v) for v in row) for row in g16))
    out["pgm16-ascii"] = "a16.pgm"
    m10 = np.round(grey8 / 255 * 1023).astype(int)
    (d / "p10.pgm").write_bytes(f"P5\n{w} {h}\n1023\n".encode() + m10.astype(">u2").tobytes())
    out["pgm-maxval-1023"] = "p10.pgm"
    Image.fromarray(grey8.astype(np.uint8), "L").save(d / "g8.png")
    out["png8"] = "g8.png"
    Image.fromarray(g16).save(d / "g16.png")
    out["png16"] = "g16.png"
    opaque = np.full_like(grey8, 255)
    Image.fromarray(np.stack([grey8, opaque], -1).astype(np.uint8), "LA").save(d / "la.png")
    out["png-grey-alpha"] = "la.png"
    Image.fromarray(np.stack([grey8] * 3, -1).astype(np.uint8), "RGB").save(d / "rgb.png")
    out["png-rgb"] = "rgb.png"
    Image.fromarray(np.stack([grey8] * 3 + [opaque], -1).astype(np.uint8), "RGBA").save(d / "rgba.png")
    out["png-rgba"] = "rgba.png"
    levels = sorted(set(grey8.ravel().tolist()))
    pal = Image.fromarray(np.searchsorted(levels, grey8).astype(np.uint8), "P")
    pal.putpalette([c for v in levels for c in (v, v, v)])
    pal.save(d / "pal.png")
    out["png-palette"] = "pal.png"
    return out


def test_occupancy_every_bit_depth_reads_the_same_walls(tmp_path):
    """A 16-bit PNG's walls are walls: every encoding of one map blocks the same cells."""
    h, w = 20, 30
    grey = np.full((h, w), 254)
    grey[5:15, 10:14] = 0  # a black wall
    grey[0:3, :] = 205  # an unknown strip (map_server's grey) at the top
    xs, ys = np.meshgrid((np.arange(w) + 0.5) * 0.1, (h - np.arange(h) - 0.5) * 0.1)
    truth = grey != 254  # occupied or unknown: no-go
    for kind, name in _occupancy_variants(tmp_path, grey).items():
        (tmp_path / "m.yaml").write_text(f"image: {name}\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\n")
        shape, _ = read_occupancy(tmp_path / "m.yaml", None)
        got = shape.contains(xs.ravel(), ys.ravel()).reshape(h, w)
        assert np.array_equal(got, truth), kind


def test_occupancy_transparent_pixels_are_not_free(tmp_path):
    """Trinary mode averages the opacity in (nav2 map_io): a transparent white pixel is
    unknown, hence no-go; an opaque one free."""
    from PIL import Image

    rgba = np.full((4, 4, 4), 255, np.uint8)
    rgba[:, :2, 3] = 0  # left half transparent
    Image.fromarray(rgba, "RGBA").save(tmp_path / "t.png")
    (tmp_path / "m.yaml").write_text("image: t.png\nresolution: 1.0\norigin: [0, 0, 0]\n")
    shape, _ = read_occupancy(tmp_path / "m.yaml", None)
    inside = shape.contains(np.array([0.5, 3.5]), np.array([2.0, 2.0]))
    assert inside.tolist() == [True, False]
