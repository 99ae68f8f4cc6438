"""The limits as objects (``limits_of``): each limit's rules agree with one another and with
the motor model: its affine speed rows are the motor's values at that speed, its NLP bounds
admit exactly what its ``required`` allows, the total binds only below the sum of the
per-motor limits, and the checks at rest, the vectorised test and the violations agree."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model import power as PW
from skidsteer.model.limits import check_limits, limits_of, speed_interval, within_limits

VEH = P.vehicle("pioneer3at")
RNG = np.random.default_rng(7)


def _veh(**kw):
    return dataclasses.replace(VEH, **kw)


@pytest.mark.parametrize("regen", [False, True])
def test_each_speed_row_is_the_motor_models_value_at_that_speed(regen):
    veh = _veh(recover_regen=regen, i_max=4.0, P_total_max=80.0)
    w1 = (RNG.uniform(-12, 12, 50), RNG.uniform(-12, 12, 50))  # wheel speeds per m/s [rad/m]
    tau = (RNG.uniform(-3, 3, 50), RNG.uniform(-3, 3, 50))
    v = 0.37
    st = [PW.motor_state(t, w * v, veh) for w, t in zip(w1, tau)]
    value = {"power": lambda s: s.P, "voltage": lambda s: s.U, "current": lambda s: s.i, "speed": lambda s: s.omega}
    total = PW.total_power(st[0].P, st[1].P, veh)
    for r in limits_of(veh).speed_rows(w1, tau, veh):
        got = r.a * v + r.c
        if r.motor == "both":  # each row a lower bound of the drawn total, one of them equal to it
            assert np.all(got <= total + 1e-9)
            continue
        x = value[r.quantity](st[0 if r.motor == "left" else 1])
        np.testing.assert_allclose(np.abs(got), np.abs(x), rtol=1e-12, atol=1e-12)
    tot_rows = [r.a * v + r.c for r in limits_of(veh).speed_rows(w1, tau, veh) if r.motor == "both"]
    # sigma(P_l) + sigma(P_r) = max(0, P_l, P_r, P_l + P_r); with recovery the sum alone
    drawn = np.max(tot_rows, axis=0) if regen else np.maximum(np.max(tot_rows, axis=0), 0.0)
    assert len(tot_rows) == (1 if regen else 3)
    np.testing.assert_allclose(drawn, total, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("regen", [False, True])
def test_nlp_bounds_admit_exactly_what_the_limit_allows(regen):
    lims = limits_of(_veh(recover_regen=regen, i_max=4.0))
    x = RNG.uniform(-80, 80, 2000)
    for lim in lims.per_motor:
        st = PW.MotorState(tau=x, omega=x, i=x, U=x, E=x, P=x, P_m=x, P_e=x)
        lo, hi = lim.bounds()
        np.testing.assert_array_equal((x >= lo) & (x <= hi), lim.required(st) <= lim.limit)
    assert lims.power.bounds()[0] == (-VEH.P_max if regen else -np.inf)


def test_the_total_binds_only_below_the_sum_of_the_motors_limits():
    assert not limits_of(_veh(P_total_max=2 * VEH.P_max)).total.binding
    assert not limits_of(_veh(P_total_max=np.inf)).total.binding
    assert limits_of(_veh(P_total_max=1.9 * VEH.P_max)).total.binding
    # redundant: the speed interval is the one without any vehicle limit
    w1, tau = (np.linspace(1, 12, 30), np.linspace(12, 1, 30)), (np.full(30, 1.5), np.full(30, 2.0))
    a = speed_interval(_veh(P_total_max=2 * VEH.P_max), *w1, *tau)
    b = speed_interval(_veh(P_total_max=np.inf), *w1, *tau)
    np.testing.assert_array_equal(a[1], b[1])
    # binding: at the upper end the drawn total is at the limit where the total sets it
    veh = _veh(P_total_max=60.0, U_max=np.inf, v_max=np.inf)
    lo, hi, _, by = speed_interval(veh, *w1, *tau, explain=True)
    sel = by == "both total-power"
    assert sel.any()
    drawn = PW.total_power(PW.motor_power(tau[0], w1[0] * hi, veh), PW.motor_power(tau[1], w1[1] * hi, veh), veh)
    np.testing.assert_allclose(drawn[sel], 60.0, rtol=1e-12)


def test_at_rest_names_the_limits_no_speed_can_meet():
    veh = _veh(i_max=3.0)
    k = veh.motor_constant
    # left: 3.5 A (over i_max; copper 0.74 * 3.5^2 = 9 W is within P_max); right: 1 A
    v = limits_of(veh).at_rest((np.array([1.0, 3.5]) * k, np.array([1.0, 1.0]) * k), veh, np.array([0.2, 0.7]))
    assert [(x.motor, x.quantity, x.at) for x in v] == [("left", "current", 0.7)]
    assert v[0].required == pytest.approx(3.5) and v[0].limit == 3.0
    # 10 A: copper power 74 W over P_max, R_e i = 7.4 V within U_max
    v = limits_of(VEH).at_rest((np.array([10.0]) * k, np.array([0.0])), VEH, np.array([1.0]))
    assert [(x.motor, x.quantity) for x in v] == [("left", "power")]
    assert v[0].required == pytest.approx(VEH.R_e * 100.0)


@pytest.mark.parametrize("regen", [False, True])
def test_within_limits_is_no_violation(regen):
    veh = _veh(recover_regen=regen, i_max=4.0, P_total_max=80.0)
    tau, w = RNG.uniform(-4, 4, (2, 3000)), RNG.uniform(-10, 10, (2, 3000))
    left, right = PW.motor_state(tau[0], w[0], veh), PW.motor_state(tau[1], w[1], veh)
    ok = within_limits(left, right, veh)
    assert 0 < ok.sum() < ok.size
    bad = np.zeros(ok.size, bool)
    for k in range(ok.size):  # each sample on its own: any violation at all
        one = [PW.motor_state(tau[j][k:k + 1], w[j][k:k + 1], veh) for j in (0, 1)]
        bad[k] = bool(check_limits(one[0], one[1], veh, rtol=0.0))
    np.testing.assert_array_equal(ok, ~bad)
