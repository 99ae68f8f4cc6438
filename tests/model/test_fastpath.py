"""The fast path (``model.fastpath``): tabulated patch friction against the exact quadrature."""

import numpy as np
import pytest
from skidsteer.model.dynamics import resistance_torques
from skidsteer.model.fastpath import FastModel
from skidsteer.model.steady import steady_state


@pytest.fixture(scope="module")
def fast(p3at, vinyl):
    return FastModel.build(p3at, vinyl)


def test_fast_path_within_half_a_percent_over_the_envelope(p3at, vinyl, fast):
    assert fast.max_rel_error < 5e-3
    # independent check on a fresh grid: all radii both ways, reversing, point turns, grades
    rc = np.concatenate([10 ** np.linspace(-1.5, 5, 200), -(10 ** np.linspace(-1.5, 5, 200))])
    v = np.linspace(-0.93, 0.93, 7)
    V, RC, TH = np.meshgrid(v[v != 0], rc, [-0.2, 0.0, 0.25], indexing="ij")
    exact = steady_state(p3at, vinyl, V.ravel(), RC.ravel(), pitch=TH.ravel())
    arc = fast.arc(V.ravel(), 1 / RC.ravel(), TH.ravel())
    scale = 0.01 * np.max(np.abs(exact.right.tau))
    for e, f in ((exact.left, (arc.left.tau, arc.left.i, arc.left.P)), (exact.right, (arc.right.tau, arc.right.i, arc.right.P))):
        assert np.max(np.abs(f[0] - e.tau) / np.maximum(np.abs(e.tau), scale)) < 5e-3
    assert np.max(np.abs(arc.right.P - exact.right.P)) < 0.01  # W


def test_fast_scalar_call_equals_vector_call(fast):
    for v, k, th in [(0.7, 1 / 1.2, 0.0), (0.3, -2.0, 0.1), (0.5, 0.0, -0.05), (-0.4, 0.7, 0.0), (0.0, 0.0, 0.0)]:
        s = fast.arc_scalar(v, k, th)
        a = fast.arc(v, k, th)
        assert s == pytest.approx((a.left.P, a.right.P, a.left.i, a.right.i, a.left.U, a.right.U), rel=1e-12, abs=1e-12)


def test_fast_path_coulomb_and_straight_line(p3at, vinyl):
    fc = FastModel.build(p3at, vinyl, law="coulomb")
    assert fc.max_rel_error < 1e-9
    w = np.array([3.0])
    assert fc.resistance(w, w)[0][0] == pytest.approx(resistance_torques(w, w, p3at, vinyl)[0][0], rel=1e-12)


def test_arc_power_holds_left_and_right_motor_states(p3at, vinyl):
    from skidsteer.model.fastpath import FastModel
    from skidsteer.model.power import MotorState

    fast = FastModel.build(p3at, vinyl, check_points=0)
    a = fast.arc(np.array([0.3, 0.6]), np.array([1.0, -0.5]))
    assert isinstance(a.left, MotorState) and a.left.i is a.left.i and a.right.P is a.right.P and a.left.U is a.left.U
    # P = U i (eq 40) on both sides, and a CW arc mirrors the CCW one with the sides swapped
    np.testing.assert_allclose(a.left.P, a.left.U * a.left.i, rtol=1e-12)
    b = fast.arc(np.array([0.3, 0.6]), np.array([-1.0, 0.5]))
    np.testing.assert_allclose(b.left.P, a.right.P, rtol=1e-9)
    np.testing.assert_allclose(b.right.tau, a.left.tau, rtol=1e-9)
