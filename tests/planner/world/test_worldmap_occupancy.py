"""A map_server occupancy map read as one no-go shape: the window under the planning area,
the origin's yaw, NaN origins and misspelt keys named in the YAML."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("rasterio")

from world_files import RES, write_pgm, write_world

from skidsteer.model.errors import InputError
from skidsteer.planner.world.worldmap_occupancy import read_occupancy


def test_rotated_occupancy_window_equals_the_whole(tmp_path):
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


@pytest.mark.parametrize("bad", [".nan", ".inf", "-.inf"])
def test_occupancy_origin_nan_named_in_the_yaml(tmp_path, bad):
    write_pgm(tmp_path / "s.pgm", np.full((4, 4), 254))
    (tmp_path / "m.yaml").write_text(f"image: s.pgm\nresolution: 0.1\norigin: [{bad}, 0.0, 0.0]\n")
    with pytest.raises(InputError, match=r"m\.yaml: origin\[0\] .* not a finite number"):
        read_occupancy(tmp_path / "m.yaml", None)


def test_occupancy_yaml_misspelt_key_is_refused_and_extra_keys_kept(tmp_path):
    write_pgm(tmp_path / "s.pgm", np.full((4, 4), 254))
    (tmp_path / "m.yaml").write_text("image: s.pgm\nresolution: 0.1\norigin: [0, 0, 0]\noccupied_tresh: 0.9\n")
    with pytest.raises(InputError, match=r"m\.yaml: unknown key 'occupied_tresh'; did you mean 'occupied_thresh'"):
        read_occupancy(tmp_path / "m.yaml", None)
    (tmp_path / "m.yaml").write_text("image: s.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nfloor_name: lab\n")
    read_occupancy(tmp_path / "m.yaml", None)  # an unrelated key of another tool: kept
