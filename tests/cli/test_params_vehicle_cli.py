"""A parameter file names its vehicle and terrain: the commands take them from it, refuse a
conflicting --vehicle, and a log that names no terrain (or one the library does not know)
uses the file's, saying so."""

from __future__ import annotations

import json

import pytest

from skidsteer.cli import main

PARAMS = """[fit]
vehicle = "husky-a200"
terrain = "asphalt"

[parameters]
mu = { value = 0.8, unit = "1" }
K = { value = 0.003, unit = "m" }
c_rr = { value = 0.02, unit = "1" }

[effects]
names = ["side-no-load-current", "motoring-only-current"]

[effects.values]
i_0l = { value = 1.8, unit = "A" }
i_0r = { value = 2.3, unit = "A" }
i_gen = { value = 1.7, unit = "A" }
"""


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def params(tmp_path):
    p = tmp_path / "robot.toml"
    p.write_text(PARAMS)
    return str(p)


def test_steady_takes_vehicle_terrain_and_effects_from_the_file(capsys, params):
    code, out, err = run(capsys, "steady", "--params", params, "--speed", "0.5", "--radius", "inf", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["parameters"]["vehicle"] == "husky-a200" and d["parameters"]["terrain"] == "asphalt"
    assert "husky-a200" in err and "from" in err
    assert d["effects"] == ["side-no-load-current"] and d["reporting_only_effects"] == ["motoring-only-current"]
    pt = d["points"][0]
    # straight: no sliding; the current is the rolling resistance's plus each motor's own
    # no-load current (independent arithmetic)
    from skidsteer.model import params as P
    from skidsteer.model.params import G

    v = P.vehicle("husky-a200")
    i_roll = v.r * 0.02 * v.m * G / 2 / (v.K_T * v.gear * v.eta)
    assert pt["i_l"] == pytest.approx(i_roll + 1.8, rel=1e-4) and pt["i_r"] == pytest.approx(i_roll + 2.3, rel=1e-4)


def test_a_conflicting_vehicle_is_refused(capsys, params):
    code, _, err = run(capsys, "steady", "--params", params, "--vehicle", "pioneer3at", "--speed", "0.5", "--radius", "inf")
    assert code == 2 and "fitted on husky-a200" in err and "Traceback" not in err


def test_check_arc_limits_are_on_what_the_motors_draw(capsys, params):
    code, out, _ = run(capsys, "check", "--params", params, "--speed", "0.3", "--radius", "inf", "--json")
    assert code == 0
    d = json.loads(out)
    # the left motor draws its rolling current plus its no-load current 1.8 A
    from skidsteer.model import params as P
    from skidsteer.model.params import G

    v = P.vehicle("husky-a200")
    i_roll = v.r * 0.02 * v.m * G / 2 / (v.K_T * v.gear * v.eta)
    assert d["state"]["i_l"] == pytest.approx(i_roll + 1.8, rel=1e-4)
    # the highest feasible straight speed: where the right motor's voltage
    # K_T gear omega + R_e i reaches U_max (its current i_roll + 2.3 A), or the top wheel speed
    i_r = i_roll + 2.3
    v_volt = (v.U_max - v.R_e * i_r) / (v.K_T * v.gear) * v.r
    expect = min(v_volt, v.omega_max * v.r)
    assert d["max_feasible_speed_mps"] == pytest.approx(expect, rel=1e-6)


@pytest.mark.parametrize("label", [None, "gravel"])
def test_a_log_without_a_known_terrain_uses_the_files(capsys, params, shared_data, tmp_path, label):
    src = (shared_data / "borealtc" / "asphalt" / "run_03.csv").read_text().splitlines()
    lines = [ln for ln in src if not ln.startswith("# terrain:")]
    if label:
        lines.insert(1, f"# terrain: {label}")
    log = tmp_path / "run.csv"
    log.write_text("\n".join(lines) + "\n")
    code, out, err = run(capsys, "compare", str(log), "--params", params, "--no-rollout", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["parameters"]["terrain"] == "asphalt"
    assert any("using 'asphalt'" in n for n in d["notes"])
