"""The effects library: each effect's physics against an independent statement of it, the
user-effect loader, and the command-line effect specs."""

from __future__ import annotations


import numpy as np
import pytest

from skidsteer.model import dynamics as D
from skidsteer.model.effect_api import EffectBase, StepContext
from skidsteer.model.effects import apply_electrical, candidates, combined_loads, library, LIBRARY_CLASSES, load_effects_file, parse_effect_specs
from skidsteer.model.effects_electrical import causal_lowpass
from skidsteer.model.errors import InputError
from skidsteer.model.params import G

REQUIRED = {"grade", "viscous", "rolling-speed", "load-split", "load-transfer", "winding-temperature", "regen-efficiency", "no-load-current", "side-asymmetry", "side-no-load-current", "motoring-only-current"}


def _ctx(pioneer, wl, wr, dwl=0.0, dwr=0.0, pitch=0.0, t=None, extra=None):
    v, ter = pioneer
    wl = np.atleast_1d(np.asarray(wl, float))
    wr = np.broadcast_to(np.asarray(wr, float), wl.shape).copy()
    n = wl.size
    b = lambda a: np.broadcast_to(np.asarray(a, float), (n,)).copy()  # noqa: E731
    return StepContext(np.arange(n) * 0.02 if t is None else t, wl, wr, b(dwl), b(dwr), b(pitch), v, ter, extra or {})


def test_library_is_complete_and_documented():
    lib = library()
    assert REQUIRED <= set(lib)
    for name, e in lib.items():
        assert e.explain and "\n" not in e.explain and e.physics
        assert e.params
        for k, p in e.params.items():
            assert p.name == k and p.unit and p.min <= p.value <= p.max
            assert p.min <= e.typical.get(k, p.value) <= p.max
        assert any(callable(getattr(e, h, None)) for h in ("torques", "loads", "electrical"))
    # parameter names are unique and do not collide with the chapter's symbols
    candidates()


def test_grade_is_gravity_along_the_heading(pioneer):
    v, _ = pioneer
    e = library()["grade"]
    pitch = np.array([-0.1, 0.0, 0.05, 0.2])
    ctx = _ctx(pioneer, np.ones(4), np.ones(4), pitch=pitch)
    dl, dr = e.torques(ctx, {"grade_k": 1.0})
    gl, gr = D.gravity_torques(v, pitch)
    np.testing.assert_allclose(dl, gl, rtol=1e-12)
    np.testing.assert_allclose(dr, gr, rtol=1e-12)
    # grade_k scales the logged pitch (the grade is k times it)
    np.testing.assert_allclose(e.torques(ctx, {"grade_k": 0.5})[0], D.gravity_torques(v, 0.5 * pitch)[0], rtol=1e-12)
    # and every normal load is reduced by cos(grade), as in model.dynamics
    ld = e.loads(ctx, {"grade_k": 1.0})
    for k in ("front_left", "rear_left", "front_right", "rear_right"):
        np.testing.assert_allclose(getattr(ld, k), 0.25 * np.cos(pitch), rtol=1e-12)


def test_viscous_and_rolling_speed_scale_as_stated(pioneer):
    v, ter = pioneer
    lib = library()
    w = np.array([-3.0, 1.0, 2.0, 6.0])
    ctx = _ctx(pioneer, w, 2 * w)
    dl, dr = lib["viscous"].torques(ctx, {"visc_c": 0.25})
    np.testing.assert_allclose(dl, 0.25 * w)
    np.testing.assert_allclose(dr, 0.5 * w)
    # rolling-speed: the rolling torque r c_rr m g/2 grows by k (r omega)^2, against the motion
    dl, _ = lib["rolling-speed"].torques(ctx, {"crr_v2": 2.0})
    roll = v.r * ter.c_rr * v.m * G / 2
    np.testing.assert_allclose(dl, roll * 2.0 * (v.r * w) ** 2 * np.sign(w), rtol=1e-6)


