"""One source of truth: numpy and CasADi evaluate the same functions (``model.backend``)."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from skidsteer.model import power as pw
from skidsteer.model.backend import (
    backend_of,
    casadi_backend,
    is_symbolic,
    safe_div,
    sinc,
)
from skidsteer.model.dynamics import Contact, inverse_dynamics, resistance_torques
from skidsteer.model.steady import steady_state


@pytest.fixture(scope="module")
def casadi_model(p3at, vinyl):
    wl, wr, al, ar, th = (ca.SX.sym(n) for n in ("wl", "wr", "al", "ar", "th"))
    tl, tr = inverse_dynamics(wl, wr, al, ar, p3at, vinyl, contact=Contact(pitch=th))
    Pl, Pr = pw.motor_power(tl, wl, p3at), pw.motor_power(tr, wr, p3at)
    cl, cr = resistance_torques(wl, wr, p3at, vinyl, contact=Contact(law="coulomb"))
    return ca.Function("m", [wl, wr, al, ar, th], [tl, tr, Pl, Pr, cl, cr])


@settings(max_examples=80, deadline=None)
@given(wl=st.floats(-9, 9), wr=st.floats(-9, 9), al=st.floats(-3, 3), ar=st.floats(-3, 3), th=st.floats(-0.4, 0.4))
def test_numpy_and_casadi_agree(p3at, vinyl, casadi_model, wl, wr, al, ar, th):
    out = [float(x) for x in casadi_model(wl, wr, al, ar, th)]
    tl, tr = inverse_dynamics(np.array([wl]), np.array([wr]), al, ar, p3at, vinyl, contact=Contact(pitch=th))
    cl, cr = resistance_torques(np.array([wl]), np.array([wr]), p3at, vinyl, contact=Contact(law="coulomb"))
    ref = [tl[0], tr[0], pw.motor_power(tl, wl, p3at)[0], pw.motor_power(tr, wr, p3at)[0], cl[0], cr[0]]
    for a, b in zip(out, ref):
        assert a == pytest.approx(b, rel=1e-9, abs=1e-9)


def test_casadi_gradient_matches_finite_differences(p3at, vinyl, casadi_model):
    wl, wr = ca.SX.sym("wl"), ca.SX.sym("wr")
    tl, tr = resistance_torques(wl, wr, p3at, vinyl)
    J = ca.Function("J", [wl, wr], [ca.jacobian(ca.vertcat(tl, tr), ca.vertcat(wl, wr))])
    x = np.array([2.0, 5.0])
    h = 1e-6
    f = lambda z: np.array(resistance_torques(z[:1], z[1:], p3at, vinyl)).ravel()
    fd = np.column_stack([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(2)])
    assert np.array(J(*x)) == pytest.approx(fd, rel=1e-5, abs=1e-7)


@pytest.mark.parametrize("sym", ["SX", "MX"])
def test_steady_state_builds_casadi_expressions(p3at, vinyl, sym):
    """``steady_state`` on CasADi symbols: the expression evaluated at numbers is the numpy
    result, and its gradient matches central finite differences of the numpy result."""
    ca = pytest.importorskip("casadi")

    X = getattr(ca, sym)
    v, r, th = X.sym("v"), X.sym("r"), X.sym("th")
    st = steady_state(p3at, vinyl, v, r, pitch=th)
    outs = [st.left.tau, st.right.tau, st.left.i, st.right.U, st.left.P, st.right.P, st.P_total, st.yaw_rate, st.actual_radius]
    x = ca.vertcat(v, r, th)
    f = ca.Function("f", [x], [ca.vertcat(*outs)])
    jac = ca.Function("j", [x], [ca.jacobian(ca.vertcat(*outs), x)])

    def num(pt):
        n = steady_state(p3at, vinyl, pt[0], pt[1], pitch=pt[2])
        return np.array([float(np.asarray(a).ravel()[0]) for a in
                         (n.left.tau, n.right.tau, n.left.i, n.right.U, n.left.P, n.right.P, n.P_total, n.yaw_rate, n.actual_radius)])

    for pt in ([0.5, 1.2, 0.05], [0.3, -0.7, -0.1], [0.8, 4.0, 0.0]):
        np.testing.assert_allclose(np.asarray(f(pt)).ravel(), num(pt), rtol=1e-9, atol=1e-9)
        J = np.asarray(jac(pt))
        for k in range(3):
            h = 1e-6 * max(1.0, abs(pt[k]))
            up, dn = list(pt), list(pt)
            up[k] += h
            dn[k] -= h
            fd = (num(up) - num(dn)) / (2 * h)
            np.testing.assert_allclose(J[:, k], fd, rtol=1e-5, atol=1e-6)
    # straight (radius inf) with a symbolic speed: finite, and the two sides equal
    s2 = steady_state(p3at, vinyl, v, np.inf)
    g = ca.Function("g", [v], [s2.left.tau, s2.right.tau, s2.P_total])
    tl, tr, P = (float(a) for a in g(0.6))
    assert tl == tr and math.isfinite(P)
    assert P == pytest.approx(float(steady_state(p3at, vinyl, 0.6, np.inf).P_total[0]), rel=1e-12)


def test_steady_state_refuses_casadi_vectors(p3at, vinyl):
    ca = pytest.importorskip("casadi")
    from skidsteer.model.errors import InputError

    with pytest.raises(InputError, match="scalar"):
        steady_state(p3at, vinyl, ca.SX.sym("v", 3), 1.0)


def test_turn_in_place_builds_casadi_expressions(p3at, vinyl):
    ca = pytest.importorskip("casadi")
    from skidsteer.model.steady import turn_in_place

    w = ca.SX.sym("w")
    st = turn_in_place(p3at, vinyl, w, pitch=0.05)
    f = ca.Function("f", [w], [st.left.tau, st.right.P, st.P_total])
    for rate in (0.5, -1.2):
        n = turn_in_place(p3at, vinyl, rate, pitch=0.05)
        got = [float(a) for a in f(rate)]
        np.testing.assert_allclose(got, [n.left.tau[0], n.right.P[0], n.P_total[0]], rtol=1e-9)


def test_sinc_is_one_at_zero_and_agrees_between_backends():
    xp_np, xp_ca = backend_of(0.0), casadi_backend()
    z = np.array([0.0, 1e-9, 0.3, -2.0, 10.0])
    expect = np.array([1.0, 1.0, math.sin(0.3) / 0.3, math.sin(-2.0) / -2.0, math.sin(10.0) / 10.0])
    assert np.allclose(sinc(xp_np, z), expect, rtol=1e-12, atol=1e-15)
    s = ca.SX.sym("z")
    f = ca.Function("f", [s], [sinc(xp_ca, s)])
    assert [float(f(x)) for x in z] == pytest.approx(expect.tolist(), rel=1e-9, abs=1e-12)


def test_safe_div_fills_where_the_denominator_vanishes():
    xp = backend_of(0.0)
    out = safe_div(xp, np.array([1.0, 2.0, 3.0]), np.array([2.0, 0.0, -1.0]), fill=7.0)
    assert out.tolist() == [0.5, 7.0, -3.0]
    assert not is_symbolic(out) and is_symbolic(ca.SX.sym("x"))
