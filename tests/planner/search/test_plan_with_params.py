"""Planning with the calibrated robot at plan level: the grade effect changes the route the
way the physics says (a robot that responds more to the grade detours around a hill), and
the sweep's plan tasks plan with the parameter file's effects."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.effects import library
from skidsteer.model.robot import RobotModel
from skidsteer.planner.world.maps import map_from_dict
from skidsteer.planner.search.plan import solve

VEH = P.vehicle("husky-a200")


def _hill(h: float):
    return map_from_dict({"name": "hill", "bounds_m": [0, 0, 6, 4], "default_terrain": "asphalt", "vehicle": "husky-a200", "radii_m": [0.8],
                          "turn_in_place": False, "start": {"x": 0.8, "y": 2, "heading_deg": 0}, "goal": {"x": 5.2, "y": 2, "heading_deg": 0},
                          "elevation": {"hills": [{"x": 3, "y": 2, "height_m": h, "sigma_m": 0.5}]}})


def test_a_robot_that_feels_the_grade_more_detours_around_the_hill():
    # grade_k = 3: the robot climbs as the chapter's model would climb a grade three times as
    # steep; over the hill then costs more than the way round, which the chapter's robot
    # (grade_k = 1, the same as no grade effect) does not take
    m = _hill(0.35)
    plain = solve(m, VEH, "energy", planner="lattice")
    feels = solve(m, VEH, "energy", planner="lattice", robot=RobotModel(VEH, {t.name: t for t in m.terrains}, (library()["grade"],), {"grade_k": 3.0}))
    assert plain.ok and feels.ok
    z0, z1 = (float(np.max(m.elevation(r.exact.x, r.exact.y))) for r in (plain, feels))
    assert z0 == pytest.approx(0.35, rel=0.05)  # straight over the top
    assert z1 < 0.5 * z0 and feels.exact.length_m > plain.exact.length_m  # round it: longer, lower
    # the detour is the cheaper way for that robot: its energy over the plain route is higher
    over = RobotModel(VEH, {t.name: t for t in m.terrains}, (library()["grade"],), {"grade_k": 3.0})
    from skidsteer.planner.search.arcs import ArcModel

    am = ArcModel(VEH, m, robot=over)
    assert am.exact(plain.pieces, list(plain.speeds)).energy_j > feels.exact.energy_j


PARAMS = """[fit]
vehicle = "husky-a200"
terrain = "asphalt"

[parameters]
mu = { value = 0.62, unit = "1", source = "test" }
K = { value = 0.003, unit = "m", source = "test" }
c_rr = { value = 0.05, unit = "1", source = "test" }

[effects]
names = ["side-no-load-current"]

[effects.values]
i_0l = { value = 1.8, unit = "A", source = "test" }
i_0r = { value = 2.4, unit = "A", source = "test" }
"""

FLAT = """name = "pad"
vehicle = "husky-a200"
default_terrain = "asphalt"
bounds_m = [0, 0, 6, 5]
radii_m = [0.8]
turn_in_place = false
start = { x = 1, y = 1.5, heading_deg = 0 }
goal = { x = 4.5, y = 3, heading_deg = 0 }
"""


def test_the_sweeps_plan_task_plans_with_the_params_effects(tmp_path):
    from skidsteer.sweeps import sweep_runners as R
    from skidsteer.model.robot_files import robot_from_params_file
    from skidsteer.planner.checks import check_plan as K
    from skidsteer.planner.routes.calibrated_map import robot_on_map
    from skidsteer.planner.world.maps import load_map

    (tmp_path / "robot.toml").write_text(PARAMS)
    (tmp_path / "pad.toml").write_text(FLAT)
    params = str(tmp_path / "robot.toml")
    status, figures, detail, _ = R._run_plan({"map": str(tmp_path / "pad.toml"), "params": params, "planner": "lattice", "objective": "energy"})
    assert status == "ok"
    # the task's energy is the calibrated robot's: the plan re-evaluated with the file's effects
    from skidsteer.model.params_file import apply_params_file

    veh, ter = apply_params_file(VEH, P.terrain("asphalt", vehicle=VEH), params)
    tmap, robot, _ = robot_on_map(robot_from_params_file(params, veh, [ter]), load_map(str(tmp_path / "pad.toml"), vehicle="husky-a200"))
    known = {t.name: t for t in tmap.terrains}
    with_fx = K.check_plan_data(detail["plan"], "task", robot.vehicle, ter, known=known, tmap=tmap, robot=robot)
    without = K.check_plan_data(detail["plan"], "task", robot.vehicle, ter, known=known, tmap=tmap)
    assert figures["energy_j"] == pytest.approx(with_fx["energy_j"], rel=0.005)
    assert figures["energy_j"] > 1.2 * without["energy_j"]  # the no-load currents are in it


def test_a_no_load_current_makes_the_planned_route_faster(tmp_path):
    # with a speed-dependent loss the least-energy speed is inside the limits; a no-load
    # current charges i_0 U per second, so the planned route is driven faster
    from skidsteer.planner.world.maps import load_map

    (tmp_path / "pad.toml").write_text(FLAT)
    m = load_map(str(tmp_path / "pad.toml"))
    lib = library()
    terr = {t.name: t for t in m.terrains}
    visc = solve(m, VEH, "energy", planner="lattice", robot=RobotModel(VEH, terr, (lib["viscous"],), {"visc_c": 0.45}))
    idle = solve(m, VEH, "energy", planner="lattice", robot=RobotModel(VEH, terr, (lib["viscous"], lib["no-load-current"]), {"visc_c": 0.45, "i_0": 2.0}))
    assert visc.ok and idle.ok
    v0, v1 = visc.exact.length_m / visc.exact.time_s, idle.exact.length_m / idle.exact.time_s
    assert v1 > 1.15 * v0 and idle.exact.time_s < visc.exact.time_s
