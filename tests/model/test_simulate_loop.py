"""The simulator's step loop: its energy bookkeeping closes (electrical = mechanical + copper;
motor work = resistance work + kinetic energy left)."""

from __future__ import annotations

import pytest

from skidsteer.model.programs import program
from skidsteer.model.simulate import simulate


@pytest.fixture(scope="module")
def fig18(pioneer):
    v, t = pioneer
    return simulate(v, t, program("fig18"))


def test_energy_bookkeeping(fig18):
    e = fig18.energy
    # electrical energy drawn = mechanical (tau omega / eta) + copper (R_e i^2)
    assert e["electrical"] == pytest.approx(e["mechanical"] + e["copper"], rel=1e-9)
    # motor work = work against the resistances + kinetic energy left (the integrator's
    # own bookkeeping, not an identity of the motor model)
    assert e["motor_work"] == pytest.approx(e["resistance_work"] + e["kinetic_final"], rel=1e-3)
    assert e["copper"] > 0 and e["motor_work"] > 0
