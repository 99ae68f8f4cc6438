"""The regenerated-power and whole-vehicle limits through the planner: ``check`` (steady arcs
and timed trajectories), the arc speed intervals of ``check`` and of the planner's
``arcs.speed_interval``, and the velocity profile's bounds, on variant vehicles where these
limits are the active ones (on the chapter's robot 102 W = 2 x 51 W: the total never binds).

The references are independent: the chapter's straight-line power written out here, and a
brute-force scan of the speed through the model's limit checker.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest

from skidsteer.model import dynamics as D
from skidsteer.model import params as P
from skidsteer.model.kinematics import commanded_wheel_speeds
from skidsteer.model.limits import check_limits
from skidsteer.model import power as PW
from skidsteer.model.power import total_power
from skidsteer.model.status import ProfileStatus
from skidsteer.model.steady import steady_state
from skidsteer.model import feasibility as K
from skidsteer.model import feasibility_trajectory as FT
from skidsteer.planner.search import arcs
from skidsteer.planner.routes.ground_path import from_pieces
from skidsteer.planner.profiles import profile as pr, profile_nlp as pn, profile_problem as pq

from chapter_reference import straight_power

VEH = P.vehicle("pioneer3at")
TER = P.terrain("vinyl")
REGEN = dataclasses.replace(VEH, recover_regen=True, P_max=20.0, P_total_max=None)
TOTAL = dataclasses.replace(VEH, P_total_max=1.3 * VEH.P_max)

REGEN_T = dataclasses.replace(REGEN, P_total_max=1.3 * REGEN.P_max)  # regen and a binding total

LOW_U = dataclasses.replace(VEH, U_max=8.0, P_max=200.0, P_total_max=None)  # -U_max binds on a reversed wheel
LOW_I = dataclasses.replace(VEH, i_max=3.0)  # a finite current limit
TINY = dataclasses.replace(VEH, P_max=0.3, P_total_max=1e6)  # a per-motor power bound with a slope a < 1 W/(m/s)
FAST = dataclasses.replace(TOTAL, v_max=4.0, U_max=math.inf)  # the total binds beyond 1 m/s
KINK = dataclasses.replace(FAST, P_max=100.0)  # only the total binds, after the inner motor's sigma kink
VARIANTS = {"regen": REGEN, "total": TOTAL, "regen+total": REGEN_T, "chapter": VEH, "low-U": LOW_U, "low-i": LOW_I, "tiny": TINY, "fast": FAST, "kink": KINK}
CASES = [  # (vehicle, radius [m], pitch [rad])
    ("regen", math.inf, -0.4),
    ("regen", 2.0, -0.3),
    ("regen", -2.0, -0.3),  # the mirror: the right (inner) motor generates most
    ("regen", -0.7, -0.15),
    ("regen", 0.6, 0.0),
    ("total", math.inf, 0.1),
    ("total", math.inf, 0.14),
    ("total", 4.0, 0.1),
    ("total", 1.5, 0.05),
    ("total", -0.9, 0.0),
    ("regen+total", math.inf, 0.08),
    ("regen+total", 1.2, 0.05),
    ("chapter", 0.8, 0.0),
    ("chapter", VEH.B / 2, 0.0),  # the inner wheel at rest: its power and voltage do not grow with v
    ("low-U", 0.1, -0.2),  # downhill tight turn: the reversed inner wheel's -U_max binds first
    ("low-U", -0.1, -0.2),
    ("low-i", 0.4, 0.0),  # the current exceeds 3 A at any speed
    ("low-i", 3.0, 0.0),
    ("tiny", math.inf, -0.0638),  # grade and rolling resistance almost cancel: tau ~ 0.04 N m
    ("tiny", VEH.B / 2, 0.0),  # the inner wheel at rest draws copper power > P_max at any speed
    ("fast", math.inf, 0.0),  # sigma(P_l) + sigma(P_r) <= 1.3 P_max closes the interval at 2.8 m/s
    ("kink", 2.5, 0.0),  # ... after the inner motor has started generating (a kink of the total)
]
V_GRID = np.linspace(1e-3, 4.2, 2101)


@functools.lru_cache(maxsize=None)
def brute_force_feasible(veh, radius, pitch):
    """Feasible steady speeds on the grid, sample by sample, through the model's checker."""
    st = steady_state(veh, TER, V_GRID, radius, pitch=pitch)
    bad = {x.at for x in check_limits(st.left, st.right, veh, at=V_GRID, first_only=False)}
    return np.array([v not in bad for v in V_GRID])


