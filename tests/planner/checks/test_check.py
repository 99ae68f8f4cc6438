"""Feasibility checks: the chapter's 0.7 m/s, 1.2 m arc, closed-form limits against brute
force on the model, mirror symmetry, arcs infeasible at any speed, timed trajectories."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.steady import steady_state
from skidsteer.model import feasibility as F
from skidsteer.model import feasibility_trajectory as FT
from skidsteer.planner.checks import check as K

VEH = P.vehicle("pioneer3at")
TER = P.terrain("vinyl")


def test_chapter_example_outer_motor_over_its_limit_while_total_is_below():
    res = F.check_arc(VEH, TER, 0.7, 1.2)
    assert not res.feasible
    power = [v for v in res.violations if v.quantity == "power"]
    assert len(power) == 1
    v = power[0]
    assert v.motor == "right" and v.role == "outer"  # CCW turn: the right side is outer
    assert 51.0 < v.required < 60.0 and v.limit == 51.0  # chapter: ~58 W > 51 W
    assert res.state["P_total"] < VEH.total_power_limit  # the total alone would pass
    vmax = res.max_feasible_speed_mps
    assert vmax is not None and vmax < 0.7
    assert F.check_arc(VEH, TER, 0.999 * vmax, 1.2).feasible
    assert not F.check_arc(VEH, TER, 1.001 * vmax, 1.2).feasible


def test_max_speed_agrees_with_brute_force_on_the_model():
    # independent: a fine speed sweep through steady_state + limits, no closed form
    for radius in (0.3, 1.2, 5.0, math.inf, -0.8):
        vmax = F.arc_speed_interval(VEH, TER, radius).hi
        speeds = np.linspace(0.001, 1.2, 4000)
        st = steady_state(VEH, TER, speeds, radius)
        ok = np.array([not st.violations(k) for k in range(speeds.size)])
        brute = speeds[ok].max()
        assert brute <= vmax + 1e-9 and vmax - brute <= speeds[1] - speeds[0]


def test_min_radius_is_the_feasibility_boundary():
    res = F.check_arc(VEH, TER, 0.7, 1.2)
    rmin = res.min_feasible_radius_m
    assert rmin is not None and rmin > 1.2
    assert F.check_arc(VEH, TER, 0.7, 1.001 * rmin).feasible
    assert not F.check_arc(VEH, TER, 0.7, 0.999 * rmin).feasible
    # and at the highest feasible speed for 1.2 m, 1.2 m is (just) the smallest radius
    vmax = res.max_feasible_speed_mps
    r2 = F.check_arc(VEH, TER, vmax * (1 - 1e-6), 1.2).min_feasible_radius_m
    assert r2 == pytest.approx(1.2, rel=1e-3)


def test_mirror_turn_swaps_the_motors():
    a, b = F.check_arc(VEH, TER, 0.7, 1.2), F.check_arc(VEH, TER, 0.7, -1.2)
    assert [v.motor for v in b.violations] == ["left" for _ in a.violations]
    assert b.max_feasible_speed_mps == pytest.approx(a.max_feasible_speed_mps, rel=1e-12)
    assert b.min_feasible_radius_m == pytest.approx(a.min_feasible_radius_m, rel=1e-5)


def test_a_current_limit_makes_tight_arcs_infeasible_at_any_speed():
    weak = dataclasses.replace(VEH, i_max=3.0)
    res = F.check_arc(weak, TER, 0.05, 0.3)
    assert not res.feasible and res.max_feasible_speed_mps is None
    assert any(v.quantity == "current" for v in res.violations)
    # at zero speed the current is the same: the resistance torque depends on the radius only
    st = steady_state(weak, TER, [1e-6, 0.5], 0.3)
    assert st.right.i[0] == pytest.approx(st.right.i[1], rel=1e-12) and st.right.i[0] > 3.0


def test_steady_trajectory_reproduces_the_steady_state():
    t = np.linspace(0.0, 4.0, 9)
    res = FT.check_speed_radius(VEH, TER, t, np.full(9, 0.7), np.full(9, 1.2))
    st = steady_state(VEH, TER, 0.7, 1.2)
    assert np.allclose(res.right.P, st.right.P[0], rtol=1e-12)
    assert not res.feasible and {(v.motor, v.quantity) for v in res.violations} >= {("right", "power")}
    assert res.violations[0].at is not None


def test_acceleration_adds_inertial_torque():
    t = np.array([0.0, 1.0])
    still = FT.check_speed_radius(VEH, TER, t, [0.3, 0.3], [math.inf, math.inf])
    accel = FT.check_speed_radius(VEH, TER, t, [0.3, 0.6], [math.inf, math.inf])
    # straight: tau = (m r^2/2) * domega per side ... by the mass matrix, M00 + M01 = m r^2 / 2
    dw = 0.3 / VEH.r
    assert accel.left.tau[0] - still.left.tau[0] == pytest.approx(VEH.m * VEH.r**2 / 2 * dw, rel=1e-12)


def test_circle_poses_give_the_commanded_radius_by_eq3():
    R, v = 1.5, 0.3  # actual radius; the commanded one is R / alpha
    t = np.linspace(0, 10, 201)
    phi = v * t / R
    x, y, h = R * np.sin(phi), R * (1 - np.cos(phi)), phi
    res = FT.check_poses(VEH, TER, t, x, y, h)
    st = steady_state(VEH, TER, v, R / TER.alpha)
    k = slice(40, -40)  # away from the spline ends
    assert np.allclose(res.left.omega[k], st.left.omega[0], rtol=1e-4)
    assert np.allclose(res.right.P[k], st.right.P[0], rtol=1e-2)


def test_bad_trajectories():
    with pytest.raises(InputError, match="at least 2"):
        FT.check_speed_radius(VEH, TER, [0.0], [0.1], [1.0])
    with pytest.raises(InputError, match="does not increase"):
        FT.check_speed_radius(VEH, TER, [0.0, 0.0], [0.1, 0.1], [1.0, 1.0])
    with pytest.raises(InputError, match="point turn"):
        F.check_arc(VEH, TER, 0.3, 0.0)


def test_circle_as_poses_is_the_steady_arc_to_its_ends():
    # 0.7 m/s on a circle of (geometric) radius 1.2 m, sampled every 0.1 s: the wheels see
    # the commanded radius 1.2 / alpha (eq 3); no spline artefact at the ends (not-a-knot)
    R, v = 1.2, 0.7
    t = np.arange(0.0, 10.0 + 1e-9, 0.1)
    phi = v * t / R
    res = FT.check_poses(VEH, TER, t, R * np.sin(phi), R * (1 - np.cos(phi)))
    st = steady_state(VEH, TER, v, R / TER.alpha)
    for got, want in ((res.right.P, st.right.P[0]), (res.left.P, st.left.P[0])):
        assert np.allclose(got, want, rtol=0.01, atol=0.01 * VEH.P_max)  # everywhere, ends included
    # and evaluated between its samples: no wheel rim travels more than 5 mm between points
    assert res.spacing_m <= 0.005 and res.points > 10 * t.size
    d = res.to_dict()
    assert d["checked"]["points"] == res.points and d["samples"] == t.size


def test_speed_radius_trajectory_equals_the_arc_and_is_checked_between_samples():
    res = FT.check_speed_radius(VEH, TER, [0.0, 2.0], [0.7, 0.7], [1.2, 1.2])
    arc = F.check_arc(VEH, TER, 0.7, 1.2)
    assert np.allclose(res.right.P, arc.state["P_r"], rtol=1e-9)
    assert res.points > 100 and res.spacing_m <= 0.005


def test_speed_change_between_two_samples_is_evaluated_in_between():
    # straight to a tight turn between two samples: the wheel speeds are linear in time, the
    # commanded curvature (their ratio) is not, and the peak lies between the samples
    t = [0.0, 1.0]
    coarse = FT.check_speed_radius(VEH, TER, t, [0.6, 0.05], [math.inf, 0.25], spacing_m=None)
    dense = FT.check_speed_radius(VEH, TER, t, [0.6, 0.05], [math.inf, 0.25])
    assert dense.points > coarse.points
    assert max(np.max(dense.left.P), np.max(dense.right.P)) >= max(np.max(coarse.left.P), np.max(coarse.right.P)) - 1e-9


def test_absurd_pitch_is_an_input_error():
    with pytest.raises(InputError, match="pitch"):
        F.check_arc(VEH, TER, 0.5, 1.0, pitch=10.0)


def test_the_model_level_checks_live_once():
    """The model-level checks live once, in ``skidsteer.model.feasibility`` (arcs) and
    ``feasibility_trajectory``: the planner's module does not re-export them, the package
    ``skidsteer.planner`` exports those objects."""
    import skidsteer.planner as SP

    for mod, names in ((F, ("check_arc", "arc_speed_interval", "min_feasible_radius", "SpeedInterval", "ArcCheck")),
                       (FT, ("check_wheel_trajectory", "check_speed_radius", "check_speed_curvature", "check_poses", "evaluate_wheel_trajectory",
                             "path_wheel_accelerations", "TrajectoryCheck", "DENSE_SPACING_M"))):
        for name in names:
            assert callable(getattr(mod, name)) or name == "DENSE_SPACING_M", name
            assert name not in K.__all__, name
            if name in SP.__all__:
                assert getattr(SP, name) is getattr(mod, name), name


def test_check_results_carry_a_check_status():
    from skidsteer.model.status import CheckStatus

    ok = F.check_arc(VEH, TER, 0.3, 2.0)
    bad = F.check_arc(VEH, TER, 0.7, 0.05)
    assert ok.status is CheckStatus.FEASIBLE and ok.feasible
    assert bad.status is CheckStatus.INFEASIBLE and not bad.feasible


def test_a_constant_speed_on_one_arc_is_the_steady_state_of_its_commanded_radius():
    # eq (3): the wheels see the commanded radius R / alpha of the ground track's radius R;
    # at a constant speed on one arc the dense check is the steady state there
    from skidsteer.model import power as PW
    from skidsteer.planner.routes.ground_path import from_pieces

    R, v = 1.5, 0.35
    path = from_pieces([R * math.pi / 2], [1.0 / R], "vinyl", transition_m=0.0)
    s = np.linspace(0.0, path.length, 9)
    res = K.evaluate_path_motion(VEH, {"vinyl": TER}, path, s, np.full(s.size, v))
    st = steady_state(VEH, TER, v, np.array([R / TER.alpha]))
    assert res.time_s == pytest.approx(path.length / v, rel=1e-9)
    assert np.allclose(res.left.P, st.left.P[0], rtol=1e-6) and np.allclose(res.right.P, st.right.P[0], rtol=1e-6)
    assert res.energy_j == pytest.approx(float(PW.total_power(st.left.P, st.right.P, VEH)[0]) * path.length / v, rel=1e-6)


def test_a_check_finds_a_terrain_by_name_once_and_says_what_of_a_robot_it_evaluates():
    get = K.terrain_lookup({"grass": TER}, P.terrain("asphalt", vehicle=VEH), VEH)
    assert get("grass") is TER and get("asphalt").name == "asphalt" and get("vinyl") is get("vinyl")  # loaded once
    assert get("vinyl") == P.terrain("vinyl", vehicle=VEH)
    assert K.robot_notes(None) == []
