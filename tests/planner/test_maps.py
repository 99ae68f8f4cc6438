"""Terrain maps: loading, terrain look-up, elevation and grade, the planner's raster, and
clear errors for malformed files."""

import math

import numpy as np
import pytest

from skidsteer.model.errors import InputError
from skidsteer.planner.maps import available, load_map, map_from_dict, raster

BASE = {"bounds_m": [0, 0, 20, 10], "default_terrain": "vinyl"}


def test_embedded_maps_load_with_start_goal_free():
    assert {"lab", "outdoor", "narrow"} <= set(available())
    for name in available():
        m = load_map(name)
        assert m.start is not None and m.goal is not None
        assert m.blocked_by(m.start.x, m.start.y) is None
        assert m.blocked_by(m.goal.x, m.goal.y) is None


def test_outdoor_terrain_lookup():
    m = load_map("outdoor")
    names = m.terrain_names()
    assert names[0] == "asphalt" and {"grass", "gravel"} <= set(names)
    x = np.array([15.0, 15.0 + 5.4, 10.0, 2.0, 28.0])
    y = np.array([9.0, 9.0, 1.0, 18.0, 9.0])
    got = [names[k] for k in m.terrain_index(x, y)]
    assert got == ["grass", "grass", "gravel", "asphalt", "asphalt"]


def test_later_region_wins_and_polygon_contains():
    d = dict(BASE, regions=[{"terrain": "grass", "rect": [0, 0, 10, 10]}, {"terrain": "vinyl", "polygon": [[2, 2], [6, 2], [4, 6]]}],
             terrains={"grass": {"mu": 0.5, "K": 0.01, "c_rr": 0.1, "alpha": 2.0}})
    m = map_from_dict(d)
    names = m.terrain_names()
    pts = np.array([[4.0, 3.0], [1.0, 1.0], [5.5, 5.5], [15.0, 5.0]])
    got = [names[k] for k in m.terrain_index(pts[:, 0], pts[:, 1])]
    # inside the triangle: vinyl (later region); in the rect outside the triangle: grass
    assert got == ["vinyl", "grass", "grass", "vinyl"]


@pytest.mark.parametrize("elev", [
    {"hills": [{"x": 8, "y": 5, "height_m": 1.5, "sigma_m": 2.0}, {"x": 14, "y": 3, "height_m": -0.7, "sigma_m": 1.2}]},
    {"grid": {"origin_m": [0, 0], "spacing_m": 2.5, "z_m": [[0, 0.3, 0.9, 0.2, 0, 0.1, 0, 0, 0.4], [0.2, 0.8, 1.4, 0.5, 0, 0, 0.3, 0.1, 0],
                                                          [0, 0.4, 0.6, 0.1, 0.2, 0, 0, 0, 0], [0, 0, 0.1, 0.2, 0.1, 0.5, 0.9, 0.3, 0],
                                                          [0, 0, 0, 0, 0, 0.2, 0.4, 0.1, 0]]}},
])
def test_pitch_along_heading_matches_finite_difference_of_elevation(elev):
    m = map_from_dict(dict(BASE, elevation=elev))
    rng = np.random.default_rng(4)
    x = rng.uniform(1, 19, 400)
    y = rng.uniform(1, 9, 400)
    h = rng.uniform(-math.pi, math.pi, 400)
    if "grid" in elev:  # bilinear: differentiable inside cells, keep clear of cell edges
        u, v = (x / 2.5) % 1, (y / 2.5) % 1
        keep = (np.minimum(u, 1 - u) > 0.02) & (np.minimum(v, 1 - v) > 0.02)
        x, y, h = x[keep], y[keep], h[keep]
    e = 1e-5
    dz = (m.elevation(x + e * np.cos(h), y + e * np.sin(h)) - m.elevation(x - e * np.cos(h), y - e * np.sin(h))) / (2 * e)
    np.testing.assert_allclose(m.pitch(x, y, h), np.arctan(dz), atol=1e-7)
    # nose-up positive: heading up the slope climbs
    assert np.all(np.sign(m.pitch(x, y, h))[np.abs(dz) > 1e-3] == np.sign(dz[np.abs(dz) > 1e-3]))
    # the map's max slope bounds every grade (it feeds the admissible heuristic)
    gx, gy = m.gradient(x, y)
    assert np.all(np.arctan(np.hypot(gx, gy)) <= m.max_slope)


def test_raster_is_conservative_and_matches_terrain():
    m = load_map("outdoor")
    rs = raster(m)
    rng = np.random.default_rng(1)
    x, y = rng.uniform(0, 30, 20000), rng.uniform(0, 20, 20000)
    free_r = rs.is_free(x, y)
    assert np.all(m.is_free(x, y)[free_r]), "raster says free where the map is blocked"
    assert free_r.mean() > 0.8 * m.is_free(x, y).mean()
    # terrain from the cell centre: equal to the exact look-up away from region boundaries
    same = rs.terrain_index(x, y) == m.terrain_index(x, y)
    assert same.mean() > 0.99


