"""The robot model's steady operating points with effects: numpy and CasADi agree, the
chapter's model is the no-effect limit, and a hook CasADi cannot build is refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.effect_api import EffectBase, param
from skidsteer.model.effects import library
from skidsteer.model.errors import InputError
from skidsteer.model.robot import require_casadi, steady_wheels
from skidsteer.model.steady import steady_state_wheels

# operating points (omega_l, omega_r [rad/s], pitch [rad]): straight, gentle turn, tight
# turn whose inner wheel brakes (generates), turn in place, downhill (regen), uphill, reverse
POINTS = [(5.0, 5.0, 0.0), (4.0, 6.0, 0.05), (2.0, 6.0, 0.0), (-1.0, 6.0, 0.0), (-3.0, 3.0, 0.02), (6.0, 6.0, -0.25), (2.0, 3.0, 0.2), (-4.0, -5.0, 0.0)]


def _casadi_states(veh, terr, effects, values):
    import casadi as ca

    w = ca.SX.sym("w", 3)
    L, R = steady_wheels(veh, terr, w[0], w[1], pitch=w[2], effects=effects, values=values, reported=True)
    return ca.Function("f", [w], [L.tau, R.tau, L.i, R.i, L.U, R.U, L.P, R.P])


@pytest.mark.parametrize("name", list(library()))
def test_every_library_effect_same_in_numpy_and_casadi(name):
    veh, terr = P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200")
    e = library()[name]
    values = {k: float(e.typical.get(k, p.value)) for k, p in e.params.items()}
    if name == "grade":  # grade_k = 1 is the chapter's own grade: scale it to see the hook act
        values["grade_k"] = 1.5
    f = _casadi_states(veh, terr, [e], values)
    wl, wr, th = (np.array(c) for c in zip(*POINTS))
    L, R = steady_wheels(veh, terr, wl, wr, pitch=th, effects=[e], values=values, reported=True)
    base_l, _ = steady_wheels(veh, terr, wl, wr, pitch=th)
    changed = False
    for k, pt in enumerate(POINTS):
        sym = [float(x) for x in f(np.array(pt))]
        num = [L.tau[k], R.tau[k], L.i[k], R.i[k], L.U[k], R.U[k], L.P[k], R.P[k]]
        for s, n in zip(sym, num):
            assert math.isclose(s, float(n), rel_tol=1e-9, abs_tol=1e-9), (name, pt, sym, num)
        changed |= abs(float(L.P[k]) - float(base_l.P[k])) > 1e-6
    # the effect acts somewhere (a test of equality that could pass with the hooks dropped
    # would prove nothing)
    assert changed, name


def test_no_effects_is_the_chapters_steady_state():
    veh, terr = P.vehicle("pioneer3at"), P.terrain("vinyl")
    wl, wr, th = (np.array(c) for c in zip(*POINTS))
    L, R = steady_wheels(veh, terr, wl, wr, pitch=th)
    st = steady_state_wheels(veh, terr, wl, wr, pitch=th)
    np.testing.assert_allclose(L.P, st.left.P, rtol=1e-12)
    np.testing.assert_allclose(R.tau, st.right.tau, rtol=1e-12)


def test_grade_effect_at_one_is_the_chapters_grade_and_scales_it():
    veh, terr = P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200")
    g = library()["grade"]
    wl = wr = np.full(3, 4.0)
    th = np.array([0.0, 0.1, -0.1])
    st = steady_state_wheels(veh, terr, wl, wr, pitch=th)
    L, _ = steady_wheels(veh, terr, wl, wr, pitch=th, effects=[g], values={"grade_k": 1.0})
    np.testing.assert_allclose(L.tau, st.left.tau, rtol=1e-12)
    L2, _ = steady_wheels(veh, terr, wl, wr, pitch=th, effects=[g], values={"grade_k": 2.0})
    st2 = steady_state_wheels(veh, terr, wl, wr, pitch=2 * th)
    np.testing.assert_allclose(L2.tau, st2.left.tau, rtol=1e-12)


def test_no_load_current_adds_i0_and_its_power():
    # independent arithmetic: i = i_model + i_0, U = U_model + R_e i_0, P = U i
    veh, terr = P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200")
    e = library()["no-load-current"]
    L0, _ = steady_wheels(veh, terr, np.array([5.0]), np.array([5.0]))
    L, _ = steady_wheels(veh, terr, np.array([5.0]), np.array([5.0]), effects=[e], values={"i_0": 1.5})
    i0 = 1.5 * math.tanh(5.0 / 0.05)
    assert math.isclose(float(L.i[0]), float(L0.i[0]) + i0, rel_tol=1e-12)
    assert math.isclose(float(L.P[0]), (float(L0.U[0]) + veh.R_e * i0) * (float(L0.i[0]) + i0), rel_tol=1e-12)


def test_reporting_only_effect_is_left_out_of_what_the_motors_draw():
    veh, terr = P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200")
    e = library()["motoring-only-current"]
    wl, wr = np.array([2.0]), np.array([6.0])  # the inner wheel brakes
    L0, _ = steady_wheels(veh, terr, wl, wr)
    assert float(L0.i[0]) * 2.0 < 0  # it generates
    L, _ = steady_wheels(veh, terr, wl, wr, effects=[e], values={"i_gen": 0.3})
    Lr, _ = steady_wheels(veh, terr, wl, wr, effects=[e], values={"i_gen": 0.3}, reported=True)
    assert float(L.P[0]) == float(L0.P[0])
    assert abs(float(Lr.i[0])) == pytest.approx(0.3)


class NumpyOnly(EffectBase):
    name = "numpy-only"
    explain = "a loss written with numpy functions"
    params = {"np_c": param(0.1, "N m", 0.0, 1.0)}

    def torques(self, ctx, values):
        return values["np_c"] * np.sign(np.asarray(ctx.omega_l, float)), 0.0


def test_a_hook_casadi_cannot_build_is_refused_by_name():
    veh, terr = P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200")
    with pytest.raises(InputError, match="numpy-only.*torques hook cannot build CasADi"):
        require_casadi([NumpyOnly()], veh, terr, where="profile")
    require_casadi(list(library().values()), veh, terr)  # every library effect can
