"""A route driven run by run (``profile_drive.profile_route``): stops at turns in place and changes of
direction, each run profiled from rest to rest, the totals those of the parts; ``plan
--compare``'s profiled routes (``profile_routes``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model import power as PW
from skidsteer.model.steady import turn_in_place
from skidsteer.planner.profiles import profile as pr, profile_problem as pq, profile_drive as prt
from skidsteer.planner.routes.route import Route

VEH = P.vehicle("pioneer3at")
VINYL = P.terrain("vinyl")
TOL = 1.005  # 0.5 %


def test_a_route_with_a_turn_in_place_stops_there_and_adds_the_turns_figures():
    a = {"kind": "straight", "start": {"x": 0, "y": 0, "heading": 0}, "length_m": 1.5, "radius_m": "inf", "terrain": "vinyl", "speed_mps": 0.5}
    turn = {"kind": "turn-in-place", "start": {"x": 1.5, "y": 0, "heading": 0}, "length_m": 0.0, "angle_rad": 1.2, "yaw_rate_rps": 0.6,
            "energy_j": 7.0, "time_s": 2.0, "peak_power_w": {"left": 30.0, "right": 30.0}, "terrain": "vinyl"}
    b = {"kind": "arc", "start": {"x": 1.5, "y": 0, "heading": 1.2}, "length_m": 1.0, "radius_m": -1.0, "terrain": "vinyl", "speed_mps": 0.4}
    out = prt.profile_route(Route.from_dict({"segments": [a, turn, b]}), VEH, terrains={"vinyl": VINYL}, objective="energy")
    assert out.success and len(out.runs) == 2 and len(out.turns) == 1
    parts = [pr.solve_profile(pq.ProfileProblem(pq.path_of_plan({"segments": [x]}), VEH, objective="energy")) for x in (a, b)]
    # the turn in place at its planned yaw rate, on the flat: constant power for angle / yaw rate
    st = turn_in_place(VEH, VINYL, 0.6)
    e_turn = float(np.ravel(PW.total_power(st.left.P, st.right.P, VEH))[0]) * 1.2 / 0.6
    assert out.energy_j == pytest.approx(sum(p.total_energy_J for p in parts) + e_turn, rel=1e-6)
    assert out.time_s == pytest.approx(sum(p.total_time_s for p in parts) + 2.0, rel=1e-6)
    assert max(out.peak_power_w.values()) <= TOL * VEH.P_max
    # the second run leaves in the turn's new heading
    x, y, h = out.runs[1].problem.path.poses(np.array([1.0]))
    assert float(h[0]) == pytest.approx(1.2 - 1.0)  # 1 m of a right turn of radius 1 m
    d = out.to_dict()
    assert d["runs"] == 2 and d["turns_in_place"] == 1 and [leg["kind"] for leg in d["legs"]] == ["run", "turn-in-place", "run"]


def test_reversing_is_a_stop_and_a_mirror_run():
    fwd = {"kind": "arc", "start": {"x": 0, "y": 0, "heading": 0}, "length_m": 1.2, "radius_m": 1.0, "terrain": "vinyl", "speed_mps": 0.4}
    # back along the same arc: the direction of travel is the other way round, so it turns right
    back = {"kind": "arc", "length_m": 1.2, "radius_m": -1.0, "terrain": "vinyl", "speed_mps": -0.4}
    route = Route.from_dict({"segments": [fwd, back]})
    out = prt.profile_route(route, VEH, terrains={"vinyl": VINYL}, objective="time")
    one = pr.solve_profile(pq.ProfileProblem(pq.path_of_plan({"segments": [fwd]}), VEH, objective="time"))
    assert len(out.runs) == 2 and out.reverse == (False, True)
    # the reversed run retraces the arc: it ends where the route started
    back_path = out.runs[1].problem.path
    x, y, _ = back_path.poses(np.array([back_path.length]))
    assert math.hypot(float(x[0]), float(y[0])) < 0.01
    # front-back symmetric model: the reversed run costs what the forward one does
    assert out.time_s == pytest.approx(2 * one.total_time_s, rel=1e-4)
    assert out.energy_j == pytest.approx(2 * one.total_energy_J, rel=1e-4)


def test_plan_compare_report_gets_profiled_routes():
    seg = {"kind": "straight", "start": {"x": 0, "y": 0, "heading": 0}, "length_m": 2.0, "radius_m": "inf", "terrain": "vinyl", "speed_mps": 0.5}
    report = {"routes": {"energy": {"status": "ok", "segments": [seg]}, "time": {"status": "ok", "segments": [seg]}}, "difference": {}}
    prt.profile_routes(report, VEH, None)
    e, t = report["routes"]["energy"]["profiled"], report["routes"]["time"]["profiled"]
    assert e["status"] == t["status"] == "ok" and e["objective"] == "energy" and t["objective"] == "time"
    assert set(e) >= {"time_s", "energy_j", "peak_power_w"}
    # same path: minimum energy never costs more energy nor takes less time
    assert e["energy_j"] <= t["energy_j"] * (1 + 1e-6) and e["time_s"] >= t["time_s"] * (1 - 1e-6)
    assert report["difference"]["profiled"]["energy_saved_j"] == pytest.approx(t["energy_j"] - e["energy_j"])
    assert "profiled (minimum energy" in prt.profiled_text(e)


def test_runs_solved_in_two_threads_are_those_solved_one_after_another():
    fwd = {"kind": "arc", "start": {"x": 0, "y": 0, "heading": 0}, "length_m": 1.2, "radius_m": 1.0, "terrain": "vinyl", "speed_mps": 0.4}
    back = {"kind": "straight", "length_m": 0.8, "radius_m": "inf", "terrain": "vinyl", "speed_mps": -0.4}
    again = {"kind": "arc", "length_m": 0.9, "radius_m": -0.7, "terrain": "vinyl", "speed_mps": 0.4}
    route = Route.from_dict({"segments": [fwd, back, again]})
    one, two = (prt.profile_route(route, VEH, terrains={"vinyl": VINYL}, objective="energy", parallel=p) for p in (False, True))
    assert one.success and two.success and len(one.runs) == 3
    for a, b in zip(one.runs, two.runs):  # each run's own solve, bit for bit
        assert a.total_energy_J == b.total_energy_J and a.total_time_s == b.total_time_s
        np.testing.assert_array_equal(a.v, b.v)
