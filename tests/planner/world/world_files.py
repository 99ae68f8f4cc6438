"""World-map files the world-map tests write: a map_server PGM + YAML with a wall, an
elevation GeoTIFF, and the TOML map naming them (the same ground as a plain TOML map)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

RES = 0.05
W, H = 8.0, 5.0  # m
OBST = (3.5, 1.0, 4.5, 3.5)  # a wall the route must go round [m]
Z = [[0.0, 0.1, 0.3, 0.4, 0.3, 0.2, 0.1, 0.0, 0.0],
     [0.0, 0.2, 0.5, 0.6, 0.5, 0.3, 0.1, 0.0, 0.0],
     [0.0, 0.1, 0.4, 0.5, 0.4, 0.2, 0.1, 0.0, 0.0],
     [0.0, 0.0, 0.1, 0.2, 0.1, 0.1, 0.0, 0.0, 0.0],
     [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
     [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]  # heights / 5 every 1 m from (0, 0), rows along y
Z = [[v / 5 for v in row] for row in Z]
COMMON = '''
name = "{name}"
vehicle = "pioneer3at"
robot_radius_m = 0.3
default_terrain = "vinyl"
radii_m = [0.6, 1.2]
start = {{ x = 1.0, y = 2.0, heading_deg = 0 }}
goal  = {{ x = 7.0, y = 2.0, heading_deg = 0 }}
'''


def write_pgm(path: Path, img: np.ndarray) -> None:
    """Binary PGM (P5) as map_server writes it; row 0 is the top of the map."""
    h, w = img.shape
    path.write_bytes(f"P5\n{w} {h}\n255\n".encode() + img.astype(np.uint8).tobytes())


def write_world(d: Path, *, yaw: float = 0.0, unknown_strip: bool = False) -> Path:
    import rasterio
    from rasterio.transform import Affine

    nx, ny = int(round(W / RES)), int(round(H / RES))
    xc = (np.arange(nx) + 0.5) * RES
    yc = (np.arange(ny) + 0.5) * RES
    X, Y = np.meshgrid(xc, yc)
    occ = (X > OBST[0]) & (X < OBST[2]) & (Y > OBST[1]) & (Y < OBST[3])
    img = np.where(occ, 0, 254)  # black occupied, white free
    if unknown_strip:
        img[(Y > 4.5)] = 205  # map_server's unknown grey
    write_pgm(d / "site.pgm", img[::-1])
    (d / "site.yaml").write_text(f"image: site.pgm\nresolution: {RES}\norigin: [0.0, 0.0, {yaw}]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    z = np.asarray(Z, np.float32)
    # heights at the cell centres = the TOML grid's nodes (1 m apart from (0, 0))
    with rasterio.open(d / "dem.tif", "w", driver="GTiff", width=z.shape[1], height=z.shape[0], count=1, dtype="float32",
                       transform=Affine(1.0, 0.0, -0.5, 0.0, -1.0, (z.shape[0] - 1) + 0.5), crs="EPSG:32618") as ds:
        ds.write(z[::-1], 1)
    p = d / "world.toml"
    p.write_text(COMMON.format(name="world") + 'bounds_m = [0, 0, 8, 5]\noccupancy = "site.yaml"\nelevation = "dem.tif"\n')
    return p


def write_toml(d: Path) -> Path:
    p = d / "plain.toml"
    z = ",\n  ".join("[" + ", ".join(repr(float(v)) for v in row) + "]" for row in Z)
    p.write_text(COMMON.format(name="plain") + f'bounds_m = [0, 0, 8, 5]\n[[obstacles]]\nrect = {list(OBST)}\n'
                 f'[elevation.grid]\norigin_m = [0, 0]\nspacing_m = 1.0\nz_m = [\n  {z}]\n')
    return p
