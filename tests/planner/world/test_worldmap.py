"""Maps from the robot's world: a map_server occupancy PGM + YAML, an elevation GeoTIFF and
a terrain-class raster plan the same route as the equivalent TOML map."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rasterio")

from skidsteer.model.errors import InputError
from skidsteer.planner.world.maps import load_map

from world_files import COMMON, RES, W, H, write_toml, write_world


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
    from skidsteer.planner.search.plan import solve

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
    from skidsteer.planner.world.worldmap_occupancy import read_occupancy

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




def test_a_relative_vehicle_file_of_a_world_map_named_by_a_relative_path(tmp_path, monkeypatch):
    """``vehicle = "v.toml"`` resolves once from the map's folder, also when the map itself
    is named by a path relative to the working folder."""
    from skidsteer.model.params import resolve

    d = tmp_path / "site"
    d.mkdir()
    p = write_world(d)
    (d / "my_vehicle.toml").write_text(Path(resolve("vehicles", "pioneer3at")).read_text())
    p.write_text(p.read_text().replace('vehicle = "pioneer3at"', 'vehicle = "my_vehicle.toml"'))
    monkeypatch.chdir(tmp_path)
    m = load_map("site/world.toml")
    assert Path(m.vehicle_name) == Path("site/my_vehicle.toml") and len(m.nogo) == 1
