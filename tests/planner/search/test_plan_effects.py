"""The planner's evaluation with the calibrated robot's effects: the least-energy speed of a
cruise against dE/dv = 0 of an independently written energy per metre, the chapter's answer
without effects, and the direction each library effect moves a plan."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from skidsteer.model import params as P
from skidsteer.model.effect_api import SIGN_SPEED
from skidsteer.model.effects import library
from skidsteer.model.params import G
from skidsteer.model.robot import RobotModel
from skidsteer.planner.search.arcs import ArcModel
from skidsteer.planner.search.arcs_pieces import Piece
from skidsteer.planner.search.local import LocalPlanner
from skidsteer.planner.world.maps import map_from_dict

VEH = P.vehicle("husky-a200")
FLAT = map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": "asphalt", "vehicle": "husky-a200"})


def _model(names=(), values=None, tmap=FLAT, veh=VEH):
    lib = library()
    return ArcModel(veh, tmap, robot=RobotModel(veh, {}, tuple(lib[n] for n in names), dict(values or {})))


def _cruise_energy_per_m(v, c_visc, i0):
    """Energy per metre [J/m] of a straight cruise at speed v, written from the physics alone:
    per side a rolling torque r c_rr m g / 2 plus c omega (omega = v / r), the motor current
    tau / (K_T gear eta) plus the no-load current, the voltage K_T gear omega + R_e i, the
    power U i, both sides."""
    veh, t = VEH, P.terrain("asphalt", vehicle="husky-a200")
    w = v / veh.r
    tau = veh.r * t.c_rr * veh.m * G / 2.0 + c_visc * w
    i = tau / (veh.K_T * veh.gear * veh.eta) + i0 * math.tanh(w / SIGN_SPEED)
    U = veh.K_T * veh.gear * w + veh.R_e * i
    return 2.0 * max(U * i, 0.0) / v


@pytest.mark.parametrize("i0", [0.0, 1.5])
def test_least_energy_cruise_speed_is_where_dE_dv_vanishes(i0):
    c = 0.45
    v_star = minimize_scalar(lambda v: _cruise_energy_per_m(v, c, i0), bounds=(0.06, 0.97), method="bounded", options={"xatol": 1e-6}).x
    assert 0.1 < v_star < 0.9  # an interior optimum: the test can tell a wrong speed
    am = _model(("viscous", "no-load-current"), {"visc_c": c, "i_0": i0})
    lp = LocalPlanner(am, "energy")
    conn = lp.connect((2.0, 10.0, 0.0), (12.0, 10.0, 0.0))
    assert conn.feasible and conn.word.types in ("LSL", "RSR", "LSR", "RSL") and conn.length_m == pytest.approx(10.0)
    for v in conn.speeds:
        assert v == pytest.approx(v_star, rel=0.02)
    # the planner's energy of the edge, and the exact re-evaluation at the exact speeds
    assert conn.energy_j == pytest.approx(10.0 * _cruise_energy_per_m(v_star, c, i0), rel=0.005)
    pieces = [Piece((2.0, 10.0, 0.0), 0.0, 10.0)]
    ex_v = am.exact_speeds(pieces, lp.max_speed_mps, objective="energy")
    np.testing.assert_allclose(ex_v, v_star, rtol=0.02)
    ex = am.exact(pieces, list(ex_v))
    assert ex.energy_j == pytest.approx(10.0 * _cruise_energy_per_m(float(ex_v[0]), c, i0), rel=0.005)
    # time keeps its fastest feasible speed
    assert min(LocalPlanner(am, "time").connect((2.0, 10.0, 0.0), (12.0, 10.0, 0.0)).speeds) > 0.95


def test_no_load_current_moves_the_least_energy_speed_up():
    slow = LocalPlanner(_model(("viscous", "no-load-current"), {"visc_c": 0.45, "i_0": 0.0}), "energy").connect((2, 10, 0), (12, 10, 0))
    fast = LocalPlanner(_model(("viscous", "no-load-current"), {"visc_c": 0.45, "i_0": 1.5}), "energy").connect((2, 10, 0), (12, 10, 0))
    assert min(fast.speeds) > 1.2 * max(slow.speeds)


def test_without_effects_the_chapters_answer_is_unchanged():
    a, b = (2.0, 3.0, 0.3), (9.0, 12.0, 2.0)
    plain = LocalPlanner(ArcModel(VEH, FLAT), "energy").connect(a, b)
    robot = LocalPlanner(_model(), "energy").connect(a, b)
    assert robot.cost == plain.cost and robot.speeds == plain.speeds and robot.word == plain.word
    # the fastest feasible speed is the least-energy one of the chapter's model
    assert max(plain.speeds) == pytest.approx(LocalPlanner(ArcModel(VEH, FLAT), "time").max_speed_mps * 0.98, rel=0.01)


@pytest.mark.parametrize("name,value", [("viscous", {"visc_c": 0.45}), ("rolling-speed", {"crr_v2": 3.0})])
def test_speed_dependent_losses_slow_the_energy_optimal_pieces(name, value):
    with_fx = LocalPlanner(_model((name,), value), "energy").connect((2, 10, 0), (12, 10, 0))
    without = LocalPlanner(_model(), "energy").connect((2, 10, 0), (12, 10, 0))
    assert max(with_fx.speeds) < 0.9 * min(without.speeds)
    assert with_fx.energy_j > without.energy_j


def test_no_load_current_makes_routes_faster():
    # with a speed-dependent loss the optimum is interior; time then costs i_0 U per second:
    # pieces whose least-energy speed is inside the limits are driven faster (those at a
    # power limit get slower: the limit is on i + i_0, what the motors draw). Not always
    # shorter: the copper cross term 2 R i i_0 also makes high-friction tight turns dearer,
    # which favours wider radii.
    rng = np.random.default_rng(4)
    base = LocalPlanner(_model(("viscous",), {"visc_c": 0.45}), "energy", turn_in_place=False)
    idle = LocalPlanner(_model(("viscous", "no-load-current"), {"visc_c": 0.45, "i_0": 2.0}), "energy", turn_in_place=False)
    L0 = T0 = L1 = T1 = 0.0
    for _ in range(25):
        a = (float(rng.uniform(4, 8)), float(rng.uniform(4, 8)), float(rng.uniform(-3, 3)))
        b = (a[0] + float(rng.uniform(-3, 3)), a[1] + float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)))
        c0, c1 = base.connect(a, b), idle.connect(a, b)
        assert c0.feasible and c1.feasible
        L0, T0, L1, T1 = L0 + c0.length_m, T0 + c0.time_s, L1 + c1.length_m, T1 + c1.time_s
        # the straight pieces (the longest chunks at the top speed of their word) are faster
        assert max(c1.speeds) > 1.2 * max(c0.speeds) or max(c0.speeds) > 0.97
    assert L1 / T1 > 1.1 * L0 / T0


def _arc_energy(am, curvature, objective="energy"):
    lp = LocalPlanner(am, objective, turn_in_place=False, radii_m=[1.0 / abs(curvature)])
    R = 1.0 / abs(curvature)
    ang = 1.5
    # a left (or right) arc of radius R from (10, 10, 0): its end pose
    s = 1.0 if curvature > 0 else -1.0
    end = (10 + R * math.sin(ang), 10 + s * R * (1 - math.cos(ang)), s * ang)
    return lp.connect((10.0, 10.0, 0.0), end)


def test_side_asymmetry_breaks_the_left_right_mirror():
    plain = _model()
    fx = _model(("side-asymmetry",), {"asym_k": 0.4})
    L0, R0 = _arc_energy(plain, 1 / 2.5), _arc_energy(plain, -1 / 2.5)
    assert L0.energy_j == pytest.approx(R0.energy_j, rel=1e-9)
    L1, R1 = _arc_energy(fx, 1 / 2.5), _arc_energy(fx, -1 / 2.5)
    assert abs(L1.energy_j - R1.energy_j) > 0.01 * L1.energy_j


@pytest.mark.parametrize("name,value", [("load-split", {"cg_dy": 0.08}), ("load-transfer", {"cg_h": 0.4})])
def test_load_effects_leave_the_straight_and_change_the_turns(name, value):
    plain, fx = _model(), _model((name,), value)
    s0 = LocalPlanner(plain, "time", turn_in_place=False).connect((2, 10, 0), (12, 10, 0))
    s1 = LocalPlanner(fx, "time", turn_in_place=False).connect((2, 10, 0), (12, 10, 0))
    assert s1.energy_j == pytest.approx(s0.energy_j, rel=1e-4)  # no sliding, no acceleration
    a0, a1 = _arc_energy(plain, 1 / 1.0, "time"), _arc_energy(fx, 1 / 1.0, "time")
    assert abs(a1.energy_j - a0.energy_j) > 1e-3 * a0.energy_j


def test_regen_efficiency_lowers_the_cost_of_a_braking_inner_wheel():
    plain, fx = _model(), _model(("regen-efficiency",), {"eta_gen": 0.6})
    a0, a1 = _arc_energy(plain, 1 / 0.6, "time"), _arc_energy(fx, 1 / 0.6, "time")
    assert a1.energy_j < a0.energy_j


def test_winding_temperature_costs_energy():
    s0 = LocalPlanner(_model(), "time").connect((2, 10, 0), (12, 10, 0))
    s1 = LocalPlanner(_model(("winding-temperature",), {"wt_k": 0.05, "wt_tau": 20.0}), "time").connect((2, 10, 0), (12, 10, 0))
    assert s1.energy_j > 1.01 * s0.energy_j


def test_reporting_only_effect_leaves_the_plan_as_it_is():
    a, b = (2.0, 3.0, 0.3), (9.0, 12.0, 2.0)
    s0 = LocalPlanner(_model(), "energy").connect(a, b)
    s1 = LocalPlanner(_model(("motoring-only-current",), {"i_gen": 0.3}), "energy").connect(a, b)
    assert s1.cost == s0.cost and s1.word == s0.word


def _hill(g):
    return map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": "asphalt", "vehicle": "husky-a200",
                          "elevation": {"grid": {"origin_m": [0, 0], "spacing_m": 5.0, "z_m": [[g * 5.0 * i for i in range(5)]] * 5}}})


def test_grade_effect_scales_the_climb():
    hill, steeper = _hill(0.08), _hill(math.tan(2 * math.atan(0.08)))
    go = ((2, 10, 0), (12, 10, 0))
    up0 = LocalPlanner(ArcModel(VEH, hill), "time", turn_in_place=False).connect(*go)
    up1 = LocalPlanner(_model(("grade",), {"grade_k": 1.0}, tmap=hill), "time", turn_in_place=False).connect(*go)
    up2 = LocalPlanner(_model(("grade",), {"grade_k": 2.0}, tmap=hill), "time", turn_in_place=False).connect(*go)
    # grade_k = 1 is the chapter's grade; grade_k = 2 responds as the chapter's model on a
    # grade twice as steep
    assert up1.energy_j == pytest.approx(up0.energy_j, rel=0.01)
    up_steep = LocalPlanner(ArcModel(VEH, steeper), "time", turn_in_place=False).connect(*go)
    assert up2.energy_j == pytest.approx(up_steep.energy_j, rel=0.01)
    assert up2.energy_j > 1.3 * up1.energy_j


def test_heuristic_stays_admissible_with_effects():
    from skidsteer.planner.world.maps import load_map

    m = load_map("outdoor")
    am = _model(("viscous", "no-load-current", "regen-efficiency"), {"visc_c": 0.3, "i_0": 1.5, "eta_gen": 0.5}, tmap=m)
    rng = np.random.default_rng(2)
    for obj in ("energy",):
        lp = LocalPlanner(am, obj)
        n = 0
        while n < 30:
            a = (float(rng.uniform(1, 29)), float(rng.uniform(1, 19)), float(rng.uniform(-3, 3)))
            b = (a[0] + float(rng.uniform(-4, 4)), a[1] + float(rng.uniform(-4, 4)), float(rng.uniform(-3, 3)))
            c = lp.connect(a, b)
            if not c.feasible:
                continue
            n += 1
            assert lp.heuristic(a, b) <= lp.bound(a, b) <= c.cost + 1e-9  # the OMPL bound prices turning too


@pytest.mark.parametrize("R,grade", [(1.0, 0.0), (2.5, 0.06), (math.inf, -0.06), (0.6, 0.0)])
def test_exact_speeds_are_the_brute_force_least_energy_ones(R, grade):
    """The final speed of a piece (exact model, with effects) against a brute-force search of
    the exact energy per metre over the feasible speeds (steady_state with the effects)."""
    from skidsteer.model.limits import within_limits
    from skidsteer.model.power import total_power
    from skidsteer.model.steady import steady_state

    names, values = ("viscous", "no-load-current", "regen-efficiency"), {"visc_c": 0.3, "i_0": 1.5, "eta_gen": 0.5}
    hill = _hill(grade) if grade else FLAT
    am = _model(names, values, tmap=hill)
    piece = Piece((5.0, 10.0, 0.0), 0.0 if math.isinf(R) else 1.0 / R, 1.0)
    v_plan = float(am.exact_speeds([piece], 0.98, objective="energy")[0])
    ex = am.exact([piece], [v_plan])
    t = P.terrain("asphalt", vehicle="husky-a200")
    pitch = float(np.mean(ex.pitch))
    rc = math.inf if math.isinf(R) else R / t.alpha
    v = np.linspace(0.05, 0.98, 4000)
    lib = library()
    st = steady_state(VEH, t, v, rc, pitch=pitch, effects=[lib[n] for n in names], values=values)
    ok = within_limits(st.left, st.right, VEH, 1.0 - am.margin)
    e = np.where(ok, total_power(st.left.P, st.right.P, VEH) / v, np.inf)
    v_best = float(v[np.argmin(e)])
    assert ok.any()
    # the same least energy per metre (the optimum is flat: compare energies, and speeds loosely)
    e_plan = ex.energy_j / ex.length_m
    assert e_plan == pytest.approx(float(np.min(e)), rel=0.003)
    assert v_plan == pytest.approx(v_best, rel=0.05, abs=0.01)


@pytest.mark.parametrize("i0", [0.0, 1.5])
def test_profile_cruises_at_the_least_energy_speed(i0):
    """`profile --objective energy` with the robot's effects: on a long straight from rest to
    rest, the cruise in the middle is at the v* of dE/dv = 0 (independent energy per metre)."""
    from skidsteer.planner.routes.ground_path import from_pieces
    from skidsteer.planner.profiles import profile as pr, profile_problem as pq

    c = 0.45
    v_star = minimize_scalar(lambda v: _cruise_energy_per_m(v, c, i0), bounds=(0.06, 0.97), method="bounded", options={"xatol": 1e-6}).x
    lib = library()
    path = from_pieces([40.0], [0.0], "asphalt")
    pb = pq.ProfileProblem(path, VEH, terrains={"asphalt": P.terrain("asphalt", vehicle="husky-a200")}, objective="energy", nodes=60, accel_max=0.5, decel_max=0.5,
                           effects=(lib["viscous"], lib["no-load-current"]), effect_values={"visc_c": c, "i_0": i0},
                           effect_terrain=P.terrain("asphalt", vehicle="husky-a200"))
    res = pr.solve_profile(pb)
    assert res.success, res.message
    mid = (res.s > 15.0) & (res.s < 25.0)
    np.testing.assert_allclose(res.v[mid], v_star, rtol=0.02)
    # the dense check evaluates the same robot: its energy agrees with the optimiser's
    assert res.verification is not None and res.verification.energy_j == pytest.approx(res.total_energy_J, rel=0.01)


def test_profile_refuses_load_effects_and_hooks_casadi_cannot_build():
    from skidsteer.model.errors import InputError
    from skidsteer.planner.routes.ground_path import from_pieces
    from skidsteer.planner.profiles import profile_problem as pq

    path = from_pieces([5.0], [0.0], "asphalt")
    TA = P.terrain("asphalt", vehicle=VEH)
    with pytest.raises(InputError, match="load-split.*normal loads"):
        pq.ProfileProblem(path, VEH, terrains={"asphalt": TA}, effects=(library()["load-split"],), effect_values={"cg_dy": 0.05},
                          effect_terrain=TA).validated()
    from skidsteer.model.effect_api import EffectBase, param

    class NumpyDrag(EffectBase):
        name = "numpy-drag"
        explain = "a drag written with numpy functions"
        params = {"nd_c": param(0.1, "N m", 0.0, 1.0)}

        def torques(self, ctx, values):
            w = np.asarray(ctx.omega_l, float)
            return values["nd_c"] * np.sign(w), values["nd_c"] * np.sign(w)

    with pytest.raises(InputError, match="numpy-drag.*cannot build CasADi"):
        pq.ProfileProblem(path, VEH, terrains={"asphalt": TA}, effects=(NumpyDrag(),), effect_terrain=TA).validated()