def assert_interval_matches(lo, hi, ok):
    if hi < lo:  # infeasible at any speed
        assert not ok.any(), f"empty interval but feasible speeds {V_GRID[ok][:5]}"
        return
    h = V_GRID[1] - V_GRID[0]
    inside = (V_GRID >= lo + h) & (V_GRID <= hi - h)
    outside = (V_GRID < lo - h) | (V_GRID > hi + h)
    assert ok[inside].all(), f"infeasible speeds inside [{lo}, {hi}]: {V_GRID[inside & ~ok][:5]}"
    assert not ok[outside].any(), f"feasible speeds outside [{lo}, {hi}]: {V_GRID[outside & ok][:5]}"


NO_REGEN_LOW = dataclasses.replace(REGEN, recover_regen=False)
# a steep downhill with the total limit binding at standstill: copper 2 x 21.3 W > 40 W at
# v = 0, while 0.022..0.93 m/s is feasible (the mechanical power is negative there). The
# check's own interval once returned "empty" here (a strict xfail); with the one
# ``limits.speed_interval`` the total's three affine rows give the lower end.
STEEP_DOWNHILL = ("no-regen-low", math.inf, -0.4)
VARIANTS["no-regen-low"] = NO_REGEN_LOW


@pytest.mark.parametrize("name,radius,pitch", CASES + [STEEP_DOWNHILL])
def test_check_arc_speed_interval_matches_brute_force(name, radius, pitch):
    veh = VARIANTS[name]
    ok = brute_force_feasible(veh, radius, pitch)
    assert not ok.all(), "the case must have an active limit inside the scanned speeds"
    iv = K.arc_speed_interval(veh, TER, radius, pitch=pitch)
    assert_interval_matches(iv.lo, iv.hi, ok)


@pytest.mark.parametrize("name,radius,pitch", CASES + [("no-regen-low", math.inf, -0.4)])
def test_planner_speed_interval_matches_brute_force(name, radius, pitch):
    veh = VARIANTS[name]
    ok = brute_force_feasible(veh, radius, pitch)
    # unit-speed wheel speeds and the (speed-independent) torques at them, as the planner uses
    w1l, w1r = commanded_wheel_speeds(1.0, radius, veh.r, veh.B)
    tl, tr = D.resistance_torques(np.atleast_1d(w1l), np.atleast_1d(w1r), veh, TER, contact=D.Contact(pitch=pitch))
    g, _ = D.gravity_torques(veh, pitch)
    lo, hi = arcs.speed_interval(veh, np.atleast_1d(w1l), np.atleast_1d(w1r), tl + g, tr + g)
    assert_interval_matches(float(lo[0]), float(hi[0]), ok)


