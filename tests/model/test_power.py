import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skidsteer.model import power as pw
from skidsteer.model.chapter import characteristics, inner_transition_radii
from skidsteer.model.steady import steady_state


@given(tau=st.floats(-20, 20), omega=st.floats(-20, 20))
def test_power_identity_U_i_is_mechanical_plus_electrical(p3at, tau, omega):
    s = pw.motor_state(tau, omega, p3at)
    assert s.U * s.i == pytest.approx(s.P_m + s.P_e, rel=1e-12, abs=1e-9)
    assert s.U == pytest.approx(s.E + p3at.R_e * s.i, rel=1e-12, abs=1e-12)
    # torque from current (36) inverts current from torque (37)
    assert pw.torque_from_current(s.i, p3at) == pytest.approx(tau, rel=1e-12, abs=1e-12)
    # E i is exactly the mechanical power the drive delivers, tau omega / eta
    assert s.E * s.i == pytest.approx(tau * omega / p3at.eta, rel=1e-12, abs=1e-9)


def test_sigma_and_regen_flag(p3at):
    assert pw.total_power(np.array([-5.0]), np.array([20.0]), p3at)[0] == 20.0
    regen = replace(p3at, recover_regen=True)
    assert pw.total_power(np.array([-5.0]), np.array([20.0]), regen)[0] == 15.0
    assert pw.sigma(np.array([-1.0, 0.0, 2.0])).tolist() == [0.0, 0.0, 2.0]


def test_outer_motor_always_consumes(p3at, vinyl):
    st_ = steady_state(p3at, vinyl, 0.2, 10 ** np.linspace(-0.7, 4, 48))
    assert np.all(st_.right.tau > 0) and np.all(st_.right.i > 0) and np.all(st_.right.U > 0) and np.all(st_.right.P > 0)


def test_inner_motor_three_regimes(p3at, vinyl):
    # chapter section 4.1 at 0.2 m/s: consumes above r_upper (51), generates between (53),
    # consumes again below r_lower with both current and voltage reversed (55)
    r_lo, r_hi = inner_transition_radii(p3at, vinyl)
    assert 0.5 < r_lo < r_hi < 50
    cases = {
        "case1": (r_hi * 3, dict(tau=1, i=1, U=1, P=1)),
        "case2": (math.sqrt(r_lo * r_hi), dict(tau=-1, i=-1, U=1, P=-1)),
        "case3": (0.25, dict(tau=-1, i=-1, U=-1, P=1)),
    }
    for name, (rc, signs) in cases.items():
        s = steady_state(p3at, vinyl, 0.2, rc).left
        assert s.omega[0] > 0, name  # the inner wheel still turns forward
        for q, sg in signs.items():
            assert np.sign(getattr(s, q)[0]) == sg, (name, q)
    reg = pw.regime(*(np.array([steady_state(p3at, vinyl, 0.2, cases[c][0]).left.__dict__[k][0] for c in cases]) for k in ("P", "tau", "omega")))
    assert reg.tolist() == ["consuming", "generating", "consuming-braking"]


def test_transition_radii_are_where_the_power_changes_sign(p3at, vinyl):
    r_lo, r_hi = inner_transition_radii(p3at, vinyl)
    for r in (r_lo, r_hi):
        assert abs(steady_state(p3at, vinyl, 0.2, r).left.P[0]) < 1e-6
        assert np.sign(steady_state(p3at, vinyl, 0.2, r * 0.98).left.P[0]) != np.sign(steady_state(p3at, vinyl, 0.2, r * 1.02).left.P[0])


def test_the_chapters_published_numbers(p3at, vinyl):
    ch = characteristics(p3at, vinyl)
    # r_upper ~ 10^1.1 m within 0.1 decade
    assert abs(math.log10(ch.r_upper_m) - 1.1) <= 0.1
    # r_lower ~ 10^0 m: see test_the_chapters_lower_transition_radius (a recorded miss)
    assert ch.outer_large_exponential_w == pytest.approx(3.0, rel=0.10)
    assert ch.outer_large_coulomb_w == pytest.approx(35.0, rel=0.10)
    assert ch.arc_outer_w == pytest.approx(58.0, rel=0.10)
    assert ch.arc_total_w == pytest.approx(58.0, rel=0.10)
    # the chapter's point: one motor over its 51 W although the total is far below 102 W
    assert ch.arc_outer_w > p3at.P_max and ch.arc_total_w < p3at.total_power_limit and not ch.arc_feasible


@pytest.mark.xfail(strict=True, reason="measured: r_lower = 10^0.133 m, 0.133 decade from the chapter's 10^0 m (see scenarios/CALIBRATION.md)")
def test_the_chapters_lower_transition_radius(p3at, vinyl):
    """The chapter (section 4.2): r_lower ~ 10^0 m, on its simulation grid of 0.1 decade."""
    ch = characteristics(p3at, vinyl)
    assert abs(math.log10(ch.r_lower_m) - 0.0) <= 0.1


def test_chapter_arc_violations_name_the_outer_motor(p3at, vinyl):
    for rc, motor in ((1.2, "right"), (-1.2, "left")):
        v = steady_state(p3at, vinyl, 0.7, rc).violations(0)
        power = [x for x in v if x.quantity == "power"]
        assert len(power) == 1 and power[0].motor == motor and power[0].role == "outer"
        assert power[0].required > power[0].limit == 51.0
        assert not any(x.quantity == "total-power" for x in v)
    # a slower arc at the same radius is fine
    assert steady_state(p3at, vinyl, 0.4, 1.2).violations(0) == []


def test_mechanical_share_dominates_at_large_radius_electrical_at_small(p3at, vinyl):
    # chapter Fig. 12
    big = steady_state(p3at, vinyl, 0.2, 1e3)
    small = steady_state(p3at, vinyl, 0.2, 0.3)
    mech = lambda s: (s.left.P_m + s.right.P_m)[0]
    elec = lambda s: (s.left.P_e + s.right.P_e)[0]
    assert mech(big) > elec(big)
    assert elec(small) > mech(small)
