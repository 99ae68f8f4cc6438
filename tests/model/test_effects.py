"""The effects library: each effect's physics against an independent statement of it, the
user-effect loader, and the command-line effect specs."""

from __future__ import annotations


import numpy as np
import pytest

from effect_ctx import step_context as _ctx

from skidsteer.model.effect_api import EffectBase
from skidsteer.model.effects import apply_electrical, candidates, combined_loads, library, LIBRARY_CLASSES, load_effects_file, parse_effect_specs

from skidsteer.model.errors import InputError

REQUIRED = {"grade", "viscous", "rolling-speed", "load-split", "load-transfer", "winding-temperature", "regen-efficiency", "no-load-current", "side-asymmetry", "side-no-load-current", "motoring-only-current"}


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


def test_combined_loads_add_their_deviations(pioneer):
    lib = library()
    ctx = _ctx(pioneer, [4.0], [6.0], dwl=1.0, dwr=1.0)
    vals = {"cg_dy": 0.03, "cg_h": 0.2}
    a = lib["load-split"].loads(ctx, vals)
    b = lib["load-transfer"].loads(ctx, vals)
    c = combined_loads([lib["load-split"], lib["load-transfer"]], ctx, vals)
    for k in ("front_left", "rear_left", "front_right", "rear_right"):
        np.testing.assert_allclose(getattr(c, k), getattr(a, k) + getattr(b, k) - 0.25)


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