def _write(tmp_path, text, name="bad.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


@pytest.mark.parametrize("body, field", [
    ('bounds_m = [0, 0, 5]\ndefault_terrain = "vinyl"\n', "bounds_m"),
    ('bounds_m = [0, 0, 5, 5]\ndefault_terrain = "vinyl"\ncolour = 3\n', "colour"),
    ('bounds_m = [0, 0, 5, 5]\ndefault_terrain = "vinyl"\n[[regions]]\nrect = [0, 0, 1, 1]\n', "regions[0]"),
    ('bounds_m = [0, 0, 5, 5]\ndefault_terrain = "vinyl"\n[[obstacles]]\nrect = [3, 3, 1, 1]\n', "obstacles[0].rect"),
    ('bounds_m = [0, 0, 5, 5]\ndefault_terrain = "vinyl"\n[[obstacles]]\npolygon = [[0, 0], [1, 1]]\n', "obstacles[0].polygon"),
    ('bounds_m = [0, 0, 5, 5]\ndefault_terrain = "vinyl"\n[[elevation.hills]]\nx = 1\ny = 1\nheight_m = 1\n', "sigma_m"),
    ('bounds_m = [0, 0, 5, 5]\ndefault_terrain = "vinyl"\n[[elevation.hills]]\nx = 1\ny = 1\nheight_m = 1\nsigma_m = -2\n', "elevation.hills[0].sigma_m"),
    ('bounds_m = [0, 0, 5, 5]\ndefault_terrain = "mud"\n[terrains.mud]\nmu = 0.5\nK = 0.01\nalpha = 2\n', "c_rr"),
    ('bounds_m = [0, 0, 5, 5]\ndefault_terrain = "vinyl"\nstart = { x = 1, y = "a" }\n', "start.y"),
    ('bounds_m = [0, 0, 5, 5]\ndefault_terrain = "vinyl"\nradii_m = [0.5, -1]\n', "radii_m"),
    ('bounds_m = [0, 0, 5, 5]\ndefault_terrain = "vinyl"\nradii_m = [1e-9]\n', "radii_m"),
    ('bounds_m = [0, 0, 5, 5]\ndefault_terrain = "vinyl"\nradii_m = [0.5, 0]\nturn_in_place = false\n', "turn_in_place"),
    ('bounds_m = [0, 0, 5, 5]\ndefault_terrain = "vinyl"\nturn_in_place = "yes"\n', "turn_in_place"),
    ('bounds_m = [0, 0, 5, 5]\ndefault_terrain = "vinyl"\nreverse = 1\n', "reverse"),
])
def test_bad_map_file_names_file_and_field(tmp_path, body, field):
    f = _write(tmp_path, body)
    with pytest.raises(InputError) as ei:
        load_map(f)
    msg = str(ei.value)
    assert "bad.toml" in msg and field in msg, msg
    assert "\n" not in msg


_B = 'bounds_m = [0, 0, 5, 5]\ndefault_terrain = "vinyl"\n'


@pytest.mark.parametrize("body, where, near", [
    (_B + "radus_m = [1.0]\n", "bad.toml", "radii_m"),
    (_B + "robot_radis_m = 0.2\n", "bad.toml", "robot_radius_m"),
    (_B + "start = { x = 1, y = 1, heading = 90 }\n", "start", "heading_deg"),
    (_B + "[[obstacles]]\ncircle = [1, 1, 0.5]\nlabl = 'tree'\n", "obstacles[0]", "label"),
    (_B + "[[regions]]\nterrain = 'vinyl'\nrect = [0, 0, 1, 1]\nterain = 'x'\n", "regions[0]", "terrain"),
    (_B + "[[elevation.hills]]\nx = 1\ny = 1\nheight_m = 1\nsigma_m = 2\nsigma = 1\n", "elevation.hills[0]", "sigma_m"),
    (_B + "[elevation]\nhill = []\n", "elevation", "hills"),
    (_B + "[elevation.grid]\nspacing_m = 1\nz_m = [[0, 0], [0, 0]]\norigin = [0, 0]\n", "elevation.grid", "origin_m"),
    ('bounds_m = [0, 0, 5, 5]\ndefault_terrain = "mud"\n[terrains.mud]\nmu = 0.5\nK = 0.01\nc_rr = 0.1\nalpha = 2\nalfa = 3\n', "terrains.mud", "alpha"),
])
def test_misspelt_map_keys_are_refused_with_the_nearest_name(tmp_path, body, where, near):
    f = _write(tmp_path, body)
    with pytest.raises(InputError) as ei:
        load_map(f)
    msg = str(ei.value)
    assert "bad.toml" in msg and where in msg and f"did you mean {near!r}" in msg, msg


def test_not_toml_and_missing_file(tmp_path):
    with pytest.raises(InputError, match="not valid TOML"):
        load_map(_write(tmp_path, "a = = b"))
    with pytest.raises(InputError):
        load_map(tmp_path / "nope.toml")
