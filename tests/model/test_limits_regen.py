"""Regenerated-power and whole-vehicle power limits, and the worst sample a violation report
names, against values computed here from the chapter's equations.

A drive that recovers power (``recover_regen = true``) must also *take* the generated power
back, so ``|P| <= P_max`` (not only ``P <= P_max``). On the chapter's robot the total limit
102 W equals 2 x 51 W and can never be the active one, so these tests use variant vehicles:
a regenerating one with a low P_max, and one with ``P_total_max = 1.3 P_max``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.limits import check_limits
from skidsteer.model.power import motor_state
from chapter_reference import straight_power

VEH = P.vehicle("pioneer3at")
TER = P.terrain("vinyl")
REGEN = dataclasses.replace(VEH, recover_regen=True, P_max=20.0, P_total_max=None)
TOTAL = dataclasses.replace(VEH, P_total_max=1.3 * VEH.P_max)


def test_the_reference_state_generates_31_W():
    # a steep downhill (-0.4 rad) at 0.9 m/s: each motor returns about 30 W into a 20 W drive
    P_side = straight_power(REGEN, TER, 0.9, -0.4)
    assert -33 < P_side < -27


def test_generated_power_beyond_p_max_is_a_violation_when_recovered():
    v, pitch = 0.9, -0.4
    P_side = straight_power(REGEN, TER, v, pitch)
    st = motor_state(np.array([-1.0]), np.array([v / REGEN.r]), REGEN)
    st = dataclasses.replace(st, P=np.array([P_side]))
    viol = check_limits(st, st, REGEN)
    power = [x for x in viol if x.quantity == "power"]
    assert {x.motor for x in power} == {"left", "right"}
    for x in power:
        assert x.required == pytest.approx(abs(P_side), rel=1e-12)
        assert x.limit == 20.0
    # the same state without recovery: the generated power is dropped (sigma), no violation
    assert not [x for x in check_limits(st, st, dataclasses.replace(REGEN, recover_regen=False)) if x.quantity == "power"]


def test_generated_power_within_p_max_is_feasible():
    st = motor_state(np.array([-1.0]), np.array([5.0]), REGEN)
    st = dataclasses.replace(st, P=np.array([-19.0]))
    assert not [x for x in check_limits(st, st, REGEN) if x.quantity == "power"]


def test_total_power_limit_is_active_below_each_motors_limit():
    # each side below P_max: the total 1.2 P_max is within 1.3 P_max, 1.4 P_max is not
    for frac, expect in ((0.6, False), (0.7, True)):
        st = motor_state(np.array([1.0]), np.array([5.0]), TOTAL)
        st = dataclasses.replace(st, P=np.array([frac * TOTAL.P_max]))
        viol = check_limits(st, st, TOTAL)
        assert not [x for x in viol if x.quantity == "power"]
        tot = [x for x in viol if x.quantity == "total-power"]
        assert bool(tot) is expect
        if expect:
            assert tot[0].required == pytest.approx(2 * frac * TOTAL.P_max)
            assert tot[0].limit == pytest.approx(1.3 * TOTAL.P_max)


@pytest.mark.parametrize("first_only", [True, False])
def test_worst_sample_is_the_largest_violation_with_its_time(first_only):
    """A known peak: powers with several violating samples; the report names the largest
    (value and time), not the first, the last or the least."""
    t = np.arange(10) * 0.5
    P_l = np.array([10.0, 52.0, 60.0, 55.0, 62.8, 51.5, 30.0, 58.0, 40.0, 20.0])
    P_r = np.array([5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 53.0, 70.0, 5.0])
    sl = dataclasses.replace(motor_state(np.ones(10), np.ones(10), VEH), P=P_l)
    sr = dataclasses.replace(motor_state(np.ones(10), np.ones(10), VEH), P=P_r)
    viol = check_limits(sl, sr, VEH, at=t, first_only=first_only)
    left = [x for x in viol if x.motor == "left" and x.quantity == "power"]
    right = [x for x in viol if x.motor == "right" and x.quantity == "power"]
    if first_only:
        assert [(x.required, x.at) for x in left] == [(62.8, 2.0)]
        assert [(x.required, x.at) for x in right] == [(70.0, 4.0)]
    else:
        assert sorted(x.at for x in left) == [0.5, 1.0, 1.5, 2.0, 2.5, 3.5]
        assert sorted(x.at for x in right) == [3.5, 4.0]
    # the whole vehicle: 102 W exceeded at t = 3.5 (111 W) and t = 4.0 (110 W): the worst is 3.5
    tot = [(round(x.required, 9), x.at) for x in viol if x.quantity == "total-power"]
    assert tot == ([(111.0, 3.5)] if first_only else [(111.0, 3.5), (110.0, 4.0)])
