"""A fit's parameter file on a map: its terrain values on the terrain it was fitted on and no
other, its effects that draw power in the planner's model (the reporting-only ones left out),
and the calibrated robot on a map with and without that terrain."""

from __future__ import annotations

import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.planner.routes import calibrated_map as CM
from skidsteer.planner.world.maps import load_map, map_from_dict

PARAMS = """[fit]
vehicle = "husky-a200"
terrain = "asphalt"

[parameters]
mu = { value = 0.62, unit = "1", source = "test" }
K = { value = 0.003, unit = "m", source = "test" }
c_rr = { value = 0.05, unit = "1", source = "test" }

[effects]
names = ["side-no-load-current", "motoring-only-current"]

[effects.values]
i_0l = { value = 1.8, unit = "A", source = "test" }
i_0r = { value = 2.4, unit = "A", source = "test" }
"""


@pytest.fixture(scope="module")
def params(tmp_path_factory):
    f = tmp_path_factory.mktemp("cal") / "params.toml"
    f.write_text(PARAMS)
    return str(f)


def test_the_files_terrain_values_go_to_the_terrain_it_was_fitted_on_only(params):
    veh = P.vehicle("husky-a200")
    tmap = load_map("outdoor", vehicle="husky-a200")
    before = {t.name: t for t in tmap.terrains}
    out, veh2, name, notes = CM.map_with_params_file(tmap, veh, params)
    after = {t.name: t for t in out.terrains}
    assert name == "asphalt"
    assert (after["asphalt"].mu, after["asphalt"].K, after["asphalt"].c_rr) == (0.62, 0.003, 0.05)
    assert all(after[n] == before[n] for n in before if n != "asphalt")  # the grass and gravel keep their own values
    assert veh2 == veh  # the file has no vehicle values
    assert any("side-no-load-current" in n and "planner's model" in n for n in notes)
    assert any("motoring-only-current" in n and "left out" in n for n in notes)
    with pytest.raises(InputError, match="terrain 'ice' is not on map 'outdoor'"):
        CM.map_with_params_file(tmap, veh, params, "ice")


def test_the_robot_has_the_effects_that_draw_power_and_the_reporting_ones_apart(params):
    used, left = CM.power_effects(["side-no-load-current", "motoring-only-current", "no-such-effect"])
    assert [e.name for e in used] == ["side-no-load-current"] and left == ["motoring-only-current", "no-such-effect"]
    tmap, veh, cal, _ = CM.map_with_params_file(load_map("outdoor", vehicle="husky-a200"), P.vehicle("husky-a200"), params)
    robot = CM.robot_for_map(params, tmap, veh, cal)
    assert [e.name for e in robot.drawing_effects] == ["side-no-load-current"]
    assert [e.name for e in robot.reporting_effects] == ["motoring-only-current"]
    assert robot.calibrated == ("asphalt",) and dict(robot.values) == {"i_0l": 1.8, "i_0r": 2.4}
    settings = CM.robot_profile_settings(robot)
    assert [e.name for e in settings["effects"]] == ["side-no-load-current"] and settings["effect_terrain"].mu == 0.62
    assert CM.robot_profile_settings(None) == {}


def test_on_a_map_without_the_calibrated_terrain_the_map_keeps_its_values(params):
    veh = P.vehicle("husky-a200")
    tmap, _, cal, _ = CM.map_with_params_file(load_map("outdoor", vehicle="husky-a200"), veh, params)
    robot = CM.robot_for_map(params, tmap, veh, cal)
    lab = map_from_dict({"name": "yard", "vehicle": "husky-a200", "bounds_m": [0, 0, 5, 5], "default_terrain": "gravel",
                         "terrains": {"gravel": {"mu": 0.55, "K": 0.01, "c_rr": 0.08, "alpha": 1.8, "source": "test"}}})
    out, moved, notes = CM.robot_on_map(robot, lab)
    assert out.terrains == lab.terrains and set(moved.terrains) == {t.name for t in lab.terrains}
    assert any("map 'yard' has no 'asphalt'" in n for n in notes)
    same, back, _ = CM.robot_on_map(robot, load_map("outdoor", vehicle="husky-a200"))
    assert {t.name: t for t in same.terrains}["asphalt"].mu == 0.62 and back.vehicle == veh
    assert CM.robot_on_map(robot, None) == (None, robot, [])
