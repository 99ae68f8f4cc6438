"""Maps from the robot's world: a map_server occupancy PGM + YAML, an elevation GeoTIFF and
a terrain-class raster plan the same route as the equivalent TOML map."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rasterio")

from skidsteer.model.errors import InputError
from skidsteer.planner.maps import load_map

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


def test_occupancy_and_dem_equal_the_toml_map(tmp_path):
    a = load_map(write_toml(tmp_path))
    b = load_map(write_world(tmp_path))
    rng = np.random.default_rng(3)
    x, y, h = rng.uniform(0, W, 4000), rng.uniform(0, H, 4000), rng.uniform(-math.pi, math.pi, 4000)
    np.testing.assert_allclose(b.elevation(x, y), a.elevation(x, y), atol=1e-6)
    np.testing.assert_allclose(b.pitch(x, y, h), a.pitch(x, y, h), atol=1e-6)
    assert b.max_slope >= a.max_slope - 1e-6  # float32 heights
    # the occupied cells are the wall: signed distance exact at the cell centres, free alike
    xc, yc = np.meshgrid((np.arange(160) + 0.5) * RES, (np.arange(100) + 0.5) * RES)
    np.testing.assert_allclose(b.nogo[-1].signed_distance(xc, yc), a.obstacles[0].signed_distance(xc, yc), atol=1e-9)
    agree = b.is_free(x, y) == a.is_free(x, y)
    assert agree.mean() > 0.995


def test_same_route_as_the_toml_map(tmp_path):
    from skidsteer.model.params import vehicle
    from skidsteer.planner.plan import solve

    a = load_map(write_toml(tmp_path))
    b = load_map(write_world(tmp_path))
    kw = dict(time_s=20, iterations=1500, seed=1)
    ra, rb = solve(a, vehicle("pioneer3at"), "energy", **kw), solve(b, vehicle("pioneer3at"), "energy", **kw)
    assert ra.ok and rb.ok
    # the route goes round the wall on both maps, with the same cost
    assert rb.exact.energy_j == pytest.approx(ra.exact.energy_j, rel=0.01)
    assert rb.exact.length_m == pytest.approx(ra.exact.length_m, rel=0.01)
    ya = np.interp(np.linspace(0, 1, 50), ra.exact.s / ra.exact.s[-1], ra.exact.y)
    yb = np.interp(np.linspace(0, 1, 50), rb.exact.s / rb.exact.s[-1], rb.exact.y)
    assert np.max(np.abs(ya - yb)) < 0.1


def test_unknown_is_nogo_yaw_and_negate(tmp_path):
    m = load_map(write_world(tmp_path, unknown_strip=True))
    assert not m.is_free(np.array([2.0]), np.array([4.8]))[0]  # unknown grey
    assert m.is_free(np.array([2.0]), np.array([3.0]))[0]
    # origin yaw: the grid turned by 90 deg about its origin at (8, 0): x_map = 8 - v, y_map = u
    d = tmp_path / "rot"
    d.mkdir()
    write_world(d)
    (d / "site.yaml").write_text(f"image: site.pgm\nresolution: {RES}\norigin: [8.0, 0.0, {math.pi / 2}]\nnegate: 1\n")
    from skidsteer.planner.worldmap import read_occupancy

    shape, extent = read_occupancy(d / "site.yaml", None)
    assert extent == pytest.approx((3.0, 0.0, 8.0, 8.0))
    # negate: the black wall is now free and the white rest occupied
    u, v = 4.0, 2.0  # inside the wall in the image's own frame
    assert not shape.contains(np.array([8.0 - v]), np.array([u]))[0]
    assert shape.contains(np.array([8.0 - 0.5]), np.array([0.5]))[0]


def test_terrain_raster_with_legend(tmp_path):
    import rasterio
    from rasterio.transform import Affine

    cls = np.ones((10, 16), np.uint8)
    cls[:, 8:] = 2  # x >= 4 m is grass (0.5 m cells, rows from the top)
    with rasterio.open(tmp_path / "classes.tif", "w", driver="GTiff", width=16, height=10, count=1, dtype="uint8",
                       transform=Affine(0.5, 0.0, 0.0, 0.0, -0.5, 5.0)) as ds:
        ds.write(cls, 1)
    p = tmp_path / "t.toml"
    p.write_text(COMMON.format(name="t") + 'bounds_m = [0, 0, 8, 5]\nterrain_raster = "classes.tif"\n'
                 '[terrain_legend]\n1 = "vinyl"\n2 = "grass"\n[terrains.grass]\nmu = 0.5\nK = 0.01\nc_rr = 0.1\nalpha = 2.0\n')
    m = load_map(p)
    names = [m.terrain_names()[k] for k in m.terrain_index(np.array([1.0, 3.9, 4.1, 7.5]), np.array([1.0, 4.0, 0.2, 4.9]))]
    assert names == ["vinyl", "vinyl", "grass", "grass"]
    p.write_text(p.read_text().replace('2 = "grass"', '3 = "grass"'))
    with pytest.raises(InputError, match=r"class 2 .* not in \[terrain_legend\]"):
        load_map(p)


def test_window_reads_only_the_planning_area(tmp_path):
    import rasterio
    from rasterio.transform import Affine

    from skidsteer.planner.worldmap import read_raster_window

    z = np.arange(200 * 300, dtype=np.float32).reshape(200, 300)
    with rasterio.open(tmp_path / "big.tif", "w", driver="GTiff", width=300, height=200, count=1, dtype="float32",
                       transform=Affine(2.0, 0.0, 100.0, 0.0, -2.0, 600.0), tiled=True, blockxsize=64, blockysize=64) as ds:
        ds.write(z, 1)
    rw = read_raster_window(tmp_path / "big.tif", (200.0, 300.0, 240.0, 320.0))
    assert rw.values.shape[0] <= 12 + 2 and rw.values.shape[1] <= 20 + 2 and rw.shape_full == (200, 300)
    # the cell whose centre is (221, 311): column (221 - 100) / 2 = 60, row (600 - 311) / 2 = 144
    i = int((221 - rw.x0) / rw.res_m)
    j = int((311 - rw.y0) / rw.res_m)
    assert rw.values[j, i] == z[144, 60]


def test_relative_paths_and_bad_input(tmp_path, monkeypatch):
    p = write_world(tmp_path)
    veh = tmp_path / "my_vehicle.toml"
    from skidsteer.model.params import resolve

    veh.write_text(Path(resolve("vehicles", "pioneer3at")).read_text())
    p.write_text(p.read_text().replace('vehicle = "pioneer3at"', 'vehicle = "my_vehicle.toml"'))
    monkeypatch.chdir("/")
    m = load_map(p)
    assert Path(m.vehicle_name) == veh and len(m.nogo) == 1
    (tmp_path / "site.yaml").write_text("image: nothere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    with pytest.raises(InputError, match="nothere.pgm"):
        load_map(p)
    (tmp_path / "site.yaml").write_text("image: site.pgm\nresolution: -1\n")
    with pytest.raises(InputError, match="resolution"):
        load_map(p)


def test_plan_cli_on_a_world_map_with_a_window(tmp_path, capsys):
    """A map TOML whose bounds are a part of a larger occupancy image: only that window is
    read, and `plan --out` plans on it and draws it."""
    import json

    from skidsteer.cli import main

    p = write_world(tmp_path)
    p.write_text(p.read_text().replace("bounds_m = [0, 0, 8, 5]", "bounds_m = [0.5, 0.5, 7.5, 4.5]"))
    m = load_map(p)
    ny, nx = m.nogo[-1].inside.shape
    assert nx < W / RES and ny < H / RES  # a window, not the whole image
    assert main(["plan", str(p), "--iterations", "1500", "--time", "20", "--json", "--out", str(tmp_path / "o")]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["status"] == "ok" and (tmp_path / "o" / "plan_energy.png").exists() and len(rep["route_files"]) == 2


def test_rotated_occupancy_window_equals_the_whole(tmp_path):
    from skidsteer.planner.worldmap import read_occupancy

    write_world(tmp_path)
    (tmp_path / "site.yaml").write_text(f"image: site.pgm\nresolution: {RES}\norigin: [8.0, 0.0, {math.pi / 2}]\n")
    whole, extent = read_occupancy(tmp_path / "site.yaml", None)
    part, _ = read_occupancy(tmp_path / "site.yaml", (4.0, 2.0, 7.0, 6.0))
    assert part.inside.size < whole.inside.size / 2
    rng = np.random.default_rng(5)
    x, y = rng.uniform(4.0, 7.0, 3000), rng.uniform(2.0, 6.0, 3000)
    assert np.array_equal(part.contains(x, y), whole.contains(x, y))
    # the signed distance is the whole map's wherever the nearest blocked cell lies in the window
    near = np.abs(whole.signed_distance(x, y)) < 0.04
    np.testing.assert_allclose(part.signed_distance(x, y)[near], whole.signed_distance(x, y)[near], atol=1e-9)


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
    from skidsteer.planner.worldmap import read_occupancy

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

    from skidsteer.planner.worldmap import read_occupancy

    rgba = np.full((4, 4, 4), 255, np.uint8)
    rgba[:, :2, 3] = 0  # left half transparent
    Image.fromarray(rgba, "RGBA").save(tmp_path / "t.png")
    (tmp_path / "m.yaml").write_text("image: t.png\nresolution: 1.0\norigin: [0, 0, 0]\n")
    shape, _ = read_occupancy(tmp_path / "m.yaml", None)
    inside = shape.contains(np.array([0.5, 3.5]), np.array([2.0, 2.0]))
    assert inside.tolist() == [True, False]


@pytest.mark.parametrize("bad", [".nan", ".inf", "-.inf"])
def test_occupancy_origin_nan_named_in_the_yaml(tmp_path, bad):
    from skidsteer.planner.worldmap import read_occupancy

    write_pgm(tmp_path / "s.pgm", np.full((4, 4), 254))
    (tmp_path / "m.yaml").write_text(f"image: s.pgm\nresolution: 0.1\norigin: [{bad}, 0.0, 0.0]\n")
    with pytest.raises(InputError, match=r"m\.yaml: origin\[0\] .* not a finite number"):
        read_occupancy(tmp_path / "m.yaml", None)


def test_occupancy_yaml_misspelt_key_is_refused_and_extra_keys_kept(tmp_path):
    from skidsteer.planner.worldmap import read_occupancy

    write_pgm(tmp_path / "s.pgm", np.full((4, 4), 254))
    (tmp_path / "m.yaml").write_text("image: s.pgm\nresolution: 0.1\norigin: [0, 0, 0]\noccupied_tresh: 0.9\n")
    with pytest.raises(InputError, match=r"m\.yaml: unknown key 'occupied_tresh'; did you mean 'occupied_thresh'"):
        read_occupancy(tmp_path / "m.yaml", None)
    (tmp_path / "m.yaml").write_text("image: s.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nfloor_name: lab\n")
    read_occupancy(tmp_path / "m.yaml", None)  # an unrelated key of another tool: kept
