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


# ---------------------------------------------------------------------------------------
# limits.speed_interval: the one affine speed interval (planner arcs, check, profile)

from skidsteer.model.limits import speed_interval  # noqa: E402

def _only(veh, **kw):
    """``veh`` with every limit infinite except those given."""
    base = dict(U_max=np.inf, i_max=np.inf, v_max=np.inf, P_total_max=np.inf)
    return dataclasses.replace(veh, **(base | kw))


def test_speed_interval_of_a_power_limit_by_hand():
    # P = tau w1 v/eta + R_e (tau/k)^2 <= P_max  =>  v <= (P_max - R_e i^2) eta/(tau w1)
    veh = _only(VEH)
    tau, w1 = 2.0, 10.0
    i = tau / (veh.K_T * veh.gear * veh.eta)
    v_hi = (veh.P_max - veh.R_e * i * i) * veh.eta / (tau * w1)
    lo, hi, lo_by, hi_by = speed_interval(veh, [w1], [w1], [tau], [tau], explain=True)
    assert lo[0] == 0.0 and lo_by[0] == ""
    assert hi[0] == pytest.approx(v_hi, rel=1e-12)
    assert hi_by[0] == "left power"  # a tie with the right motor names the first row
    # a reserve scales the limit: (0.5 P_max - copper) over the same slope
    _, hi_half = speed_interval(veh, [w1], [w1], [tau], [tau], 0.5)
    assert hi_half[0] == pytest.approx((0.5 * veh.P_max - veh.R_e * i * i) * veh.eta / (tau * w1), rel=1e-12)


@pytest.mark.parametrize("v_max,expected", [(0.8, "right speed"), (5.0, "right voltage")])
def test_speed_interval_voltage_and_wheel_speed_by_hand(v_max, expected):
    veh = _only(VEH, U_max=10.0, v_max=v_max, P_max=1e6)
    tau_l, tau_r, w1l, w1r = 1.0, -0.5, 8.0, 12.0
    i_r = tau_r / (veh.K_T * veh.gear * veh.eta)
    v_u = (10.0 - veh.R_e * i_r) / (veh.K_T * veh.gear * w1r)  # right: K_T gear w1 v + R_e i <= U_max
    v_w = (v_max / veh.r) / w1r  # right wheel at omega_max
    lo, hi, _, hi_by = speed_interval(veh, [w1l], [w1r], [tau_l], [tau_r], explain=True)
    assert lo[0] == 0.0
    assert hi[0] == pytest.approx(min(v_u, v_w), rel=1e-12)
    assert hi_by[0] == expected


def test_speed_interval_is_empty_when_a_limit_fails_at_any_speed():
    veh = _only(VEH, i_max=1.0)
    tau = 1.5 * veh.motor_constant  # 1.5 A whatever the speed
    lo, hi, _, hi_by = speed_interval(veh, [3.0], [3.0], [tau], [0.1], explain=True)
    assert hi[0] < lo[0] and hi[0] == -np.inf and hi_by[0] == "left current"
    # a lower end above the upper one: the generating left motor's copper power needs speed
    # (its mechanical power is negative), the motoring right motor's power forbids it
    veh = _only(VEH, P_max=5.0)
    tl, tr, w1 = -4.0, 1.6, 10.0
    cl = veh.R_e * (tl / veh.motor_constant) ** 2
    cr = veh.R_e * (tr / veh.motor_constant) ** 2
    v_lo = (cl - 5.0) * veh.eta / (-tl * w1)
    v_hi = (5.0 - cr) * veh.eta / (tr * w1)
    assert v_lo > v_hi
    lo, hi, lo_by, hi_by = speed_interval(veh, [w1], [w1], [tl], [tr], explain=True)
    assert lo[0] == pytest.approx(v_lo, rel=1e-12) and hi[0] == pytest.approx(v_hi, rel=1e-12)
    assert (lo_by[0], hi_by[0]) == ("left power", "right power")


def test_speed_interval_unbounded_above_and_bounded_below():
    # generating (tau < 0) with no regen: P falls with v, never above P_max once below;
    # the copper power at v = 0 exceeds P_max, so slow speeds are infeasible: [lo, inf)
    veh = _only(VEH, P_max=5.0)
    tau, w1 = -4.0, 10.0
    i = tau / veh.motor_constant
    copper = veh.R_e * i * i
    assert copper > 5.0
    lo, hi, lo_by, hi_by = speed_interval(veh, [w1], [w1], [tau], [tau], explain=True)
    assert hi[0] == np.inf and hi_by[0] == ""
    assert lo[0] == pytest.approx((copper - 5.0) * veh.eta / (-tau * w1), rel=1e-12) and lo_by[0] == "left power"


def test_speed_interval_total_power_is_three_affine_rows():
    # sigma(P_l) + sigma(P_r) <= T: by hand on a turn where the inner motor generates
    veh = _only(VEH, P_max=100.0, P_total_max=60.0)
    tl, tr, w1l, w1r = -0.5, 3.0, 2.0, 12.0
    pl = lambda v: tl * w1l * v / veh.eta + veh.R_e * (tl / veh.motor_constant) ** 2  # noqa: E731
    pr = lambda v: tr * w1r * v / veh.eta + veh.R_e * (tr / veh.motor_constant) ** 2  # noqa: E731
    v = np.linspace(0, 5, 500001)
    ok = np.maximum(pl(v), 0) + np.maximum(pr(v), 0) <= 60.0
    lo, hi, _, hi_by = speed_interval(veh, [w1l], [w1r], [tl], [tr], explain=True)
    assert hi[0] == pytest.approx(v[ok].max(), abs=2e-5) and hi_by[0] == "both total-power"


def test_the_planner_check_and_profile_share_the_one_speed_interval(monkeypatch):
    import math

    from skidsteer.model import feasibility as check
    from skidsteer.model import limits
    from skidsteer.planner.search import arcs
    from skidsteer.planner.routes.ground_path import from_pieces
    from skidsteer.planner.profiles import profile as pr, profile_problem as pq

    assert arcs.speed_interval is limits.speed_interval
    calls = []
    real = limits.speed_interval

    def spy(*a, **k):
        calls.append(k.get("explain", False))
        return real(*a, **k)

    monkeypatch.setattr(check, "speed_interval", spy)
    monkeypatch.setattr(pr, "speed_interval", spy)
    check.arc_speed_interval(VEH, TER, 2.0)
    path = from_pieces([1.0, 1.0], [0.0, 1.0])
    pb = pq.ProfileProblem(path, VEH, terrains={t: TER for t in path.zone_terrain}, nodes=5)
    pr._eval_steady_caps(pq.node_data(pb), pb)
    assert calls == [True, True]
    assert math.isfinite(check.arc_speed_interval(VEH, TER, 2.0).hi)