@pytest.mark.parametrize("name,radius,pitch", [("regen", 2.0, -0.3), ("low-U", 0.1, -0.2), ("total", math.inf, 0.14), ("chapter", 3.0, 0.0)])
def test_planner_reserve_scales_every_limit(name, radius, pitch):
    """``scale`` (the planner's reserve) is the interval of a vehicle whose every limit is
    multiplied by it; the current limit included (infeasible at any speed once i_max x scale
    falls below the arc's current)."""
    veh = VARIANTS[name]
    w1l, w1r = (np.atleast_1d(w) for w in commanded_wheel_speeds(1.0, radius, veh.r, veh.B))
    tl, tr = D.resistance_torques(w1l, w1r, veh, TER, contact=D.Contact(pitch=pitch))
    g, _ = D.gravity_torques(veh, pitch)
    s = 0.8
    scaled = dataclasses.replace(veh, P_max=veh.P_max * s, U_max=veh.U_max * s, i_max=veh.i_max * s, v_max=veh.v_max * s,
                                 P_total_max=None if veh.P_total_max is None else veh.P_total_max * s)
    got = arcs.speed_interval(veh, w1l, w1r, tl + g, tr + g, s)
    ref = arcs.speed_interval(scaled, w1l, w1r, tl + g, tr + g)
    assert np.allclose(got, ref, rtol=1e-12)
    if not got[1][0] >= got[0][0]:
        return  # infeasible at any speed with the reserve already
    i_arc = float(np.max(np.abs(np.concatenate([tl + g, tr + g])))) / veh.motor_constant
    for i_max, feasible in ((i_arc / s * 1.01, True), (i_arc / s * 0.99, False)):
        lo, hi = arcs.speed_interval(dataclasses.replace(veh, i_max=i_max), w1l, w1r, tl + g, tr + g, s)
        assert bool(hi[0] >= lo[0]) is feasible


def test_a_wheel_at_rest_over_its_power_limit_is_infeasible_at_any_speed():
    """Speed-independent power (omega = 0 on that side): P = R_e i^2 for every v; above
    P_max no speed helps, below it the wheel never limits."""
    veh = dataclasses.replace(VEH, P_max=0.5, P_total_max=1e6)
    w1l, w1r = np.array([0.0, 0.0]), np.array([1 / veh.r, 1 / veh.r])
    tl = np.array([1.0, 0.3])  # copper 0.98 W and 0.088 W on the resting wheel
    tr = np.zeros(2)
    lo, hi = arcs.speed_interval(veh, w1l, w1r, tl, tr)
    copper = veh.R_e * (tl / veh.motor_constant) ** 2
    assert copper[0] > veh.P_max > copper[1]
    assert hi[0] < lo[0]
    assert hi[1] >= lo[1] and hi[1] == pytest.approx(veh.v_max)


def test_regen_limit_closes_the_downhill_interval_at_the_chapters_speed():
    """Straight downhill: -P(v) = P_max where P is the chapter's straight-line power."""
    pitch = -0.3
    iv = K.arc_speed_interval(REGEN, TER, math.inf, pitch=pitch)
    P1, P2 = straight_power(REGEN, TER, 1.0, pitch), straight_power(REGEN, TER, 2.0, pitch)
    slope, c = P2 - P1, 2 * P1 - P2  # P = c + slope v (affine: the torque is speed-independent)
    v_star = (-REGEN.P_max - c) / slope
    assert iv.hi == pytest.approx(v_star, rel=1e-9)
    assert "power" in iv.hi_limit
    # and without recovery the generated power is no limit: the wheel-speed limit closes it
    plain = K.arc_speed_interval(dataclasses.replace(REGEN, recover_regen=False), TER, math.inf, pitch=pitch)
    assert plain.hi > v_star * 1.1 and "power" not in plain.hi_limit


def test_check_arc_reports_regenerated_power_beyond_the_drive():
    v, pitch = 0.9, -0.4
    res = K.check_arc(REGEN, TER, v, math.inf, pitch=pitch)
    assert not res.feasible
    power = [x for x in res.violations if x.quantity == "power"]
    assert {x.motor for x in power} == {"left", "right"}
    for x in power:
        assert x.required == pytest.approx(abs(straight_power(REGEN, TER, v, pitch)), rel=1e-6)
    assert K.check_arc(dataclasses.replace(REGEN, recover_regen=False), TER, v, math.inf, pitch=pitch).feasible


def test_check_arc_reports_the_total_power_of_both_motors():
    v, pitch = 0.8, 0.14
    each = straight_power(TOTAL, TER, v, pitch)
    assert each < TOTAL.P_max < 2 * each  # each motor within its limit, the sum above 1.3 P_max
    assert 2 * each > TOTAL.total_power_limit
    res = K.check_arc(TOTAL, TER, v, math.inf, pitch=pitch)
    assert [x.quantity for x in res.violations] == ["total-power"]
    assert res.violations[0].required == pytest.approx(2 * each, rel=1e-6)


