"""Every public function of model/power.py and the limit checker's edges, against the
chapter's equations written out here (eqs 27, 33-47) - the functions that
``motor_state`` does not go through are used by the planner's speed intervals, so each is
tested on its own. Added after the mutation run (docs/testing.md) showed ``voltage`` and
``electrical_power`` could be changed without any model test noticing."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model import power as pw
from skidsteer.model.limits import check_limits, roles_from_speeds

VEH = P.vehicle("pioneer3at")
KM = VEH.K_T * VEH.gear * VEH.eta  # wheel torque per ampere (eq 36)
TAU = np.array([2.5, -1.2, 0.8, 0.0])  # N m
OMEGA = np.array([4.0, 6.0, -3.0, 5.0])  # rad/s


def test_each_power_function_is_the_chapters_equation():
    i = TAU / KM  # (37)
    assert pw.current(TAU, VEH) == pytest.approx(i, rel=1e-12)
    assert pw.torque_from_current(i, VEH) == pytest.approx(TAU, rel=1e-12, abs=1e-15)
    E = VEH.K_T * VEH.gear * OMEGA
    assert pw.back_emf(OMEGA, VEH) == pytest.approx(E, rel=1e-12)
    assert pw.voltage(TAU, OMEGA, VEH) == pytest.approx(E + VEH.R_e * i, rel=1e-12)  # (27)
    assert pw.mechanical_power(TAU, OMEGA, VEH) == pytest.approx(TAU * OMEGA / VEH.eta, rel=1e-12, abs=1e-15)  # (34)
    assert pw.electrical_power(TAU, VEH) == pytest.approx(VEH.R_e * i**2, rel=1e-12, abs=1e-15)  # (35)
    P_ref = TAU * OMEGA / VEH.eta + VEH.R_e * i**2  # (39)
    assert pw.motor_power(TAU, OMEGA, VEH) == pytest.approx(P_ref, rel=1e-12, abs=1e-15)
    # the identity U i = P_m + P_e (33), for the standalone functions too
    assert pw.voltage(TAU, OMEGA, VEH) * pw.current(TAU, VEH) == pytest.approx(P_ref, rel=1e-12, abs=1e-12)
    st = pw.motor_state(TAU, OMEGA, VEH)
    for a, b in ((st.U, pw.voltage(TAU, OMEGA, VEH)), (st.P_e, pw.electrical_power(TAU, VEH)), (st.P, pw.motor_power(TAU, OMEGA, VEH))):
        assert a == pytest.approx(b, rel=1e-12, abs=1e-12)


def test_sigma_drawn_and_total_power():
    Pl, Pr = np.array([10.0, -4.0, -1.0]), np.array([-3.0, 6.0, -2.0])
    assert pw.sigma(Pl) == pytest.approx([10.0, 0.0, 0.0])  # (46)
    assert pw.total_power(Pl, Pr, VEH) == pytest.approx([10.0, 6.0, 0.0])  # (47)
    regen = dataclasses.replace(VEH, recover_regen=True)
    assert pw.drawn_power(Pl, regen) == pytest.approx(Pl)
    assert pw.total_power(Pl, Pr, regen) == pytest.approx(Pl + Pr)


def test_regimes_of_the_inner_motor_at_small_powers():
    """Section 4.1's three cases decided by signs only: a small positive mechanical power is
    still case 1 (consuming), however small."""
    tau, omega = np.array([0.01, -0.5, -0.5]), np.array([0.5, 2.0, 0.05])
    P = pw.motor_power(tau, omega, VEH)
    assert pw.regime(P, tau, omega).tolist() == ["consuming", "generating", "consuming-braking"]
    assert P[2] > 0 and tau[2] * omega[2] < 0  # case 3: copper loss exceeds the returned power
    # a stalled wheel holding a torque (omega = 0): tau omega = 0 >= 0 and P = R_e i^2 > 0, case 1
    assert pw.regime(pw.motor_power(1.0, 0.0, VEH), 1.0, 0.0).tolist() == "consuming"


def test_roles_of_a_ccw_a_cw_and_a_straight_motion():
    left, right = roles_from_speeds([1.0, 3.0, 2.0, -3.0], [3.0, 1.0, 2.0, -1.0])
    assert left.tolist() == ["inner", "outer", "", "outer"]
    assert right.tolist() == ["outer", "inner", "", "inner"]


def test_limit_tolerance_is_relative_and_one_sided():
    """``rtol``: a value above the limit by less than rtol relative is not a violation, one
    above by more is; the same for the whole-vehicle limit."""
    lim = VEH.P_max
    base = pw.motor_state(np.ones(3), np.ones(3), VEH)
    for rtol in (1e-9, 1e-3):
        Pv = np.array([lim * (1 + 0.5 * rtol), lim * (1 + 2 * rtol), lim * (1 - 0.5 * rtol)])
        st = dataclasses.replace(base, P=Pv)
        low = dataclasses.replace(base, P=np.zeros(3))
        v = [x for x in check_limits(st, low, VEH, at=[0, 1, 2], rtol=rtol, first_only=False) if x.quantity == "power"]
        assert [x.at for x in v] == [1.0]
        tl = VEH.total_power_limit
        both = dataclasses.replace(base, P=np.array([tl * (1 + 0.5 * rtol), tl * (1 + 2 * rtol), tl]) / 2)
        tot = [x.at for x in check_limits(both, both, VEH, at=[0, 1, 2], rtol=rtol, first_only=False) if x.quantity == "total-power"]
        assert tot == [1.0]


def test_scalar_roles_label_every_sample_of_an_array_state():
    st = dataclasses.replace(pw.motor_state(np.ones(3), np.ones(3), VEH), P=np.array([10.0, 20.0, 60.0]))
    v = check_limits(st, st, VEH, at=[0.0, 1.0, 2.0], roles=(np.array(["inner"]), np.array(["outer"])))
    assert {(x.motor, x.role, x.at) for x in v if x.quantity == "power"} == {("left", "inner", 2.0), ("right", "outer", 2.0)}


def test_zero_power_is_not_generation():
    """Case 2 (generating) means power returned to the source, P < 0: an unloaded motor
    (tau = 0, so P = 0 exactly) returns nothing and is case 1 (tau omega = 0 >= 0)."""
    P0 = pw.motor_power(0.0, 5.0, VEH)
    assert P0 == 0.0
    assert pw.regime(P0, 0.0, 5.0).tolist() == "consuming"
    # a slightly negative power (copper loss below the returned power) is generation
    tau = -0.5
    w = 1.0
    assert pw.motor_power(tau, w, VEH) < 0 and pw.regime(pw.motor_power(tau, w, VEH), tau, w).tolist() == "generating"


def test_a_value_exactly_at_its_limit_is_feasible():
    """A limit is a maximum: required == limit is allowed (no tolerance needed), per motor and
    for the whole vehicle."""
    base = pw.motor_state(np.ones(2), np.ones(2), VEH)
    at_lim = dataclasses.replace(base, P=np.array([VEH.P_max, 0.5 * VEH.P_max]))
    assert [x for x in check_limits(at_lim, at_lim, VEH, at=[0, 1], rtol=0.0) if x.quantity == "power"] == []
    tl = 1.3 * VEH.P_max
    veh = dataclasses.replace(VEH, P_total_max=tl)
    assert veh.total_power_limit == pytest.approx(tl)
    half = dataclasses.replace(base, P=np.array([veh.total_power_limit / 2, 1.0]))
    assert [x for x in check_limits(half, half, veh, at=[0, 1], rtol=0.0) if x.quantity == "total-power"] == []
    over = dataclasses.replace(base, P=np.array([veh.total_power_limit / 2 * (1 + 1e-12), 1.0]))
    assert [x.at for x in check_limits(over, over, veh, at=[0, 1], rtol=0.0) if x.quantity == "total-power"] == [0.0]


def test_roles_given_per_sample_name_the_role_of_the_violating_sample():
    """Two samples, roles per sample (a CCW then a CW turn): the violation at sample 1 carries
    sample 1's role, not sample 0's."""
    st = dataclasses.replace(pw.motor_state(np.ones(2), np.ones(2), VEH), P=np.array([10.0, 60.0]))
    v = check_limits(st, st, VEH, at=[0.0, 1.0], roles=(np.array(["inner", "outer"]), np.array(["outer", "inner"])))
    assert {(x.motor, x.role, x.at) for x in v if x.quantity == "power"} == {("left", "outer", 1.0), ("right", "inner", 1.0)}


def test_results_are_frozen_dataclasses():
    """The project's style contract: small frozen dataclasses (a shared state cannot be
    changed behind a caller's back)."""
    from skidsteer.model.limits import Violation

    for obj, field in ((pw.motor_state(1.0, 1.0, VEH), "P"), (Violation("left", "power", 60.0, 51.0), "required")):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, field, 0.0)
