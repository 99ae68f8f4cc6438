"""The simulate scenario schema (model/scenario.py) and the simulated log it writes."""

from __future__ import annotations

import pytest

from skidsteer.model.errors import InputError
from skidsteer.model.scenario import Scenario, read_scenario, simulate_log


def test_vehicle_slash_terrain_and_defaults():
    assert read_scenario(None) == Scenario("pioneer3at", "vinyl")
    assert read_scenario("pioneer3at/carpet") == Scenario("pioneer3at", "carpet")
    assert read_scenario("husky") == Scenario("husky", "vinyl")


def test_a_scenario_file_with_ground_and_controller(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('vehicle = "pioneer3at"\nterrain = "vinyl"\n[ground]\nhill_height = 0.2\nhill_sigma = 1.5\n[controller]\nkp = 2\nki = 20\n')
    sc = read_scenario(str(f))
    assert sc.ground.hill_height == 0.2 and sc.ground.hill_sigma == 1.5
    assert (sc.controller.kp, sc.controller.ki) == (2.0, 20.0)


@pytest.mark.parametrize("body, needle", [
    ('colour = "red"\n', "unknown field(s) colour"),
    ("[ground]\nhill_height = nan\n", "hill_height must be a finite number"),
    ("[ground]\nhill_sigma = 0\n", "hill_sigma must be positive"),
    ("[ground]\nbump = 1\n", "[ground] unknown field(s) bump"),
    ("[controller]\nkq = 1\n", "[controller] takes kp, ki, kd"),
])
def test_a_bad_scenario_file_names_the_file_and_field(tmp_path, body, needle):
    f = tmp_path / "bad.toml"
    f.write_text(body)
    with pytest.raises(InputError) as e:
        read_scenario(str(f))
    assert needle in str(e.value) and "bad.toml" in str(e.value)


def test_the_simulated_log_reports_what_the_file_does_not_say(pioneer, tmp_path):
    from skidsteer.model.effects import library, parse_effect_specs
    from skidsteer.model.measurement.logs import read_log
    from skidsteer.model.programs import program
    from skidsteer.model.simulate import Noise
    from skidsteer.model.simulate_control import Controller

    v, t = pioneer
    effs, vals = parse_effect_specs(["viscous=0.3"], library())
    out = tmp_path / "run.csv"
    run = simulate_log(out, v, t, program("straight"), controller=Controller(4, 40, 0), noise=Noise.parse("none"), seed=1,
                       effects=effs, values=vals, rate_hz=50.0)
    d = run.to_dict()
    assert run.status == "ok" and d["status"] == "ok" and d["effects"] == ["viscous"] and list(d["effect_values"].values()) == [0.3]
    log = read_log(out)
    assert "viscous" not in out.read_text() and len(log) == d["summary"]["samples"]