def test_load_split_moment_balance(pioneer):
    v, _ = pioneer
    e = library()["load-split"]
    ld = e.loads(_ctx(pioneer, [1.0], [1.0]), {"cg_dy": 0.04})
    total = ld.front_left + ld.rear_left + ld.front_right + ld.rear_right
    np.testing.assert_allclose(total, 1.0)
    # moment about the centre: patch centroids at +-(L + C)/4 carry the CG at dy
    arm = (v.L + v.C) / 4
    moment = arm * (ld.front_left + ld.front_right) - arm * (ld.rear_left + ld.rear_right)
    np.testing.assert_allclose(moment, 0.04)


def test_load_transfer_moment_balance(pioneer):
    v, ter = pioneer
    e = library()["load-transfer"]
    h = 0.3
    wl, wr, dw = 4.0, 6.0, 2.0
    ld = e.loads(_ctx(pioneer, [wl], [wr], dwl=dw, dwr=dw), {"cg_h": h})
    arm = (v.L + v.C) / 4
    a_x = v.r * dw
    # pitch moment of the normal loads balances the inertial force at height h
    m_pitch = arm * (ld.front_left + ld.front_right - ld.rear_left - ld.rear_right) * G
    np.testing.assert_allclose(m_pitch, -h * a_x, rtol=1e-12)
    # roll moment: centripetal acceleration v * yaw rate towards the turn's centre (left)
    speed = v.r * (wl + wr) / 2
    yaw = v.r * (wr - wl) / (ter.alpha * v.B)
    m_roll = v.B / 2 * (ld.front_right + ld.rear_right - ld.front_left - ld.rear_left) * G
    np.testing.assert_allclose(m_roll, h * speed * yaw, rtol=1e-12)
    np.testing.assert_allclose(ld.front_left + ld.rear_left + ld.front_right + ld.rear_right, 1.0)


def test_combined_loads_add_their_deviations(pioneer):
    lib = library()
    ctx = _ctx(pioneer, [4.0], [6.0], dwl=1.0, dwr=1.0)
    vals = {"cg_dy": 0.03, "cg_h": 0.2}
    a = lib["load-split"].loads(ctx, vals)
    b = lib["load-transfer"].loads(ctx, vals)
    c = combined_loads([lib["load-split"], lib["load-transfer"]], ctx, vals)
    for k in ("front_left", "rear_left", "front_right", "rear_right"):
        np.testing.assert_allclose(getattr(c, k), getattr(a, k) + getattr(b, k) - 0.25)


def test_regen_efficiency_multiplies_when_generating(pioneer):
    v, _ = pioneer
    e = library()["regen-efficiency"]
    w = np.array([5.0, 5.0])
    tau = np.array([2.0, -2.0])  # motoring, generating
    i = tau / v.motor_constant
    u = v.K_T * v.gear * w + v.R_e * i
    ctx = _ctx(pioneer, w, w)
    i2, _, u2, _ = e.electrical(ctx, {"eta_gen": 0.6}, i, i, u, u)
    assert i2[0] == i[0]
    # generating: the electrical power of the shaft is eta_gen tau omega, i = tau eta_gen/(K_T gear)
    np.testing.assert_allclose(i2[1], tau[1] * 0.6 / (v.K_T * v.gear))
    np.testing.assert_allclose(u2 - v.R_e * i2, v.K_T * v.gear * w)  # the back-EMF is unchanged