def test_trajectory_report_names_the_known_peak_value_and_time():
    """Straight line at a constant speed over a varying grade: the power at each sample is
    the chapter's straight-line power at that sample's pitch; the report must name the
    largest excess (at t = 2.0 s), not a smaller one."""
    t = np.arange(11) * 0.5
    pitch = np.array([0.0, 0.05, 0.27, 0.28, 0.30, 0.27, 0.0, 0.29, 0.26, 0.02, 0.0])
    v = 0.6
    w = np.full(t.size, v / VEH.r)
    res = FT.check_wheel_trajectory(VEH, TER, t, w, w, pitch)
    ref = np.array([straight_power(VEH, TER, v, p) for p in pitch])
    assert (ref > VEH.P_max).sum() >= 4  # several violating samples, one peak
    power = [x for x in res.violations if x.quantity == "power"]
    assert {x.motor for x in power} == {"left", "right"}
    for x in power:
        assert x.at == 2.0
        assert x.required == pytest.approx(ref.max(), rel=1e-6)
    # the check runs between the samples too (a continuous trajectory): at least both ends of
    # every violating sample's two intervals are counted
    assert res.counts["left power"] >= 2 * int((ref > VEH.P_max).sum())
    # on the samples only (no points inserted between them), every interior sample is
    # evaluated at both ends of its two intervals
    res_s = FT.check_wheel_trajectory(VEH, TER, t, w, w, pitch, spacing_m=None)
    assert res_s.counts["left power"] == 2 * int((ref > VEH.P_max).sum())


# ---------------------------------------------------------------------------------------
# the profile's bounds


def _power_arrays(res):
    return np.asarray(res.left.P, float), np.asarray(res.right.P, float)


def test_profile_keeps_regenerated_power_within_the_drive_and_uses_it():
    path = from_pieces([3.0], [0.0], pitches=-0.3)
    res = pr.solve_profile(pq.ProfileProblem(path, REGEN, objective="time", nodes=60))
    assert res.success, res.message
    Pl, Pr = _power_arrays(res)
    assert min(Pl.min(), Pr.min()) >= -REGEN.P_max * (1 + 1e-4)
    assert min(Pl.min(), Pr.min()) <= -REGEN.P_max * (1 - 1e-3)  # the regen limit is active
    chk = FT.check_speed_curvature(REGEN, TER, res.t, res.v, res.nodes.curvature_cmd, res.nodes.pitch, s=res.nodes.s)
    assert chk.feasible, chk.violations


@pytest.mark.parametrize("objective", ["time", "energy"])
def test_profile_keeps_the_total_power_within_its_limit_and_uses_it(objective):
    path = from_pieces([3.0], [0.0], pitches=0.1)
    res = pr.solve_profile(pq.ProfileProblem(path, TOTAL, objective=objective, nodes=60, deadline_s=None))
    assert res.success, res.message
    Pl, Pr = _power_arrays(res)
    tot = total_power(Pl, Pr, TOTAL)
    assert tot.max() <= TOTAL.total_power_limit * (1 + 1e-4)
    assert max(Pl.max(), Pr.max()) < TOTAL.P_max * 0.9  # each motor well inside its own limit
    if objective == "time":
        assert tot.max() >= TOTAL.total_power_limit * (1 - 1e-3)  # the total is the active limit
        assert any(a.constraint == "total-power" for a in res.active)
    chk = FT.check_speed_curvature(TOTAL, TER, res.t, res.v, res.nodes.curvature_cmd, res.nodes.pitch, s=res.nodes.s)
    assert chk.feasible, chk.violations


