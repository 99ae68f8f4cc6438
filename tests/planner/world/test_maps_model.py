"""The map's look-ups: the terrain under a point (later regions win), polygons, and the
grade along a heading against a finite difference of the elevation."""

import math

import numpy as np
import pytest

from skidsteer.planner.world.maps import load_map, map_from_dict

BASE = {"bounds_m": [0, 0, 20, 10], "default_terrain": "vinyl"}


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
