import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skidsteer.model.dynamics import Contact, forward_dynamics, gravity_torques, inverse_dynamics, mass_matrix, resistance_torques
from skidsteer.model.kinematics import body_velocity
from skidsteer.model.params import G


def test_mass_matrix_is_newton_euler_with_eq3(p3at, vinyl):
    # Eq (7) from first principles: the net wheel forces tau/r act at +-B/2, so
    # m dv/dt = (tau_l + tau_r)/r and I dyaw/dt = (tau_r - tau_l) B/(2 r), with v and the yaw
    # rate from eq (3). Check M against that for random wheel accelerations.
    M = mass_matrix(p3at, vinyl.alpha)
    assert np.allclose(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)
    rng = np.random.default_rng(1)
    for al, ar in rng.normal(size=(20, 2)) * 5:
        tau_l, tau_r = M @ np.array([al, ar])
        vdot, yawdd = body_velocity(al, ar, p3at.r, p3at.B, vinyl.alpha)
        assert p3at.m * vdot == pytest.approx((tau_l + tau_r) / p3at.r, rel=1e-12, abs=1e-12)
        assert p3at.I * yawdd == pytest.approx((tau_r - tau_l) * p3at.B / (2 * p3at.r), rel=1e-12, abs=1e-12)


@settings(max_examples=50, deadline=None)
@given(wl=st.floats(-8, 8), wr=st.floats(-8, 8), al=st.floats(-5, 5), ar=st.floats(-5, 5), pitch=st.floats(-0.3, 0.3))
def test_forward_inverts_inverse_dynamics(p3at, vinyl, wl, wr, al, ar, pitch):
    tl, tr = inverse_dynamics(np.array([wl]), np.array([wr]), al, ar, p3at, vinyl, contact=Contact(pitch=pitch))
    a = forward_dynamics(np.array([wl]), np.array([wr]), tl, tr, p3at, vinyl, contact=Contact(pitch=pitch))
    assert a[0][0] == pytest.approx(al, abs=1e-9)
    assert a[1][0] == pytest.approx(ar, abs=1e-9)


def test_steady_state_torque_is_the_resistance(p3at, vinyl):
    # eq (48): at constant wheel speeds the motor torques equal the resistance torques
    wl, wr = np.array([3.0]), np.array([5.0])
    tl, tr = inverse_dynamics(wl, wr, 0.0, 0.0, p3at, vinyl)
    rl, rr = resistance_torques(wl, wr, p3at, vinyl)
    assert (tl[0], tr[0]) == (rl[0], rr[0])


def test_linear_acceleration_needs_m_r_over_2_per_side(p3at, vinyl):
    # straight line, both wheels accelerating at a: each side supplies r * m * (r a)/2 extra
    a = 2.0
    w = np.array([4.0])
    tl, tr = inverse_dynamics(w, w, a, a, p3at, vinyl)
    rl, rr = resistance_torques(w, w, p3at, vinyl)
    assert tl[0] - rl[0] == pytest.approx(p3at.m * p3at.r**2 * a / 2, rel=1e-12)
    assert tr[0] - rr[0] == pytest.approx(p3at.m * p3at.r**2 * a / 2, rel=1e-12)


@pytest.mark.parametrize("pitch", [0.05, 0.2, -0.1])
def test_grade_adds_gravity_and_reduces_normal_load(p3at, vinyl, pitch):
    wl, wr = np.array([2.0, 4.0]), np.array([2.0, 6.0])
    flat = resistance_torques(wl, wr, p3at, vinyl)
    slope = resistance_torques(wl, wr, p3at, vinyl, contact=Contact(pitch=pitch))
    # every normal-load term (sliding friction, rolling resistance) scales with cos(pitch)
    assert slope[0] == pytest.approx(flat[0] * math.cos(pitch), rel=1e-12)
    assert slope[1] == pytest.approx(flat[1] * math.cos(pitch), rel=1e-12)
    g = gravity_torques(p3at, pitch)
    assert g[0] == g[1] == pytest.approx(p3at.r * p3at.m * G * math.sin(pitch) / 2)
    tl, tr = inverse_dynamics(wl, wr, 0, 0, p3at, vinyl, contact=Contact(pitch=pitch))
    # uphill costs more torque on both sides, downhill less
    assert np.all(np.sign(pitch) * (tl - flat[0]) > 0)


def test_alpha_changes_inertia_and_friction_but_not_the_straight_line(p3at, vinyl):
    stiff = replace(vinyl, alpha=2.0)
    w = np.array([5.0])
    assert resistance_torques(w, w, p3at, stiff)[0] == pytest.approx(resistance_torques(w, w, p3at, vinyl)[0])
    M1, M2 = mass_matrix(p3at, 1.5), mass_matrix(p3at, 2.0)
    assert M1[0, 0] + M1[0, 1] == pytest.approx(M2[0, 0] + M2[0, 1])  # m r^2/2 either way


