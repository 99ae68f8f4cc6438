"""Each side's speed loop and drive over one step: the PI law where nothing limits it, the
voltage and power limits met exactly, anti-windup, and the drive's view of the electrical hooks over steps."""

from __future__ import annotations

import math

import pytest

from skidsteer.model.errors import InputError
from skidsteer.model.effects_electrical import NoLoadCurrent
from skidsteer.model.robot import DriveModel
from skidsteer.model.simulate_control import Controller, ElectricalMap, control_side
from skidsteer.model.simulate_plant import plant


@pytest.fixture(scope="module")
def drive_plant(pioneer):
    return plant(*pioneer)


def _motor_map(p, w):
    """The motor's own map torque -> reported (U, i): U = E + R_e i, i = tau / K_c (eqs 27, 36)."""
    return (p.Ke * w, p.Re / p.Kc, 0.0, 1.0 / p.Kc)


def test_unlimited_loop_delivers_the_pi_voltage(drive_plant):
    p, g = drive_plant, Controller(kp=4.0, ki=40.0)
    aff = _motor_map(p, 2.0)
    tau, sat_v, sat_p, integral, e = control_side(2.1, 2.0, 0.01, 0.0, True, aff, g, p, 1e-3)
    U = 4.0 * 0.1 + 40.0 * 0.01
    assert not (sat_v or sat_p) and e == pytest.approx(0.1)
    assert aff[0] + aff[1] * tau == pytest.approx(U, rel=1e-12)  # the reported voltage is the loop's output
    assert integral == pytest.approx(0.01 + 0.1 * 1e-3)


def test_the_voltage_limit_is_met_exactly_and_the_integral_stops(drive_plant):
    p, g = drive_plant, Controller(kp=50.0, ki=40.0)
    aff = _motor_map(p, 8.0)  # fast: the back-EMF leaves little head-room, the current stays small
    tau, sat_v, sat_p, integral, _ = control_side(12.0, 8.0, 0.3, 0.0, True, aff, g, p, 1e-3)
    assert sat_v and not sat_p
    assert aff[0] + aff[1] * tau == pytest.approx(p.Umax, rel=1e-12)
    assert integral == 0.3  # clipped and the error pushes further: no wind-up


def test_the_power_limit_is_met_exactly(drive_plant):
    p, g = drive_plant, Controller(kp=1e4, ki=40.0)
    aff = _motor_map(p, 0.0)  # at rest: no back-EMF, the current would be large
    tau, sat_v, sat_p, integral, _ = control_side(5.0, 0.0, 0.3, 0.0, True, aff, g, p, 1e-3)
    U, i = aff[0] + aff[1] * tau, aff[2] + aff[3] * tau
    assert sat_p and not sat_v
    assert U * i == pytest.approx(p.Pmax, rel=1e-9) and abs(U) <= p.Umax
    assert integral == 0.3


def test_the_derivative_term_acts_after_the_first_step(drive_plant):
    p = drive_plant
    aff = _motor_map(p, 1.0)
    g = Controller(kp=0.0, ki=0.0, kd=0.01)
    t_first = control_side(1.1, 1.0, 0.0, 0.0, True, aff, g, p, 1e-3)[0]
    t_next = control_side(1.1, 1.0, 0.0, 0.05, False, aff, g, p, 1e-3)[0]
    assert aff[0] + aff[1] * t_first == pytest.approx(0.0, abs=1e-12)
    assert aff[0] + aff[1] * t_next == pytest.approx(0.01 * 0.05 / 1e-3, rel=1e-9)


@pytest.mark.parametrize("bad", [{"kp": -1.0}, {"ki": math.nan}, {"kd": math.inf}])
def test_a_negative_or_non_finite_gain_is_refused(bad):
    with pytest.raises(InputError, match=f"controller gain {next(iter(bad))}"):
        Controller(**bad)


class _CountedNoLoad(NoLoadCurrent):
    """The library's no-load current (affine in the torque), counting its evaluations."""

    calls = 0

    def electrical(self, ctx, values, i_l, i_r, u_l, u_r):
        type(self).calls += 1
        return super().electrical(ctx, values, i_l, i_r, u_l, u_r)


def _emap(pioneer, p):
    V, T = pioneer
    _CountedNoLoad.calls = 0
    return ElectricalMap([_CountedNoLoad()], DriveModel(V, T, (), {"i_0": 0.4}), p, {"memory": {}})


def _no_load_map(p, w):
    """Hand-derived map of a motor drawing i_0 = 0.4 A more while running (w >> SIGN_SPEED):
    i = tau / K_c + i_0, U = E + R_e i (eqs 27, 36)."""
    return (p.Ke * w + p.Re * 0.4, p.Re / p.Kc, 0.4, 1.0 / p.Kc)


def test_the_electrical_map_of_an_affine_hook_is_the_hooks_exactly_and_alike_on_both_sides(pioneer, drive_plant):
    p = drive_plant
    emap = _emap(pioneer, p)
    affl, affr = emap.affine(0, 0.0, 3.0, 3.0, 0.0, 0.0, 0.0, p.Ke * 3.0, p.Ke * 3.0, 0.5, 0.5)
    assert affl == affr
    assert affl == pytest.approx(_no_load_map(p, 3.0), rel=1e-9, abs=1e-12)


def test_the_electrical_map_follows_the_speed_between_refreshes(pioneer, drive_plant):
    """Refreshed at the first step, every REFRESH steps, when a speed moves by more than MOVE
    and when a torque changes sign; in between its back-EMF part follows the speed."""
    p = drive_plant
    emap = _emap(pioneer, p)
    w = 3.0
    emap.affine(0, 0.0, w, w, 0.0, 0.0, 0.0, p.Ke * w, p.Ke * w, 0.5, 0.5)
    assert _CountedNoLoad.calls == 1
    for k in range(1, emap.REFRESH):  # small moves, same torque sign: no evaluation
        w += 0.5 * emap.MOVE / emap.REFRESH
        affl, _ = emap.affine(k, k * 1e-3, w, w, 0.0, 0.0, 0.0, p.Ke * w, p.Ke * w, 0.5, 0.5)
        assert affl == pytest.approx(_no_load_map(p, w), rel=1e-9, abs=1e-12)
    assert _CountedNoLoad.calls == 1
    emap.affine(emap.REFRESH, 0.01, w, w, 0.0, 0.0, 0.0, p.Ke * w, p.Ke * w, 0.5, 0.5)
    assert _CountedNoLoad.calls == 2
    w += 2 * emap.MOVE  # a speed jump
    emap.affine(emap.REFRESH + 1, 0.011, w, w, 0.0, 0.0, 0.0, p.Ke * w, p.Ke * w, 0.5, 0.5)
    assert _CountedNoLoad.calls == 3
    emap.affine(emap.REFRESH + 2, 0.012, w, w, 0.0, 0.0, 0.0, p.Ke * w, p.Ke * w, -0.5, 0.5)  # the left torque reverses
    assert _CountedNoLoad.calls == 4