def test_no_load_current_and_asymmetry(pioneer):
    v, ter = pioneer
    lib = library()
    ctx = _ctx(pioneer, [3.0, -3.0], [3.0, -3.0])
    i = np.zeros(2)
    u = np.zeros(2)
    i2, _, u2, _ = lib["no-load-current"].electrical(ctx, {"i_0": 0.4}, i, i, u, u)
    np.testing.assert_allclose(i2, [0.4, -0.4], rtol=1e-6)
    np.testing.assert_allclose(u2, v.R_e * i2)
    dl, dr = lib["side-asymmetry"].torques(ctx, {"asym_k": 0.3})
    roll = v.r * ter.c_rr * v.m * G / 2
    np.testing.assert_allclose(dr, [0.3 * roll, -0.3 * roll], rtol=1e-6)
    np.testing.assert_allclose(dl, -dr)  # what one side gains the other loses


def test_winding_temperature_is_causal_and_settles(pioneer):
    v, _ = pioneer
    e = library()["winding-temperature"]
    t = np.arange(0, 200, 0.02)
    i = np.where(t > 10, 4.0, 0.0)
    i_future = i.copy()
    i_future[t > 100] = 8.0
    ctx = _ctx(pioneer, np.ones(t.size), np.ones(t.size), t=t, extra={"i_l": i, "i_r": i})
    ctx_f = _ctx(pioneer, np.ones(t.size), np.ones(t.size), t=t, extra={"i_l": i_future, "i_r": i_future})
    vals = {"wt_k": 0.03, "wt_tau": 20.0}
    hl, _ = e.heat(ctx, vals, i, i)
    hf, _ = e.heat(ctx_f, vals, i_future, i_future)
    past = t <= 100
    np.testing.assert_array_equal(hl[past], hf[past])  # the future does not heat the past
    assert hl[t <= 10].max() == 0.0
    # after 4.5 time constants the filtered copper loss is R_e i^2 to 1 %
    assert hl[np.searchsorted(t, 100.0)] == pytest.approx(v.R_e * 16.0, rel=0.012)
    _, _, u2, _ = e.electrical(ctx, vals, i, i, np.zeros_like(i), np.zeros_like(i))
    k = np.searchsorted(t, 100.0)
    assert u2[k] == pytest.approx(v.R_e * 0.03 * hl[k] * 4.0)


def test_causal_lowpass_is_exact_for_ramps_and_over_gaps():
    """A piecewise-linear input through the filter, against the ODE's exact solution."""
    from scipy.integrate import solve_ivp

    t = np.r_[np.arange(0, 10, 0.02), np.arange(12, 20, 0.02)]
    x = np.interp(t, [0, 5, 11, 20], [0.0, 8.0, 2.0, 6.0])  # kinks on sample times or in the gap
    y = causal_lowpass(t, x, 3.0)
    ref = solve_ivp(lambda s, yy: (np.interp(s, t, x) - yy) / 3.0, (0, t[-1]), [0.0], t_eval=t, max_step=0.01, rtol=1e-10, atol=1e-12).y[0]
    np.testing.assert_allclose(y, ref, atol=1e-6)
    # causal: changing the future does not change the past
    x2 = x.copy()
    x2[t > 15] = 0.0
    np.testing.assert_array_equal(causal_lowpass(t, x2, 3.0)[t <= 15], y[t <= 15])


USER_EFFECT = '''
import numpy as np
from skidsteer.model.effect_api import EffectBase, param

class BrakeDrag(EffectBase):
    name = "brake-drag"
    explain = "a dragging brake: a constant torque against the rotation of each wheel"
    physics = "dtau = tau_b sign(omega)"
    params = {"tau_b": param(0.1, "N m", 0.0, 5.0, "drag torque")}
    typical = {"tau_b": 0.5}

    def torques(self, ctx, values):
        tb = values["tau_b"]
        return tb * np.tanh(ctx.omega_l / 0.05), tb * np.tanh(ctx.omega_r / 0.05)
'''


def test_user_effect_file_is_loaded(tmp_path, pioneer):
    f = tmp_path / "my_effects.py"
    f.write_text(USER_EFFECT)
    effs = load_effects_file(f)
    assert [e.name for e in effs] == ["brake-drag"]
    known = candidates([f])
    assert "brake-drag" in known and REQUIRED <= set(known)
    e, vals = parse_effect_specs(["brake-drag=0.7"], known)
    assert vals == {"tau_b": 0.7}
    dl, _ = e[0].torques(_ctx(pioneer, [2.0], [2.0]), vals)
    np.testing.assert_allclose(dl, 0.7, rtol=1e-6)


