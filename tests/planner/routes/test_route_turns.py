"""Turns in place evaluated densely with the exact model: the worst heading on a hill, a
calibrated robot's effects in the turn, the fastest yaw rate that holds every limit, and the
largest excess over each limit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model import power as PW
from skidsteer.model.steady import turn_in_place
from skidsteer.planner.world import maps as M
from skidsteer.planner.routes.route import Route
from skidsteer.planner.routes.route_turns import evaluate_turn


def test_a_route_with_a_turn_in_place_on_a_hill_is_evaluated_at_its_worst_heading():
    # a turn in place on the flank: the grade along the heading goes through its extremes
    tmap = M.load_map("outdoor")
    veh = P.vehicle(tmap.vehicle_name)
    x, y = 15.0 - 2.5, 9.0  # the hill's steepest ring (sigma from its centre)
    yaw = 0.6
    run = {"kind": "straight", "start": {"x": x - 1.0, "y": y, "heading": 0.0}, "length_m": 1.0, "radius_m": "inf", "speed_mps": 0.3, "terrain": "grass"}
    turn = {"kind": "turn-in-place", "start": {"x": x, "y": y, "heading": 0.0}, "length_m": 0.0, "angle_rad": 2 * math.pi, "yaw_rate_rps": yaw, "terrain": "grass"}
    route = Route.from_dict({"segments": [run, turn]})
    ev = evaluate_turn(route.turns[0], veh, {t.name: t for t in tmap.terrains}, tmap)
    # independently: the heading of the largest uphill grade is toward the hill's centre (0 rad)
    h = np.linspace(0, 2 * math.pi, 3601)
    pitch = np.asarray(tmap.pitch(np.full(h.size, x), np.full(h.size, y), h), float)
    st = turn_in_place(veh, next(t for t in tmap.terrains if t.name == "grass"), np.full(h.size, yaw), pitch=pitch)
    worst = max(float(np.max(st.left.P)), float(np.max(st.right.P)))
    assert max(ev.peak_power_w.values()) == pytest.approx(worst, rel=1e-4)
    drawn = np.asarray(PW.total_power(st.left.P, st.right.P, veh), float)
    assert ev.energy_j == pytest.approx(float(np.trapezoid(drawn, h / yaw)), rel=1e-4)
    assert ev.time_s == pytest.approx(2 * math.pi / yaw)


def test_a_turn_in_place_is_evaluated_with_the_robots_effects():
    # a no-load current i_0 per motor: i' = i + i_0 sign(omega), U' = U + R_e i_0 sign(omega),
    # P' = U' i' at every point of the turn, from the chapter's turn without the effect
    from skidsteer.model import params as P
    from skidsteer.model.effect_api import SIGN_SPEED
    from skidsteer.model.effects import library
    from skidsteer.model.power import total_power
    from skidsteer.model.robot import RobotModel
    from skidsteer.planner.routes.route import Segment
    from skidsteer.planner.routes.route_turns import evaluate_turn

    veh = P.vehicle("husky-a200")
    t = P.terrain("asphalt", vehicle=veh)
    seg = Segment(start=(0.0, 0.0, 0.0), length_m=0.0, radius_m=0.0, commanded_radius_m=0.0, speed_mps=0.0, terrain="asphalt", pitch_rad=0.0,
                  energy_j=math.nan, time_s=math.nan, peak_power_w={}, kind="turn-in-place", angle_rad=math.pi / 2, yaw_rate_rps=0.8)
    i0 = 1.5
    robot = RobotModel(veh, {"asphalt": t}, (library()["no-load-current"],), {"i_0": i0})
    plain = evaluate_turn(seg, veh, {"asphalt": t})
    fx = evaluate_turn(seg, veh, {"asphalt": t}, robot=robot)
    P2 = []
    for st in (plain.left, plain.right):
        sgn = np.tanh(np.asarray(st.omega) / SIGN_SPEED)  # the effect's smoothed sign
        P2.append((np.asarray(st.U) + veh.R_e * i0 * sgn) * (np.asarray(st.i) + i0 * sgn))
    want = float(np.mean(total_power(P2[0], P2[1], veh))) * plain.time_s
    assert fx.energy_j == pytest.approx(want, rel=1e-3) and fx.energy_j > plain.energy_j
    assert fx.time_s == pytest.approx(plain.time_s)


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


def test_the_excess_over_each_limit_is_the_worse_motors_and_merges_to_the_larger():
    from skidsteer.planner.routes.route_turns import max_excess_pct, merge_excess

    veh = P.vehicle("pioneer3at")
    st = turn_in_place(veh, P.terrain("vinyl"), np.full(5, 1.0))
    got = max_excess_pct(st.left, st.right, veh)
    # the power excess by hand: the larger motor power against P_max
    want = 100.0 * (max(float(np.max(st.left.P)), float(np.max(st.right.P))) / veh.P_max - 1.0)
    assert got["power"] == pytest.approx(want)
    assert merge_excess({"power": 3.0, "current": -50.0}, {"power": -1.0, "current": None, "speed": -20.0}) == {"power": 3.0, "current": -50.0, "speed": -20.0}
