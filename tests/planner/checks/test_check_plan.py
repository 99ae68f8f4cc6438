"""A plan's JSON checked as planned: each segment steady at its planned speed, each turn in
place at its yaw rate; the energy is the steady power times the segment's time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model import power as PW
from skidsteer.model.errors import InputError
from skidsteer.model.steady import steady_state, turn_in_place
from skidsteer.planner.checks.check_plan import check_plan_data

VEH = P.vehicle("pioneer3at")
TER = P.terrain("vinyl")


def _seg(**kw):
    return {"kind": "straight", "start": {"x": 0.0, "y": 0.0, "heading": 0.0}, "length_m": 2.0, "radius_m": "inf", "speed_mps": 0.4,
            "terrain": "vinyl"} | kw


def test_a_steady_segment_draws_its_steady_power_for_its_time():
    rep = check_plan_data({"segments": [_seg(radius_m=1.5, kind="arc")]}, "plan.json", VEH, TER)
    st = steady_state(VEH, TER, 0.4, np.array([1.5 / TER.alpha]))  # the commanded radius of a 1.5 m arc (eq 3)
    power = float(PW.total_power(st.left.P, st.right.P, VEH)[0])
    assert rep["feasible"] and rep["duration_s"] == pytest.approx(2.0 / 0.4)
    assert rep["energy_j"] == pytest.approx(power * 2.0 / 0.4, rel=1e-9)
    assert rep["checked"]["points"] >= 2.0 / 0.005 and rep["segments_checked"] == 1


def test_driven_backwards_on_the_flat_costs_what_forward_does():
    fwd = check_plan_data({"segments": [_seg(radius_m=2.0, kind="arc")]}, "p", VEH, TER)
    back = check_plan_data({"segments": [_seg(radius_m=2.0, kind="arc", speed_mps=-0.4)]}, "p", VEH, TER)
    assert back["energy_j"] == pytest.approx(fwd["energy_j"], rel=1e-9)  # the model is front-back symmetric


def test_a_turn_in_place_is_checked_at_its_yaw_rate():
    turn = {"kind": "turn-in-place", "start": {"x": 0.0, "y": 0.0, "heading": 0.0}, "length_m": 0.0, "angle_rad": math.pi, "yaw_rate_rps": 0.5,
            "terrain": "vinyl"}
    rep = check_plan_data({"segments": [turn]}, "p", VEH, TER)
    st = turn_in_place(VEH, TER, np.array([0.5]))
    assert rep["duration_s"] == pytest.approx(2 * math.pi)
    assert rep["energy_j"] == pytest.approx(float(PW.total_power(st.left.P, st.right.P, VEH)[0]) * 2 * math.pi, rel=1e-6)


def test_a_speed_beyond_the_motors_is_a_violation_of_that_segment():
    rep = check_plan_data({"segments": [_seg(), _seg(start={"x": 2.0, "y": 0.0, "heading": 0.0}, speed_mps=5.0)]}, "p", VEH, TER)
    assert not rep["feasible"] and {v["segment"] for v in rep["violations"]} == {1}


def test_a_plan_without_segments_is_refused():
    with pytest.raises(InputError, match="p: the plan has no segments"):
        check_plan_data({"segments": []}, "p", VEH, TER)
    with pytest.raises(InputError, match="segment 0: no speed_mps"):
        check_plan_data({"segments": [{"length_m": 1.0, "radius_m": "inf"}]}, "p", VEH, TER)
