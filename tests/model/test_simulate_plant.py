"""One step of the simulator's mechanics: the friction table against the exact integral,
Karnopp's static friction at rest, and no sign change of a wheel speed within a step."""

from __future__ import annotations

import numpy as np
import pytest

from skidsteer.model.dynamics import Contact, mass_matrix
from skidsteer.model.params import G
from skidsteer.model.simulate_plant import plant, step_mechanics

EVEN = (0.25, 0.25, 0.25, 0.25)


def test_plant_constants_are_the_chapters(pioneer):
    v, t = pioneer
    p = plant(v, t)
    M = mass_matrix(v, t.alpha)
    assert (p.m11, p.m12, p.m22) == (M[0, 0], M[0, 1], M[1, 1])
    assert p.Kc == pytest.approx(v.K_T * v.gear * v.eta, rel=1e-12)  # eq (36): wheel torque per ampere
    assert p.roll_unit * 0.5 == pytest.approx(v.r * t.c_rr * v.m * G / 2, rel=1e-12)  # one side's rolling torque


def test_a_wheel_at_rest_holds_below_its_breakaway_torque(pioneer):
    p = plant(*pioneer)
    roll = p.roll_unit * 0.5
    dwl, dwr, wl, wr, Fl, Fr, rl, rr = step_mechanics(0.0, 0.0, 0.9 * roll, -0.5 * roll, 0.0, 0.0, EVEN, p, 1e-3)
    assert (dwl, dwr, wl, wr, Fl, Fr) == (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert (rl, rr) == pytest.approx((0.9 * roll, -0.5 * roll))  # the ground supplies the holding torque


def test_above_breakaway_it_accelerates_with_the_net_torque(pioneer):
    p = plant(*pioneer)
    roll = p.roll_unit * 0.5
    tau = 3.0 * roll
    dwl, dwr, wl, wr, *_ = step_mechanics(0.0, 0.0, tau, tau, 0.0, 0.0, EVEN, p, 1e-3)
    # both sides break away: M domega = tau - roll per side
    det = p.m11 * p.m22 - p.m12 ** 2
    net = tau - roll
    assert dwl == pytest.approx((p.m22 - p.m12) * net / det) and dwr == pytest.approx(dwl)
    assert wl == pytest.approx(1e-3 * dwl) and wl > 0


def test_a_wheel_does_not_reverse_within_a_step(pioneer):
    p = plant(*pioneer)
    # coasting to a stop with a large braking torque: the speed stops at zero, not below
    _, _, wl, wr, *_ = step_mechanics(1e-4, 1e-4, -50.0, -50.0, 0.0, 0.0, EVEN, p, 1e-2)
    assert wl == 0.0 and wr == 0.0


def test_the_friction_is_the_patch_table_under_the_load_split(pioneer):
    from skidsteer.model.dynamics import Loads, resistance_torques

    v, t = pioneer
    p = plant(v, t)
    wl, wr, loads = 0.6, 1.4, (0.3, 0.2, 0.27, 0.23)
    _, _, _, _, Fl, Fr, rl, rr = step_mechanics(wl, wr, 0.0, 0.0, 0.0, 0.0, loads, p, 1e-3)
    el, er = resistance_torques(np.array([wl]), np.array([wr]), v, t, contact=Contact(loads=Loads(*loads)))
    assert Fl + rl == pytest.approx(el[0], abs=2e-3) and Fr + rr == pytest.approx(er[0], abs=2e-3)


def test_friction_table_matches_exact_integral(pioneer):
    # the simulator's friction is the fast path's per-patch table: exact in any load split
    import numpy as np

    from skidsteer.model.dynamics import Loads, patch_area, resistance_torques
    from skidsteer.model.fastpath import FastModel
    from skidsteer.model.params import G

    v, t = pioneer
    fm = FastModel.build(v, t, check_points=0)
    rng = np.random.default_rng(0)
    th = rng.uniform(-np.pi, np.pi, 300)
    wl, wr = np.cos(th), np.sin(th)
    loads = Loads(0.3, 0.2, 0.27, 0.23)
    el, er = resistance_torques(wl, wr, v, t, contact=Contact(loads=loads))
    p = v.m * G / patch_area(v)
    for k in range(th.size):
        (fl, rl, fr, rr), _ = fm.patch_scalar(wl[k], wr[k])
        roll_l = v.r * t.c_rr * v.m * G * 0.5 * np.sign(wl[k])
        roll_r = v.r * t.c_rr * v.m * G * 0.5 * np.sign(wr[k])
        assert p * (0.3 * fl + 0.2 * rl) + roll_l == pytest.approx(el[k], abs=2e-3)
        assert p * (0.27 * fr + 0.23 * rr) + roll_r == pytest.approx(er[k], abs=2e-3)
