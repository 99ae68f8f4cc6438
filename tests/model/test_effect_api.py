"""The contract an effect is written against: hooks as overridable methods, parameters made
with ``param``, outputs refused when not finite, and the helpers the library's effects share
(the smoothed sign, the chapter's rolling torque)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model.effect_api import (
    SIGN_SPEED,
    EffectBase,
    as_array,
    checked_output,
    effect_params,
    param,
    rolling_torque,
    smooth_sign,
)
from skidsteer.model.dynamics import Loads
from skidsteer.model.effects import library
from skidsteer.model.errors import InputError, SkidsteerError
from skidsteer.model.params import G
from effect_ctx import step_context


def test_param_is_an_effect_parameter_with_its_bounds():
    p = param(0.5, "N m s/rad", 0.0, 50.0, "yaw damping", vary=False)
    assert (p.value, p.unit, p.min, p.max, p.vary, p.source, p.description) == (0.5, "N m s/rad", 0.0, 50.0, False, "effect", "yaw damping")
    assert param(1, "A").min == -math.inf and param(1, "A").max == math.inf and isinstance(param(1, "A").value, float)


def test_smooth_sign_is_odd_and_the_sign_beyond_a_few_sign_speeds():
    w = np.array([-1.0, -10 * SIGN_SPEED, -SIGN_SPEED / 100, 0.0, SIGN_SPEED / 100, 10 * SIGN_SPEED, 1.0])
    s = smooth_sign(w)
    np.testing.assert_allclose(s, -s[::-1], atol=0.0)  # odd
    assert s[3] == 0.0 and np.all(np.abs(s) <= 1.0)
    np.testing.assert_allclose(s[[0, 1, 5, 6]], np.sign(w[[0, 1, 5, 6]]), atol=1e-8)  # the sign well away from rest
    assert abs(s[4]) < 0.011  # near rest it does not jump: no chattering at omega = 0


def test_as_array_keeps_casadi_expressions_and_makes_floats_of_the_rest():
    ca = pytest.importorskip("casadi")
    x = ca.SX.sym("x")
    assert as_array(x) is x
    a = as_array([1, 2])
    assert a.dtype == float and a.tolist() == [1.0, 2.0]
    assert isinstance(smooth_sign(x), ca.SX)


def test_rolling_torque_is_the_chapters_per_side_rolling_resistance(pioneer):
    v, t = pioneer
    ctx = step_context(pioneer, [1.0], [1.0])
    # eq (25): f_r = c_rr (m g / 2) per side at the wheel of radius r
    assert rolling_torque(ctx) == pytest.approx(v.r * t.c_rr * v.m * G / 2, rel=1e-12)


def test_checked_output_refuses_nan_and_inf_naming_effect_and_hook():
    e = library()["viscous"]
    out = (np.array([1.0, 2.0]), np.array([0.0, 3.0]))
    assert checked_output(e, "torques", out) is out
    with pytest.raises(InputError, match=r"effect 'viscous': its torques hook returned NaN or infinity at 1 of 2 samples"):
        checked_output(e, "torques", (np.array([1.0, np.nan]), np.zeros(2)))
    with pytest.raises(InputError, match="at 1 of 1 samples"):
        checked_output(e, "electrical", (math.inf, 0.0, 0.0, 0.0))
    with pytest.raises(InputError, match="loads hook returned NaN"):
        checked_output(e, "loads", Loads(0.25, 0.25, 0.25, float("nan")))
    with pytest.raises(InputError, match="returned str, not numbers"):
        checked_output(e, "torques", ("x", 0.0))


def test_effect_params_are_collected_and_a_repeated_name_refused():
    lib = library()
    got = effect_params([lib["viscous"], lib["side-no-load-current"]])
    assert set(got) == {"visc_c", "i_0l", "i_0r"} and got["visc_c"].unit == "N m s/rad"
    assert effect_params(None) == {}
    with pytest.raises(SkidsteerError, match="'visc_c' is defined by two effects"):
        effect_params([lib["viscous"], type(lib["viscous"])()])


def test_hooks_are_methods_of_effect_base_and_has_hook_sees_overrides_only():
    from skidsteer.model.effect_api import HOOKS, has_hook, with_hook

    lib = library()
    assert all(callable(getattr(EffectBase, h)) for h in HOOKS)
    assert has_hook(lib["viscous"], "torques") and not has_hook(lib["viscous"], "electrical")
    assert has_hook(lib["grade"], "loads") and has_hook(lib["grade"], "torques")
    assert with_hook(lib.values(), "advance") == [lib["winding-temperature"]]
    with pytest.raises(InputError, match="unknown effect hook 'torque'"):
        has_hook(lib["viscous"], "torque")


def test_a_misspelt_hook_is_refused_when_the_class_is_defined():
    with pytest.raises(TypeError, match="misspelt hook 'torques'"):
        type("Bad", (EffectBase,), {"name": "bad", "torque": lambda self, ctx, values: (0.0, 0.0)})