@pytest.mark.parametrize(
    "text, match",
    [
        ("x = 1\n", "defines no effect"),
        ("raise RuntimeError('boom')\n", "cannot import"),
        (USER_EFFECT.replace('param(0.1, "N m", 0.0, 5.0', 'param(9.0, "N m", 0.0, 5.0'), "outside its bounds"),
        (USER_EFFECT.replace('"tau_b"', '"mu"'), "collide"),
        (USER_EFFECT.replace('name = "brake-drag"', 'name = "viscous"'), "already defined"),
    ],
)
def test_bad_user_effect_files(tmp_path, text, match):
    f = tmp_path / "bad.py"
    f.write_text(text)
    with pytest.raises(InputError, match=match):
        candidates([f])


def test_effect_specs_errors():
    known = library()
    with pytest.raises(InputError, match="unknown effect"):
        parse_effect_specs(["viscus"], known)
    with pytest.raises(InputError, match="outside"):
        parse_effect_specs(["viscous=-1"], known)
    with pytest.raises(InputError, match="no parameter"):
        parse_effect_specs(["viscous.c=1"], known)
    e, v = parse_effect_specs(["winding-temperature.wt_tau=50,viscous"], known)
    assert [x.name for x in e] == ["winding-temperature", "viscous"]
    assert v["wt_tau"] == 50.0 and v["wt_k"] == known["winding-temperature"].typical["wt_k"]


def test_electrical_hooks_apply_in_order(pioneer):
    lib = library()
    ctx = _ctx(pioneer, [5.0], [5.0])
    i = np.array([-1.0])
    u = np.array([3.0])
    a = apply_electrical([lib["no-load-current"], lib["regen-efficiency"]], ctx, {"i_0": 0.4, "eta_gen": 0.5}, i, i, u, u)
    b = apply_electrical([lib["regen-efficiency"], lib["no-load-current"]], ctx, {"i_0": 0.4, "eta_gen": 0.5}, i, i, u, u)
    assert not np.allclose(a[0], b[0])  # order matters and is the given one
    assert len(LIBRARY_CLASSES) == len(library())


def test_side_no_load_current_is_per_motor(pioneer):
    """Each side gets its own constant current along its rotation, and the voltage its R_e drop."""
    v, _ = pioneer
    e = library()["side-no-load-current"]
    ctx = _ctx(pioneer, [3.0, -3.0], [-2.0, 2.0])
    z = np.zeros(2)
    il, ir, ul, ur = e.electrical(ctx, {"i_0l": 0.3, "i_0r": 0.8}, z, z, z, z)
    np.testing.assert_allclose(il, [0.3, -0.3], rtol=1e-6)
    np.testing.assert_allclose(ir, [-0.8, 0.8], rtol=1e-6)
    np.testing.assert_allclose(ul, v.R_e * il)
    np.testing.assert_allclose(ur, v.R_e * ir)
    # equal per-motor currents are the shared no-load current
    a = e.electrical(ctx, {"i_0l": 0.4, "i_0r": 0.4}, z, z, z, z)
    b = library()["no-load-current"].electrical(ctx, {"i_0": 0.4}, z, z, z, z)
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y)


