"""Terrain maps: loading, terrain look-up, elevation and grade, the planner's raster, and
clear errors for malformed files."""


import pytest

from skidsteer.model.errors import InputError
from skidsteer.planner.world.maps import available, load_map

BASE = {"bounds_m": [0, 0, 20, 10], "default_terrain": "vinyl"}


def test_embedded_maps_load_with_start_goal_free():
    assert {"lab", "outdoor", "narrow"} <= set(available())
    for name in available():
        m = load_map(name)
        assert m.start is not None and m.goal is not None
        assert m.blocked_by(m.start.x, m.start.y) is None
        assert m.blocked_by(m.goal.x, m.goal.y) is None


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