def test_profile_keeps_the_current_within_a_finite_limit_and_uses_it():
    path = from_pieces([2.0], [0.0], pitches=0.05)
    veh = dataclasses.replace(VEH, i_max=2.5)
    res = pr.solve_profile(pq.ProfileProblem(path, veh, objective="time", nodes=50))
    assert res.success, res.message
    i = np.concatenate([np.asarray(res.left.i, float), np.asarray(res.right.i, float)])
    assert np.abs(i).max() <= veh.i_max * (1 + 1e-4)
    assert np.abs(i).max() >= veh.i_max * (1 - 1e-3)  # accelerating uphill on the current limit
    chk = FT.check_speed_curvature(veh, TER, res.t, res.v, res.nodes.curvature_cmd, res.nodes.pitch, s=res.nodes.s)
    assert chk.feasible, chk.violations


def test_profile_energy_with_recovery_is_the_integral_of_both_powers():
    """With recovery the energy is the signed integral of P_l + P_r over time (no sigma):
    the trapezoid of the profile's own power samples (start, middle, end of each interval)
    over the times of those samples, each half's time from its length and its end speeds at
    constant acceleration, 2 ds / (v_a + v_b)."""
    path = from_pieces([2.0, 0.8 * math.pi / 2], [0.0, 1 / 0.8], pitches=-0.1)
    res = pr.solve_profile(pq.ProfileProblem(path, REGEN, objective="energy", nodes=50))
    assert res.success, res.message
    # (3(n-1),): start, middle and end of each interval, as the robot drives it
    P = np.asarray(res.left.P, float) + np.asarray(res.right.P, float)
    P0, Pm, P1 = P[0::3], P[1::3], P[2::3]
    # times of the two halves from the node speeds alone (constant acceleration in s, so
    # v^2 is linear in s: the middle speed is the rms of the ends, each half takes
    # (ds / 2) over its mean speed)
    v, ds = np.asarray(res.v, float), np.diff(np.asarray(res.s, float))
    vm = np.sqrt((v[:-1] ** 2 + v[1:] ** 2) / 2)
    dt1, dt2 = ds / (v[:-1] + vm), ds / (vm + v[1:])
    assert np.sum(dt1 + dt2) == pytest.approx(res.total_time_s, rel=1e-9)
    E = float(np.sum(dt1 * (P0 + Pm) / 2 + dt2 * (Pm + P1) / 2))
    assert res.total_energy_J == pytest.approx(E, rel=1e-6)
    assert P.min() < 0  # some power really is recovered on this downhill


# ---------------------------------------------------------------------------------------
# arcs.speed_interval at its limits, from its definition (each limit a maximum, affine in v)


def test_speed_interval_a_current_exactly_at_its_limit_is_feasible():
    """The current does not depend on the speed (rate-independent friction): at exactly
    i_max on either motor every speed the other limits allow is feasible; just above, none."""
    w1 = np.array([1.0 / VEH.r])
    tau_hi, tau_lo = np.array([1.5]), np.array([0.4])
    for tl, tr in ((tau_hi, tau_lo), (tau_lo, tau_hi)):
        at = dataclasses.replace(VEH, i_max=float(abs(PW.current(tau_hi, VEH))[0]))
        lo, hi = arcs.speed_interval(at, w1, w1, tl, tr)
        assert hi[0] > lo[0] and hi[0] > 0.5
        over = dataclasses.replace(VEH, i_max=float(abs(PW.current(tau_hi, VEH))[0]) * (1 - 1e-9))
        lo, hi = arcs.speed_interval(over, w1, w1, tl, tr)
        assert hi[0] < lo[0]


def test_speed_interval_power_exactly_at_its_limit_with_a_wheel_at_rest_is_feasible():
    """A turn about the left wheel (w1l = 0): the left motor's power is its copper loss at
    every speed (a = 0); with P_max exactly that loss every speed is allowed by it."""
    tl, tr = np.array([2.0]), np.array([0.5])
    cl = float(PW.electrical_power(tl, VEH)[0])
    veh = dataclasses.replace(VEH, P_max=cl, P_total_max=math.inf)
    w1l, w1r = np.array([0.0]), np.array([2.0 / VEH.r])
    lo, hi = arcs.speed_interval(veh, w1l, w1r, tl, tr)
    assert hi[0] > lo[0] and hi[0] > 0
    lo, hi = arcs.speed_interval(dataclasses.replace(veh, P_max=cl * (1 - 1e-9)), w1l, w1r, tl, tr)
    assert hi[0] < lo[0]


