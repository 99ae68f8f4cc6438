"""Turns in place (r_c = 0) as a motion primitive: the model at r_c = 0, the planner's
segment against `skidsteer steady`, CW against CCW, the issue's energy-per-radian claim,
and the words (turn-straight-turn) reaching their goal pose."""

import json
import math

import numpy as np
import pytest

from skidsteer.cli import main
from skidsteer.model import terrain, vehicle
from skidsteer.model.steady import steady_state, turn_in_place
from skidsteer.planner.search.arcs import ArcModel
from skidsteer.planner.search.arcs_pieces import Piece
from skidsteer.model.limits import speed_interval
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.world.maps import map_from_dict
from skidsteer.planner.search.plan_verify import route_result


def _flat(**extra):
    return map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": "vinyl", **extra})


def _asphalt():
    # the outdoor map's asphalt, as the issue's claim is about it
    return map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": "asphalt",
                          "terrains": {"asphalt": {"mu": 0.45, "K": 0.004, "c_rr": 0.03, "alpha": 1.8}}})


def test_turn_in_place_is_the_point_turn_of_the_friction_model():
    """Both wheels at equal and opposite speeds; torques equal and opposite (both motors
    motoring, eq 9-23 at r_c = 0); yaw rate by eq (3) equals the one asked for; and the
    torques do not depend on the rate (rate-independent friction)."""
    v, t = vehicle(), terrain("vinyl")
    st = turn_in_place(v, t, [0.3, 0.9])
    assert np.allclose(st.left.omega, -st.right.omega) and np.all(st.right.omega > 0)
    assert np.allclose(st.yaw_rate, [0.3, 0.9])
    assert np.allclose(st.left.tau, -st.right.tau) and np.allclose(st.right.tau[0], st.right.tau[1])
    assert np.all(st.left.P > 0) and np.all(st.right.P > 0)  # both motors motor
    # a very small commanded radius tends to the turn in place (continuity of the model)
    w = 0.9
    rc = 1e-5
    v_lin = w * t.alpha * rc  # actual yaw = v / (alpha r_c)
    near = steady_state(v, t, v_lin, rc)
    assert near.right.tau[0] == pytest.approx(st.right.tau[1], rel=1e-3)
    assert near.P_total[0] == pytest.approx(st.P_total[1], rel=1e-3)


def test_cw_mirrors_ccw_with_motors_swapped():
    v, t = vehicle(), terrain("vinyl")
    ccw, cw = turn_in_place(v, t, 0.8), turn_in_place(v, t, -0.8)
    for a, b in ((ccw.left, cw.right), (ccw.right, cw.left)):
        assert a.P[0] == pytest.approx(b.P[0], rel=1e-12)
        # CCW's left wheel runs backwards as CW's right wheel does: same speed and torque
        assert a.tau[0] == pytest.approx(b.tau[0], rel=1e-12)
        assert a.omega[0] == pytest.approx(b.omega[0], rel=1e-12)
    m = _flat()
    am = ArcModel(v, m)
    e = {}
    for sgn in (1, -1):
        p = [Piece((10, 10, 0.3), 0.0, 0.0, sgn * 1.2)]
        sp = am.exact_speeds(p, 1.0)
        ex = am.exact(p, sp)
        e[sgn] = (ex.energy_j, ex.time_s, ex.peak_power_w)
    assert e[1][0] == pytest.approx(e[-1][0], rel=1e-12) and e[1][1] == pytest.approx(e[-1][1], rel=1e-12)
    assert e[1][2]["left"] == pytest.approx(e[-1][2]["right"]) and e[1][2]["right"] == pytest.approx(e[-1][2]["left"])


def test_issue_claim_turn_in_place_is_cheaper_per_radian_than_tight_arcs_on_asphalt():
    """The issue: on outdoor asphalt a steady turn costs ~128 J/rad at 0.6 m and ~117 J/rad
    at 0.4 m, a turn in place near its power limit ~90 J/rad. Measured here with the exact
    model at each motion's highest feasible rate (no reserve)."""
    v = vehicle()
    t = _asphalt().terrains[0]

    def best(st_unit, cap):
        lo, hi = speed_interval(v, st_unit.left.omega, st_unit.right.omega, st_unit.left.tau, st_unit.right.tau)
        return min(float(hi[0]), cap)

    per_rad = {}
    for R in (0.6, 0.4):
        rc = R / t.alpha
        vmax = best(steady_state(v, t, 1.0, rc), v.v_max)
        st = steady_state(v, t, vmax, rc)
        per_rad[R] = float(st.P_total[0] / st.yaw_rate[0])
    w = best(turn_in_place(v, t, 1.0), math.inf)  # v_max caps linear speed, not the yaw rate
    st = turn_in_place(v, t, w)
    per_rad[0.0] = float(st.P_total[0] / w)
    assert 115 < per_rad[0.6] < 135 and 108 < per_rad[0.4] < 122
    assert 1.0 < w < 1.3 and 85 < per_rad[0.0] < 95
    assert per_rad[0.0] < per_rad[0.4] < per_rad[0.6]
    # the power limit is what stops it: 51 W per motor at the top rate
    assert max(st.left.P[0], st.right.P[0]) == pytest.approx(v.P_max, rel=1e-6)


