"""`check` evaluates the calibrated robot the planner and the profile evaluated: for one route
and one parameter file, the plan's energy_j, the check of the plan JSON and of its
route.mcap, and the profile's energy and the check of the profile agree, with effects and
without; the traction rule on grades is the planner's."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from skidsteer.cli import main

# a short route on the outdoor map: asphalt, up the grass hill's foot (grade and two terrains)
ROUTE = ("--start", "7,8,0", "--goal", "9,9.5,90")

# a fitted file as `skidsteer fit` writes it (the Husky on asphalt, a no-load current per side)
PARAMS = """[fit]
vehicle = "husky-a200"
terrain = "asphalt"

[parameters]
mu = { value = 0.62, unit = "1", source = "test" }
K = { value = 0.003, unit = "m", source = "test" }
c_rr = { value = 0.05, unit = "1", source = "test" }

[effects]
names = [{names}]

[effects.values]
{values}
"""


def _params(path, names, values):
    path.write_text(PARAMS.replace("{names}", ", ".join(f'"{n}"' for n in names))
                    .replace("{values}", "\n".join(f'{k} = {{ value = {v}, unit = "A", source = "test" }}' for k, v in values.items())))
    return str(path)


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr().out
    return code, json.loads(out)


@pytest.mark.parametrize("effects", [(), ("side-no-load-current",)])
def test_plan_profile_and_check_agree_on_the_energy(tmp_path, capsys, effects):
    params = _params(tmp_path / "robot.toml", effects, {"i_0l": 1.8, "i_0r": 2.4} if effects else {})
    out = ("--out", tmp_path / "p") if effects else ()  # route.mcap (and its plot) once
    code, plan = _run(capsys, "plan", "outdoor", *ROUTE, "--planner", "lattice", "--params", params, "--json", *out)
    assert code == 0 and plan["status"] == "ok"
    (tmp_path / "plan.json").write_text(json.dumps(plan))
    # check of the plan (steady segments at their planned speeds, the calibrated robot)
    code, chk = _run(capsys, "check", tmp_path / "plan.json", "--params", params, "--json")
    assert chk["kind"] == "plan" and chk["feasible"] == plan["feasible"] and code == (0 if plan["feasible"] else 1)
    assert chk["energy_j"] == pytest.approx(plan["energy_j"], rel=0.005)
    assert chk["duration_s"] == pytest.approx(plan["time_s"], rel=1e-6)
    if effects:  # route.mcap of the plan carries the plan: the same verdict and energy
        code, chk_mcap = _run(capsys, "check", tmp_path / "p" / "route.mcap", "--params", params, "--json")
        assert chk_mcap["kind"] == "plan" and chk_mcap["feasible"] == chk["feasible"]
        assert chk_mcap["energy_j"] == pytest.approx(chk["energy_j"], rel=0.005)
    # the profile of the plan, and check of the profile at the profile's own speeds
    code, prof = _run(capsys, "profile", tmp_path / "plan.json", "--params", params, "--objective", "energy", "--nodes", "60", "--json")
    assert code == 0, prof
    assert code == 0 and prof["success"]
    (tmp_path / "prof.json").write_text(json.dumps(prof))
    code, chk_prof = _run(capsys, "check", tmp_path / "prof.json", "--params", params, "--json")
    assert code == 0 and chk_prof["feasible"]
    assert chk_prof["energy_j"] == pytest.approx(prof["energy_j"], rel=0.005)
    if effects:  # every effect the file names, re-evaluated: what check reports
        assert prof["energy_with_effects_j"] == pytest.approx(chk_prof["energy_j"], rel=0.005)
        # the no-load currents are in every figure: without them the same speeds cost less
        code, chk0 = _run(capsys, "check", tmp_path / "prof.json", "--vehicle", "husky-a200", "--terrain", "asphalt", "--json")
        assert chk0["energy_j"] < 0.95 * chk_prof["energy_j"]


def test_check_refuses_a_grade_beyond_the_tyres_traction(tmp_path, capsys):
    from skidsteer.model import params as P
    from skidsteer.model.traction import traction_grade

    veh = P.vehicle("husky-a200")
    ice = P.terrain("ice", vehicle=veh)
    g = traction_grade(ice)
    for pitch, ok in ((0.9 * math.atan(g), True), (1.1 * math.atan(g), False)):
        seg = {"kind": "straight", "start": {"x": 0, "y": 0, "heading": 0}, "length_m": 1.0, "radius_m": "inf", "commanded_radius_m": "inf",
               "speed_mps": 0.2, "terrain": "ice", "pitch_rad": pitch}
        f = tmp_path / "plan.json"
        f.write_text(json.dumps({"segments": [seg]}))
        code, chk = _run(capsys, "check", f, "--vehicle", "husky-a200", "--terrain", "ice", "--json")
        grade = [v for v in chk["violations"] if v["quantity"] == "grade"]
        assert bool(grade) == (not ok)
        if grade:
            assert code == 1 and grade[0]["limit"] == pytest.approx(g) and grade[0]["required"] == pytest.approx(math.tan(pitch))


def test_the_planner_and_check_use_one_traction_rule():
    # the planner's tables stop at the steepest grade some terrain of the map can hold
    from skidsteer.model.traction import traction_grade
    from skidsteer.planner.search.arcs import ArcModel
    from skidsteer.planner.search.local_tables import EdgeTables
    from skidsteer.planner.world.maps import map_from_dict
    from skidsteer.model import params as P

    veh = P.vehicle("husky-a200")
    steep = map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": "ice", "vehicle": "husky-a200",
                           "elevation": {"grid": {"origin_m": [0, 0], "spacing_m": 5.0, "z_m": [[2.0 * 5.0 * i for i in range(5)]] * 5}}})
    g = EdgeTables.drivable_grade(ArcModel(veh, steep), np.array([0.0]))
    lim = traction_grade(steep.terrains[0])
    assert g <= math.tan(math.atan(lim) + math.atan(2.0) / 8)  # within one scan step above the rule


def test_the_fastest_turn_rate_of_the_robot_is_at_its_limit():
    # with a viscous loss and a no-load current the turn's torques and currents grow with the
    # rate: the fastest rate holding every limit is lower than the chapter's, and binding
    from dataclasses import replace

    from skidsteer.model import params as P
    from skidsteer.model.effects import library
    from skidsteer.model.robot import RobotModel
    from skidsteer.planner.routes.route import Segment
    from skidsteer.planner.routes.route_turns import evaluate_turn, fastest_turn_rate

    veh = P.vehicle("husky-a200")
    t = {"asphalt": P.terrain("asphalt", vehicle=veh)}
    seg = Segment(start=(0.0, 0.0, 0.0), length_m=0.0, radius_m=0.0, commanded_radius_m=0.0, speed_mps=0.0, terrain="asphalt", pitch_rad=0.0,
                  energy_j=math.nan, time_s=math.nan, peak_power_w={}, kind="turn-in-place", angle_rad=math.pi / 2, yaw_rate_rps=0.8)
    robot = RobotModel(veh, t, (library()["viscous"], library()["no-load-current"]), {"visc_c": 2.0, "i_0": 3.0})
    w0, w1 = fastest_turn_rate(seg, veh, t), fastest_turn_rate(seg, veh, t, robot=robot)
    assert 0 < w1 < 0.95 * w0
    at = evaluate_turn(replace(seg, yaw_rate_rps=w1), veh, t, robot=robot)
    above = evaluate_turn(replace(seg, yaw_rate_rps=1.01 * w1), veh, t, robot=robot)
    assert -0.01 < max(at.max_excess_pct.values()) <= 1e-6 and not at.violations and above.violations


def test_a_timed_trajectory_over_a_grade_beyond_traction_is_infeasible(tmp_path, capsys):
    from skidsteer.model import params as P
    from skidsteer.model.traction import traction_grade

    g = traction_grade(P.terrain("ice", vehicle=P.vehicle("husky-a200")))
    for pitch, ok in ((0.9 * math.atan(g), True), (1.1 * math.atan(g), False)):
        f = tmp_path / "cmd.csv"
        f.write_text("t,v,radius,pitch\n" + "".join(f"{0.1 * k},0.1,inf,{pitch}\n" for k in range(11)))
        code, chk = _run(capsys, "check", f, "--vehicle", "husky-a200", "--terrain", "ice", "--json")
        grade = [v for v in chk["violations"] if v["quantity"] == "grade"]
        assert bool(grade) == (not ok) and (code == 1 if grade else True)