def test_motoring_only_current_reports_i_gen_while_braking(pioneer):
    """A generating motor (current against its rotation) reports i_gen with the current's
    sign; a motoring one reports its current; the voltage is untouched; mirror symmetric."""
    e = library()["motoring-only-current"]
    w = np.array([5.0, 5.0, -5.0, -5.0])
    i = np.array([2.0, -3.0, -2.0, 3.0])  # motoring, generating, motoring, generating
    u = np.array([1.0, 2.0, 3.0, 4.0])
    ctx = _ctx(pioneer, w, w)
    il, ir, ul, ur = e.electrical(ctx, {"i_gen": 0.6}, i, -i, u, u)
    np.testing.assert_allclose(il, [2.0, -0.6, -2.0, 0.6])
    np.testing.assert_array_equal(ul, u)
    # the mirrored motion (speeds and currents negated) gives the negated report
    ctx_m = _ctx(pioneer, -w, -w)
    il_m, _, _, _ = e.electrical(ctx_m, {"i_gen": 0.6}, -i, i, u, u)
    np.testing.assert_allclose(il_m, -il)


@pytest.mark.parametrize("cls", LIBRARY_CLASSES, ids=lambda c: c.name)
def test_every_library_effect_documents_its_parameters_with_units(cls):
    """The class docstring says what the effect models and names each parameter with its
    unit and bounds (the reference a user reads before ``--effect NAME=VALUE``)."""
    import inspect

    doc = inspect.getdoc(cls)
    assert doc and cls.__doc__ is not EffectBase.__doc__
    assert "Attributes\n----------\nparams : dict of str to Parameter" in doc
    for k, p in cls.params.items():
        assert f"``{k}`` [{p.unit}], in [{p.min:g}, {p.max:g}]" in doc or (f"``{k}``" in doc and f"[{p.unit}], in [{p.min:g}, {p.max:g}]" in doc), k


def test_every_library_class_is_public_in_its_kind_module():
    import importlib

    for c in LIBRARY_CLASSES:
        assert c.__module__.startswith("skidsteer.model.effects_"), c
        assert c.__name__ in importlib.import_module(c.__module__).__all__, c


def test_readme_own_effect_block_loads_as_printed(tmp_path, pioneer):
    """The README's ``my_effects.py`` block, extracted verbatim, is a valid effects file and
    its effect does what its ``physics`` says (equal and opposite torques ~ yaw rate)."""
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    begin = readme.index("```python\n# my_effects.py\n") + len("```python\n")
    f = tmp_path / "my_effects.py"
    f.write_text(readme[begin:readme.index("```", begin)], encoding="utf-8")
    (e,) = load_effects_file(f)
    assert e.name == "yaw-damping" and isinstance(e, EffectBase)
    ctx = _ctx(pioneer, [1.0, 2.0], [3.0, 2.0])
    dl, dr = e.torques(ctx, {"c_yaw": 5.0})
    v, t = pioneer
    yaw = v.r * (np.array([3.0, 2.0]) - np.array([1.0, 2.0])) / (t.alpha * v.B)
    np.testing.assert_allclose(dr, 5.0 * yaw * v.r / v.B, rtol=1e-12)
    np.testing.assert_allclose(dl, -dr, rtol=1e-12)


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


def test_a_parameter_name_used_by_two_effects(tmp_path):
    """Two effects sharing a parameter name: a user's files -> InputError naming them; in
    the library call itself a SkidsteerError (diagnose skips such a candidate)."""
    from skidsteer.model.effect_api import effect_params
    from skidsteer.model.errors import SkidsteerError

    f = tmp_path / "dup.py"
    f.write_text("from skidsteer.model.effect_api import EffectBase, param\n"
                 "class Dup(EffectBase):\n    name = 'dup'\n    explain = 'x'\n"
                 "    params = {'visc_c': param(0.1, 'N m s/rad', 0.0, 1.0)}\n"
                 "    def torques(self, ctx, values):\n        return 0.0, 0.0\n")
    with pytest.raises(InputError, match=r"--effects-from .*dup.py: effect parameter 'visc_c' is defined by two effects"):
        candidates([f])
    lib = library()
    with pytest.raises(SkidsteerError, match="'visc_c' is defined by two effects"):
        effect_params([lib["viscous"], library()["viscous"]])
