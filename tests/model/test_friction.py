"""The shear-displacement integral against physics: the chapter's own formulas evaluated
independently, symmetries, limits (straight line, large radius, wheel at rest, reversing),
Coulomb's radius independence and quadrature convergence."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skidsteer.model.dynamics import Contact, patch_area, resistance_torques
from skidsteer.model.friction import DEFAULT_QUADRATURE, FINE_QUADRATURE, Quadrature, sliding_friction_side
from skidsteer.model.kinematics import commanded_wheel_speeds
from skidsteer.model.params import G
from chapter_reference import chapter_patch_friction


def _side(wl, wr, side, veh, ter, law="exponential", q=DEFAULT_QUADRATURE):
    p = veh.m * G / 4 / patch_area(veh)
    return sliding_friction_side(
        np.atleast_1d(wl), np.atleast_1d(wr), side, r=veh.r, B=veh.B, b=veh.b, L=veh.L, C=veh.C,
        alpha=ter.alpha, mu=ter.mu, K=ter.K, p_front=p, p_rear=p, law=law, quadrature=q,
    )


def chapter_friction(wl, wr, side, veh, ter):
    """Eqs (10)-(19), (22) exactly as printed (explicit R, arctan angles), by adaptive
    cubature: an evaluation independent of the project's closed form and quadrature (the
    chapter's even load: one pressure on both patches)."""
    p = veh.m * G / 4 / patch_area(veh)
    return chapter_patch_friction(wl, wr, side, veh, ter, p, p)


@pytest.mark.parametrize("rc", [0.6, 1.0, 3.0, 12.0, 100.0])
def test_matches_the_chapter_equations_evaluated_independently(p3at, vinyl, rc):
    wl, wr = commanded_wheel_speeds(0.3, rc, p3at.r, p3at.B)
    for side in (-1, 1):
        ref = chapter_friction(wl, wr, side, p3at, vinyl)
        ours = _side(wl, wr, side, p3at, vinyl, q=FINE_QUADRATURE)[0]
        assert ours == pytest.approx(ref, rel=2e-4, abs=1e-6)
        # and the default rule is within 0.1 % of it
        assert _side(wl, wr, side, p3at, vinyl)[0] == pytest.approx(ref, rel=1e-3, abs=1e-3 * abs(ref) + 1e-6)


def test_signs_outer_resists_inner_is_dragged(p3at, vinyl):
    wl, wr = commanded_wheel_speeds(0.2, 2.0, p3at.r, p3at.B)  # CCW: left inner, right outer
    assert _side(wl, wr, +1, p3at, vinyl)[0] > 0  # outer tread slips back: friction resists
    assert _side(wl, wr, -1, p3at, vinyl)[0] < 0  # inner tread skids forward: friction drives


