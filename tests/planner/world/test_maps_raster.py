"""The planner's raster of a map (conservative free cells, the map's terrain) and the
clearance path samples need for the continuous path between them to be clear."""

import math

import numpy as np
import pytest

from skidsteer.planner.world.maps import load_map
from skidsteer.planner.world.maps_raster import raster, sample_radius_m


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


def test_the_inflated_radius_is_the_chord_bound_and_grows_with_the_sagitta():
    assert sample_radius_m(0.3, 0.2) == pytest.approx(math.hypot(0.3, 0.1))
    assert sample_radius_m(0.3, 0.2, 1.0) == pytest.approx(math.hypot(0.3 + 1.0 * (1 - math.cos(0.1)), 0.1))
    assert sample_radius_m(0.3, 0.2, 0.5) > sample_radius_m(0.3, 0.2, 1.0) > sample_radius_m(0.3, 0.2)
    assert sample_radius_m(0.3, 0.2, 0.01) == pytest.approx(0.4)  # more than half a turn between samples: every point within ds/2
    assert sample_radius_m(0.3, 1e-9) == pytest.approx(0.3)
    assert sample_radius_m(0.3, 0.2, np.array([math.inf, 1.0, 0.01])) == pytest.approx([sample_radius_m(0.3, 0.2), sample_radius_m(0.3, 0.2, 1.0), 0.4])