def test_speed_interval_wheel_speed_limit_is_omega_max_over_the_fastest_wheel():
    """|omega| = |w1| v <= omega_max: v <= omega_max / max |w1|, for any wheel speed per
    m/s, also below 1 rad/s per m/s (a wheel radius above 1 m)."""
    zero = np.zeros(3)
    w1l, w1r = np.array([0.5, 0.2, 3.0]), np.array([0.25, 0.8, 9.0])
    lo, hi = arcs.speed_interval(VEH, w1l, w1r, zero, zero)
    assert hi == pytest.approx(VEH.omega_max / np.maximum(w1l, w1r), rel=1e-12)
    assert lo == pytest.approx(zero)


def test_profile_that_ipopt_does_not_finish_is_a_failure_not_a_success(monkeypatch):
    """A solve stopped by Ipopt's iteration limit has no optimum: ``success`` is False, the
    status names Ipopt's return status (a fresh NLP is built with the lowered limit)."""
    monkeypatch.setitem(pn._IPOPT_BASE, "max_iter", 2)
    monkeypatch.setattr(pn, "_CACHE", {})
    path = from_pieces([2.0, 0.8 * math.pi / 2], [0.0, 1 / 0.8], pitches=0.05)
    res = pr.solve_profile(pq.ProfileProblem(path, VEH, objective="time", nodes=30))
    assert not res.success and res.status == ProfileStatus.FAILED
    assert res.solver_status == "Maximum_Iterations_Exceeded", res.solver_status
    assert res.to_dict(samples=False)["status"] == "failed: Maximum_Iterations_Exceeded"  # the JSON value of old


def test_profile_the_solver_refuses_says_why(monkeypatch):
    """CasADi refusing the problem (a RuntimeError) is a failed result whose message carries
    the error's last line (the reason), not a crash and not a bare exception name."""
    build = pn._build

    def refusing(*a, **k):
        nlp = dataclasses.replace(build(*a, **k))

        def solver(**_):
            raise RuntimeError("Error in Function::call for 'solver'\n  Ill-posed problem detected")

        nlp.solver = solver
        return nlp

    monkeypatch.setattr(pr, "_build", refusing)  # where solve_profile calls it
    path = from_pieces([2.0], [0.0])
    res = pr.solve_profile(pq.ProfileProblem(path, VEH, objective="time", nodes=20))
    assert not res.success and res.status == ProfileStatus.FAILED and res.status_text == "failed: solver error"
    assert res.to_dict(samples=False)["status"] == "failed: solver error"
    assert "Ill-posed problem detected" in res.message, res.message


def test_profile_that_ipopt_solves_is_optimal():
    """Ipopt's ``Solve_Succeeded`` is the status ``optimal`` (``acceptable`` is only its
    reduced-tolerance stop)."""
    res = pr.solve_profile(pq.ProfileProblem(from_pieces([2.0], [0.0]), VEH, objective="time", nodes=20))
    assert res.success and res.status == "optimal", (res.status, res.message)


def test_profile_with_recovery_keeps_the_whole_vehicle_limit_and_reports_its_solve_time():
    """Recovering drive, total limit 1.3 P_max: on a straight line both motors draw the same
    power, so the total 2 P (not P_l - P_r = 0) is what binds, below 2 P_max; the solve time
    reported is a part of the call's wall time."""
    import time

    t0 = time.perf_counter()
    res = pr.solve_profile(pq.ProfileProblem(from_pieces([3.0], [0.0]), REGEN_T, objective="time", nodes=30))
    wall = time.perf_counter() - t0
    assert res.success, res.message
    tot = np.asarray(res.left.P, float) + np.asarray(res.right.P, float)
    lim = REGEN_T.total_power_limit
    assert tot.max() <= lim * (1 + 1e-4)
    assert tot.max() >= lim * (1 - 1e-3)  # accelerating on the total limit
    assert 0.0 <= res.solve_time_s <= wall
