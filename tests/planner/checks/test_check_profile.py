"""A profile's JSON checked on its continuous path, and a profiled route leg by leg: a constant
speed on a straight is the steady state, the route's totals are its legs'."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model import power as PW
from skidsteer.model.errors import InputError
from skidsteer.model.steady import steady_state, turn_in_place
from skidsteer.planner.checks.check_profile import check_profile_data, check_route_profile_data
from skidsteer.planner.routes.ground_path import from_pieces

VEH = P.vehicle("pioneer3at")
TER = P.terrain("vinyl")


def _profile(length=2.0, v=0.3, start=(0.0, 0.0, 0.0)):
    path = from_pieces([length], [0.0], start=start)
    s = np.linspace(0.0, length, 11)
    return json.loads(json.dumps({"profile": {"s_m": s, "v_mps": np.full(s.size, v)}, "path": path.to_dict()},
                                 default=lambda a: np.asarray(a).tolist()))


def test_a_constant_speed_on_a_straight_is_the_steady_state():
    res = check_profile_data(_profile(), "p.json", VEH, TER)
    st = steady_state(VEH, TER, 0.3, np.array([math.inf]))
    assert res.feasible and res.time_s == pytest.approx(2.0 / 0.3)
    assert res.energy_j == pytest.approx(float(PW.total_power(st.left.P, st.right.P, VEH)[0]) * 2.0 / 0.3, rel=1e-6)


def test_a_profiled_route_is_checked_leg_by_leg_and_its_totals_add_up():
    route = {"segments": [
        {"kind": "straight", "start": {"x": 0.0, "y": 0.0, "heading": 0.0}, "length_m": 2.0, "radius_m": "inf", "speed_mps": 0.3, "terrain": "vinyl"},
        {"kind": "turn-in-place", "length_m": 0.0, "angle_rad": math.pi / 2, "yaw_rate_rps": 0.5, "terrain": "vinyl"}]}
    data = {"kind": "route-profile", "route": route, "legs": [{"kind": "run", "profile": _profile()}, {"kind": "turn-in-place"}]}
    rep = check_route_profile_data(data, "r.json", VEH, TER)
    run = check_profile_data(_profile(), "p.json", VEH, TER)
    st = turn_in_place(VEH, TER, np.array([0.5]))
    turn_j = float(PW.total_power(st.left.P, st.right.P, VEH)[0]) * (math.pi / 2) / 0.5
    assert rep["feasible"] and rep["duration_s"] == pytest.approx(run.time_s + math.pi)
    assert rep["energy_j"] == pytest.approx(run.energy_j + turn_j, rel=1e-6)
    data["legs"] = data["legs"][::-1]
    with pytest.raises(InputError, match="r.json: leg 0: a turn in place the route does not have"):
        check_route_profile_data(data, "r.json", VEH, TER)


def test_a_profile_without_its_path_cannot_be_checked():
    with pytest.raises(InputError, match="no 'path' object"):
        check_profile_data({"profile": {"s_m": [0, 1], "v_mps": [0, 0]}}, "p.json", VEH, TER)
    with pytest.raises(InputError, match="the profile was not solved"):
        check_profile_data({"success": False, "status": "infeasible"}, "p.json", VEH, TER)