@settings(max_examples=60, deadline=None)
@given(v=st.floats(0.01, 1.0), rc=st.floats(0.01, 1e5), pitch=st.floats(-0.4, 0.4), law=st.sampled_from(["exponential", "coulomb"]))
def test_mirror_symmetry_cw_equals_ccw_with_sides_swapped(p3at, vinyl, v, rc, pitch, law):
    wl, wr = commanded_wheel_speeds(v, rc, p3at.r, p3at.B)
    ccw = resistance_torques(np.array([wl]), np.array([wr]), p3at, vinyl, contact=Contact(pitch=pitch, law=law))
    cw = resistance_torques(np.array([wr]), np.array([wl]), p3at, vinyl, contact=Contact(pitch=pitch, law=law))
    assert cw[0][0] == pytest.approx(ccw[1][0], rel=1e-12, abs=1e-12)
    assert cw[1][0] == pytest.approx(ccw[0][0], rel=1e-12, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(wl=st.floats(-10, 10), wr=st.floats(-10, 10))
def test_driving_backwards_reverses_every_torque(p3at, vinyl, wl, wr):
    # (omega_l, omega_r) -> (-omega_l, -omega_r): the front and rear patches swap roles
    f = resistance_torques(np.array([wl]), np.array([wr]), p3at, vinyl)
    b = resistance_torques(np.array([-wl]), np.array([-wr]), p3at, vinyl)
    assert b[0][0] == pytest.approx(-f[0][0], rel=1e-9, abs=1e-12)
    assert b[1][0] == pytest.approx(-f[1][0], rel=1e-9, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(wl=st.floats(-10, 10), wr=st.floats(-10, 10), lam=st.floats(0.01, 100))
def test_friction_depends_on_radius_not_speed(p3at, vinyl, wl, wr, lam):
    if abs(wl) + abs(wr) < 1e-3:
        return
    for side in (-1, 1):
        a = _side(wl, wr, side, p3at, vinyl)[0]
        b = _side(lam * wl, lam * wr, side, p3at, vinyl)[0]
        assert b == pytest.approx(a, rel=1e-9, abs=1e-12)


def test_straight_line_has_no_sliding_friction(p3at, vinyl):
    for w in (0.5, 3.0, -2.0):
        for law in ("exponential", "coulomb"):
            assert _side(w, w, 1, p3at, vinyl, law)[0] == 0.0
            assert _side(w, w, -1, p3at, vinyl, law)[0] == 0.0
    # only rolling resistance remains, opposing the motion
    tl, tr = resistance_torques(np.array([2.0]), np.array([2.0]), p3at, vinyl)
    assert tl[0] == tr[0] == pytest.approx(p3at.r * vinyl.c_rr * p3at.m * G / 2, rel=1e-12)


def test_large_radius_limit_without_loss_of_digits(p3at, vinyl):
    # Near straight motion F is linear in the wheel-speed difference (the curvature): F/delta
    # must converge to a constant, to the last digits, down to differences where the chapter's
    # R*(cos(phi) - 1) would have cancelled to nothing. delta = 2**-k keeps the inputs exact.
    k = np.arange(10, 50, 5)
    delta = 2.0 ** -k
    wl, wr = np.ones_like(delta), 1.0 + delta  # R = alpha*B/2*(2 + delta)/delta, up to ~1e15 m
    for side in (-1, 1):
        slope = _side(wl, wr, side, p3at, vinyl) / delta
        assert np.all(np.isfinite(slope)) and abs(slope[-1]) > 0
        # O(delta) linearisation error from k = 25 on; beyond k = 35 agreement to 1e-9
        assert slope[3:] == pytest.approx(np.full(slope.size - 3, slope[-1]), rel=1e-6)
        assert slope[5:] == pytest.approx(np.full(slope.size - 5, slope[-1]), rel=1e-9)
    # the inner and outer sides are equal and opposite in that limit
    a = _side(wl, wr, 1, p3at, vinyl)[-1]
    b = _side(wl, wr, -1, p3at, vinyl)[-1]
    assert a == pytest.approx(-b, rel=1e-9)


def test_coulomb_torque_is_independent_of_radius(p3at, vinyl):
    radii = 10.0 ** np.linspace(-0.6, 8, 50)
    wl, wr = commanded_wheel_speeds(0.2, radii, p3at.r, p3at.B)
    tl, tr = resistance_torques(wl, wr, p3at, vinyl, contact=Contact(law="coulomb"))
    # whenever the inner wheel turns forward (r_c > B/2) the sliding direction field is fixed
    assert np.ptp(tl) < 1e-9 and np.ptp(tr) < 1e-9
    # and the exponential law tends to Coulomb as the shear displacement grows (K -> 0)
    from dataclasses import replace

    stiff = replace(vinyl, K=1e-9)
    el, er = resistance_torques(wl[:5], wr[:5], p3at, stiff)
    assert el == pytest.approx(tl[:5], rel=1e-4)
    assert er == pytest.approx(tr[:5], rel=1e-4)


def test_wheel_at_rest_is_fully_developed_and_continuous(p3at, vinyl):
    # inner wheel at rest: r_c = B/2 exactly; its treads never leave the patch
    wl, wr = 0.0, 5.0
    at_rest = _side(wl, wr, -1, p3at, vinyl)[0]
    coulomb = _side(wl, wr, -1, p3at, vinyl, "coulomb")[0]
    assert at_rest == pytest.approx(coulomb, rel=1e-12)
    # approaching rest from either side gives the same limit
    for eps in (1e-4, -1e-4):
        assert _side(eps, wr, -1, p3at, vinyl)[0] == pytest.approx(at_rest, rel=2e-3)
    # both wheels at rest: no sliding, no friction (static friction is not determined)
    assert _side(0.0, 0.0, 1, p3at, vinyl)[0] == 0.0


def test_point_turn_is_antisymmetric(p3at, vinyl):
    tl, tr = resistance_torques(np.array([-3.0]), np.array([3.0]), p3at, vinyl)
    assert tl[0] == pytest.approx(-tr[0], rel=1e-12)
    assert tr[0] > 0


def test_quadrature_converges_over_the_envelope(p3at, vinyl):
    rc = np.concatenate([10 ** np.linspace(-2, 5, 300), -(10 ** np.linspace(-2, 5, 300)), [0.0]])
    v = np.where(rc == 0, 0.0, 0.5)
    wl, wr = commanded_wheel_speeds(v, np.where(rc == 0, np.inf, rc), p3at.r, p3at.B)
    wl = np.append(wl, [-2.0, 0.0, 1.0])
    wr = np.append(wr, [2.0, 3.0, -0.5])
    finer = resistance_torques(wl, wr, p3at, vinyl, contact=Contact(quadrature=Quadrature(nx=20, ny=320)))
    fine = resistance_torques(wl, wr, p3at, vinyl, contact=Contact(quadrature=FINE_QUADRATURE))
    default = resistance_torques(wl, wr, p3at, vinyl)
    scale = max(np.max(np.abs(finer[0])), np.max(np.abs(finer[1])))
    for k in (0, 1):
        floor = 0.05 * scale  # relative error, except near the inner torque's zero crossing
        assert np.max(np.abs(fine[k] - finer[k]) / np.maximum(np.abs(finer[k]), floor)) < 1e-4
        assert np.max(np.abs(default[k] - finer[k]) / np.maximum(np.abs(finer[k]), floor)) < 1e-3


@settings(max_examples=60, deadline=None)
@given(
    mu=st.floats(0.05, 1.2),
    K=st.floats(1e-4, 0.05),
    dalpha=st.floats(0.01, 2.0),
    v=st.floats(0.05, 1.0),
    rc=st.floats(0.05, 1e4),
    sign=st.sampled_from([-1.0, 1.0]),
)
def test_terrain_properties_bounded_by_coulomb_and_monotone_in_K(p3at, vinyl, mu, K, dalpha, v, rc, sign):
    from dataclasses import replace

    # with each tread ICR outside its patch (alpha > 1 + b/B) the sliding direction has one
    # sign over a patch, so the developing shear stress can never exceed Coulomb's p*mu
    ter = replace(vinyl, mu=mu, K=K, alpha=1.0 + p3at.b / p3at.B + dalpha)
    wl, wr = commanded_wheel_speeds(v, sign * rc, p3at.r, p3at.B)
    for side in (-1, 1):
        exp_ = _side(wl, wr, side, p3at, ter)[0]
        coul = _side(wl, wr, side, p3at, ter, "coulomb")[0]
        assert abs(exp_) <= abs(coul) * (1 + 1e-12) + 1e-12
        assert exp_ * coul >= 0  # same direction
        # a stiffer shear response (smaller K) develops more friction
        softer = _side(wl, wr, side, p3at, replace(ter, K=2 * K))[0]
        assert abs(softer) <= abs(exp_) * (1 + 1e-12) + 1e-12
        # friction scales with mu exactly
        assert _side(wl, wr, side, p3at, replace(ter, mu=2 * mu))[0] == pytest.approx(2 * exp_, rel=1e-12, abs=1e-14)


def test_shear_field_reuses_displacements_for_any_K(p3at, vinyl):
    # the K-free displacement field gives, for every K, the same per-patch friction as the
    # full integral (what fits over logs rely on when they vary K)
    from skidsteer.model.friction import shear_field

    rng = np.random.default_rng(3)
    th = rng.uniform(-math.pi, math.pi, 700)  # forward, reversing, point turns, mixed blocks
    wl, wr = 2.0 * np.cos(th), 2.0 * np.sin(th)
    geo = dict(r=p3at.r, B=p3at.B, b=p3at.b, L=p3at.L, C=p3at.C, alpha=vinyl.alpha)
    for side in (-1, 1):
        field = shear_field(wl, wr, side, **geo)
        for K in (1e-4, vinyl.K, 0.02):
            front, rear = field.patch_friction(K)
            ref_f = sliding_friction_side(wl, wr, side, mu=1.0, K=K, p_front=1.0, p_rear=0.0, **geo)
            ref_r = sliding_friction_side(wl, wr, side, mu=1.0, K=K, p_front=0.0, p_rear=1.0, **geo)
            assert front == pytest.approx(ref_f, rel=1e-12, abs=1e-15)
            assert rear == pytest.approx(ref_r, rel=1e-12, abs=1e-15)