def test_planned_turn_in_place_equals_skidsteer_steady(capsys):
    """A route that is one turn in place: its segment's energy, time and peak powers equal
    `skidsteer steady --speed 0 --radius 0 --yaw-rate W` at the segment's own yaw rate."""
    m = _flat()
    lp = LocalPlanner(ArcModel(vehicle(), m), "energy")
    a, b = (10.0, 10.0, 0.2), (10.0, 10.0, 0.2 - 2.0)
    r = route_result(lp, [a, b], dict(objective="energy", planner="lattice", map_name=m.name, start=a, goal=b))
    assert r.ok and r.exact.feasible and len(r.segments) == 1
    seg = r.segments[0].to_dict()
    assert seg["kind"] == "turn-in-place" and seg["radius_m"] == 0.0 and seg["length_m"] == 0.0
    assert seg["angle_rad"] == pytest.approx(-2.0) and seg["yaw_rate_rps"] < 0
    w = seg["yaw_rate_rps"]
    assert main(["steady", "--terrain", "vinyl", "--speed", "0", "--radius", "0", "--yaw-rate", repr(w), "--json"]) == 0
    pt = json.loads(capsys.readouterr().out)["points"][0]
    assert pt["yaw_rate_rps"] == pytest.approx(w)
    assert seg["time_s"] == pytest.approx(2.0 / abs(w))
    assert seg["energy_j"] == pytest.approx(pt["P_total"] * 2.0 / abs(w), rel=1e-9)
    assert seg["peak_power_w"]["left"] == pytest.approx(pt["P_l"], rel=1e-9)
    assert seg["peak_power_w"]["right"] == pytest.approx(pt["P_r"], rel=1e-9)
    # within the reserve of 2 % of the limit that binds
    assert max(pt["P_l"], pt["P_r"]) == pytest.approx(0.98 * vehicle().P_max, rel=1e-3)


def test_steady_yaw_rate_needs_a_turn_in_place(capsys):
    assert main(["steady", "--speed", "0.3", "--radius", "0", "--yaw-rate", "1"]) == 2
    assert "turn in place" in capsys.readouterr().err
    assert main(["steady", "--speed", "0", "--radius", "0"]) == 2
    assert "--yaw-rate" in capsys.readouterr().err


def test_energy_connection_turns_in_place_where_it_is_cheaper_and_not_when_forbidden():
    a, b = (5.0, 5.0, 0.0), (5.0, 10.0, math.pi / 2)
    lp = LocalPlanner(ArcModel(vehicle(), _asphalt()), "energy")
    c = lp.connect(a, b)
    assert c.feasible and "T" in c.word.types
    m = map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": "asphalt", "turn_in_place": False,
                       "terrains": {"asphalt": {"mu": 0.45, "K": 0.004, "c_rr": 0.03, "alpha": 1.8}}})
    c2 = LocalPlanner(ArcModel(vehicle(), m), "energy").connect(a, b)
    assert c2.feasible and "T" not in c2.word.types and c2.energy_j > c.energy_j


def test_planner_turn_in_place_cost_agrees_with_the_exact_model_on_the_hill():
    """The fast path's turn-in-place rows (per unit yaw rate, grade on the table grid)
    against the exact model, turning on the outdoor hill's flank where the grade along the
    heading changes as the vehicle turns."""
    from skidsteer.planner.world.maps import load_map

    m = load_map("outdoor")
    am = ArcModel(vehicle(), m)
    lp = LocalPlanner(am, "energy")
    # on asphalt 6 m from the hill's top (the grass ends at 5.5 m; on the grass flank a turn
    # in place breaks the copper limit: 45.5 W of the 51 W at any rate on the level already)
    for x, y, h0, dh in ((9.0, 9.0, 0.0, 2.5), (15.0, 15.0, 1.0, -2.0), (21.0, 9.0, -0.5, 1.2)):
        a, b = (x, y, h0), (x, y, h0 + dh)
        c = lp.connect(a, b)
        assert c.feasible and c.word.types == "T"
        ps = c.pieces(a)
        sp = am.exact_speeds(ps, lp.max_speed_mps)
        ex = am.exact(ps, sp)
        assert ex.feasible and np.ptp(ex.pitch) > 0.01  # the grade really changes while turning
        # a turn in place near its copper limit is steeply rate-limited by the grade (1.10
        # rad/s level, 0.43 rad/s at 4.6 deg): the planner takes the map's exact gradient at
        # the turn's point and the 0.0005 grade grid (the raster's cell centre gave 1.6-3.4 %)
        assert c.energy_j == pytest.approx(ex.energy_j, rel=0.01)
        assert c.time_s == pytest.approx(ex.time_s, rel=0.01)
