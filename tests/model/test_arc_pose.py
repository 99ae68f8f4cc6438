"""The one exact pose update (kinematics.arc_pose): geometry checks, and that every pose
integration of the library goes through it."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from skidsteer.model import kinematics as K

poses = st.tuples(st.floats(-50, 50), st.floats(-50, 50), st.floats(-7, 7))


@given(p=poses, length=st.floats(-20, 20), kappa=st.floats(-1e-7, 1e-7))
def test_vanishing_curvature_is_the_straight_line(p, length, kappa):
    x, y, h = K.arc_pose(*p, length, kappa * length)
    # the arc bends off the line by kappa L^2 / 2 <= 2e-5 m at most here: compare with it
    dev = abs(kappa) * length * length / 2
    assert x == pytest.approx(p[0] + length * math.cos(p[2]), abs=1e-12 + dev)
    assert y == pytest.approx(p[1] + length * math.sin(p[2]), abs=1e-12 + dev)
    # kappa exactly 0 (and 1e-300) is the line to rounding
    for k in (0.0, 1e-300, -1e-300):
        x, y, h = K.arc_pose(*p, length, k * length)
        assert (x, y) == pytest.approx((p[0] + length * math.cos(p[2]), p[1] + length * math.sin(p[2])), abs=1e-12)
        assert h == p[2] + k * length


def test_straight_limit_of_arrays_has_no_division_by_a_small_curvature():
    kap = np.array([0.0, 1e-300, 1e-16, 1e-9, -1e-9, 1e-5])
    with np.errstate(divide="raise", invalid="raise", over="raise"):
        x, y, h = K.arc_pose(np.zeros(6), np.zeros(6), np.full(6, 0.7), np.full(6, 3.0), kap * 3.0)
    # to second order the arc bends kappa L^2/2 off the line, normal to the heading
    n = np.array([-math.sin(0.7), math.cos(0.7)])
    off = (x - 3.0 * math.cos(0.7)) * n[0] + (y - 3.0 * math.sin(0.7)) * n[1]
    assert off == pytest.approx(kap * 9.0 / 2, abs=1e-12)
    assert h == pytest.approx(0.7 + kap * 3.0, abs=1e-15)


@given(p=poses, r=st.floats(0.05, 100), sign=st.sampled_from([-1.0, 1.0]))
def test_full_circle_returns_to_the_start(p, r, sign):
    kappa = sign / r
    L = 2 * math.pi / abs(kappa)
    x, y, h = K.arc_pose(*p, L, kappa * L)
    assert (x, y) == pytest.approx(p[:2], abs=1e-12 * max(1.0, r))
    assert h == pytest.approx(p[2] + sign * 2 * math.pi, abs=1e-12)
    # half way round: a diameter away, on the side the curve turns to
    x, y, _ = K.arc_pose(*p, L / 2, kappa * L / 2)
    assert math.hypot(x - p[0], y - p[1]) == pytest.approx(2 * r, rel=1e-12)
    left = -math.sin(p[2]) * (x - p[0]) + math.cos(p[2]) * (y - p[1])
    assert left == pytest.approx(sign * 2 * r, rel=1e-9)


@settings(max_examples=200)
@given(p=poses, a=st.floats(0, 10), b=st.floats(0, 10), kappa=st.floats(-5, 5))
def test_two_arcs_compose_into_one(p, a, b, kappa):
    mid = K.arc_pose(*p, a, kappa * a)
    two = K.arc_pose(*mid, b, kappa * b)
    one = K.arc_pose(*p, a + b, kappa * (a + b))
    assert two[:2] == pytest.approx(one[:2], abs=1e-9)
    assert two[2] == pytest.approx(one[2], abs=1e-12)


@given(length=st.floats(-10, 10), kappa=st.floats(-5, 5), x0=st.floats(-5, 5))
def test_mirror_curvature_mirrors_y_and_heading(length, kappa, x0):
    x1, y1, h1 = K.arc_pose(x0, 0.0, 0.0, length, kappa * length)
    x2, y2, h2 = K.arc_pose(x0, 0.0, 0.0, length, -kappa * length)
    assert x2 == pytest.approx(x1, abs=1e-12)
    assert y2 == pytest.approx(-y1, abs=1e-12)
    assert h2 == pytest.approx(-h1, abs=1e-12)


def test_agrees_with_a_fine_numerical_integration_of_the_unicycle():
    """x' = v cos h, y' = v sin h, h' = w integrated by an 8th-order Runge-Kutta."""
    for v, w, h0 in ((0.5, 0.8, 0.3), (1.2, -2.5, -2.0), (0.3, 1e-8, 1.0), (-0.4, 0.6, 0.0), (0.0, 1.5, 0.2)):
        T = 3.0
        sol = solve_ivp(lambda t, q, v=v, w=w: [v * math.cos(q[2]), v * math.sin(q[2]), w], (0.0, T), [1.0, -2.0, h0], method="DOP853", rtol=1e-12, atol=1e-13)
        x, y, h = K.arc_pose(1.0, -2.0, h0, v * T, w * T)
        assert (x, y, h) == pytest.approx(tuple(sol.y[:, -1]), abs=1e-9)


