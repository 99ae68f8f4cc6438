"""route.geojson is RFC 7946 GeoJSON (issue 25, item 1): WGS84 longitude/latitude whenever the
map has a CRS (an elevation GeoTIFF, or ``crs`` in the map file); without one the route is
written as ``route.local.json`` in map-frame metres, which says so and claims no RFC 7946.

Checked with the ``geojson`` package's validator, coordinate ranges, the scale of the
projection (UTM's k0 = 0.9996 on the central meridian, an independent fact) and a round trip
back to the map frame on a projected (UTM) test map.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import geojson

from skidsteer.cli import main
from skidsteer.planner.routes.route_write import from_lonlat

E0, N0 = 500000.0, 4500000.0  # UTM zone 17N: easting 500 km is its central meridian, 81 deg W
W, H = 12.0, 6.0


def _dem(path: Path, crs: str = "EPSG:32617") -> None:
    import rasterio
    from rasterio.transform import Affine

    xs = np.arange(0.0, W + 1.0)
    z = np.array([[0.02 * x + 0.01 * y for x in xs] for y in np.arange(0.0, H + 1.0)], np.float32)  # a gentle plane
    with rasterio.open(path, "w", driver="GTiff", width=z.shape[1], height=z.shape[0], count=1, dtype="float32",
                       transform=Affine(1.0, 0.0, E0 - 0.5, 0.0, -1.0, N0 + H + 0.5), crs=crs) as ds:
        ds.write(z[::-1], 1)


def _map(d: Path, extra: str) -> Path:
    f = d / "utm.toml"
    f.write_text(f'name = "utm"\nvehicle = "pioneer3at"\nrobot_radius_m = 0.3\ndefault_terrain = "vinyl"\nradii_m = [0.6, 1.2]\n'
                 f'start = {{ x = {E0 + 1}, y = {N0 + 3}, heading_deg = 0 }}\ngoal = {{ x = {E0 + 11}, y = {N0 + 3}, heading_deg = 0 }}\n' + extra)
    return f


def _plan(capsys, scenario: Path, out: Path) -> tuple[int, dict]:
    code = main(["plan", str(scenario), "--planner", "lattice", "--json", "--out", str(out)])
    return code, json.loads(capsys.readouterr().out)


def _mcap_xy(path: Path) -> tuple[np.ndarray, np.ndarray]:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as r:
        for c, _, raw in r.messages():
            if c.msgtype == "nav_msgs/msg/Path":
                poses = r.deserialize(raw, c.msgtype).poses
                return np.array([p.pose.position.x for p in poses]), np.array([p.pose.position.y for p in poses])
    raise AssertionError("no Path in route.mcap")


def _check_rfc7946(text: str) -> dict:
    obj = geojson.loads(text)
    assert obj.is_valid, obj.errors()
    d = json.loads(text)
    assert d["type"] == "FeatureCollection" and "crs" not in d  # RFC 7946 drops the 2008 crs member
    for f in d["features"]:
        c = np.asarray(f["geometry"]["coordinates"], float)
        assert f["geometry"]["type"] == "LineString" and c.ndim == 2 and c.shape[1] == 3 and len(c) >= 2
        assert np.all(np.abs(c[:, 0]) <= 180) and np.all(np.abs(c[:, 1]) <= 90)
    return d


def _metres(lon: np.ndarray, lat: np.ndarray) -> np.ndarray:
    """Ground distance between consecutive points on the WGS84 ellipsoid [m] (local radii of
    curvature: ample for steps of centimetres)."""
    a, e2 = 6378137.0, 6.69437999014e-3
    phi = np.radians((lat[1:] + lat[:-1]) / 2)
    w = np.sqrt(1 - e2 * np.sin(phi) ** 2)
    m_rad, n_rad = a * (1 - e2) / w**3, a / w
    return np.hypot(np.radians(np.diff(lat)) * m_rad, np.radians(np.diff(lon)) * n_rad * np.cos(phi))


def test_a_utm_geotiff_map_writes_wgs84_and_round_trips(capsys, tmp_path):
    _dem(tmp_path / "dem.tif")
    code, rep = _plan(capsys, _map(tmp_path, 'elevation = "dem.tif"\n'), tmp_path / "out")
    assert code == 0, rep
    files = sorted(Path(p).name for p in rep["route_files"])
    assert files == ["route.geojson", "route.mcap"]
    d = _check_rfc7946((tmp_path / "out" / "route.geojson").read_text())
    f = d["features"][0]
    c = np.asarray(f["geometry"]["coordinates"], float)
    assert f["properties"]["map_crs"] == "EPSG:32617"
    # 1..11 m east of the central meridian of zone 17N, 3 m north of N0: within 1e-3 deg of 81 W
    assert np.all((c[:, 0] > -81.0) & (c[:, 0] < -80.999)) and np.all((c[:, 1] > 40.6) & (c[:, 1] < 40.7))
    assert c[0, 0] == pytest.approx(-81.0 + 1.0 / (111320 * math.cos(math.radians(40.65))), abs=2e-7)
    # the elevation is the DEM's (third coordinate, metres)
    xs, ys = _mcap_xy(tmp_path / "out" / "route.mcap")
    np.testing.assert_allclose(c[:, 2], 0.02 * (xs - E0) + 0.01 * (ys - N0), atol=1e-6)
    # round trip: WGS84 back to the map's UTM coordinates = the route.mcap poses (map frame)
    bx, by = from_lonlat(f["properties"]["map_crs"], c[:, 0], c[:, 1])
    assert np.max(np.hypot(bx - xs, by - ys)) < 1e-3
    # the projection's scale: on the central meridian UTM shrinks ground lengths by k0 = 0.9996
    ground, grid = _metres(c[:, 0], c[:, 1]), np.hypot(np.diff(xs), np.diff(ys))
    k = np.sum(grid) / np.sum(ground)
    assert k == pytest.approx(0.9996, abs=2e-5)


def test_a_crs_key_in_the_map_file_gives_wgs84(capsys, tmp_path):
    f = _map(tmp_path, f'crs = "EPSG:32617"\nbounds_m = [{E0}, {N0}, {E0 + W}, {N0 + H}]\n')
    code, rep = _plan(capsys, f, tmp_path / "out")
    assert code == 0, rep
    d = _check_rfc7946((tmp_path / "out" / "route.geojson").read_text())
    assert d["features"][0]["properties"]["map_crs"] == "EPSG:32617"


def test_without_a_crs_the_route_is_local_and_says_so(capsys, tmp_path):
    f = tmp_path / "plain.toml"
    f.write_text(f'name = "plain"\nvehicle = "pioneer3at"\ndefault_terrain = "vinyl"\nbounds_m = [0, 0, {W}, {H}]\n'
                 'start = { x = 1, y = 3, heading_deg = 0 }\ngoal = { x = 11, y = 3, heading_deg = 0 }\n')
    code, rep = _plan(capsys, f, tmp_path / "out")
    assert code == 0
    assert sorted(Path(p).name for p in rep["route_files"]) == ["route.local.json", "route.mcap"]
    assert not (tmp_path / "out" / "route.geojson").exists()
    d = json.loads((tmp_path / "out" / "route.local.json").read_text())
    assert d["frame"]["rfc7946"] is False and d["frame"]["units"] == "m"
    c = np.asarray(d["features"][0]["geometry"]["coordinates"], float)
    xs, ys = _mcap_xy(tmp_path / "out" / "route.mcap")
    np.testing.assert_allclose(c[:, 0], xs) and np.testing.assert_allclose(c[:, 1], ys)
    assert c[0, :2] == pytest.approx([1, 3]) and c[-1, :2] == pytest.approx([11, 3])


@pytest.mark.parametrize("extra, needle", [
    ('crs = "EPSG:4326"\nbounds_m = [0, 0, 12, 6]\n', "not projected"),
    ('crs = "EPSG:99999999"\nbounds_m = [0, 0, 12, 6]\n', "not a coordinate reference system"),
    ('crs = 32617\nbounds_m = [0, 0, 12, 6]\n', "crs must name"),
    ('crs = "EPSG:32618"\nelevation = "dem.tif"\n', "dem.tif is in EPSG:32617"),
])
def test_a_bad_crs_is_refused_naming_it(capsys, tmp_path, extra, needle):
    _dem(tmp_path / "dem.tif")
    code = main(["plan", str(_map(tmp_path, extra)), "--planner", "lattice"])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and "utm.toml" in err