# ---------------------------------------------------------------------------------------
# the one inverse dynamics (eq 26 per side + gravity), its physics and its single source


def test_straight_line_gives_equal_torques(p3at, vinyl):
    # even loads, equal wheel speeds and accelerations: the two sides are the same problem
    w, a = np.array([1.0, 4.0, 7.0]), np.array([-2.0, 0.0, 3.0])
    tl, tr = inverse_dynamics(w, w, a, a, p3at, vinyl, contact=Contact(pitch=0.1))
    np.testing.assert_array_equal(tl, tr)


@pytest.mark.parametrize("pitch", [0.0, 0.15])
def test_cw_mirrors_ccw_with_sides_swapped(p3at, vinyl, pitch):
    rng = np.random.default_rng(4)
    wl, wr = rng.uniform(-6, 6, 30), rng.uniform(-6, 6, 30)
    al, ar = rng.normal(size=30) * 3, rng.normal(size=30) * 3
    ccw = inverse_dynamics(wl, wr, al, ar, p3at, vinyl, contact=Contact(pitch=pitch))
    cw = inverse_dynamics(wr, wl, ar, al, p3at, vinyl, contact=Contact(pitch=pitch))
    np.testing.assert_allclose(cw[0], ccw[1], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(cw[1], ccw[0], rtol=1e-12, atol=1e-12)


def test_at_constant_speed_it_is_the_resistance_plus_gravity(p3at, vinyl):
    wl, wr = np.array([2.0, -1.0]), np.array([5.0, 3.0])
    pitch = np.array([0.1, -0.2])
    tl, tr = inverse_dynamics(wl, wr, 0.0, 0.0, p3at, vinyl, contact=Contact(pitch=pitch))
    rl, rr = resistance_torques(wl, wr, p3at, vinyl, contact=Contact(pitch=pitch))
    g = p3at.r * p3at.m * G * np.sin(pitch) / 2  # written out, not gravity_torques
    np.testing.assert_allclose(tl, rl + g, rtol=1e-13)
    np.testing.assert_allclose(tr, rr + g, rtol=1e-13)


def test_the_inertia_term_is_newton_euler(p3at, vinyl):
    # equal and opposite wheel accelerations +-a: no linear acceleration, yaw acceleration
    # r (a_r - a_l)/(alpha B) = -2 r a/(alpha B) by eq (3), so I yaw'' = (tau_r - tau_l) B/(2 r)
    # gives tau_l - tau_res_l = 2 r^2 I a/(alpha B^2) = -(tau_r - tau_res_r)
    a, w = 1.7, np.array([3.0])
    tl, tr = inverse_dynamics(w, -w, a, -a, p3at, vinyl)
    rl, rr = resistance_torques(w, -w, p3at, vinyl)
    expect = 2 * p3at.r**2 * p3at.I * a / (vinyl.alpha * p3at.B**2)
    assert tl[0] - rl[0] == pytest.approx(expect, rel=1e-12)
    assert tr[0] - rr[0] == pytest.approx(-expect, rel=1e-12)
    # and the inertia part does not depend on the speeds: M domega alone
    t2 = inverse_dynamics(w, w, a, -a, p3at, vinyl, resistance=(0.0, 0.0))
    assert float(t2[0]) == pytest.approx(expect, rel=1e-12) and float(t2[1]) == pytest.approx(-expect, rel=1e-12)


def test_supplied_resistance_and_mass_replace_the_computed_ones(p3at, vinyl):
    wl, wr, al, ar = np.array([2.0]), np.array([4.0]), np.array([0.5]), np.array([-1.0])
    ref = inverse_dynamics(wl, wr, al, ar, p3at, vinyl, contact=Contact(pitch=0.05))
    res = resistance_torques(wl, wr, p3at, vinyl, contact=Contact(pitch=0.05))
    M = mass_matrix(p3at, vinyl.alpha)
    got = inverse_dynamics(wl * 0 + 99, wr * 0 - 99, al, ar, p3at, None, contact=Contact(pitch=0.05), resistance=res, mass=(M[0, 0], M[0, 1]))
    np.testing.assert_allclose(got, ref, rtol=1e-14)
    with pytest.raises(ValueError, match="terrain"):
        inverse_dynamics(wl, wr, al, ar, p3at, None)


def test_casadi_symbols_build_the_same_torques(p3at, vinyl):
    ca = pytest.importorskip("casadi")
    x = ca.SX.sym("x", 5)
    tl, tr = inverse_dynamics(x[0], x[1], x[2], x[3], p3at, vinyl, contact=Contact(pitch=x[4]))
    f = ca.Function("f", [x], [tl, tr])
    for pt in ([2.0, 4.0, 0.5, -1.0, 0.1], [-3.0, 1.0, 2.0, 0.0, -0.2]):
        num = inverse_dynamics(np.array([pt[0]]), np.array([pt[1]]), pt[2], pt[3], p3at, vinyl, contact=Contact(pitch=pt[4]))
        sym = f(pt)
        assert float(sym[0]) == pytest.approx(float(num[0][0]), rel=1e-9)
        assert float(sym[1]) == pytest.approx(float(num[1][0]), rel=1e-9)


def test_predict_check_and_profile_all_use_the_one_inverse_dynamics(monkeypatch, tmp_path, p3at, vinyl):
    """Every caller goes through ``dynamics.inverse_dynamics``: replaced by a spy that
    records its callers and adds a marker torque, each caller's torques carry the marker."""
    import inspect

    from skidsteer.model import dynamics as D
    from skidsteer.model.measurement import predict
    from skidsteer.model.robot import DriveModel
    from skidsteer.model.measurement.logs import read_log, write_log
    from skidsteer.model import feasibility_trajectory
    from skidsteer.planner.checks import check
    from skidsteer.planner.profiles import profile_nlp as pn
    from skidsteer.planner.routes import ground_path as gp

    real = D.inverse_dynamics
    callers: list[str] = []

    def spy(*a, **k):
        callers.append(inspect.stack()[1].function)
        tl, tr = real(*a, **k)
        return tl + 1000.0, tr + 1000.0

    monkeypatch.setattr(D, "inverse_dynamics", spy)
    t = np.arange(0.0, 4.0, 0.02)
    wl, wr = 3.0 + np.sin(t), 4.0 + 0.5 * np.cos(t)
    log = read_log(write_log(tmp_path / "l.csv", {"t": t, "omega_l": wl, "omega_r": wr, "i_l": 1.0 + 0 * t, "i_r": 1.0 + 0 * t}, {"vehicle": "pioneer3at", "terrain": "vinyl"}))
    pred = predict.one_step(log, DriveModel(p3at, vinyl))
    assert np.all(pred.left.tau[pred.mask] > 500)
    node, _, left, _ = feasibility_trajectory.evaluate_wheel_trajectory(p3at, vinyl, t, wl, wr)
    assert np.all(left.tau > 500)
    path = gp.from_pieces([1.0, 1.0], [0.0, 1.0])
    mot = check.evaluate_path_motion(p3at, {path.zone_terrain[0]: vinyl}, path, [0.0, 1.0, 2.0], [0.1, 0.5, 0.2])
    assert np.all(mot.left.tau > 500)
    pn._CACHE.clear()
    pn._INTERVALS.clear()  # the NLP's one-interval model, built once per vehicle and formulation
    nlp = pn._build(5, False, False, p3at, warm=False, deadline=False)
    pn._CACHE.clear()
    pn._INTERVALS.clear()
    # predict, the wheel-trajectory check, the path check (its motor states) and the profile's interval model
    assert {"one_step", "evaluate_wheel_trajectory", "_motor_states_on_path", "_interval"} <= set(callers)
    assert nlp.n == 5


def test_the_default_contact_is_the_chapters_flat_even_exponential_ground(p3at, vinyl):
    from skidsteer.model.dynamics import EVEN_LOADS, FLAT, Loads
    from skidsteer.model.friction import DEFAULT_QUADRATURE

    assert (FLAT.pitch, FLAT.law, FLAT.loads, FLAT.quadrature) == (0.0, "exponential", EVEN_LOADS, DEFAULT_QUADRATURE)
    wl, wr = np.array([1.0, -2.0]), np.array([3.0, 2.5])
    np.testing.assert_array_equal(resistance_torques(wl, wr, p3at, vinyl), resistance_torques(wl, wr, p3at, vinyl, Contact()))
    # all the weight on the left side: the right side keeps no friction and no rolling resistance
    left_only = Contact(loads=Loads(front_left=0.5, rear_left=0.5, front_right=0.0, rear_right=0.0))
    tl, tr = resistance_torques(wl, wr, p3at, vinyl, left_only)
    np.testing.assert_allclose(tr, 0.0, atol=1e-12)
    assert np.all(np.abs(tl) > np.abs(resistance_torques(wl, wr, p3at, vinyl)[0]))
    with pytest.raises(AttributeError):
        FLAT.pitch = 0.1  # type: ignore[misc]