def test_turn_in_place_turns_without_moving_and_broadcasts_along_one_arc():
    assert K.arc_pose(1.0, 2.0, 0.5, 0.0, -1.2) == (1.0, 2.0, 0.5 - 1.2)
    s = np.linspace(0.0, 2.0, 9)
    x, y, h = K.arc_pose(0.0, 0.0, 0.0, s, 0.5 * s)  # poses along one arc of radius 2
    assert np.hypot(x, y - 2.0) == pytest.approx(np.full(9, 2.0), abs=1e-12)
    assert h == pytest.approx(0.5 * s)


def test_symbolic_inputs_build_the_same_expression():
    ca = pytest.importorskip("casadi")
    L = ca.SX.sym("L")
    f = ca.Function("f", [L], list(K.arc_pose(0.5, -1.0, 0.3, L, 0.7 * L)))
    for Lv in (0.0, 1e-6, 2.0):
        assert [float(v) for v in f(Lv)] == pytest.approx(list(K.arc_pose(0.5, -1.0, 0.3, Lv, 0.7 * Lv)), abs=1e-12)


def test_point_turn_curvature_is_infinite_signed_by_the_yaw_direction():
    B = 0.4
    wl, wr = K.point_turn_wheel_speeds(np.array([0.8, -0.8]), 0.1, B)
    k = K.commanded_curvature(wl, wr, B)
    assert k[0] == math.inf and k[1] == -math.inf
    # the limit of nearly point turns: 1/r_c grows without bound with the yaw's sign
    near = K.commanded_curvature(np.array([-1.0 + 1e-9]), np.array([1.0]), B)
    assert near[0] > 1e8
    # straight is 0, both wheels at rest is NaN (no motion, no curvature); the radius agrees
    assert float(K.commanded_curvature(2.0, 2.0, B)) == 0.0
    assert math.isnan(float(K.commanded_curvature(0.0, 0.0, B)))
    assert float(K.commanded_radius(wl, wr, B)[0]) == 0.0
    # an ordinary arc: the inverse of the commanded radius
    wl, wr = K.commanded_wheel_speeds(0.5, -1.5, 0.1, B)
    assert float(K.commanded_curvature(wl, wr, B)) == pytest.approx(-1 / 1.5, rel=1e-12)


def test_every_pose_integration_goes_through_arc_pose(monkeypatch):
    """Single source: the simulator, the planner's pieces, samples and edges, the Dubins
    propagation and the ground paths all call kinematics.arc_pose."""
    from skidsteer.model import simulate, simulate_loop
    from skidsteer.planner.search import arcs, arcs_pieces, dubins, local, local_costing
    from skidsteer.planner.routes import ground_path

    for mod in (simulate_loop, arcs_pieces, dubins, local_costing, ground_path):
        assert mod.arc_pose is K.arc_pose, mod.__name__
    calls: dict[str, int] = {}
    real = K.arc_pose

    def spy(name):
        def f(*a):
            calls[name] = calls.get(name, 0) + 1
            return real(*a)

        return f

    for mod in (simulate_loop, arcs_pieces, dubins, local_costing, ground_path, K):
        monkeypatch.setattr(mod, "arc_pose", spy(mod.__name__))
    from skidsteer.model.params import terrain, vehicle
    from skidsteer.planner.search.arcs_pieces import Piece, sample_pieces
    from skidsteer.planner.world.maps import map_from_dict

    K.integrate_pose(np.linspace(0, 1, 5), np.ones(5), np.ones(5))
    dubins.propagate((0.0, 0.0, 0.0), 1.0, 1.0)
    sample_pieces([Piece((1.0, 1.0, 0.0), 0.5, 1.0)])
    ground_path.from_pieces([1.0], [0.5], ["vinyl"], [0.0]).poses([0.5])
    m = map_from_dict({"bounds_m": [0, 0, 20, 20], "default_terrain": "vinyl"})
    lp = local.LocalPlanner(arcs.ArcModel(vehicle(), m), "energy")
    lp.connect((5.0, 5.0, 0.0), (8.0, 7.0, 1.0))
    prog = simulate_program()
    simulate.simulate(vehicle(), terrain("vinyl"), prog, dt=0.002)
    assert set(calls) == {"skidsteer.model.kinematics", "skidsteer.planner.search.dubins", "skidsteer.planner.search.arcs_pieces", "skidsteer.planner.routes.ground_path", "skidsteer.planner.search.local_costing", "skidsteer.model.simulate_loop"}


def simulate_program():
    from skidsteer.model.programs import Program, Segment

    return Program("arc", (Segment(0.5, 0.3, 1.0),), accel=1.0)


def test_a_ground_path_of_one_arc_lies_on_its_circle():
    """GroundPath poses are exact on constant curvature (a trapezoid rule is off by ~1e-7 m here)."""
    from skidsteer.planner.routes import ground_path as gp

    p = gp.from_pieces([math.pi], [0.5], "vinyl", 0.0, start=(1.0, 2.0, 0.3))
    s = np.linspace(0.0, p.length, 7)
    x, y, h = p.poses(s)
    cx, cy = 1.0 - 2.0 * math.sin(0.3), 2.0 + 2.0 * math.cos(0.3)  # centre: radius 2 to the left
    assert np.hypot(x - cx, y - cy) == pytest.approx(np.full(7, 2.0), abs=1e-12)
    assert h == pytest.approx(0.3 + 0.5 * s, abs=1e-12)
