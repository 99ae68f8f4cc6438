"""Each side's speed loop and drive over one step: the PI law where nothing limits it, the
voltage and power limits met exactly, anti-windup, and the drive's state over steps."""

from __future__ import annotations

import math

import pytest

from skidsteer.model.errors import InputError
from skidsteer.model.simulate_control import Controller, Drive, control_side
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


def test_the_drive_is_symmetric_in_the_sides(drive_plant):
    d = Drive(Controller(), drive_plant, 1e-3, None)
    tl, tr, il, ir, ul, ur, sat = d.step(0, 0.0, (1.0, 1.0, 0.0, 0.0, 0.0), (1.5, 1.5), (0.0, 0.0))
    assert (tl, il, ul) == (tr, ir, ur) and sat[0] == sat[2] and sat[1] == sat[3]
    tl2, tr2, *_ = d.step(1, 1e-3, (1.0, 1.0, 0.0, 0.0, 0.0), (1.5, 1.5), (tl, tr))
    assert tl2 > tl  # the integral has grown over the step: the loop pushes harder
